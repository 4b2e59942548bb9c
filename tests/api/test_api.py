"""The Python API (issue 13): robots from any source, changed copies, sweeps in memory and into
files bitwise equal to the CLI's, fields at any poses, one pose, results, tables and studies."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
import xarray as xr
from helpers import CONFIGS, MINIMAL_YAML, assert_same_results, ok, run_cli

import cdprstiff
from cdprstiff.errors import CdprError, ResultFileError, RobotFileError
from cdprstiff.robot.bundled import bundled_names

# one small robot of every class, and the sweeps with options (planar point masses), on grids
# with nx != ny (!= nz) so that a transposition shows
SWEEPS = {
    "planar_point": ("case1", {"nx": 13, "ny": 11}, {}),
    "spatial_point": ("spatial_differential", {"nx": 6, "ny": 5, "nz": 4}, {}),
    "planar_rigid": ("planar_rigid5", {"nx": 9, "ny": 7}, {}),
    "spatial_rigid": ("spatial_rigid8", {"nx": 5, "ny": 4, "nz": 3}, {}),
    "full model": ("case4", {"nx": 9, "ny": 7}, {"model": "full"}),
    "lp": ("case1", {"nx": 7, "ny": 6}, {"wfw_method": "lp", "polygon": 8}),
}
PHI_SWEEP = {"phi": [-0.2, 0.2], "nphi": 3, "nx": 7, "ny": 5}


def _bare(robot):
    return replace(robot, source="", path="")


def _without_created(ds: xr.Dataset) -> xr.Dataset:
    out = ds.load().copy()
    out.attrs.pop("created", None)
    return out


def assert_bitwise(got: xr.Dataset, want: xr.Dataset) -> None:
    """The same variables, coordinates and attributes (all but ``created``), values bitwise."""
    got, want = _without_created(got), _without_created(want)
    assert got.identical(want), (set(got.variables) ^ set(want.variables), got.attrs.keys() ^ want.attrs.keys())
    for name, v in want.variables.items():
        assert got[name].dtype == v.dtype, name
        assert got[name].values.tobytes() == v.values.tobytes(), name


# ---------------------------------------------------------------- import cdprstiff stays light


def test_import_cdprstiff_loads_nothing_heavy():
    code = (
        "import sys, cdprstiff\n"
        "heavy = {'numpy', 'numba', 'h5py', 'xarray', 'pandas', 'cvxpy', 'clarabel', 'matplotlib', 'yaml', 'typer'}\n"
        "print(sorted({m.split('.')[0] for m in sys.modules} & heavy))\n"
        "assert callable(cdprstiff.sweep) and 'sweep' in dir(cdprstiff)\n"
        "print(sorted({m.split('.')[0] for m in sys.modules} & {'xarray', 'h5py', 'matplotlib', 'cvxpy'}))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    first, second = proc.stdout.splitlines()
    assert first == "[]"
    assert second == "[]"  # looking the API up imports none of these either


def test_every_public_name_resolves_and_is_documented():
    for name in cdprstiff.__all__:
        value = getattr(cdprstiff, name)
        if callable(value):
            assert value.__doc__, name
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = cdprstiff.nope
    assert (CONFIGS.parent / "cdprstiff" / "py.typed").is_file()


# ---------------------------------------------------------------- robots


def test_load_robot_from_a_path_a_name_text_and_a_mapping():
    import yaml

    path = CONFIGS / "case1.yaml"
    text = path.read_text()
    by_path = cdprstiff.load_robot(path)
    for other in (
        cdprstiff.load_robot(str(path)),
        cdprstiff.load_robot("case1"),
        cdprstiff.load_robot(text),
        cdprstiff.load_robot(yaml.safe_load(text)),
        cdprstiff.load_robot(by_path),
    ):
        assert _bare(other) == _bare(by_path)
    assert cdprstiff.load_robot("case1").source == text  # the file's text, as a sweep records it
    with pytest.raises(RobotFileError, match="no bundled robot of that name"):
        cdprstiff.load_robot("case99")
    with pytest.raises(RobotFileError, match=r"<text>: cables\[0\]\[0\]: unknown point 'X'"):
        cdprstiff.load_robot(MINIMAL_YAML.replace("[B1, P]", "[X, P]"))
    with pytest.raises(TypeError):
        cdprstiff.load_robot(3)


@pytest.mark.parametrize("name", bundled_names())
def test_to_yaml_gives_the_same_robot(name):
    robot = cdprstiff.load_robot(name)
    assert _bare(cdprstiff.load_robot(robot.to_yaml())) == _bare(robot)


def test_replace_changes_a_copy_and_validates_it():
    robot = cdprstiff.load_robot("case1")
    changed = robot.replace(tension={"max": 2.0}, force=0.2, grid={"n": 21}, cables={1: {"E": 5.0}})
    assert [(c.tmin, c.tmax) for c in changed.cables] == [(0.1, 2.0)] * 3
    assert changed.force_radius == 0.2
    assert changed.force_center == (0.0, 0.0)
    assert (changed.grid.nx, changed.grid.ny, changed.grid.x) == (21, 21, (-1.0, 1.0))
    assert [c.E for c in changed.cables] == [1.0, 5.0, 1.0]
    assert robot.cables[0].tmax == 1.0
    assert robot.grid.nx == 401
    # the copy's source is a robot file of the copy: what a sweep records and --resume compares
    assert _bare(cdprstiff.load_robot(changed.source)) == _bare(changed)
    assert changed.path == robot.path
    both = robot.replace(tension=(0.2, 3.0), cable={"A": 0.002})
    assert {(c.tmin, c.tmax, c.A) for c in both.cables} == {(0.2, 3.0, 0.002)}
    with pytest.raises(RobotFileError, match=r"^case1.replace\(\): tension: needs min < max"):
        robot.replace(tension=(2.0, 1.0))
    with pytest.raises(RobotFileError, match=r"grid.n: a grid needs at least 2 points"):
        robot.replace(grid={"n": 1})
    with pytest.raises(RobotFileError, match=r"cables\[0\].E: must be > 0"):
        robot.replace(cables={0: {"E": -1}})
    with pytest.raises(RobotFileError, match="no cable 7"):
        robot.replace(cables={7: {"E": 1}})
    with pytest.raises(TypeError, match="unexpected keyword"):
        robot.replace(tensions=(0, 1))


def test_tuples_and_numpy_values_in_a_mapping_are_sequences_and_numbers():
    import yaml

    data = yaml.safe_load(MINIMAL_YAML)
    with_tuples = {
        **data,
        "points": {name: tuple(xy) for name, xy in data["points"].items()},
        "cables": [tuple(route) for route in data["cables"]],
        "grid": {"n": np.int64(5)},
    }
    assert _bare(cdprstiff.load_robot(with_tuples)) == _bare(cdprstiff.load_robot(data))
    robot = cdprstiff.load_robot("case1")
    assert robot.replace(points=robot.points).points == robot.points  # its own points are tuples
    moved = robot.replace(points={"B1": np.array([0.1, 0.9])}, tension=(np.float64(0.2), 2), grid={"n": np.int64(11)})
    assert (moved.points["B1"], moved.cables[0].tmin, moved.grid.nx) == ((0.1, 0.9), 0.2, 11)


def test_a_mapping_yaml_cannot_hold_is_a_robot_file_error():
    import yaml

    data = yaml.safe_load(MINIMAL_YAML)
    with pytest.raises(RobotFileError, match=r"^<mapping>: points.B1: expected a number, text, a list or a mapping"):
        cdprstiff.load_robot({**data, "points": {**data["points"], "B1": object()}})
    looped = dict(data)
    looped["grid"] = {"n": 5, "inner": looped}
    with pytest.raises(RobotFileError, match=r"^<mapping>: grid: nested more than \d+ levels deep"):
        cdprstiff.load_robot(looped)
    with pytest.raises(RobotFileError, match=r"^case1.replace\(\): points.B1: expected a number"):
        cdprstiff.load_robot("case1").replace(points={"B1": {1, 2}})


# ---------------------------------------------------------------- sweeps


@pytest.fixture(scope="module", params=list(SWEEPS))
def swept(request, tmp_path_factory):
    """The CLI's file, the API's in-memory sweep and its sweep into a file, of one robot."""
    name, counts, options = SWEEPS[request.param]
    robot = cdprstiff.load_robot(name).replace(grid=counts)
    d = tmp_path_factory.mktemp("api")
    robot_file = d / "robot.yaml"
    robot_file.write_text(robot.source)
    flags = [f"--{k.replace('_', '-')}={v}" for k, v in options.items()]
    ok("sweep", robot_file, "-o", d / "cli.h5", "--workers", 2, "--quiet", *flags)
    from_file = cdprstiff.load_robot(robot_file)
    memory = cdprstiff.sweep(from_file, workers=2, **options)
    written = cdprstiff.sweep(from_file, workers=1, output=d / "api.h5", **options)
    return d, memory, written


def test_sweep_in_memory_is_the_cli_file_bitwise(swept):
    d, memory, _ = swept
    assert_bitwise(memory, cdprstiff.open_result(d / "cli.h5"))
    assert not list(d.glob("*.partial"))


def test_sweep_into_a_file_writes_the_cli_file(swept):
    d, _, written = swept
    assert_same_results(d / "api.h5", d / "cli.h5")
    assert_bitwise(written, cdprstiff.open_result(d / "cli.h5"))
    assert written.encoding["source"].endswith("api.h5")


def test_summary_is_the_files_and_in_the_attributes(swept):
    d, memory, _ = swept
    want = cdprstiff.summary(d / "cli.h5")
    got = cdprstiff.summary(memory)
    assert got["file"] == "(in memory)"
    same = {"file": "", "created": ""}
    assert json.dumps({**got, **same}) == json.dumps({**want, **same})  # keys in the same order too
    for key in ("mean_lambda_min", "wcw_coverage", "n_points"):
        assert memory.attrs[key] == want[key] or (np.isnan(want[key]) and np.isnan(memory.attrs[key]))
    assert cdprstiff.summary(cdprstiff.open_result(d / "cli.h5")) == {**want, "file": str(d / "cli.h5")}


def test_table_of_datasets_and_files_is_the_cli_table(swept):
    d, _, written = swept
    for fmt in ("text", "json", "csv"):
        cli = ok("table", d / "api.h5", "--format", fmt).stdout.rstrip("\n")
        assert cdprstiff.table(d / "api.h5", fmt) == cli
        assert cdprstiff.table([written], fmt) == cli.replace(str(d / "api.h5"), written.encoding["source"])
    with pytest.raises(CdprError, match="--format: unknown format 'xml'"):
        cdprstiff.table(written, "xml")


def test_an_orientation_sweep_in_memory_is_the_file_with_its_totals(tmp_path):
    robot = cdprstiff.load_robot("planar_rigid5").replace(grid=PHI_SWEEP)
    memory = cdprstiff.sweep(robot, workers=2)
    written = cdprstiff.sweep(robot, workers=1, output=tmp_path / "phi.h5")
    assert memory.wcw_total.dims == ("y", "x")
    assert memory.attrs["n_wcw_total"] == int(memory.wcw.all("phi").sum())
    assert_bitwise(memory, written)


def test_sweep_with_n_and_its_errors(tmp_path):
    ds = cdprstiff.sweep("case3", n=9, workers=1)
    assert ds.sizes == {"y": 9, "x": 9}
    assert ds.attrs["robot_yaml"] == (CONFIGS / "case3.yaml").read_text()
    with pytest.raises(CdprError, match="--model: unknown model 'rigid'"):
        cdprstiff.sweep("case3", n=9, model="rigid")
    with pytest.raises(CdprError, match="--polygon: at most 1024"):
        cdprstiff.sweep("case3", n=9, wfw_method="lp", polygon=5000)
    with pytest.raises(CdprError, match="give output="):
        cdprstiff.sweep("case3", n=9, compress="lzf")
    with pytest.raises(ResultFileError, match="no such file"):
        cdprstiff.open_result(tmp_path / "missing.h5")
    seen = []
    cdprstiff.sweep("case3", n=9, workers=1, progress=lambda done, total: seen.append((done, total)))
    assert seen[0] == (0, 81)
    assert seen[-1] == (81, 81)


def test_a_changed_robot_sweeps_differently_and_resumes_only_itself(tmp_path):
    base = cdprstiff.load_robot("case1").replace(grid={"n": 31})
    strong = base.replace(tension={"max": 3.0})
    a = cdprstiff.sweep(base, workers=1)
    b = cdprstiff.sweep(strong, workers=1)
    assert b.attrs["wfw_coverage"] > a.attrs["wfw_coverage"]
    np.testing.assert_array_equal(a.wcw, b.wcw)  # the WCW does not depend on the tension limits
    assert b.attrs["robot_yaml"] == strong.source
    cdprstiff.sweep(base, workers=1, output=tmp_path / "r.h5")
    with pytest.raises(CdprError, match="exists, made from another robot file"):
        cdprstiff.sweep(strong, workers=1, output=tmp_path / "r.h5")
    assert cdprstiff.sweep(strong, workers=1, output=tmp_path / "r.h5", force=True).attrs["robot_yaml"] == strong.source


# ---------------------------------------------------------------- poses


EVALUATE = {
    "case1": {},
    "spatial_differential": {"z": "z"},
    "planar_rigid5": {},
    "spatial_rigid8": {"z": "z"},
}


@pytest.mark.parametrize("name", list(EVALUATE))
def test_evaluate_at_the_grid_points_is_the_sweep_bitwise(name):
    robot = cdprstiff.load_robot(name)
    counts = {"nx": 6, "ny": 5, **({"nz": 3} if robot.dim == 3 else {})}
    ds = cdprstiff.sweep(robot.replace(grid=counts), workers=1)
    axes = {a: xr.DataArray(ds[a].values, dims=a) for a in ds.attrs["axes"]}
    got = cdprstiff.evaluate(robot, axes["x"], axes["y"], axes.get("z")).transpose(*ds.attrs["axes"])
    for field in ds.data_vars:
        assert got[field].values.tobytes() == ds[field].values.tobytes(), field
        assert got[field].attrs == ds[field].attrs


def test_evaluate_broadcasts_numpy_arrays_along_a_trajectory():
    t = np.linspace(0.0, 2 * np.pi, 12)
    path = cdprstiff.evaluate("case1", 0.3 * np.cos(t), 0.3 * np.sin(t))
    assert path.lambda_min.dims == ("pose",)
    assert path.sizes["pose"] == 12
    np.testing.assert_array_equal(path.x, 0.3 * np.cos(t))
    grid = cdprstiff.evaluate("case1", np.linspace(-0.5, 0.5, 4)[None, :], np.linspace(-0.4, 0.4, 3)[:, None])
    assert grid.lambda_min.dims == ("pose_0", "pose_1")
    assert grid.lambda_min.shape == (3, 4)
    for i in range(3):  # each point alone gives the same numbers
        one = cdprstiff.evaluate("case1", float(grid.x[i, 1]), float(grid.y[i, 1]))
        assert one.lambda_min.shape == ()
        assert one.lambda_min.values.tobytes() == grid.lambda_min[i, 1].values.tobytes()
    rigid = cdprstiff.evaluate("planar_rigid5", 0.1, 0.0, phi=np.radians([-5.0, 0.0, 5.0]))
    assert rigid.rot.shape == (3,)
    assert "phi" in rigid.coords
    spatial = cdprstiff.evaluate("spatial_rigid8", 0.0, 0.0, 1.0, orientation=(0.0, 0.0, np.radians([0.0, 10.0])))
    assert spatial.rot_min.shape == (2,)
    for name, z in (("planar_rigid5", None), ("spatial_point8", 1.0), ("spatial_rigid8", 1.0)):  # every class
        lp = cdprstiff.evaluate(name, [0.0, 0.1], [0.0, 0.1], z, wfw_method="lp", polygon=8)
        assert lp.wfw_alpha.dims == ("pose",)
        tensions = cdprstiff.evaluate(name, [0.0, 0.1], [0.0, 0.1], z, model="full")
        assert tensions.tension.shape == (2, cdprstiff.load_robot(name).n_cables)
    full = cdprstiff.evaluate("case1", [0.1, -0.2], [0.2, 0.0], model="full")
    assert full.tension.dims == ("pose", "cable")
    assert bool(full.tension_feasible.all())


BAD_ARGUMENTS = {
    "sweep n float": (lambda: cdprstiff.sweep("case1", n=2.0, workers=1), "--n: expected an integer, got 2.0"),
    "sweep n text": (lambda: cdprstiff.sweep("case1", n="11", workers=1), "--n: expected an integer, got '11'"),
    "sweep n bool": (lambda: cdprstiff.sweep("case1", n=True, workers=1), "--n: expected an integer, got True"),
    "sweep_file n": (lambda: cdprstiff.sweep_file("case1", "r.h5", n=2.5), "--n: expected an integer, got 2.5"),
    "with_grid nx": (lambda: cdprstiff.load_robot("case1").with_grid(nx="3"), "--nx: expected an integer, got '3'"),
    "sweep workers": (lambda: cdprstiff.sweep("case1", n=5, workers=2.5), "--workers: expected an integer, got 2.5"),
    "sweep chunk": (lambda: cdprstiff.sweep("case1", n=5, chunk_size="9"), "--chunk-size: expected an integer"),
    "sweep progress": (lambda: cdprstiff.sweep("case1", n=5, progress=5), "progress: expected True, False or a call"),
    "table empty": (lambda: cdprstiff.table([]), "table: no results given"),
    "table number": (lambda: cdprstiff.table(5), "table: expected a result file"),
    "table of numbers": (lambda: cdprstiff.table([5]), "table: expected a result file"),
    "point text": (lambda: cdprstiff.point("case1", "a", 0.1), "point: X: expected a number, got 'a'"),
    "point None": (lambda: cdprstiff.point("case1", 0.1, None), "point: Y: expected a number, got None"),
    "point huge": (lambda: cdprstiff.point("case1", 10**400, 0.1), "point: X: a number too large for a float"),
    "point z": (lambda: cdprstiff.point("spatial_point8", 0, 0, "a"), "point: Z: expected a number"),
    "point phi": (lambda: cdprstiff.point("planar_rigid5", 0, 0, phi="a"), "point: --phi: expected a number"),
    "point orientation": (
        lambda: cdprstiff.point("spatial_rigid8", 0, 0, 0.5, orientation=(1, 2)),
        "point: --orientation: expected (roll, pitch, yaw)",
    ),
    "evaluate text": (lambda: cdprstiff.evaluate("case1", "a", 0.0), "evaluate: the poses must be numbers"),
    "lp text": (lambda: cdprstiff.wfw_lp_problem("case1", "a", 0.0), "wfw_lp_problem: X: expected a number"),
    "study n": (lambda: cdprstiff.study("study_paper_family", n=2.0), "--n: expected an integer, got 2.0"),
    "study workers": (lambda: cdprstiff.study("study_paper_family", n=5, workers=2.5), "--workers: expected an int"),
    "study workers 0": (lambda: cdprstiff.study("study_paper_family", n=5, workers=0), "--workers: at least 1"),
    "study rtol": (
        lambda: cdprstiff.study_file("study_paper_family", "s.h5", n=5, converged="x"),
        "--rtol: expected a number, got 'x'",
    ),
    "load_robot empty": (lambda: cdprstiff.load_robot(""), "'': no file name given"),
    "load_study empty": (lambda: cdprstiff.load_study(""), "'': no file name given"),
    "open_result empty": (lambda: cdprstiff.open_result(""), "'': no file name given"),
    "summary empty": (lambda: cdprstiff.summary(""), "'': no file name given"),
    "open_study empty": (lambda: cdprstiff.open_study(""), "'': no file name given"),
    "sweep output empty": (lambda: cdprstiff.sweep("case1", n=5, output=""), "'': no file name given"),
    "sweep output number": (lambda: cdprstiff.sweep("case1", n=5, output=5), "expected a file name"),
    "sweep scheduler": (lambda: cdprstiff.sweep("case1", n=5, scheduler=5), "--scheduler: expected an address"),
}


@pytest.mark.parametrize("what", list(BAD_ARGUMENTS))
def test_a_bad_argument_is_a_cdpr_error_not_a_type_error(what, tmp_path, monkeypatch):
    call, message = BAD_ARGUMENTS[what]
    monkeypatch.chdir(tmp_path)
    with pytest.raises(CdprError) as info:
        call()
    assert message in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_evaluate_refuses_a_pose_the_class_does_not_take():
    with pytest.raises(CdprError, match="needs z"):
        cdprstiff.evaluate("spatial_point8", 0.0, 0.0)
    with pytest.raises(CdprError, match="is planar"):
        cdprstiff.evaluate("case1", 0.0, 0.0, 1.0)
    with pytest.raises(CdprError, match="phi is for planar rigid bodies"):
        cdprstiff.evaluate("case1", 0.0, 0.0, phi=0.1)
    with pytest.raises(CdprError, match="x must be finite"):
        cdprstiff.evaluate("case1", [0.0, np.nan], 0.0)


POINTS = {
    "case1": ([-0.2, 0.1], {}),
    "spatial_differential": ([0.1, 0.0, 0.5], {}),
    "planar_rigid5": ([0.1, 0.2], {"phi": 0.05}),
    "spatial_rigid8": ([0.0, 0.1, 1.0], {"orientation": (0.0, 0.05, 0.1)}),
}


@pytest.mark.parametrize("model", ["elastic", "full"])
@pytest.mark.parametrize("name", list(POINTS))
def test_point_to_dict_is_what_point_json_prints(name, model):
    coords, extra = POINTS[name]
    result = cdprstiff.point(name, *coords, model=model, **extra)
    flags = []
    if "phi" in extra:
        flags = ["--phi", extra["phi"]]
    if "orientation" in extra:
        flags = ["--orientation", *extra["orientation"]]
    printed = ok("point", name, *coords, "--model", model, "--json", *flags).stdout
    assert result.to_dict() == json.loads(printed)
    assert result.to_json() == printed.rstrip("\n")
    assert result.lambda_min == result.fields["lambda_min"]
    assert result.eigenvectors.shape[0] == result.eigenvalues.shape[0]  # one row per eigenvalue
    assert str(result) == ok("point", name, *coords, "--model", model, *flags).stdout.rstrip("\n")


# ---------------------------------------------------------------- studies

FAMILY = {
    "name": "six",
    "anchors": {"circle": {"count": 6, "radius": 1, "phase": 0}},
    "cables": 3,
    "shapes": ["classic", "two-segment"],
    "symmetry": 3,
    "grid": {"n": 11},
    "cases": ["case3"],
}


def test_study_returns_the_designs_and_the_front(tmp_path):
    ds = cdprstiff.study(FAMILY, workers=1)
    assert ds.sizes["design"] == ds.attrs["n_designs"] > 1
    assert ds.routes.dims == ("design", "cable")
    assert ds.sizes["cable"] == 3
    front = ds.sel(design=ds.front)
    assert bool((front.pareto == 1).all())
    assert front.sizes["rank"] == ds.attrs["n_front"]
    assert list(ds.reference.values) == ["case3"]
    table = front[["shape", "mean_lambda_min", "mean_ratio", "wcw_coverage", "wfw_coverage"]].to_dataframe()
    assert len(table) == ds.attrs["n_front"]
    assert not list(tmp_path.iterdir())
    written = cdprstiff.study(FAMILY, workers=2, output=tmp_path / "s.h5")
    ok("study", "--report", tmp_path / "s.h5")
    assert written.identical(cdprstiff.open_study(tmp_path / "s.h5"))
    for name in ("mean_lambda_min", "wcw_coverage", "pareto", "front"):
        np.testing.assert_array_equal(written[name], ds[name])


# ---------------------------------------------------------------- the LP: a cvxpy model, and --solver


def test_the_lp_is_a_cvxpy_model_that_gives_the_sweeps_alpha_and_takes_constraints():
    ds = cdprstiff.sweep("case1", n=7, wfw_method="lp", polygon=16, workers=1)
    for i, j in ((3, 3), (2, 4), (4, 2), (1, 3)):
        x, y = float(ds.x[j]), float(ds.y[i])
        lp = cdprstiff.wfw_lp_problem("case1", x, y, polygon=16)
        want = float(ds.wfw_alpha[i, j])
        got = lp.solve()
        if np.isfinite(want):
            assert got == pytest.approx(want, rel=1e-6, abs=1e-7)  # two solvers' tolerances
        else:
            assert got == want  # -inf: infeasible
    # an extra constraint on one cable is the same as a robot with that cable's tmax lowered
    lp = cdprstiff.wfw_lp_problem("case1", -0.2, 0.1)
    limited = lp.with_constraints(lp.t[0] <= 0.6).solve()
    robot = cdprstiff.load_robot("case1").replace(cables={0: {"tension": {"max": 0.6}}})
    assert limited == pytest.approx(cdprstiff.wfw_lp_problem(robot, -0.2, 0.1).solve(), rel=1e-6)
    assert limited < lp.solve()
    assert lp.t.shape == (3, 32)
    assert lp.vertices.shape == (32, 2)
    # the problem is parametrised in W: another pose is a new W.value
    other = cdprstiff.wfw_lp_problem("case1", 0.1, 0.3)
    lp.W.value = other.W.value
    assert lp.solve() == pytest.approx(other.solve(), rel=1e-9)
    with pytest.raises(CdprError, match="--polygon: a polygon needs at least 3 vertices"):
        cdprstiff.wfw_lp_problem("case1", 0.0, 0.0, polygon=2)
    for name, z, extra in (("spatial_point8", 1.0, {}), ("planar_rigid5", None, {"phi": 0.05})):  # other classes
        lp = cdprstiff.wfw_lp_problem(name, 0.1, 0.05, z, polygon=8, **extra)
        want = float(cdprstiff.evaluate(name, 0.1, 0.05, z, wfw_method="lp", polygon=8, **extra).wfw_alpha)
        assert lp.solve() == pytest.approx(want, rel=1e-6)


@pytest.mark.slow
def test_solver_solves_the_sweeps_lp_through_cvxpy(tmp_path):
    native = tmp_path / "native.h5"
    ok("sweep", "case1", "--n", 9, "--wfw-method", "lp", "--polygon", 8, "-o", native, "-w", 1, "-q")
    runs = []
    for workers in (1, 2):
        out = tmp_path / f"highs{workers}.h5"
        args = ["sweep", "case1", "--n", "9", "--wfw-method", "lp", "--polygon", "8", "--solver", "highs"]
        # the real command: a banner a solver prints at descriptor 1 would show in its stdout
        proc = run_cli(*args, "-o", out, "-w", workers)
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.splitlines()[0].startswith(f"{out}: 81 points"), proc.stdout  # no banner first
        runs.append(cdprstiff.open_result(out).load())
    a, b = runs
    assert a.attrs["solver"].startswith("cvxpy ")
    assert a.attrs["solver"].endswith(" HIGHS")
    assert a.wfw_alpha.values.tobytes() == b.wfw_alpha.values.tobytes()  # any worker count, bitwise
    ref = cdprstiff.open_result(native).load()
    np.testing.assert_array_equal(a.wfw, ref.wfw)
    np.testing.assert_allclose(a.wfw_alpha, ref.wfw_alpha, rtol=1e-6, atol=1e-7)
    assert a.attrs["n_lp_unsolved"] == 0
    memory = cdprstiff.sweep("case1", n=9, wfw_method="lp", polygon=8, solver="HIGHS", workers=1)
    assert memory.wfw_alpha.values.tobytes() == a.wfw_alpha.values.tobytes()


def test_an_unknown_or_misplaced_solver_is_one_line(tmp_path):
    from helpers import assert_one_error_line, invoke

    out = tmp_path / "r.h5"
    for args, message in (
        (["--wfw-method", "lp", "--solver", "nope"], "--solver: 'NOPE' is not a cvxpy solver; the installed"),
        (["--wfw-method", "lp", "--solver", "gurobi"], "--solver: 'GUROBI' is not installed"),
        (["--solver", "highs"], "--solver: names the solver of the LP; use it with --wfw-method lp"),
    ):
        result = invoke("sweep", "case1", "--n", 5, "-o", out, *args)
        assert_one_error_line(result)
        assert message in result.output
        assert not list(tmp_path.iterdir())


def test_a_spatial_study_has_its_anchors_in_3d():
    ds = cdprstiff.study("study_spatial_family", n=4, workers=1)
    assert ds.anchors.dims == ("anchor", "axis")
    assert list(ds.axis.values) == ["x", "y", "z"]
    assert ds.sizes["cable"] == 8
    assert ds.sizes["rank"] == ds.attrs["n_front"] >= 1
