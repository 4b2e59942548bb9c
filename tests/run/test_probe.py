"""`cdprstiff point` (run.probe, views.probe): one pose, of every class, against a sweep and the reference."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import h5py
import numpy as np
import pytest
import reference as ref
import yaml
from helpers import MINIMAL_YAML, assert_one_error_line, case, invoke, ok, robot_from, run_cli, strict_json

from cdprstiff.errors import CdprError
from cdprstiff.kernels.compiled import evaluate_points
from cdprstiff.kernels.geometry import geometry_from_robot
from cdprstiff.robot import load_robot
from cdprstiff.robot.bundled import resolve
from cdprstiff.run import store
from cdprstiff.run.probe import point_report
from cdprstiff.run.sweep import run_sweep

# point_report takes its scalar fields from the sweep's own kernel on the same coordinates,
# so they agree to rounding (in practice bitwise); 1e-12 leaves room for nothing else.
RTOL = 1e-12
SCALARS = ("lambda_min", "lambda_max", "ratio", "wfw_margin")
FLAGS = ("wcw", "wfw")


@pytest.fixture(scope="module")
def swept(sweep_result):
    """Case 1 and Case 4 swept on a 9 x 9 grid: the grid holds anchors (singular) and points outside."""
    out = {}
    for name in ("case1", "case4"):
        robot, path, _ = sweep_result(case(name).with_grid(n=9))
        out[name] = (robot, store.read_fields(path))
    return out


def assert_agrees(report, fields, i, j):
    where = f"at x={fields['x'][j]!r}, y={fields['y'][i]!r}"
    for name in SCALARS:
        want = fields[name][i, j]
        got = report[name]
        if np.isnan(want):
            assert got is None or np.isnan(got), f"{name} {where}"
        else:
            assert got == pytest.approx(want, rel=RTOL, abs=0), f"{name} {where}"
    for name in FLAGS:
        assert report[name] is bool(fields[name][i, j]), f"{name} {where}"


@pytest.mark.parametrize("name", ["case1", "case4"])
def test_point_report_equals_the_sweep_at_every_grid_point(swept, name):
    robot, fields = swept[name]
    for i, y in enumerate(fields["y"]):
        for j, x in enumerate(fields["x"]):
            assert_agrees(point_report(robot, float(x), float(y)), fields, i, j)


@pytest.mark.parametrize("name", ["case1", "case4"])
def test_point_json_equals_the_sweep(swept, name):
    _, fields = swept[name]
    wcw = fields["wcw"].astype(bool)
    inside = np.argwhere(wcw)[len(np.argwhere(wcw)) // 2]
    outside = np.argwhere(~wcw & np.isfinite(fields["lambda_min"]))[0]
    corner = (0, 0)
    for i, j in (tuple(inside), tuple(outside), corner):
        # repr round-trips a float exactly, so the CLI sees the sweep's own coordinates
        got = strict_json(ok("point", name, repr(float(fields["x"][j])), repr(float(fields["y"][i])), "--json").output)
        assert_agrees(got, fields, i, j)
        assert got["x"] == fields["x"][j]
        assert got["y"] == fields["y"][i]


def test_point_json_keys_and_shapes():
    got = strict_json(ok("point", "case1", "0.1", "-0.2", "--json").output)
    for key in ("x", "y", "lambda_min", "lambda_max", "ratio", "wcw", "wfw", "wfw_margin", "K", "J", "lengths"):
        assert key in got, key
    assert isinstance(got["wcw"], bool)
    assert isinstance(got["wfw"], bool)
    assert np.shape(got["K"]) == (2, 2)
    assert np.shape(got["J"]) == (3, 2)
    assert np.shape(got["W"]) == (2, 3)
    assert np.shape(got["lengths"]) == (3,)
    assert np.shape(got["D"]) == (3,)
    assert np.shape(got["eigenvectors"]) == (2, 2)
    assert got["model"] == "elastic"
    assert got["tension"] is None  # the elastic model needs no tensions


def test_singular_point_gives_nulls():
    # (-1, 0) is B2 of Case 1: the segment B2-P has no direction there
    got = strict_json(ok("point", "case1", "-1", "0", "--json").output)
    assert got["singular"] is True
    assert got["wcw"] is False
    assert got["wfw"] is False
    for key in ("lambda_min", "lambda_max", "ratio", "wfw_margin"):
        assert got[key] is None, key
    assert got["K"] == [[None, None], [None, None]]
    # the active lengths are still defined there
    np.testing.assert_allclose(got["lengths"], ref.active_lengths(case("case1"), (-1.0, 0.0)), rtol=1e-12)


@pytest.mark.parametrize("name", ["case1", "case3", "case4", "case5"])
def test_point_against_the_reference(name):
    robot = case(name)
    rng = np.random.default_rng(5)
    for x, y in rng.uniform(-0.6, 0.6, size=(5, 2)):
        r = point_report(robot, x, y)
        want = ref.point(robot, (x, y))
        # closed forms on both sides: agreement to rounding
        np.testing.assert_allclose(r["lengths"], ref.active_lengths(robot, (x, y)), rtol=1e-12)
        np.testing.assert_allclose(r["total_lengths"], ref.total_lengths(robot, (x, y)), rtol=1e-12)
        np.testing.assert_allclose(r["J"], ref.jacobian(robot, (x, y)), rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(r["D"], ref.cable_stiffnesses(robot, (x, y)), rtol=1e-12)
        assert r["lambda_min"] == pytest.approx(want["lambda_min"], rel=1e-10)
        assert r["lambda_max"] == pytest.approx(want["lambda_max"], rel=1e-10)
        assert r["wcw"] is bool(want["wcw"])


def test_k_w_and_eigen_are_consistent(case1):
    r = point_report(case1, 0.13, -0.21)
    J, K, D = r["J"], r["K"], r["D"]
    np.testing.assert_array_equal(r["W"], -J.T)
    np.testing.assert_allclose(K, J.T @ np.diag(D) @ J, rtol=1e-12)  # Eq. 12, elastic term
    assert K[0, 1] == K[1, 0]
    lmin, lmax = r["eigenvalues"]
    assert (lmin, lmax) == (r["lambda_min"], r["lambda_max"])
    assert r["ratio"] == pytest.approx(lmin / lmax, rel=1e-15)
    for lam, v in zip((lmin, lmax), r["eigenvectors"], strict=True):
        assert np.linalg.norm(v) == pytest.approx(1.0, rel=1e-14)
        np.testing.assert_allclose(K @ v, lam * v, rtol=1e-10, atol=1e-16)
    assert r["eigenvectors"][0] @ r["eigenvectors"][1] == pytest.approx(0.0, abs=1e-14)


def test_k_scales_with_ea_and_its_eigenvectors_do_not():
    # invariance: K scales with EA, its eigenvectors do not
    data = yaml.safe_load(MINIMAL_YAML)
    a = point_report(robot_from(data), 0.05, -0.1)
    b = point_report(robot_from({**data, "cable": {"E": 2.0e11, "A": 1.0e-6}}), 0.05, -0.1)
    scale = 2.0e11 * 1.0e-6 / 1.0e-3
    np.testing.assert_allclose(b["K"], scale * a["K"], rtol=1e-12)
    np.testing.assert_allclose(b["eigenvectors"], a["eigenvectors"], atol=1e-12)


@pytest.mark.parametrize(("x", "y"), [("-0.25", "0.1"), ("0.1", "-0.25"), ("-.2", "-1e-3")])
def test_negative_coordinates_need_no_double_dash(x, y):
    got = strict_json(ok("point", "case1", x, y, "--json").output)
    assert (got["x"], got["y"]) == (float(x), float(y))


def test_point_text():
    out = ok("point", "case1", "0", "0").output
    for words in ("case1 at P = (0, 0) m", "active length", "W = -J^T", "D = diag(k)", "K [N/m]", "lambda_min"):
        assert words in out, words
    assert "WCW: yes" in out
    assert "WFW: yes" in out


def test_point_unknown_model():
    result = invoke("point", "case1", "0", "0", "--model", "rigid")
    assert_one_error_line(result)
    assert "elastic" in result.output


@pytest.mark.parametrize("name", ["case1", "case4"])
def test_point_full_model_equals_a_full_sweep(tmp_path, name):
    robot = case(name).with_grid(n=9)
    path = tmp_path / f"{name}.h5"
    run_sweep(robot, path, workers=1, model="full")
    fields = store.read_fields(path, (*SCALARS, *FLAGS, "tension"))
    for i, y in enumerate(fields["y"]):
        for j, x in enumerate(fields["x"]):
            report = point_report(robot, float(x), float(y), model="full")
            assert_agrees(report, fields, i, j)
            np.testing.assert_array_equal(report["tension"], fields["tension"][i, j])
            if np.isfinite(report["lambda_min"]):
                # K printed by point is the one whose eigenvalues the sweep stored
                lo, hi = np.linalg.eigvalsh(report["K"])
                assert (lo, hi) == pytest.approx((report["lambda_min"], report["lambda_max"]), rel=1e-9)


def test_point_full_model_json_has_tensions():
    got = strict_json(ok("point", "case1", "0.1", "0.2", "--model", "full", "--json").output)
    assert got["model"] == "full"
    t = np.array(got["tension"])
    assert t.shape == (3,)
    assert np.all((t >= 0.1 - 1e-9) & (t <= 1.0 + 1e-9))  # within the tension limits
    J = np.array(got["J"])
    np.testing.assert_allclose(-J.T @ t, [0.0, 0.0], atol=1e-7)  # W t = force centre
    # the tension term dominates in the paper's units (E = 1 Pa): K is far above J^T D J
    elastic = strict_json(ok("point", "case1", "0.1", "0.2", "--json").output)
    assert got["lambda_min"] > 100 * elastic["lambda_min"]


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_point_not_finite(value):
    assert_one_error_line(invoke("point", "case1", value, "0"))


def test_point_takes_expressions_for_x_y_and_z_as_for_phi():
    done = run_cli("point", "case1", "deg(10)", "0.1*2", "--json")
    assert done.returncode == 0, done.stderr
    got = strict_json(done.stdout)
    assert (got["x"], got["y"]) == (math.radians(10), 0.1 * 2)
    assert got == strict_json(ok("point", "case1", repr(math.radians(10)), "0.2", "--json").output)
    assert strict_json(ok("point", "case1", "-cos(pi/3)/5", "-0.1", "--json").output)["x"] == -math.cos(math.pi / 3) / 5
    got = strict_json(ok("point", "spatial_point8", "0", "0", "1/2", "--json").output)
    assert got["z"] == 0.5


@pytest.mark.parametrize(("args", "where"), [(["abc", "0"], "X"), (["0", "1+"], "Y"), (["0", "0", "sqrt(-1)"], "Z")])
def test_a_bad_expression_for_x_y_or_z_is_one_line(args, where):
    result = invoke("point", "spatial_point8" if len(args) == 3 else "case1", *args)
    assert_one_error_line(result)
    assert result.output.startswith(f"error: {where}: ")


def test_point_bad_robot(write_yaml):
    path = write_yaml(MINIMAL_YAML.replace("B3: [1, -1]", "B3: [1]"))
    result = invoke("point", path, "0", "0")
    assert_one_error_line(result)
    assert "points.B3" in result.output


def test_point_report_rejects_unknown_model(case1):
    with pytest.raises(CdprError, match="unknown model"):
        point_report(case1, 0.0, 0.0, model="rigid")


@pytest.mark.parametrize("args", [["point", "case1", "0", "0", "--json"], ["show", "case1"]])
def test_point_and_show_do_not_import_matplotlib(args):
    code = (
        "import sys\n"
        "from cdprstiff.cli import app\n"
        f"app({args!r}, standalone_mode=False)\n"
        "assert 'matplotlib' not in sys.modules, 'matplotlib imported'\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr


# ---------------------------------------------------------------- every class

POSES = {
    "spatial_point8": ["0.1", "0.2", "1.4"],
    "spatial_differential": ["0.05", "-0.1", "0.4"],
    "planar_rigid5": ["0.1", "0.2", "--phi", "deg(5)"],
    "spatial_rigid8": ["0.1", "0.2", "1.0", "--orientation", "0", "0", "deg(5)"],
}


@pytest.mark.parametrize("config", list(POSES))
def test_point_reports_every_class(config):
    report = json.loads(ok("point", config, *POSES[config], "--json").output)
    robot = load_robot(resolve(config))
    dof = robot.dof
    assert report["robot_class"] == robot.robot_class
    assert np.shape(report["J"]) == (robot.n_cables, dof)
    assert np.shape(report["W"]) == (dof, robot.n_cables)
    k = np.array(report["K"])
    np.testing.assert_allclose(k, k.T, rtol=1e-12, atol=0)
    assert isinstance(report["wcw"], bool)
    # the scalar fields are the sweep kernel's at the same pose
    poses = {"x": np.array([float(report["x"])]), "y": np.array([float(report["y"])])}
    if "z" in report:
        poses["z"] = np.array([report["z"]])
    if robot.robot_class == "planar_rigid":
        poses["phi"] = np.array([report["phi"]])
        assert report["phi"] == pytest.approx(math.radians(5))
    if robot.robot_class == "spatial_rigid":
        poses["orientation"] = np.array([report["orientation"]])
    fields = evaluate_points(geometry_from_robot(robot), poses)
    for name, value in fields.items():
        assert report[name] == value[0], name
    text = ok("point", config, *POSES[config]).output
    assert "WCW:" in text
    assert ("rotational stiffness" in text) == robot.rigid


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["spatial_point8", "0", "0"], "needs Z"),
        (["case1", "0", "0", "1"], "planar"),
        (["case1", "0", "0", "--phi", "0.1"], "--phi is for planar rigid"),
        (["planar_rigid5", "0", "0", "--orientation", "0", "0", "0"], "--orientation is for spatial rigid"),
        (["case1", "1e308", "1e308"], "within"),
        (["case1", "nan", "0"], "finite"),
        (["planar_rigid5", "0", "0", "--phi", "deg("], "--phi"),
        (["planar_rigid5", "0", "0", "--phi", "1e9"], "within"),
    ],
)
def test_point_refuses_a_pose_the_class_does_not_take(args, words):
    result = invoke("point", *args)
    assert_one_error_line(result)
    assert words in result.output, result.output


@pytest.mark.parametrize("config", list(POSES))
def test_point_with_the_full_model_is_the_sweeps(config, tmp_path):
    # point --model full at a grid pose gives the --model full sweep's fields there, bitwise
    robot = load_robot(resolve(config)).with_grid(n=3)
    out = tmp_path / "full.h5"
    run_sweep(robot, out, workers=1, model="full")
    with h5py.File(out, "r") as f:
        centre = tuple(1 for _ in robot.grid.shape)  # the middle grid point
        want = {name: f[name][centre] for name in ("lambda_min", "lambda_max", "ratio", "wcw", "wfw_margin")}
        tension = f["tension"][centre]
        coords = [float(f[a][1]) for a in ("x", "y", "z") if a in f]
    args = [f"{v!r}" for v in coords]
    report = json.loads(ok("point", config, *args, "--model", "full", "--json").output)
    for name, value in want.items():
        got = report[name]
        assert (got is None and np.isnan(value)) or got == value, name
    np.testing.assert_array_equal(np.array(report["tension"], dtype=float), tension)
