"""Sweeps of every robot class (issue 11): N-D fields with their dimension scales, the per-class
means, the total-orientation workspaces of a phi sweep, and the same determinism as the planar
point mass (bitwise for any worker count, chunking and resume)."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest
from helpers import assert_same_results, ok, read_file

from cdprstiff.kernels.compiled import evaluate_points
from cdprstiff.kernels.geometry import geometry_from_robot
from cdprstiff.kernels.specs import field_specs
from cdprstiff.robot import load_robot, parse_robot
from cdprstiff.robot.bundled import resolve
from cdprstiff.run.store import read_summary
from cdprstiff.run.sweep import run_sweep

# small grids of the bundled robots of each new class (nx != ny != nz: transpositions show)
SMALL = {
    "spatial_point8": {"nx": 7, "ny": 6, "nz": 5},
    "spatial_differential": {"nx": 9, "ny": 8, "nz": 5},
    "planar_rigid5": {"nx": 13, "ny": 11},
    "spatial_rigid8": {"nx": 6, "ny": 5, "nz": 4},
}
MEANS = {
    "spatial_point": ("lambda_mid",),
    "planar_rigid": ("rot",),
    "spatial_rigid": ("lambda_mid", "rot_min", "rot_max"),
}


def small(name: str):
    return load_robot(resolve(name)).with_grid(**SMALL[name])


@pytest.fixture(scope="module", params=list(SMALL))
def swept(request, sweep_result):
    """(robot, result file, summary) of each class's small grid."""
    return sweep_result(small(request.param))


def test_fields_have_the_grid_shape_and_scales(swept):
    robot, out, _ = swept
    names = robot.grid.names
    with h5py.File(out, "r") as f:
        assert f.attrs["robot_class"] == robot.robot_class
        assert [a.decode() if isinstance(a, bytes) else a for a in f.attrs["axes"]] == list(names)
        for name, values in robot.grid.axes:
            np.testing.assert_array_equal(f[name][...], values)
            assert f[name].attrs["units"] == ("rad" if name == "phi" else "m")
        for field, spec in field_specs(robot.robot_class).items():
            d = f[field]
            assert d.shape == robot.grid.shape, field
            assert d.dtype == spec.dtype, field
            assert [dim[0].name.lstrip("/") for dim in d.dims] == list(names), field
            assert d.attrs["units"] == spec.units


def test_fields_are_the_kernel_at_every_grid_pose(swept):
    # the sweep's fields are the compiled points kernel's at the grid's poses, bitwise
    robot, out, _ = swept
    mesh = np.meshgrid(*(v for _, v in robot.grid.axes), indexing="ij")
    poses = {name: m.ravel() for (name, _), m in zip(robot.grid.axes, mesh, strict=True)}
    want = evaluate_points(geometry_from_robot(robot), poses)
    data, _, _ = read_file(out)
    for field, values in want.items():
        got = data[field].ravel()
        assert np.array_equal(got, values, equal_nan=True), field


def test_summary_means_are_over_the_wcw(swept):
    robot, out, summary = swept
    data, _, stored = read_file(out)
    wcw = data["wcw"].astype(bool)
    assert summary["n_wcw"] == int(wcw.sum()) > 0
    assert summary["n_points"] == robot.grid.n_points
    for name in ("lambda_min", "lambda_max", "ratio", *MEANS[robot.robot_class]):
        assert summary[f"mean_{name}"] == pytest.approx(float(np.mean(data[name][wcw])), rel=1e-12), name
        assert stored[f"mean_{name}"] == summary[f"mean_{name}"]
    assert summary["wcw_coverage"] == summary["n_wcw"] / robot.grid.n_points
    assert read_summary(out)["robot_class"] == robot.robot_class


def test_stiffness_values_are_ordered(swept):
    _robot, out, _ = swept
    data, _, _ = read_file(out)
    wcw = data["wcw"].astype(bool)
    lo, hi = data["lambda_min"][wcw], data["lambda_max"][wcw]
    assert np.all(lo <= hi)
    if "lambda_mid" in data:
        assert np.all(lo <= data["lambda_mid"][wcw])
        assert np.all(data["lambda_mid"][wcw] <= hi)
    if "rot_min" in data:
        assert np.all(data["rot_min"][wcw] <= data["rot_max"][wcw])
    np.testing.assert_array_equal(data["ratio"][wcw], lo / hi)


