"""Robot files of the spatial and rigid classes (issue 11): how the class is told apart, the new
keys, their errors (one line naming the file and the key), the grid's axes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import MINIMAL_YAML, PLANAR_RIGID, SPATIAL_POINT, SPATIAL_RIGID

from cdprstiff.errors import RobotFileError
from cdprstiff.robot import parse_robot
from cdprstiff.robot.model import rotation_rpy
from cdprstiff.robot.schema import DEFAULT_GRID_N_3D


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
