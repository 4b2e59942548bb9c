"""Robot files of the four classes (issue 11): how the class is told apart, the new keys, their
errors (one line naming the file and the key), the grid's axes; and the input limits of issue 10
(items 12 and 13: deep nesting, numbers that would overflow)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import MINIMAL_YAML

from cdprstiff.errors import RobotFileError
from cdprstiff.robot import load_robot, parse_robot
from cdprstiff.robot.model import rotation_rpy
from cdprstiff.robot.schema import DEFAULT_GRID_N_3D, LIMITS

SPATIAL_POINT = """\
name: sp
points:
  A1: [1, 1, 2]
  A2: [-1, 1, 2]
  A3: [-1, -1, 2]
  A4: [1, -1, 2]
  F1: [0, 1.5, 2]
cables:
  - [A1, P, F1, P]
  - [A2, P]
  - [A3, P]
  - [A4, P]
force: {radius: 0.1, center: [0, 0, -1]}
grid: {x: [-0.5, 0.5], y: [-0.4, 0.4], z: [0, 1], n: 5}
"""

PLANAR_RIGID = """\
name: pr
points: {A1: [-2, 1], A2: [2, 1], A3: [2, -1], A4: [-2, -1], F1: [0, 2]}
platform: {B1: [-0.2, 0.1], B2: [0.2, 0.1], B3: [0.2, -0.1], B4: [-0.2, -0.1]}
cables:
  - [A1, B2, F1, B1]
  - [A2, B2]
  - [A3, B3]
  - [A4, B4]
moment: {radius: 0.01, center: 0}
orientation: deg(10)
grid: {x: [-1, 1], y: [-0.5, 0.5], n: 7}
"""

SPATIAL_RIGID = """\
name: sr
points:
  A1: [2, 1.5, 2]
  A2: [-2, 1.5, 2]
  A3: [-2, -1.5, 2]
  A4: [2, -1.5, 2]
  A5: [2, 1.5, 0]
  A6: [-2, 1.5, 0]
  A7: [-2, -1.5, 0]
  F1: [0, 1.5, 2]
platform:
  B1: [0.2, 0.15, 0.1]
  B2: [-0.2, 0.15, 0.1]
  B3: [-0.2, -0.15, 0.1]
  B4: [0.2, -0.15, 0.1]
  B5: [0.2, 0.15, -0.1]
  B6: [-0.2, 0.15, -0.1]
  B7: [-0.2, -0.15, -0.1]
cables:
  - [A1, B2, F1, B1]
  - [A2, B2]
  - [A3, B3]
  - [A4, B4]
  - [A5, B5]
  - [A6, B6]
  - [A7, B7]
