"""analysis.margins: the WCW margin's rule, its conventions, invariances and tie-robust decisions.

References: a plain single-point loop written from the docstring's rule (not from the
vectorised code), today's exact sign test (``kernels.workspace.wrench_closure``) away from
ties, the kernels' 2-D capacity margin, and a closed form for the WFW margin of a
parallelepiped (three columns in space).
"""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np
import pytest
from helpers import CASES, case, robot_from

from cdprstiff.analysis import (
    BOUNDARY,
    INSIDE,
    OUTSIDE,
    classify,
    wcw_margin,
    wcw_tolerance,
    wfw_margin,
    wfw_tolerance,
)
from cdprstiff.analysis.planar import planar_margins, wrench_matrices
from cdprstiff.kernels.fields import evaluate
from cdprstiff.kernels.kinematics import geometry_from_robot

RNG_SEED = 20261215


def margin_one(W: np.ndarray) -> float:
    """The rule of ``wcw_margin`` for one point, as a loop (unit columns, cofactor normals)."""
    d, n = W.shape
    norms = np.linalg.norm(W, axis=0)
    if np.isnan(W).any():
        return math.nan
    keep = []
    for i in range(n):
        if norms[i] > 1e-12 * norms.max() and all(
            np.linalg.norm(W[:, i] / norms[i] - W[:, k] / norms[k]) > 1e-12 for k in keep
        ):
            keep.append(i)  # non-zero, and a direction not seen before
    U = {i: W[:, i] / norms[i] for i in keep}
    best = math.inf
    for S in combinations(keep, d - 1):
        M = np.stack([U[s] for s in S], axis=1)
        c = np.array([(-1) ** k * np.linalg.det(np.delete(M, k, axis=0)) for k in range(d)])
        if np.linalg.norm(c) <= 1e-12:
            continue
        others = [i for i in keep if i not in S]
        if not others:
            continue
        for sign in (1.0, -1.0):
            dots = [sign * float(c @ U[i]) for i in others]
            g = sum(max(0.0, x) for x in dots) if max(dots) > 0 else max(dots)
            best = min(best, g)
    return 0.0 if math.isinf(best) else best


def grid_margins(robot, n):
    g = geometry_from_robot(robot)
    xs = np.linspace(*robot.grid.x, n)
    ys = np.linspace(*robot.grid.y, n)
    return planar_margins(g, xs[None, :], ys[:, None]), evaluate(g, xs[None, :], ys[:, None])


@pytest.mark.parametrize("d", [2, 3, 4])
def test_batch_equals_the_single_point_rule(d):
    rng = np.random.default_rng(RNG_SEED + d)
    W = rng.normal(size=(300, d, d + 2))
    W[::7] = np.abs(W[::7])  # all columns in one orthant: outside
    W[5, :, 1] = 0.0  # a zero column
    W[6] = np.repeat(W[6][:, :1], d + 2, axis=1) * np.arange(1, d + 3)  # rank 1
    batch = wcw_margin(W)
    loop = np.array([margin_one(w) for w in W])
    np.testing.assert_allclose(batch, loop, rtol=1e-12, atol=1e-14)  # the same sums, reordered


def test_sign_is_wrench_closure_away_from_ties():
    # today's exact sign test and the margin decide alike wherever the margin is clearly off zero
    rng = np.random.default_rng(RNG_SEED)
    for name in CASES:
        m, f = grid_margins(case(name), 201)
        clear = np.abs(m["wcw_margin"]) > 1e-9
        assert np.array_equal((m["wcw_margin"] > 0)[clear], f["wcw"].astype(bool)[clear]), name
    for _ in range(3):
        pts = {f"A{i}": [float(v) for v in rng.uniform(-1.5, 1.5, 2)] for i in range(5)}
        routes = [["A0", "P"], ["A1", "P", "A2"], ["A3", "P", "A4", "A0", "P"], ["A4", "P"]]
        m, f = grid_margins(robot_from({"name": "r", "points": pts, "cables": routes, "grid": {"n": 5}}), 151)
        clear = np.abs(m["wcw_margin"]) > 1e-9
        assert np.array_equal((m["wcw_margin"] > 0)[clear], f["wcw"].astype(bool)[clear])


