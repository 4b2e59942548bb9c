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

import itertools

import numpy as np
import pytest
import reference as ref
import reference_numpy
from helpers import robot_from

from cdprstiff.analysis import margins
from cdprstiff.kernels import fields
from cdprstiff.kernels.closure import wfw_tolerance
from cdprstiff.kernels.compiled import evaluate_points
from cdprstiff.kernels.geometry import geometry_from_robot, make_geometry
from cdprstiff.kernels.planar_point_twin import column_crosses, min_norm_tensions_3, singular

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


# ---------------------------------------------------------------- found by mutation testing (make mutants)


@both
@pytest.mark.parametrize("angle", [90.0, 30.0])
@pytest.mark.parametrize("side", [5.0, -5.0])
@pytest.mark.parametrize(("m", "tmax"), [(1, 1.0), (2, 1.5)])
def test_segment_zonotope_ends_bound_it_along_any_direction(evaluate, angle, side, m, tmax):
    # 2 with the segment turned off the x axis, its columns of length m ([A,P,A] is A-P twice) and
    # tensions [0.1, tmax]: along u, Z = [-(tmax - 0.1) m, (tmax - 0.1) m] u and c0 = +/-5 u
    u = [float(np.cos(np.radians(angle))), float(np.sin(np.radians(angle)))]
    routes = [["A", "P"], ["B", "P"]] if m == 1 else [["A", "P", "A"], ["B", "P", "B"]]
    g = planar(
        {"A": (-u[0], -u[1]), "B": (u[0], u[1])},
        routes,
        center=(side * u[0], side * u[1]),
        radius=0.0,
        tension=(0.1, tmax),
    )
    got = at(evaluate, g, [0.3 * u[0], 0.0, -0.5 * u[0]], [0.3 * u[1], 0.0, -0.5 * u[1]])
    np.testing.assert_allclose(got["wfw_margin"], (tmax - 0.1) * m - 5.0, rtol=1e-12)
    assert not got["wfw"].any()


@both
@pytest.mark.parametrize(("side", "margin"), [(5.0, 1.9 - 5.0), (-5.0, 0.9 - 5.0)])
def test_an_uneven_segment_zonotope_has_two_different_ends(evaluate, side, margin):
    # 2 with per-cable limits: t_A in [0.1, 1], t_B in [0.1, 2] on the antiparallel columns -x and +x,
    # so Z = [0.1 - 1, 2 - 0.1] x {0} = [-0.9, 1.9] x {0}: the far end is 1.9 away on one side, 0.9 on the other
    data = {
        "name": "uneven",
        "points": {"A": [-1, 0], "B": [1, 0]},
        "cables": [
            {"route": ["A", "P"], "tension": {"min": 0.1, "max": 1.0}},
            {"route": ["B", "P"], "tension": {"min": 0.1, "max": 2.0}},
        ],
        "force": {"radius": 0.0, "center": [side, 0.0]},
        "grid": {"n": 5},
    }
    got = at(evaluate, geometry_from_robot(robot_from(data)), [-0.5, 0.0, 0.5], [0.0, 0.0, 0.0])
    np.testing.assert_allclose(got["wfw_margin"], margin, rtol=1e-12)
    assert not got["wfw"].any()


@both
@pytest.mark.parametrize("m", [1, 2])
def test_the_rank_test_is_relative_to_the_column_lengths(evaluate, m):
    # P = (0, d) off AB: the columns of [A,P] and [B,P] (length m) are at an angle of about 2d = 7e-13,
    # below PARALLEL_RTOL = 1e-12 for either length: the flat zonotope's ends count, the margin is
    # that of the segment [-0.9 m, 0.9 m] x {0} to c0 = (5, 0)
    routes = [["A", "P"], ["B", "P"]] if m == 1 else [["A", "P", "A"], ["B", "P", "B"]]
    g = planar({"A": (-1, 0), "B": (1, 0)}, routes, center=(5.0, 0.0), radius=0.0)
    got = at(evaluate, g, 0.0, 3.5e-13)
    np.testing.assert_allclose(got["wfw_margin"], 0.9 * m - 5.0, rtol=1e-9)
    assert got["wfw"][0] == 0