@pytest.mark.parametrize(("workers", "chunk_size"), [(2, 1), (2, 17), (1, 29)])
def test_bitwise_identical_for_any_workers_and_chunks(swept, tmp_path, workers, chunk_size):
    # chunk sizes that cut z-slices in odd places: rows of one chunk span two slices
    robot, out, summary = swept
    other = tmp_path / "other.h5"
    assert run_sweep(robot, other, workers=workers, chunk_size=chunk_size) == summary
    assert_same_results(other, out)


def test_resume_of_a_3d_sweep_is_bitwise(tmp_path):
    from cdprstiff.run import store

    robot = small("spatial_rigid8")
    clean = tmp_path / "clean.h5"
    run_sweep(robot, clean, workers=1)
    out = tmp_path / "r.h5"
    run_sweep(robot, out, workers=1, chunk_size=12)
    # turn the result back into a partial file with half its chunks undone
    part = store.partial_path(out)
    out.rename(part)
    with h5py.File(part, "r+") as f:
        f.attrs.modify("complete", np.uint8(0))
        done = f["chunks"]["done"][...]
        done[::2] = 0
        f["chunks"]["done"][...] = done
    run_sweep(robot, out, workers=2, chunk_size=12, resume=True)
    assert_same_results(out, clean)


def test_xarray_opens_a_3d_result(swept):
    xr = pytest.importorskip("xarray")
    robot, out, _ = swept
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert tuple(ds["wcw"].dims) == robot.grid.names
        assert ds["lambda_min"].attrs["units"] == "N/m"


# ---------------------------------------------------------------- orientation sweeps

PHI_SWEEP = """\
name: pr_phi
points: {A1: [-2, 1.5], A2: [2, 1.5], A3: [2, -1.5], A4: [-2, -1.5], F1: [0, 1.5]}
platform: {B1: [-0.2, 0.15], B2: [0.2, 0.15], B3: [0.2, -0.15], B4: [-0.2, -0.15]}
cables: [[A1, B2, F1, B1], [A2, B1], [A3, B3], [A4, B4], [A2, B3]]
cable: {E: 1.0e11, A: 1.26e-5}
tension: {min: 10, max: 800}
force: {radius: 20, center: [0, 49.05]}
moment: {radius: 1, center: 0}
grid: {x: [-1.6, 1.6], y: [-1.2, 1.2], nx: 15, ny: 11, phi: [-deg(20), deg(20)], nphi: 5}
"""


def test_an_orientation_sweep_gives_the_total_orientation_workspaces(tmp_path):
    robot = parse_robot(PHI_SWEEP)
    out = tmp_path / "phi.h5"
    summary = run_sweep(robot, out, workers=2, chunk_size=40)
    data, attrs, stored = read_file(out)
    assert data["wcw"].shape == (5, 11, 15)
    np.testing.assert_allclose(data["phi"], np.radians(np.linspace(-20, 20, 5)), rtol=0, atol=1e-15)
    for name in ("wcw", "wfw"):
        total = data[f"{name}_total"]
        assert total.shape == (11, 15)
        np.testing.assert_array_equal(total, np.all(data[name].astype(bool), axis=0))
        n = int(total.sum())
        assert 0 < n < total.size  # a real boundary inside the grid
        assert summary[f"n_{name}_total"] == stored[f"n_{name}_total"] == n
        assert summary[f"{name}_total_coverage"] == n / (11 * 15)
    # each phi slice is the fixed-orientation sweep at that phi
    for k, phi in enumerate(data["phi"]):
        fixed = parse_robot(
            PHI_SWEEP.replace(", phi: [-deg(20), deg(20)], nphi: 5}", "}") + f"orientation: {float(phi)!r}\n"
        )
        one = run_sweep(fixed, tmp_path / f"fixed{k}.h5", workers=1)
        got, _, _ = read_file(tmp_path / f"fixed{k}.h5")
        assert np.array_equal(got["wcw"], data["wcw"][k])
        assert np.array_equal(got["lambda_min"], data["lambda_min"][k], equal_nan=True)
        assert one["n_wcw"] == int(data["wcw"][k].sum())
    with h5py.File(out, "r") as f:
        assert [d[0].name.lstrip("/") for d in f["wcw_total"].dims] == ["y", "x"]
    assert attrs["robot_class"] == "planar_rigid"


