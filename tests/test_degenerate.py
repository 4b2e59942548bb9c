"""Degenerate geometry and exact thresholds, stated as rules (issue 15), for every robot class.

Each planar rule runs against the production kernel (compiled) and the numpy reference kept
in tests/reference_numpy.py, so that a bug injected into either is caught; the same rules are
carried over to the spatial point mass and the rigid bodies (rank loss, parallel and zero
columns, exact ties, an attachment point on a grid point in 2-D, 3-D and 6-D).

Rules:
- a column of W with |w| <= 1e-12 is zero: it spans nothing and is on no side of a facet;
  a longer one counts, however short;
- exact ties (a column on a facet's hyperplane, product exactly 0) count on no side;
- every column zero: Z = {0}, outside the WCW, margin -(r_f + |c_f|) - (r_m + |c_m|);
- all columns parallel (rank 1) or, in d dimensions, W of rank < d: the flat zonotope's
  facets along the missing directions count too (its ends; virtual columns of zero range),
  so the margin's sign stays exact; outside the WCW;
- an attachment point within singular_tol (1e-9 of the robot's size) of its segment's ground
  point is singular (NaN stiffness and margin, outside both workspaces); 1e-6 away is not.
"""

from __future__ import annotations

import numpy as np
import pytest
import reference_numpy
from helpers import robot_from

from cdprstiff.kernels import fields
from cdprstiff.kernels.closure import wfw_tolerance
from cdprstiff.kernels.compiled import evaluate_points
from cdprstiff.kernels.geometry import geometry_from_robot, make_geometry
from cdprstiff.kernels.kinematics import singular
from cdprstiff.kernels.stiffness import min_norm_tensions_3
from cdprstiff.kernels.workspace import column_crosses

IMPLEMENTATIONS = {"compiled": fields.evaluate, "numpy reference": reference_numpy.evaluate}
both = pytest.mark.parametrize("evaluate", IMPLEMENTATIONS.values(), ids=IMPLEMENTATIONS.keys())


def planar(points, cables, center=(0.0, 0.0), radius=0.1, tension=(0.1, 1.0)):
    data = {
        "name": "degenerate",
        "points": {k: list(v) for k, v in points.items()},
        "cables": cables,
        "tension": {"min": tension[0], "max": tension[1]},
        "force": {"radius": radius, "center": list(center)},
        "grid": {"n": 5},
    }
    return geometry_from_robot(robot_from(data))


def at(evaluate, geom, x, y):
    out = evaluate(geom, np.atleast_1d(np.asarray(x, float)), np.atleast_1d(np.asarray(y, float)))
    return {k: v.reshape(-1) for k, v in out.items()}


# ---------------------------------------------------------------- planar point mass (issue 15)


@both
def test_antiparallel_columns_on_a_line_are_no_side_of_it(evaluate):
    # 1: A and B antiparallel (their cross is exactly 0), C and D above: a closed half-plane holds all
    g = planar(
        {"A": (-1, 0), "B": (1, 0), "C": (-0.5, 1), "D": (0.5, 1)}, [["A", "P"], ["B", "P"], ["C", "P"], ["D", "P"]]
    )
    got = at(evaluate, g, [0.0, 0.3, -0.4], [0.0, 0.0, 0.0])
    assert not got["wcw"].any()


@both
@pytest.mark.parametrize("cx", [5.0, -5.0])
def test_segment_zonotope_ends_bound_it_on_both_sides(evaluate, cx):
    # 2: Z = [-0.9, 0.9] x {0}; a far force on either side along the line is out of reach
    g = planar({"A": (-1, 0), "B": (1, 0)}, [["A", "P"], ["B", "P"]], center=(cx, 0.0), radius=0.0)
    got = at(evaluate, g, [-0.5, 0.0, 0.5], [0.0, 0.0, 0.0])
    np.testing.assert_allclose(got["wfw_margin"], 0.9 - 5.0, rtol=1e-15)
    assert not got["wfw"].any()


@both
def test_every_column_cancelling_leaves_the_origin_alone(evaluate):
    # 3 and 6: [A,P,B] and [B,P,A] with P on AB: both columns are exactly zero
    g = planar({"A": (-1, 0), "B": (1, 0)}, [["A", "P", "B"], ["B", "P", "A"]], center=(0.3, 0.4), radius=0.1)
    got = at(evaluate, g, [0.0, 0.25], [0.0, 0.0])
    np.testing.assert_array_equal(got["wfw_margin"], -(0.1 + 0.5))
    assert not got["wcw"].any()
    assert not got["wfw"].any()