@both
@pytest.mark.parametrize("k", [0, 1, 2])
def test_a_cancelling_cable_is_a_zero_column_wherever_it_is_listed(evaluate, k):
    # [B,P,E] with P on BE: its column is rounding noise of either sign, which must not count as a
    # direction whichever of the three columns it is (n = 3: the sign test); U and D alone close nothing
    cables = [["U", "P"], ["D", "P"]]
    cables.insert(k, ["B", "P", "E"])
    g = planar({"B": (-1, 0), "E": (1, 0), "U": (0, 1), "D": (0, -1)}, cables)
    xs = np.concatenate([[0.0, 0.3, -0.7, 1 / 3], np.random.default_rng(9).uniform(-0.99, 0.99, 500)])
    got = at(evaluate, g, xs, np.zeros_like(xs))
    assert not got["wcw"].any(), np.flatnonzero(got["wcw"])[:10]
    assert not got["wfw"].any()


@both
@pytest.mark.parametrize("k", [0, 3])
def test_a_cancelling_cable_changes_no_workspace_field(evaluate, k):
    # [C,P,D] with P on the diagonal CD: its column is rounding noise in any direction; the wrench
    # set, and so WCW, WFW and the margin, are those of the triangle U, L, R alone (also where P is
    # outside the triangle and the centre outside Z: no facet along the noise)
    points = {"U": (0, 1), "L": (-1, -1), "R": (1, -1), "C": (-2, -2), "D": (2, 2)}
    base = [["U", "P"], ["L", "P"], ["R", "P"]]
    with_cable = [*base]
    with_cable.insert(k, ["C", "P", "D"])
    t = np.concatenate([[0.0], np.random.default_rng(11).uniform(-0.95, 0.95, 300)])  # at 0 exactly zero
    got = at(evaluate, planar(points, with_cable, center=(0.4, 0.3), radius=0.05), t, t)
    want = at(evaluate, planar(points, base, center=(0.4, 0.3), radius=0.05), t, t)
    assert 0 < want["wcw"].sum() < t.size
    assert (want["wfw_margin"] < 0).any()
    np.testing.assert_array_equal(got["wcw"], want["wcw"])
    np.testing.assert_array_equal(got["wfw"], want["wfw"])
    np.testing.assert_allclose(got["wfw_margin"], want["wfw_margin"], rtol=1e-12, atol=1e-12)


@both
@pytest.mark.parametrize("center", [(0.3, 0.0), (0.0, -0.3), (0.3, -0.2)])
@pytest.mark.parametrize("radius", [0.1, 0.0])
def test_square_margin_with_a_centre_on_an_axis(evaluate, center, radius):
    # four unit columns +/-x, +/-y, tensions [0.1, 1]: Z = [-0.9, 0.9]^2, so the margin of a disk
    # is 0.9 - max(|cx|, |cy|) - r; the flags are exactly 1 inside (uint8 0/1)
    g = planar(
        {"A": (-1, 0), "B": (1, 0), "C": (0, -1), "D": (0, 1)},
        [["A", "P"], ["B", "P"], ["C", "P"], ["D", "P"]],
        center=center,
        radius=radius,
    )
    got = at(evaluate, g, 0.0, 0.0)
    np.testing.assert_allclose(got["wfw_margin"], 0.9 - max(abs(center[0]), abs(center[1])) - radius, rtol=1e-14)
    assert got["wcw"][0] == 1
    assert got["wfw"][0] == 1


@both
@pytest.mark.parametrize("order", list(itertools.permutations(range(3))))
@pytest.mark.parametrize("third", [(0, 1), (0, -1)])
def test_three_columns_with_an_exact_tie_do_not_close(evaluate, order, third):
    # 1 for n = 3 (the sign test), every order: A and B antiparallel (P on AB, their cross exactly 0),
    # the third column above or below: a closed half-plane holds all three
    points = {"A": (-1, 0), "B": (1, 0), "C": third}
    cables = [[("A", "B", "C")[i], "P"] for i in order]
    got = at(evaluate, planar(points, cables), [0.0, 0.3, -0.4], [0.0, 0.0, 0.0])
    assert not got["wcw"].any()