def test_invariances():
    rng = np.random.default_rng(RNG_SEED + 1)
    W = rng.normal(size=(200, 3, 5))
    m = wcw_margin(W)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))  # a rotation or a reflection
    np.testing.assert_allclose(wcw_margin(Q @ W), m, atol=1e-12)
    np.testing.assert_allclose(wcw_margin(W[:, :, ::-1]), m, atol=1e-12)  # cable order
    np.testing.assert_allclose(wcw_margin(W * rng.uniform(0.1, 10, size=(200, 1, 5))), m, atol=1e-12)


def test_continuous_across_the_boundary():
    # along a line through the classic triangle's edge the margin changes by O(step)
    g = geometry_from_robot(case("case3"))
    x = np.linspace(0.3, 0.7, 4001)
    m = planar_margins(g, x, np.full_like(x, 0.1))["wcw_margin"]
    assert m[0] > 0 > m[-1]
    assert np.abs(np.diff(m)).max() < 1e-3  # step 1e-4 m, slope O(1)
    assert abs(np.interp(0.5, x, m)) < 1e-4  # zero on the edge x = 0.5


def test_conventions():
    e = np.array([[1.0, 0.0], [0.0, 1.0]])
    assert wcw_margin(np.zeros((2, 3))) == 0.0  # no facet: rank loss, a boundary point
    assert wcw_margin(np.array([[1.0, -2.0], [0.0, 0.0]])) == 0.0  # antiparallel pair
    assert wcw_margin(np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]])) == 0.0  # all parallel
    spanning = np.array([[1.0, -1.0, 0.0], [0.0, 1.0, -1.0]])
    assert wcw_margin(spanning) > 0
    # a zero column is left out: two columns cannot span the plane
    assert wcw_margin(np.array([[1.0, -1.0, 1e-17], [0.0, 1.0, 1e-17]])) < 0
    assert np.isnan(wcw_margin(np.array([[np.nan, -1.0, 0.0], [0.0, 1.0, -1.0]])))
    assert wcw_margin(np.concatenate([e, -e], axis=1)) == pytest.approx(1.0)  # a square: 1 to each facet
    # a quadrant, each direction twice: far outside, not a boundary point
    assert wcw_margin(np.concatenate([e, e], axis=1)) == pytest.approx(-1.0)


def test_classify():
    m = np.array([1e-3, 1e-13, -1e-13, -1e-3, np.nan])
    assert classify(m, 1e-12).tolist() == [INSIDE, BOUNDARY, BOUNDARY, OUTSIDE, OUTSIDE]
    assert wcw_tolerance(np.ones((4, 2, 3))).tolist() == [1e-12] * 4
    assert wcw_tolerance(np.zeros((2, 3))) == 0.0
    # the WFW margin's scale: sum_i tmax_i |w_i| + |force centre| + radius [N]
    W = np.array([[3.0, 0.0, -1.0], [4.0, 2.0, 0.0]])
    tol = wfw_tolerance(W, np.array([1.0, 0.5, 2.0]), np.array([0.3, 0.4]), 0.1)
    assert tol == pytest.approx(1e-12 * (5.0 + 1.0 + 2.0 + 0.5 + 0.1))


def test_wfw_margin_equals_the_planar_capacity_margin():
    rng = np.random.default_rng(RNG_SEED + 2)
    for name in ("case1", "case2", "case4"):
        r = case(name)
        g = geometry_from_robot(r)
        px, py = rng.uniform(-1, 1, 2000), rng.uniform(-1, 1, 2000)
        W = wrench_matrices(g, px, py)
        want = evaluate(g, px, py)["wfw_margin"]
        got = wfw_margin(W, g.tmin, g.tmax, g.center, g.radius)
        np.testing.assert_allclose(got, want, atol=1e-12)  # the same facets and sums


def test_wfw_margin_of_a_parallelepiped():
    # three columns in space: Z is a parallelepiped; c0 is inside iff W^-1 c0 is in the box,
    # and the margin is the distance to the nearest face
    rng = np.random.default_rng(RNG_SEED + 3)
    tmin, tmax = np.full(3, 0.1), np.full(3, 1.0)
    for _ in range(200):
        W = rng.normal(size=(3, 3))
        c0 = rng.normal(size=3)
        t = np.linalg.solve(W, c0)
        dist = [
            min(t[i] - tmin[i], tmax[i] - t[i])
            * abs(np.linalg.det(W))
            / np.linalg.norm(np.cross(*np.delete(W, i, 1).T))
            for i in range(3)
        ]
        assert wfw_margin(W, tmin, tmax, c0, 0.0) == pytest.approx(min(dist), abs=1e-9)
        assert wfw_margin(W, tmin, tmax, c0, 0.05) == pytest.approx(min(dist) - 0.05, abs=1e-9)