force: {radius: 20, center: [0, 0, 100]}
moment: {radius: 2, center: [0, 0, 0]}
orientation: [0, 0, deg(5)]
grid: {x: [-1.6, 1.6], y: [-1.1, 1.1], z: [0.3, 1.7], n: 4}
"""


def edit(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def error_of(text: str) -> RobotFileError:
    with pytest.raises(RobotFileError) as info:
        parse_robot(text, "r.yaml")
    exc = info.value
    assert str(exc).startswith("r.yaml: "), str(exc)
    assert "\n" not in str(exc)
    return exc


# ---------------------------------------------------------------- the four classes


@pytest.mark.parametrize(
    ("text", "robot_class", "dim", "dof"),
    [
        (MINIMAL_YAML, "planar_point", 2, 2),
        (SPATIAL_POINT, "spatial_point", 3, 3),
        (PLANAR_RIGID, "planar_rigid", 2, 3),
        (SPATIAL_RIGID, "spatial_rigid", 3, 6),
    ],
)
def test_the_class_is_told_apart_by_dimension_and_platform(text, robot_class, dim, dof):
    robot = parse_robot(text)
    assert (robot.robot_class, robot.dim, robot.dof, robot.rigid) == (robot_class, dim, dof, "rigid" in robot_class)


def test_a_planar_point_mass_keeps_todays_model():
    robot = parse_robot(MINIMAL_YAML)
    assert robot.platform == {}
    assert (robot.moment_center, robot.moment_radius, robot.orientation) == ((), 0.0, ())
    assert robot.platform_points() == {"P": (0.0, 0.0)}
    assert robot.grid.shape == (5, 5)
    assert robot.grid.names == ("y", "x")
    np.testing.assert_array_equal(robot.rotation(), np.eye(2))


def test_spatial_point_mass():
    robot = parse_robot(SPATIAL_POINT)
    assert robot.points["F1"] == (0.0, 1.5, 2.0)
    assert robot.force_center == (0.0, 0.0, -1.0)
    assert robot.grid.shape == (5, 5, 5)
    assert robot.grid.names == ("z", "y", "x")
    assert robot.grid.z == (0.0, 1.0)
    assert robot.grid.n_points == 125
    assert robot.grid.n_rows == 25
    assert robot.platform_points() == {"P": (0.0, 0.0, 0.0)}


def test_planar_rigid_body():
    robot = parse_robot(PLANAR_RIGID)
    assert robot.platform["B2"] == (0.2, 0.1)
    assert robot.cables[0].route == ("A1", "B2", "F1", "B1")
    assert robot.moment_center == (0.0,)
    assert robot.moment_radius == 0.01
    assert robot.orientation == (math.radians(10),)
    c, s = math.cos(math.radians(10)), math.sin(math.radians(10))
    np.testing.assert_allclose(robot.rotation(), [[c, -s], [s, c]], rtol=0, atol=1e-16)
    assert robot.grid.shape == (7, 7)


def test_spatial_rigid_body():
    robot = parse_robot(SPATIAL_RIGID)
    assert robot.moment_center == (0.0, 0.0, 0.0)
    assert robot.orientation == (0.0, 0.0, math.radians(5))
    assert robot.grid.shape == (4, 4, 4)
    np.testing.assert_allclose(robot.rotation(), rotation_rpy(0, 0, math.radians(5)))


def test_rotation_rpy_is_rz_ry_rx():
    # R = Rz(yaw) Ry(pitch) Rx(roll): a roll alone turns y into z, a yaw alone x into y
    np.testing.assert_allclose(rotation_rpy(math.pi / 2, 0, 0) @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(rotation_rpy(0, 0, math.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(rotation_rpy(0, math.pi / 2, 0) @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    r = rotation_rpy(0.3, -0.7, 1.9)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(r) == pytest.approx(1.0)


def test_rigid_defaults():
    text = edit(PLANAR_RIGID, "moment: {radius: 0.01, center: 0}\norientation: deg(10)\n", "")
    robot = parse_robot(text)
    assert (robot.moment_center, robot.moment_radius, robot.orientation) == ((0.0,), 0.0, (0.0,))
    text = edit(SPATIAL_RIGID, "moment: {radius: 2, center: [0, 0, 0]}\norientation: [0, 0, deg(5)]\n", "")
    robot = parse_robot(text)
    assert (robot.moment_center, robot.moment_radius, robot.orientation) == ((0.0,) * 3, 0.0, (0.0,) * 3)


def test_spatial_default_grid_is_a_41_cube():
    robot = parse_robot(edit(SPATIAL_POINT, "grid: {x: [-0.5, 0.5], y: [-0.4, 0.4], z: [0, 1], n: 5}\n", ""))
    assert robot.grid.shape == (DEFAULT_GRID_N_3D,) * 3
    assert robot.grid.z == (-1.0, 1.0)


def test_per_axis_counts_and_with_grid():
    robot = parse_robot(edit(SPATIAL_POINT, "n: 5}", "nx: 3, ny: 4, nz: 5}"))
    assert robot.grid.shape == (5, 4, 3)
    assert robot.with_grid(n=6).grid.shape == (6, 6, 6)  # --n overrides every axis
    assert robot.with_grid(nz=2).grid.shape == (2, 4, 3)
    with pytest.raises(RobotFileError, match="at least 2"):
        robot.with_grid(n=1)


def test_orientation_sweep_of_a_planar_rigid_body():
    text = edit(PLANAR_RIGID, "orientation: deg(10)\n", "")
    text = edit(text, "n: 7}", "n: 7, phi: [-deg(10), deg(10)], nphi: 3}")
    robot = parse_robot(text)
    assert robot.grid.shape == (3, 7, 7)
    assert robot.grid.names == ("phi", "y", "x")
    np.testing.assert_allclose(robot.grid.phis, np.radians([-10, 0, 10]), atol=1e-16)
    assert robot.with_grid(n=4).grid.shape == (4, 4, 4)


def test_row_coords_walk_the_leading_axes_in_order():
    grid = parse_robot(edit(SPATIAL_POINT, "n: 5}", "nx: 3, ny: 4, nz: 2}")).grid
    coords = grid.row_coords(0, grid.n_rows)
    zz, yy = np.meshgrid(grid.zs, grid.ys, indexing="ij")  # flat row r = (r // ny, r % ny)
    np.testing.assert_array_equal(coords["z"], zz.ravel())
    np.testing.assert_array_equal(coords["y"], yy.ravel())
    part = grid.row_coords(3, 6)
    np.testing.assert_array_equal(part["y"], yy.ravel()[3:6])
    planar = parse_robot(MINIMAL_YAML).grid
    assert list(planar.row_coords(1, 3)) == ["y"]
    np.testing.assert_array_equal(planar.row_coords(1, 3)["y"], planar.ys[1:3])


def test_routes_of_rigid_bodies():
    # a passive ground-ground segment and a platform-platform segment (it moves with the platform)
    robot = parse_robot(edit(PLANAR_RIGID, "- [A2, B2]", "- [A2, B2, B3, A3, F1, B1]"))
    assert robot.cables[1].route == ("A2", "B2", "B3", "A3", "F1", "B1")
    # a route may start on the platform
    assert parse_robot(edit(PLANAR_RIGID, "- [A2, B2]", "- [B2, A2]")).cables[1].route == ("B2", "A2")


# ---------------------------------------------------------------- errors of issue 11


@pytest.mark.parametrize(
    ("text", "old", "new", "key", "words"),
    [
        (MINIMAL_YAML, "B2: [-1, -1]", "B2: [-1, -1, 0]", "points.B2", "same dimension"),
        (SPATIAL_POINT, "A2: [-1, 1, 2]", "A2: [-1, 1]", "points.A2", "same dimension"),
        (PLANAR_RIGID, "B1: [-0.2, 0.1]", "A1: [-0.2, 0.1]", "platform.A1", "already a ground point"),
        (PLANAR_RIGID, "B1: [-0.2, 0.1]", "B1: [-0.2, 0.1, 0]", "platform.B1", "coordinates"),
        (PLANAR_RIGID, "- [A2, B2]", "- [A2, P]", "cables[1][1]", "platform"),
        (PLANAR_RIGID, "B1: [-0.2, 0.1]", "P: [-0.2, 0.1]", "platform.P", "end-effector"),
        (PLANAR_RIGID, "- [A2, B2]", "- [A2, A3]", "cables[1]", "no active segment"),
        (PLANAR_RIGID, "- [A2, B2]", "- [A2, B2, B2]", "cables[1][2]", "twice in a row"),
        (MINIMAL_YAML, "grid: {n: 5}", "moment: {radius: 1}\ngrid: {n: 5}", "moment", "point mass takes no moment"),
        (MINIMAL_YAML, "grid: {n: 5}", "orientation: 0.1\ngrid: {n: 5}", "orientation", "no orientation"),
        (MINIMAL_YAML, "grid: {n: 5}", "grid: {n: 5, z: [0, 1]}", "grid.z", "no z axis"),
        (MINIMAL_YAML, "grid: {n: 5}", "grid: {n: 5, phi: [0, 1], nphi: 3}", "grid.phi", "planar rigid"),
        (SPATIAL_RIGID, "grid: {x:", "grid: {phi: [0, 1], x:", "grid.phi", "planar rigid"),
        (SPATIAL_RIGID, "orientation: [0, 0, deg(5)]", "orientation: [0, deg(5)]", "orientation", "3 coordinates"),
        (PLANAR_RIGID, "orientation: deg(10)", "orientation: [0, 1]", "orientation", "1 coordinates"),
        (SPATIAL_RIGID, "center: [0, 0, 0]}", "center: [0, 0]}", "moment.center", "3 coordinates"),
        (SPATIAL_POINT, "center: [0, 0, -1]}", "center: [0, -1]}", "force.center", "3 coordinates"),
        (PLANAR_RIGID, "radius: 0.01,", "radius: -1,", "moment.radius", ">= 0"),
        (PLANAR_RIGID, "n: 7}", "n: 7, nphi: 3}", "grid.nphi", "needs grid.phi"),
        (PLANAR_RIGID, "n: 7}", "n: 7, phi: [0, 1]}", "orientation", "not both"),
        (PLANAR_RIGID, "n: 7}", "n: 7, phi: [1, 0]}", "grid.phi", "min < max"),
    ],
)
def test_class_errors_are_one_line_naming_the_key(text, old, new, key, words):
    exc = error_of(edit(text, old, new))
    assert exc.key == key, str(exc)
    assert words in str(exc), str(exc)


# ---------------------------------------------------------------- issue 10, items 12 and 13


@pytest.mark.parametrize(
    "text",
    [
        "points: " + "[" * 10_000 + "]" * 10_000 + "\n",
        "points: " + "{a: " * 5_000 + "1" + "}" * 5_000 + "\n",
        "name: x\npoints:\n" + "".join("  " * (i + 1) + f"k{i}:\n" for i in range(40)) + "  " * 41 + "v\n",
    ],
    ids=["list 10000 deep", "mapping 5000 deep", "block mapping 40 deep"],
)
def test_deep_nesting_is_one_line(text):
    exc = error_of(text)
    assert "nested" in str(exc) or "deep" in str(exc), str(exc)


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("B1: [0, 1]", "B1: [1e308, 1]", "points.B1[0]"),
        ("B1: [0, 1]", "B1: [tan(pi/2), 1]", "points.B1[0]"),  # 1.6e16
        ("B1: [0, 1]", "B1: [e**700, 1]", "points.B1[0]"),
        ("grid: {n: 5}", "cable: {E: 1e308}\ngrid: {n: 5}", "cable.E"),
        ("grid: {n: 5}", "cable: {A: 1e308}\ngrid: {n: 5}", "cable.A"),
        ("grid: {n: 5}", "cable: {E: 1e-308, A: 1e-308}\ngrid: {n: 5}", "cable.E"),
        ("grid: {n: 5}", "cable: {E: 1e-10, A: 1e-10}\ngrid: {n: 5}", "cable"),  # E A = 1e-20 N
        ("grid: {n: 5}", "cable: {E: 1e14, A: 1e14}\ngrid: {n: 5}", "cable"),  # E A = 1e28 N
        ("grid: {n: 5}", "grid: {x: [-1e308, 1], n: 5}", "grid.x[0]"),
        ("grid: {n: 5}", "grid: {y: [-1, 2e6], n: 5}", "grid.y[1]"),
        ("grid: {n: 5}", "tension: {max: 1e300}\ngrid: {n: 5}", "tension.max"),
        ("grid: {n: 5}", "force: {radius: 1e300}\ngrid: {n: 5}", "force.radius"),
        ("grid: {n: 5}", "force: {center: [1e300, 0]}\ngrid: {n: 5}", "force.center[0]"),
        ("- [B2, P]", "- {route: [B2, P], E: 1e300}", "cables[1].E"),
    ],
)
def test_numbers_outside_the_sensible_range_are_refused(old, new, key):
    exc = error_of(edit(MINIMAL_YAML, old, new))
    assert exc.key == key, str(exc)
    assert "range" in str(exc), str(exc)


def test_the_limits_leave_real_robots_alone():
    # steel cable, 4 mm: E = 200 GPa, A = 1.26e-5 m^2; a 1 km stadium camera; a 1 mm micro-robot
    for modulus, a, size in ((2e11, 1.26e-5, 1000.0), (1.0, 1e-3, 1.0), (7e10, 1e-8, 1e-3)):
        text = MINIMAL_YAML.replace("grid: {n: 5}", f"cable: {{E: {modulus!r}, A: {a!r}}}\ngrid: {{n: 5}}")
        text = text.replace("[0, 1]", f"[0, {size!r}]")
        robot = parse_robot(text)
        assert modulus == robot.cables[0].E
    assert LIMITS["coordinate"] >= 1e4  # a 10 km cable robot still fits


def test_load_robot_refuses_a_huge_file(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_bytes(b"#" * (17 * 2**20))
    with pytest.raises(RobotFileError, match="larger than"):
        load_robot(path)


# ---------------------------------------------------------------- show, for every class


@pytest.mark.parametrize(
    ("config", "words"),
    [
        (
            "spatial_point8",
            ["class: spatial point mass", "A1  -2.000000   1.500000   3.000000", "force ball", "z [0.2, 2.8] m"],
        ),
        ("spatial_differential", ["B1 - P - E1 - M1 - P", "41 x 41 x 41 = 68921 points"]),
        (
            "planar_rigid5",
            [
                "class: planar rigid body",
                "platform points, body frame [m] (4)",
                "A1 - B2 - F1 - B1",
                "active:  A1-B2, B2-F1, F1-B1  (3)",
                "moment interval: 0 +- 1 N m",
                "orientation: phi 0 deg",
            ],
        ),
        (
            "spatial_rigid8",
            [
                "class: spatial rigid body",
                "moment ball: radius 2 N m around (0, 0, 0) N m",
                "roll 0, pitch 0, yaw 0 deg",
            ],
        ),
    ],
)
def test_show_prints_every_class(config, words):
    from helpers import ok

    out = ok("show", config).output
    for w in words:
        assert w in out, w


def test_show_a_platform_to_platform_segment():
    from cdprstiff.views.probe import describe_robot, format_robot

    robot = parse_robot(edit(PLANAR_RIGID, "- [A2, B2]", "- [A2, B2, B3, A3]"))
    info = describe_robot(robot)
    assert info["cables"][1]["active"] == [["A2", "B2"], ["B3", "A3"]]
    [seg] = info["cables"][1]["passive"]
    assert seg["segment"] == ["B2", "B3"]
    assert seg["on_platform"]
    assert seg["length"] == pytest.approx(0.2)
    assert "B2-B3 0.2 m (on the platform)" in format_robot(info)


# ---------------------------------------------------------------- point, for every class

POSES = {
    "spatial_point8": ["0.1", "0.2", "1.4"],
    "spatial_differential": ["0.05", "-0.1", "0.4"],
    "planar_rigid5": ["0.1", "0.2", "--phi", "deg(5)"],
    "spatial_rigid8": ["0.1", "0.2", "1.0", "--orientation", "0", "0", "deg(5)"],
}


@pytest.mark.parametrize("config", list(POSES))
def test_point_reports_every_class(config):
    import json

    from helpers import ok

    from cdprstiff.kernels.compiled import evaluate_points
    from cdprstiff.kernels.geometry import geometry_from_robot
    from cdprstiff.robot.bundled import resolve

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
    from helpers import assert_one_error_line, invoke

    result = invoke("point", *args)
    assert_one_error_line(result)
    assert words in result.output, result.output


@pytest.mark.parametrize("config", list(POSES))
def test_point_with_the_full_model_is_the_sweeps(config, tmp_path):
    # point --model full at a grid pose gives the --model full sweep's fields there, bitwise
    import json

    from helpers import ok

    from cdprstiff.robot.bundled import resolve
    from cdprstiff.run.sweep import run_sweep

    robot = load_robot(resolve(config)).with_grid(n=3)
    out = tmp_path / "full.h5"
    run_sweep(robot, out, workers=1, model="full")
    import h5py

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