@both
def test_a_zero_first_column_does_not_hide_the_segment_ends(evaluate):
    # 4: cable 0's column is rounding noise, the others along x: Z is a segment, c0 beyond its end
    g = planar(
        {"C": (-1, -1), "D": (3, 3), "A": (-1, 0), "B": (1, 0)},
        [["C", "P", "D"], ["A", "P"], ["B", "P"]],
        center=(5.0, 0.0),
        radius=0.0,
    )
    got = at(evaluate, g, 0.0, 0.0)
    np.testing.assert_allclose(got["wfw_margin"], 0.9 - 5.0, rtol=1e-15)
    assert not got["wfw"][0]


def test_lp_sweep_counts_a_zero_margin_as_exactly_feasible(tmp_path):
    # 5: margin exactly 0 at the centre (the unit disk touches the square Z): n_wfw_exact = n_wfw
    from cdprstiff.run.sweep import run_sweep

    data = {
        "name": "square",
        "points": {"A": [-1, 0], "B": [1, 0], "C": [0, -1], "D": [0, 1]},
        "cables": [["A", "P"], ["B", "P"], ["C", "P"], ["D", "P"]],
        "tension": {"min": 0.0, "max": 1.0},
        "force": {"radius": 1.0, "center": [0, 0]},
        "grid": {"n": 5},
    }
    robot = robot_from(data)
    exact = run_sweep(robot, tmp_path / "exact.h5")
    got = at(fields.evaluate, geometry_from_robot(robot), 0.0, 0.0)
    assert got["wfw_margin"][0] == 0.0
    assert not got["wfw"][0]  # a tie: on the boundary (issue 14), counted as such
    assert exact["n_wfw_boundary"] >= 1
    lp = run_sweep(robot, tmp_path / "lp.h5", wfw_method="lp")
    assert lp["n_wfw_exact"] == exact["n_wfw"]


@both
def test_a_short_column_above_the_zero_threshold_still_spans(evaluate):
    # 7: P 1e-8 above AB: [A,P,B] leaves a column of length 2e-8, which closes the wrench set
    g = planar({"A": (-1, 0), "B": (1, 0), "C": (-1, 1), "D": (1, 1)}, [["A", "P", "B"], ["C", "P"], ["D", "P"]])
    got = at(evaluate, g, 0.0, 1e-8)
    assert got["wcw"][0] == 1


def test_closed_form_tensions_leave_a_nearly_rank_deficient_w_undecided():
    # 8: det(W W^T) / trace^2 about 1.5e-13, below RANK_RTOL = 1e-12: the QP decides, not the formula
    eps = 1.4e-6
    jx = (np.array([3.0]), np.array([-3.0]), np.array([-3.0]))
    jy = (np.array([0.0]), np.array([eps]), np.array([-eps]))
    _, _, decided = min_norm_tensions_3(jx, jy, column_crosses(jx, jy), np.full(3, 0.1), np.full(3, 1.0), np.zeros(2))
    assert not decided[0]


@both
def test_an_anchor_is_singular_and_a_point_near_it_is_not(evaluate):
    # 9: one batch, P exactly on an anchor and 1e-6 from it
    g = planar({"A": (-1, 0), "B": (1, 0), "C": (0, 1)}, [["A", "P"], ["B", "P"], ["C", "P"]])
    got = at(evaluate, g, [-1.0, -1.0 + 1e-6], [0.0, 0.0])
    assert np.isnan(got["lambda_min"][0])
    assert np.isnan(got["wfw_margin"][0])
    assert np.isfinite(got["lambda_min"][1])
    assert np.isfinite(got["wfw_margin"][1])
    assert got["wcw"][0] == 0
    assert got["wfw"][0] == 0
    mask = singular(g, np.array([-1.0, -1.0 + 1e-6]), np.array([0.0, 0.0]))
    assert mask.tolist() == [True, False]


# ---------------------------------------------------------------- the same rules in 3-D and 6-D


def spatial(ground, mult, **kw):
    return make_geometry(np.asarray(ground, float), np.asarray(mult), **kw)


def pts3(*p):
    p = np.asarray(p, float).reshape(-1, 3)
    return {"x": p[:, 0], "y": p[:, 1], "z": p[:, 2]}


def test_spatial_exact_ties_are_no_side():
    # A, B, E in the plane z = 0 through P (exact zero z parts), C and D above: z >= 0 holds them all
    g = spatial([(-1, 0, 0), (1, 0, 0), (0, -1, 0), (0, 1, 1), (0.5, 0.5, 1)], np.eye(5, dtype=int))
    assert evaluate_points(g, pts3((0, 0, 0)))["wcw"][0] == 0


def test_spatial_short_column_spans_and_zero_columns_do_not():
    ground = [(-1, 0, 0), (1, 0, 0), (1, 0, 1), (-0.5, 0.866, 1), (-0.5, -0.866, 1)]
    mult = [[1, 1, 0, 0, 0], [0, 0, 1, 0, 0], [0, 0, 0, 1, 0], [0, 0, 0, 0, 1]]
    g = spatial(ground, mult)
    got = evaluate_points(g, pts3((0, 0, 1e-8), (0, 0, 0)))
    assert got["wcw"].tolist() == [1, 0]  # 2e-8 counts; exactly on AB the column is zero