@both
@pytest.mark.parametrize("center", [(-5.0, 0.0), (0.0, 4.0), (3.0, -3.0)])
def test_two_columns_at_an_angle_margin_is_the_facets(evaluate, center):
    # two columns about 0.5 rad apart (full rank, |cross| < 1): Z is a parallelogram, and with the
    # centre far outside it the margin is the facets' (tests/reference/), with no segment ends
    data = {
        "name": "two",
        "points": {"A": [-1.0, 0.0], "C": [-float(np.cos(0.5)), -float(np.sin(0.5))]},
        "cables": [["A", "P"], ["C", "P"]],
        "tension": {"min": 0.1, "max": 1.0},
        "force": {"radius": 0.05, "center": list(center)},
        "grid": {"n": 5},
    }
    robot = robot_from(data)
    pts = [(0.0, 0.0), (0.1, -0.05), (-0.2, 0.1)]
    got = at(evaluate, geometry_from_robot(robot), [p[0] for p in pts], [p[1] for p in pts])
    want = [ref.point(robot, p)["wfw_margin"] for p in pts]
    np.testing.assert_allclose(got["wfw_margin"], want, rtol=1e-12, atol=1e-12)
    assert not got["wfw"].any()


@both
@pytest.mark.parametrize(
    "limits", [[(0.25, 1.0), (0.5, 1.25)], [(0.25, 1.0), (0.375, 0.875)]], ids=["same half-range", "same mid-tension"]
)
def test_per_cable_limits_with_one_shared_half_range_or_mid(evaluate, limits):
    # the kernel's shortcuts for tension ranges of one width or one centre must not mix them up:
    # the margin against tests/reference/, the other two cables at [0.25, 1] (binary fractions:
    # the half-ranges or mid-tensions are equal exactly)
    cables = [{"route": [a, "P"], "tension": {"min": lo, "max": hi}} for a, (lo, hi) in zip("AB", limits, strict=True)]
    data = {
        "name": "limits",
        "points": {"A": [-1, 0], "B": [1, 0], "C": [0, -1], "D": [0, 1]},
        "cables": [*cables, ["C", "P"], ["D", "P"]],
        "tension": {"min": 0.25, "max": 1.0},
        "force": {"radius": 0.05, "center": [0.1, -0.2]},
        "grid": {"n": 5},
    }
    robot = robot_from(data)
    pts = [(0.0, 0.0), (0.2, 0.1), (-0.3, 0.25)]
    got = at(evaluate, geometry_from_robot(robot), [p[0] for p in pts], [p[1] for p in pts])
    want = [ref.point(robot, p)["wfw_margin"] for p in pts]
    np.testing.assert_allclose(got["wfw_margin"], want, rtol=1e-12, atol=1e-12)


@both
def test_every_column_rounding_noise_leaves_the_origin_alone(evaluate):
    # 3 and 6 off the exact points: along AB the two columns of [A,P,B], [B,P,A] are rounding noise
    g = planar({"A": (-1, 0), "B": (1, 0)}, [["A", "P", "B"], ["B", "P", "A"]], center=(0.3, 0.4), radius=0.1)
    xs = np.random.default_rng(12).uniform(-0.99, 0.99, 300)
    got = at(evaluate, g, xs, np.zeros_like(xs))
    np.testing.assert_array_equal(got["wfw_margin"], -(0.1 + 0.5))
    assert not got["wcw"].any()
    assert not got["wfw"].any()


@both
def test_singular_means_strictly_within_singular_tol(evaluate):
    # P exactly singular_tol from the anchor A = (0, 0) (d^2 = tol^2 bitwise) is not singular; half of it is
    g = planar({"A": (0, 0), "B": (2, 0), "C": (1, 2)}, [["A", "P"], ["B", "P"], ["C", "P"]])
    tol = g.singular_tol
    got = at(evaluate, g, [tol, 0.5 * tol], [0.0, 0.0])
    assert np.isfinite(got["lambda_max"][0])
    assert np.isnan(got["lambda_max"][1])
    mask = singular(g, np.array([tol, 0.5 * tol]), np.array([0.0, 0.0]))
    assert mask.tolist() == [False, True]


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