def test_cli_sweeps_and_tables_every_class(tmp_path):
    outs = []
    for name in SMALL:
        out = tmp_path / f"{name}.h5"
        result = ok("sweep", name, "--n", 5, "-o", out, "--workers", 1)
        assert "WCW" in result.stdout
        outs.append(out)
    table = ok("table", *outs).stdout
    for name in SMALL:
        assert name in table
    assert math.isfinite(read_summary(outs[0])["mean_lambda_mid"])


# ---------------------------------------------------------------- ParaView


def test_a_3d_result_gets_an_xdmf_sidecar_that_names_its_datasets(swept):
    import xml.etree.ElementTree as ET

    robot, out, _ = swept
    side = out.with_suffix(".xdmf")
    if len(robot.grid.shape) == 2:
        assert not side.exists()  # planar: no sidecar
        return
    assert side.is_file()
    root = ET.parse(side).getroot()
    grid = root.find("Domain/Grid")
    topo = grid.find("Topology")
    assert topo.get("TopologyType") == "3DRectMesh"
    assert topo.get("Dimensions") == " ".join(map(str, robot.grid.shape))
    with h5py.File(out, "r") as f:
        coords = [item.text for item in grid.find("Geometry").findall("DataItem")]
        assert coords == [f"{out.name}:/{a}" for a in reversed(robot.grid.names)]  # X, Y, Z
        names = []
        for attr in grid.findall("Attribute"):
            item = attr.find("DataItem")
            file, dataset = item.text.split(":")
            assert file == out.name
            d = f[dataset]
            assert " ".join(map(str, d.shape)) == item.get("Dimensions")
            assert int(item.get("Precision")) == d.dtype.itemsize
            names.append(attr.get("Name"))
    assert set(field_specs(robot.robot_class)) <= set(names)


def test_a_planar_result_has_no_sidecar(tmp_path, case1):
    out = tmp_path / "p.h5"
    run_sweep(case1.with_grid(n=5), out, workers=1)
    assert not out.with_suffix(".xdmf").exists()


# ---------------------------------------------------------------- options of every class


@pytest.mark.parametrize("name", list(SMALL))
@pytest.mark.parametrize("options", [{"model": "full"}, {"wfw_method": "lp", "polygon": 6}])
def test_sweeps_with_options_for_every_class(tmp_path, name, options):
    robot = load_robot(resolve(name)).with_grid(n=4)
    one = tmp_path / "one.h5"
    summary = run_sweep(robot, one, workers=1, **options)
    two = tmp_path / "two.h5"
    assert run_sweep(robot, two, workers=2, chunk_size=9, **options) == summary
    assert_same_results(two, one)  # bitwise, for any workers and chunking
    data, attrs, stored = read_file(one)
    assert attrs["robot_class"] == robot.robot_class
    assert attrs["wfw_method"] == options.get("wfw_method", "exact")
    shape = robot.grid.shape
    assert data["unsolved"].shape == shape
    assert stored["n_mean"] == summary["n_mean"]
    if options.get("model") == "full":
        assert data["tension"].shape == (*shape, robot.n_cables)
        feasible = data["tension_feasible"].astype(bool)
        assert summary["n_tension_feasible"] == int(feasible.sum())
        t = data["tension"][feasible]
        tmin = np.array([c.tmin for c in robot.cables])
        tmax = np.array([c.tmax for c in robot.cables])
        assert np.all(t >= tmin - 1e-9 * tmax)
        assert np.all(t <= tmax * (1 + 1e-9))
        mask = data["wcw"].astype(bool) & feasible
        assert summary["n_mean"] == int(mask.sum())
        if mask.any():
            assert summary["mean_lambda_min"] == pytest.approx(float(np.mean(data["lambda_min"][mask])), rel=1e-12)
    else:
        # the polytope contains the required set: the LP's WFW lies inside the exact one
        lp = data["wfw"].astype(bool)
        assert np.all(data["wfw_margin"][lp] >= 0)
        assert summary["n_wfw_exact"] == int(np.count_nonzero(data["wfw_margin"] >= 0))
        assert summary["n_lp_unsolved"] == 0