def test_spatial_all_columns_cancelling():
    g = spatial([(-1, 0, 0), (1, 0, 0)], [[1, 1], [1, 1]], force_center=(0.3, 0.4, 1.2), force_radius=0.1)
    got = evaluate_points(g, pts3((0, 0, 0), (0.5, 0, 0)))
    np.testing.assert_array_equal(got["wfw_margin"], -(0.1 + 1.3))
    assert not got["wcw"].any()
    assert not got["wfw"].any()


def test_planar_rigid_all_columns_cancelling():
    # a cable from A through platform point b to B with A, p + R b, B on a line: force and moment cancel
    g = make_geometry(
        [(-1, 0), (1, 0)],
        [[1, 1], [1, 1]],
        body=[(0.1, 0), (0.1, 0)],
        force_center=(0.3, 0.4),
        force_radius=0.1,
        moment_center=(0.2,),
        moment_radius=0.05,
    )
    got = evaluate_points(g, {"x": np.array([-0.1]), "y": np.array([0.0])})
    np.testing.assert_allclose(got["wfw_margin"], -(0.1 + 0.5) - (0.05 + 0.2), rtol=1e-15)
    assert got["wcw"][0] == 0
    assert got["wfw"][0] == 0


@pytest.mark.parametrize(
    ("center", "feasible"),
    [((5, 0, 0), False), ((-5, 0, 0), False), ((0.2, 0, 0), True), ((-0.85, 0, 0), True), ((0.2, 0.1, 0), False)],
)
def test_spatial_parallel_columns_keep_the_margin_sign_exact(center, feasible):
    # Z = [-0.9, 0.9] x {0} x {0}: rank 1 in 3-D; virtual columns give its ends and sides
    g = spatial([(-1, 0, 0), (1, 0, 0)], np.eye(2, dtype=int), force_center=center)
    got = evaluate_points(g, pts3((-0.3, 0, 0), (0.4, 0, 0)))
    assert (got["wfw_margin"] >= 0).tolist() == [feasible] * 2
    # a force inside the flat Z fits only on its line: a boundary point (issue 14)
    tol = wfw_tolerance(g)
    assert (np.abs(got["wfw_margin"]) <= tol).tolist() == [feasible] * 2
    assert not got["wfw"].any()
    assert not got["wcw"].any()


def test_spatial_rank_two_keeps_the_margin_sign_exact():
    # every anchor in the plane z = 0 and P in it: Z is a flat polygon; a centre in it (r = 0) fits
    ground = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]
    inside = spatial(ground, np.eye(4, dtype=int), force_center=(0.1, 0.0, 0.0))
    off = spatial(ground, np.eye(4, dtype=int), force_center=(0.1, 0.0, 1e-6))
    p = pts3((0.1, 0.2, 0.0))
    fits = evaluate_points(inside, p)
    assert fits["wfw_margin"][0] >= 0
    assert abs(fits["wfw_margin"][0]) <= wfw_tolerance(inside)
    assert fits["wfw"][0] == 0  # a boundary point, not inside (issue 14)
    assert evaluate_points(off, p)["wfw_margin"][0] < -wfw_tolerance(off)
    assert evaluate_points(off, p)["wfw"][0] == 0


CORNERS = np.array([[sx, sy, sz] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)], float)


@pytest.mark.parametrize("cls", ["spatial_point", "planar_rigid", "spatial_rigid"])
def test_an_attachment_on_a_grid_point_is_singular_and_one_near_it_is_not(cls):
    if cls == "spatial_point":
        g = spatial(CORNERS * 2, np.eye(8, dtype=int))
        a = g.ground[0]
        poses = pts3(a, a + np.array([1e-6, 0, 0]))
    elif cls == "planar_rigid":
        g = make_geometry(
            [(-2, -1), (2, -1), (2, 1), (-2, 1)],
            np.eye(4, dtype=int),
            body=[(-0.1, 0), (0.1, 0), (0.1, 0.1), (-0.1, 0.1)],
        )
        a = g.ground[0] - g.body[0]  # p with p + R b = G (phi = 0)
        poses = {"x": np.array([a[0], a[0] + 1e-6]), "y": np.array([a[1], a[1]])}
    else:
        g = make_geometry(CORNERS * [2, 1.5, 1], np.eye(8, dtype=int), body=CORNERS * 0.1)
        a = g.ground[3] - g.body[3]
        poses = pts3(a, a + np.array([0, 1e-6, 0]))
    got = evaluate_points(g, poses)
    for name, values in got.items():
        if values.dtype == np.uint8:
            assert values[0] == 0, name
        else:
            assert np.isnan(values[0]), name
            assert np.isfinite(values[1]) or name.startswith(("lambda", "ratio", "rot")), name
    assert np.isfinite(got["wfw_margin"][1])