@pytest.mark.parametrize(("delta", "singular_k"), [(1e-9, True), (1e-3, False)])
def test_a_nearly_singular_rigid_body_stiffness_is_nan(delta, singular_k):
    """K is singular where a pivot of its elimination is at most SINGULAR_K_RTOL (1e-12)
    times its diagonal entry: four cables on one platform point (0, 0.1) except the first,
    delta off it, make the moment column -0.1 x the force-x column plus delta u_0y, so
    the pivot after phi is about (delta / 0.1)^2 of its diagonal (1e-16 for delta = 1e-9,
    1e-4 for 1e-3). Only the stiffness fields follow K; the workspace fields stay finite."""
    body = [(delta, 0.1), (0.0, 0.1), (0.0, 0.1), (0.0, 0.1)]
    g = make_geometry([(-2, -1), (2, -1), (2, 1), (-2, 1)], np.eye(4, dtype=int), body=body)
    poses = {"x": np.array([0.3]), "y": np.array([0.2])}
    got = evaluate_points(g, poses)
    for name in ("lambda_min", "lambda_max", "ratio", "rot"):
        assert np.isnan(got[name][0]) == singular_k, name
    assert np.isfinite(got["wfw_margin"][0])
    assert np.isfinite(got["wcw_margin"][0])
    if not singular_k:
        assert 0.0 < got["lambda_min"][0] <= got["lambda_max"][0]


# ---------------------------------------------------------------- the WCW margin's special columns


TRI = {"A": (-1.0, -1.0), "B": (1.0, -1.0), "C": (0.0, 1.0)}
TRI_CABLES = [["A", "P"], ["B", "P"], ["C", "P"]]


def _columns(points, cables, p):
    """W (1, 2, n) of single-segment cables [X, P]: the unit vectors from P to their anchors."""
    d = np.array([np.subtract(points[c[0]], p) for c in cables], float)
    return (d / np.linalg.norm(d, axis=1)[:, None]).T[None]


@pytest.mark.parametrize("p", [(0.0, -0.2), (0.1, 0.3), (0.9, 0.9), (-2.0, 0.5), (0.0, -3.0), (0.3, 2.0)])
def test_a_twin_column_counts_once_in_the_wcw_margin(p):
    """Each direction counts once: a fourth cable from A (the twin of the first, or there and
    back through a pulley at P: a column of length 2), or every cable twice, leaves the WCW
    margin of the triangle as it is, inside and outside (a twin kept would count twice in
    every sum; one left out must stay out of a facet's max and min);
    ``analysis.margins.wcw_margin`` is the rule."""
    want = margins.wcw_margin(_columns(TRI, TRI_CABLES, p))[0]
    twins = (
        [*TRI_CABLES, ["A", "P"]],
        [["A", "P"], *TRI_CABLES],
        [*TRI_CABLES, *TRI_CABLES],
        [c for c in TRI_CABLES for _ in (0, 1)],
        [*TRI_CABLES, ["A", "P", "A"]],  # J = 2 u_A: a twin of length 2, after or before
        [[x, "P", x] for x in "ABC"] + TRI_CABLES,  # every cable with a twin of length 2 first
        TRI_CABLES + [[x, "P", x] for x in "ABC"],  # and after
    )
    for cables in (TRI_CABLES, *twins):  # the twin after or before the others, every cable twice
        got = at(fields.evaluate, planar(TRI, cables), *p)["wcw_margin"][0]
        assert abs(got - want) <= 1e-12, cables
    assert (want > margins.DECISION_RTOL) == (p in [(0.0, -0.2), (0.1, 0.3)])


def test_one_direction_only_has_no_facet_and_a_zero_wcw_margin():
    """Twin cables only (one direction at P): no facet, a rank-loss boundary point, margin 0."""
    got = at(fields.evaluate, planar(TRI, [["A", "P"], ["A", "P"]]), 0.2, 0.3)
    assert got["wcw_margin"][0] == 0.0
    assert margins.wcw_margin(_columns(TRI, [["A", "P"], ["A", "P"]], (0.2, 0.3)))[0] == 0.0
    assert got["wcw"][0] == 0