# ---------------------------------------------------------------- ties (issue 14)

CASE3_N101_INSIDE = 3204  # 31.41 % of 101 x 101: the tie-consistent count of the issue
CASE3_N101_BOUNDARY = 87  # the column x = 0.5 between B1 and B3, inside the square


def counts(robot, n=101):
    m, _ = grid_margins(robot, n)
    c = classify(m["wcw_margin"], m["wcw_tol"])
    return int((c == INSIDE).sum()), int((c == BOUNDARY).sum())


def case3_like(points, name="case3x"):
    cables = [["B1", "P"], ["B2", "P"], ["B3", "P"]]
    return robot_from({"name": name, "points": points, "cables": cables, "grid": {"n": 101}})


def test_case3_ties_are_boundary_points():
    inside, boundary = counts(case("case3"))
    assert (inside, boundary) == (CASE3_N101_INSIDE, CASE3_N101_BOUNDARY)
    assert round(100 * inside / 101**2, 2) == 31.41


@pytest.mark.parametrize(
    "points",
    [
        {"B1": [0.5, "sqrt(3)/2"], "B2": [-1, 0], "B3": [0.5, "-sqrt(3)/2"]},  # 0.5 instead of cos(pi/3)
        {"B1": ["-sin(pi/3)", "cos(pi/3)"], "B2": [0, -1], "B3": ["sin(pi/3)", "cos(pi/3)"]},  # 90 degrees
        {"B1": ["-cos(pi/3)", "-sin(pi/3)"], "B2": [1, 0], "B3": ["-cos(pi/3)", "sin(pi/3)"]},  # 180 degrees
        {"B1": ["sin(pi/3)", "-cos(pi/3)"], "B2": [0, 1], "B3": ["-sin(pi/3)", "-cos(pi/3)"]},  # 270 degrees
        {"B1": ["-cos(pi/3)", "sin(pi/3)"], "B2": [1, 0], "B3": ["-cos(pi/3)", "-sin(pi/3)"]},  # mirrored x
        {"B1": ["cos(pi/3)", "-sin(pi/3)"], "B2": [-1, 0], "B3": ["cos(pi/3)", "sin(pi/3)"]},  # mirrored y
    ],
    ids=["0.5", "rot90", "rot180", "rot270", "mirror-x", "mirror-y"],
)
def test_case3_ties_under_rotation_mirror_and_rewriting(points):
    assert counts(case3_like(points)) == (CASE3_N101_INSIDE, CASE3_N101_BOUNDARY)


TIE_ROBOT = {
    "name": "tie",
    "points": {"A0": [-7.375, 3.125], "A1": [3.125, 10.625], "A2": [-2.125, -2.75]},
    "cables": [["A1", "P", "A0", "P"], ["A1", "P", "A1", "P", "A0"], ["A2", "P", "A1", "P"]],
    "force": {"radius": 0.0},
    "grid": {"x": [0, 1], "y": [8, 9], "n": 5},
}


def test_the_issues_tie_robot():
    r = robot_from(TIE_ROBOT)
    g = geometry_from_robot(r)
    m = planar_margins(g, np.array([0.5]), np.array([8.75]))
    assert classify(m["wcw_margin"], m["wcw_tol"]).tolist() == [BOUNDARY]  # P on the line A0-A1
    # mirrored through x = 0.5 (points and grid), the same decision
    mirrored = dict(TIE_ROBOT, points={k: [1 - x, y] for k, (x, y) in TIE_ROBOT["points"].items()})
    g2 = geometry_from_robot(robot_from(mirrored))
    m2 = planar_margins(g2, np.array([0.5]), np.array([8.75]))
    assert classify(m2["wcw_margin"], m2["wcw_tol"]).tolist() == [BOUNDARY]
    # on its grid the tie is the only boundary point
    xs, ys = r.grid.xs, r.grid.ys
    mg = planar_margins(g, xs[None, :], ys[:, None])
    assert int((classify(mg["wcw_margin"], mg["wcw_tol"]) == BOUNDARY).sum()) == 1