SQUARE = {"A": (-1.0, -1.0), "B": (1.0, -1.0), "C": (1.0, 1.0), "D": (-1.0, 1.0)}
SQUARE_CABLES = [["A", "P"], ["B", "P"], ["C", "P"], ["D", "P"]]


@pytest.mark.parametrize("p", [(0.2, 0.1), (-0.5, 0.7), (0.9, -0.3), (1.5, 0.2), (0.0, -2.5)])
def test_a_facet_with_two_columns_on_one_side_sums_them(p):
    """Four columns: a facet's side holding two of them counts the sum of both (the rule's
    sum of positive parts), not the larger one alone."""
    got = at(fields.evaluate, planar(SQUARE, SQUARE_CABLES), *p)["wcw_margin"][0]
    want = margins.wcw_margin(_columns(SQUARE, SQUARE_CABLES, p))[0]
    assert abs(got - want) <= 1e-12


@both
def test_a_flat_point_among_regular_ones_gets_the_same_margin_as_alone(evaluate):
    """Two cables: rank 1 on the line AB only. One point on it among nine off it in one call
    has the margin it has alone, and the nine theirs (the segment's ends are taken for the
    flat points of a tile, and only for them)."""
    g = planar({"A": (-1.0, 0.0), "B": (1.0, 0.0)}, [["A", "P"], ["B", "P"]], center=(3.0, 0.0), radius=0.1)
    xs = np.array([0.3, 0.1, 0.2, -0.4, 0.5, 0.6, -0.7, 0.8, -0.2, 0.05])
    ys = np.array([0.0, 0.2, -0.3, 0.4, 0.1, -0.5, 0.6, -0.7, 0.8, 0.9])
    batch = at(evaluate, g, xs, ys)["wfw_margin"]
    alone = at(evaluate, g, xs[:1], ys[:1])["wfw_margin"]
    assert batch[0] == alone[0]
    np.testing.assert_array_equal(batch[1:], at(evaluate, g, xs[1:], ys[1:])["wfw_margin"])  # and the others theirs
    assert batch[0] < -0.1 - 1.0  # the ends: c is 3 - 0.3 from the point, beyond both segments


@both
@pytest.mark.parametrize("cx", [3.0, -1.0])
def test_segment_ends_with_a_zero_minimum_tension(evaluate, cx):
    """Two cables along +x from P = (0, 0) (anchors (1, 0), (2, 0)), tensions [0, 1]: Z is the
    segment from 0 to 2 on the x axis, so a required force centred at (3, 0) or (-1, 0) is
    1 beyond an end: margin -1 - r (the perpendicular facets alone would give -r)."""
    g = planar(
        {"A": (1.0, 0.0), "B": (2.0, 0.0)}, [["A", "P"], ["B", "P"]], center=(cx, 0.0), radius=0.1, tension=(0.0, 1.0)
    )
    got = at(evaluate, g, 0.0, 0.0)
    np.testing.assert_allclose(got["wfw_margin"], -1.0 - 0.1, rtol=1e-12)


@pytest.mark.parametrize("seed", [1, 2])
def test_the_wcw_margin_is_the_rule_for_four_to_six_cables(seed):
    """Four to six cables from random anchors on a circle, 20 random points each: the
    kernel's WCW margin is ``analysis.margins.wcw_margin`` (sides of two or more columns sum)."""
    rng = np.random.default_rng(seed)
    for _ in range(3):
        n = int(rng.integers(4, 7))
        ang = np.sort(rng.uniform(0, 2 * np.pi, n))
        pts = {f"G{i}": (float(2 * np.cos(a)), float(2 * np.sin(a))) for i, a in enumerate(ang)}
        cables = [[f"G{i}", "P"] for i in range(n)]
        p = rng.uniform(-1, 1, (20, 2))
        got = at(fields.evaluate, planar(pts, cables), p[:, 0], p[:, 1])["wcw_margin"]
        want = np.array([margins.wcw_margin(_columns(pts, cables, q))[0] for q in p])
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
