"""Kernels: J and K against finite differences, batch against a plain loop, workspace geometry.

The plain single-point reference is tests/reference/ (written from the paper, not from the
kernels). Random points come from seeded generators; hypothesis runs derandomised.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
import reference as ref
from helpers import CASES, case, robot_from
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from reference.planar_numpy import jacobian

from cdprstiff.kernels.fields import FIELDS, evaluate
from cdprstiff.kernels.geometry import geometry_from_robot
from cdprstiff.kernels.planar_point_twin import elastic_stiffness
from cdprstiff.robot import parse_robot
from cdprstiff.run.sweep import run_sweep

# A mixed robot with every kind of route of issue 2, passive segments and per-cable data.
MIXED = {
    "name": "mixed",
    "points": {
        "B1": [0.9, 0.7],
        "E1": [-0.8, 0.9],
        "M1": [0.1, 1.1],
        "B2": [-1.0, -0.1],
        "E2": [-0.4, -1.0],
        "B3": [0.7, -0.9],
        "B4": [1.1, 0.2],
        "E4": [1.3, -0.4],
        "B5": [-0.2, 1.2],
    },
    "cables": [
        ["B1", "P", "E1", "M1", "P"],  # the paper's 3-differential cable
        ["B2", "P", "E2"],  # a two-segment differential
        {"route": ["B3", "P", "B3", "B3", "P"], "E": 2.0, "tension": {"min": 0.05, "max": 1.5}},
        {"route": ["P", "B4"], "A": 0.003},  # a classic cable, written from P
        ["E4", "B4", "P", "B5"],  # a passive segment first
        ["B5", "P", "E1", "B2"],  # a passive segment last
    ],
    "tension": {"min": 0.1, "max": 1.0},
    "force": {"radius": 0.05, "center": [0.02, -0.03]},
    "grid": {"n": 11},
}

ROUTE_ROBOTS = {
    "classic [B,P]": {"cables": [["B1", "P"], ["B2", "P"], ["B3", "P"]]},
    "two-segment [B,P,E]": {"cables": [["B1", "P", "E1"], ["B2", "P", "E2"], ["B3", "P", "B1"]]},
    "3-differential [B,P,E,M,P]": {"cables": [["B1", "P", "E1", "M1", "P"], ["B2", "P", "E2", "B3", "P"], ["B3", "P"]]},
    "superposed [B,P,B,B,P]": {"cables": [["B1", "P", "B1", "B1", "P"], ["B2", "P", "B2", "B2", "P"], ["B3", "P"]]},
    "from P [P,B]": {"cables": [["P", "B1"], ["P", "B2"], ["B3", "P"], ["P", "E2"]]},
    "mixed": {},
}


def assert_close(got, want, rel, abs_scale):
    """Elementwise |got - want| <= rel |want| + abs_scale (abs_scale may be an array)."""
    got, want = np.asarray(got), np.asarray(want)
    bad = ~(np.abs(got - want) <= rel * np.abs(want) + abs_scale)
    assert not bad.any(), (np.flatnonzero(bad)[:5], got[bad][:5], want[bad][:5])


def robot_with(**overrides):
    return robot_from({**MIXED, **overrides})


def random_points(robot, rng, count, lo=-1.2, hi=1.2, keep_away=1e-3):
    """Uniform random points at least ``keep_away`` from every ground point."""
    anchors = np.array(list(robot.points.values()))
    pts = []
    while len(pts) < count:
        p = rng.uniform(lo, hi, 2)
        if np.min(np.hypot(*(anchors - p).T)) > keep_away:
            pts.append(p)
    return np.array(pts)


def jacobian_at(geom, p):
    """J at one point through a batch of one, shape (n, 2)."""
    return jacobian(geom, np.array([p[0]]), np.array([p[1]]))[0]


def fields_at(robot, pts):
    """Package fields at an array of points, shape (m, 2) -> dict of (m,) arrays."""
    return evaluate(geometry_from_robot(robot), pts[:, 0], pts[:, 1])


def assert_matches_reference(robot, pts, got):
    """Every field at every point equals the plain reference, away from workspace boundaries."""
    checked_wcw = checked_wfw = 0
    for m, p in enumerate(pts):
        want = ref.point(robot, p)
        lmax = want["lambda_max"]
        # closed-form 2x2 eigenvalues: lambda_min = m - d cancels, so its error is a few ulps of
        # lambda_max; 1e-9 relative leaves room for the different summation orders
        assert got["lambda_max"][m] == pytest.approx(lmax, rel=1e-9), (m, p)
        assert got["lambda_min"][m] == pytest.approx(want["lambda_min"], rel=1e-9, abs=1e-12 * lmax), (m, p)
        assert got["ratio"][m] == pytest.approx(want["ratio"], rel=1e-9, abs=1e-12), (m, p)
        # the margin is O(1) N; its rounding is amplified by 1/|w_j| for short columns
        assert got["wfw_margin"][m] == pytest.approx(want["wfw_margin"], abs=1e-9), (m, p)
        # membership compared only where the point is not within rounding of the boundary
        if abs(want["gap"] - math.pi) > 1e-9:
            assert bool(got["wcw"][m]) == want["wcw"], (m, p, want["gap"])
            checked_wcw += 1
        if abs(want["wfw_margin"]) > 1e-9:
            assert bool(got["wfw"][m]) == want["wfw"], (m, p, want["wfw_margin"])
            checked_wfw += 1
    assert checked_wcw > 0.9 * len(pts)
    assert checked_wfw > 0.9 * len(pts)


# ---------------------------------------------------------------- J and K by finite differences


@pytest.mark.parametrize("name", [*ROUTE_ROBOTS, "case1", "case4"])
def test_jacobian_is_the_gradient_of_the_active_lengths(name):
    robot = case(name) if name.startswith("case") else robot_with(**ROUTE_ROBOTS[name])
    geom = geometry_from_robot(robot)
    rng = np.random.default_rng(1)
    h = 1e-6
    for p in random_points(robot, rng, 25, keep_away=0.05):
        j = jacobian_at(geom, p)
        assert j.shape == (robot.n_cables, 2)
        fd = np.empty_like(j)
        for axis in range(2):
            dp = np.zeros(2)
            dp[axis] = h
            fd[:, axis] = (ref.active_lengths(robot, p + dp) - ref.active_lengths(robot, p - dp)) / (2 * h)
        # central differences: truncation h^2 / l^2 ~ 4e-10 at l >= 0.05, rounding eps l / h ~ 1e-9
        np.testing.assert_allclose(j, fd, atol=1e-7)


def test_jacobian_of_a_single_segment_is_its_unit_vector():
    robot = robot_from({"name": "two", "points": {"A": [0, 0], "B": [3, 0]}, "cables": [["A", "P"], ["P", "B"]]})
    geom = geometry_from_robot(robot)
    # from A=(0,0) to P=(3,4): (0.6, 0.8); from B=(3,0) to P: (0, 1)
    want = [[0.6, 0.8], [0.0, 1.0]]
    np.testing.assert_allclose(jacobian_at(geom, (3.0, 4.0)), want, rtol=0, atol=1e-15)
    # single points as plain floats, and a batch of shape (2, 3)
    np.testing.assert_allclose(jacobian(geom, 3.0, 4.0), want, rtol=0, atol=1e-15)
    batch = jacobian(geom, np.full((2, 3), 3.0), np.full((2, 3), 4.0))
    assert batch.shape == (2, 3, 2, 2)
    np.testing.assert_allclose(batch, np.broadcast_to(want, (2, 3, 2, 2)), rtol=0, atol=1e-15)


def spring_force(robot, p, l0, k):
    """f = -sum_i k_i (l_ti(p) - l0_i) J_i(p): cables as linear springs (paper, Eqs. 3-4)."""
    t = k * (ref.total_lengths(robot, p) - l0)
    return -(ref.jacobian(robot, p).T @ t)


@pytest.mark.parametrize("name", [*ROUTE_ROBOTS, "case1", "case2", "case4"])
def test_elastic_stiffness_is_minus_the_force_gradient_at_zero_tension(name):
    robot = case(name) if name.startswith("case") else robot_with(**ROUTE_ROBOTS[name])
    geom = geometry_from_robot(robot)
    ea = np.array([c.E * c.A for c in robot.cables])
    rng = np.random.default_rng(2)
    h = 1e-5
    pts = random_points(robot, rng, 20, keep_away=0.05)
    got = fields_at(robot, pts)
    for m, p in enumerate(pts):
        # unstrained length = the total length at p: the tension, and so the tension term
        # (dJ^T/dp) t of Eq. 12, vanish at p and -df/dp is exactly J^T D J there (Eq. 13)
        l0 = ref.total_lengths(robot, p)
        k = ea / l0
        fd = np.empty((2, 2))
        for axis in range(2):
            dp = np.zeros(2)
            dp[axis] = h
            fd[:, axis] = -(spring_force(robot, p + dp, l0, k) - spring_force(robot, p - dp, l0, k)) / (2 * h)
        scale = np.abs(fd).max()
        j = jacobian_at(geom, p)
        kxx, kxy, kyy = elastic_stiffness(tuple(j[:, 0]), tuple(j[:, 1]), tuple(k))
        # truncation O(h^2) relative ~1e-8 at 5 cm from an anchor; rounding of l_t - l0 over 2h ~1e-10
        np.testing.assert_allclose([[kxx, kxy], [kxy, kyy]], fd, atol=1e-6 * scale)
        lmin, lmax = np.linalg.eigvalsh(0.5 * (fd + fd.T))
        assert got["lambda_max"][m] == pytest.approx(lmax, rel=1e-6)
        assert got["lambda_min"][m] == pytest.approx(lmin, rel=1e-6, abs=1e-6 * lmax)


def test_stiffness_scales_with_ea():
    pts = random_points(robot_with(), np.random.default_rng(3), 50)
    base = fields_at(robot_with(), pts)
    stiff = fields_at(robot_with(cable={"E": 7.0, "A": 0.001}), pts)
    # the per-cable overrides of MIXED keep their E or A, so scale every cable explicitly
    scaled = robot_with(
        cables=[{"route": list(c.route), "E": 5 * c.E, "A": c.A} for c in robot_with().cables],
    )
    five = fields_at(scaled, pts)
    np.testing.assert_allclose(five["lambda_max"], 5 * base["lambda_max"], rtol=1e-13)
    assert_close(five["lambda_min"], 5 * base["lambda_min"], 1e-12, 1e-13 * five["lambda_max"])
    np.testing.assert_allclose(five["ratio"], base["ratio"], rtol=1e-12, atol=1e-14)
    assert not np.allclose(stiff["lambda_max"], base["lambda_max"])  # the default E counts


# ---------------------------------------------------------------- batch equals a loop of the reference


@pytest.mark.parametrize("name", list(ROUTE_ROBOTS))
def test_batch_equals_reference_loop(name):
    robot = robot_with(**ROUTE_ROBOTS[name])
    pts = random_points(robot, np.random.default_rng(4), 300)
    assert_matches_reference(robot, pts, fields_at(robot, pts))


@pytest.mark.parametrize("name", CASES)
def test_paper_cases_equal_reference_loop(name):
    robot = case(name)
    pts = random_points(robot, np.random.default_rng(5), 200, lo=-1.0, hi=1.0)
    assert_matches_reference(robot, pts, fields_at(robot, pts))


def test_grid_broadcast_equals_pointwise():
    # px of shape (1, nx) against py of shape (ny, 1), a different nx and ny so that a
    # transposition shows; the fields come back (ny, nx) with [j, i] at (x_i, y_j)
    robot = robot_with()
    xs = np.linspace(-1.1, 1.05, 13)
    ys = np.linspace(-0.95, 1.0, 7)
    grid = evaluate(geometry_from_robot(robot), xs[None, :], ys[:, None])
    assert set(grid) == set(FIELDS)
    for name in FIELDS:
        assert grid[name].shape == (7, 13), name
    assert grid["wcw"].dtype == np.uint8
    assert grid["wfw"].dtype == np.uint8
    assert grid["lambda_min"].dtype == np.float64
    pts = np.array([(x, y) for y in ys for x in xs])
    flat = fields_at(robot, pts)
    for name in FIELDS:
        np.testing.assert_array_equal(grid[name].ravel(), flat[name], err_msg=name)
    assert_matches_reference(robot, pts, flat)


def test_scalar_points():
    robot = robot_with()
    got = evaluate(geometry_from_robot(robot), np.float64(0.1), np.float64(-0.2))
    want = ref.point(robot, (0.1, -0.2))
    assert got["lambda_max"].shape == ()
    assert float(got["lambda_max"]) == pytest.approx(want["lambda_max"], rel=1e-12)


def test_reference_hull_agrees_with_its_facets():
    # two independent reference routes to the capacity margin must agree before either is trusted
    robot = robot_with()
    tmin = [c.tmin for c in robot.cables]
    tmax = [c.tmax for c in robot.cables]
    for p in random_points(robot, np.random.default_rng(6), 100):
        w = -ref.jacobian(robot, p).T
        facets = ref.margin_facets(w, tmin, tmax, robot.force_center, robot.force_radius)
        hull = ref.margin_hull(w, tmin, tmax, robot.force_center, robot.force_radius)
        assert hull == pytest.approx(facets, abs=1e-12)


# ---------------------------------------------------------------- the paper's geometry


def test_case2_is_three_times_case3_pointwise():
    # superposing the three active segments (B = E = M): J triples, the total length triples,
    # k = EA / l0 drops by 3, so K = J^T D J triples (Sect. 4: "3 times larger", same ratios)
    c2, c3 = case("case2"), case("case3")
    pts = random_points(c3, np.random.default_rng(7), 2000, lo=-1.0, hi=1.0)
    f2, f3 = fields_at(c2, pts), fields_at(c3, pts)
    np.testing.assert_allclose(f2["lambda_max"], 3 * f3["lambda_max"], rtol=1e-12)
    assert_close(f2["lambda_min"], 3 * f3["lambda_min"], 1e-12, 1e-13 * f2["lambda_max"])
    np.testing.assert_allclose(f2["ratio"], f3["ratio"], rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(f2["wcw"], f3["wcw"])  # columns scaled by 3: the same cone
    assert np.all(f2["wfw"] >= f3["wfw"])  # a zonotope 3 times larger holds more


def triangle_barycentric(a, b, c, pts):
    t = np.array([[b[0] - a[0], c[0] - a[0]], [b[1] - a[1], c[1] - a[1]]])
    uv = np.linalg.solve(t, (pts - np.asarray(a)).T).T
    return np.column_stack([1 - uv.sum(axis=1), uv])


@pytest.mark.parametrize("name", ["case3", "case6"])
def test_classic_triangle_wcw_is_the_interior(name):
    robot = case(name)
    a, b, c = (robot.points[k] for k in ("B1", "B2", "B3"))
    pts = np.random.default_rng(8).uniform(-1.0, 1.0, (5000, 2))
    bary = triangle_barycentric(a, b, c, pts)
    inside = bary.min(axis=1) > 1e-6  # strictly inside, away from the edges by more than rounding
    outside = bary.min(axis=1) < -1e-6
    got = fields_at(robot, pts)["wcw"].astype(bool)
    assert inside.sum() > 1000
    assert outside.sum() > 2000
    assert got[inside].all()
    assert not got[outside].any()
    # edge midpoints: on the boundary, so not strictly inside
    mids = np.array([(np.add(a, b)) / 2, (np.add(b, c)) / 2])
    assert not fields_at(robot, mids)["wcw"].any()


@pytest.mark.parametrize("name", CASES)
def test_wfw_within_wcw_for_a_disk_centred_at_zero(name):
    robot = case(name).with_grid(n=201)
    g = robot.grid
    f = evaluate(geometry_from_robot(robot), g.xs[None, :], g.ys[:, None])
    assert f["wfw"].sum() > 0.2 * g.n_points  # Table 4: every WFW covers more than 22 %
    assert not np.any(f["wfw"].astype(bool) & ~f["wcw"].astype(bool))
    np.testing.assert_array_equal(f["wfw"].astype(bool), f["wfw_margin"] >= 0)


# ---------------------------------------------------------------- singular and degenerate points


def test_singular_grid_points(case1):
    # n = 5 on [-1, 1]^2 puts grid points exactly on B2 = (-1, 0), E3 = (1, 0) and M1 = (0, 1)
    # (Table 1); with filterwarnings = error any numpy warning would fail this test
    robot = case1.with_grid(n=5)
    g = robot.grid
    f = evaluate(geometry_from_robot(robot), g.xs[None, :], g.ys[:, None])
    on_anchor = np.zeros((5, 5), bool)
    for j, y in enumerate(g.ys):
        for i, x in enumerate(g.xs):
            on_anchor[j, i] = (x, y) in case1.points.values()
    assert on_anchor.sum() == 3
    assert on_anchor[2, 0]  # B2
    for name in ("lambda_min", "lambda_max", "ratio"):
        assert np.isnan(f[name][on_anchor]).all(), name
        assert np.isfinite(f[name][~on_anchor]).all(), name
    assert (f["wcw"][on_anchor] == 0).all()
    assert (f["wfw"][on_anchor] == 0).all()
    assert not (f["wfw_margin"][on_anchor] >= 0).any()  # nan or negative: never inside


@pytest.mark.parametrize("anchor", ["B1", "E1", "M1", "B2", "E2", "M2", "B3", "E3", "M3"])
def test_every_anchor_of_case1_is_singular(case1, anchor):
    x, y = case1.points[anchor]
    f = evaluate(geometry_from_robot(case1), np.array([x, 0.0]), np.array([y, 0.0]))
    assert np.isnan(f["lambda_min"][0])
    assert np.isnan(f["lambda_max"][0])
    assert f["wcw"][0] == f["wfw"][0] == 0
    assert f["wcw"][1] == 1  # the centre is in Case 1's WCW (Fig. 3)


def test_near_an_anchor_is_finite():
    robot = case("case3")
    x, y = robot.points["B2"]
    f = evaluate(geometry_from_robot(robot), np.array([x + 1e-6]), np.array([y + 1e-6]))
    assert np.isfinite(f["lambda_max"][0])
    assert np.isfinite(f["lambda_min"][0])


def test_a_passive_only_point_is_not_singular():
    # Q only ever ends a passive segment (Q-B1): P on Q is an ordinary point
    robot = robot_from(
        {
            "name": "passive",
            "points": {"Q": [0.0, -0.5], "B1": [0, 1], "B2": [-1, -1], "B3": [1, -1]},
            "cables": [["Q", "B1", "P"], ["B2", "P"], ["B3", "P"]],
        }
    )
    f = evaluate(geometry_from_robot(robot), np.array([0.0]), np.array([-0.5]))
    want = ref.point(robot, (0.0, -0.5))
    assert f["lambda_max"][0] == pytest.approx(want["lambda_max"], rel=1e-12)
    assert f["wcw"][0] == 1


def test_two_segment_cable_between_its_anchors_pulls_nothing():
    # P exactly on the segment B-E of a [B, P, E] cable (B, E and P on the x axis): its two
    # unit vectors cancel, the cable applies no force whatever its tension, and the other two
    # cables cannot hold P alone. The computed row of J is rounding noise (about 1e-16) with
    # an arbitrary sign: it must not count as a direction.
    robot = robot_from(
        {
            "name": "cancel",
            "points": {"B": [-1, 0], "E": [1, 0], "U": [0, 1], "D": [0, -1]},
            "cables": [["B", "P", "E"], ["U", "P"], ["D", "P"]],
        }
    )
    geom = geometry_from_robot(robot)
    xs = np.concatenate([[0.0, 0.3, -0.7, 1 / 3], np.random.default_rng(9).uniform(-0.99, 0.99, 500)])
    ys = np.zeros_like(xs)
    j = jacobian(geom, xs, ys)
    assert np.abs(j[:, 0, :]).max() < 1e-15
    f = evaluate(geom, xs, ys)
    assert not f["wcw"].any(), np.flatnonzero(f["wcw"])[:10]
    assert not f["wfw"].any()
    assert np.isfinite(f["lambda_max"]).all()


def test_no_warnings_anywhere_on_a_grid_through_every_anchor():
    # a grid that passes exactly through every ground point of the robot
    robot = robot_from(
        {
            "name": "ongrid",
            "points": {"B1": [-1, 1], "E1": [0, 1], "B2": [-1, -1], "E2": [1, -1], "B3": [1, 0.5]},
            "cables": [["B1", "P", "E1", "B3", "P"], ["B2", "P", "E2"], ["B3", "P", "B3", "B3", "P"]],
            "grid": {"n": 9},
        }
    )
    g = robot.grid
    f = evaluate(geometry_from_robot(robot), g.xs[None, :], g.ys[:, None])
    assert np.isnan(f["lambda_max"]).sum() == 5
    assert (f["wcw"][np.isnan(f["lambda_max"])] == 0).all()


# ---------------------------------------------------------------- hypothesis: random robots

COORD = st.one_of(
    st.floats(-1.5, 1.5, allow_nan=False, allow_infinity=False),
    st.sampled_from([-1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0]),  # on grid points: singular points
)


@st.composite
def robots(draw, centred=True):
    n_points = draw(st.integers(1, 6))
    names = [f"G{k}" for k in range(n_points)]
    points = {nm: [draw(COORD), draw(COORD)] for nm in names}

    def route():
        # ground points with P optionally between, before and after them: never P twice in a row
        grounds = draw(st.lists(st.sampled_from(names), min_size=1, max_size=4))
        ps = draw(st.lists(st.booleans(), min_size=len(grounds) + 1, max_size=len(grounds) + 1))
        if not any(ps):
            ps[draw(st.integers(0, len(grounds)))] = True
        r = ["P"] if ps[0] else []
        for g, p in zip(grounds, ps[1:], strict=True):
            r += [g, "P"] if p else [g]
        return r

    cables = []
    for _ in range(draw(st.integers(2, 6))):
        r = route()
        if draw(st.booleans()):
            cables.append(r)
        else:
            lo = draw(st.floats(0.0, 1.0))
            cables.append(
                {
                    "route": r,
                    "E": draw(st.floats(0.1, 1e3)),
                    "A": draw(st.floats(1e-6, 1e-2)),
                    "tension": {"min": lo, "max": lo + draw(st.floats(0.05, 3.0))},
                }
            )
    center = [0.0, 0.0] if centred else [draw(st.floats(-0.5, 0.5)), draw(st.floats(-0.5, 0.5))]
    return robot_from(
        {
            "name": "hyp",
            "points": points,
            "cables": cables,
            "force": {"radius": draw(st.floats(0.001, 0.5)), "center": center},
            "grid": {"n": draw(st.integers(2, 9)), "ny": draw(st.integers(2, 9))},
        }
    )


HYP = settings(
    max_examples=100,
    derandomize=True,  # reproducible: the same examples on every run
    database=None,
    deadline=None,  # the first example pays for imports
    suppress_health_check=[HealthCheck.too_slow],
)


@HYP
@given(robots())
def test_random_robots_sweep(robot):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "r.h5"
        summary = run_sweep(robot, out, workers=1, chunk_size=7)
        assert out.exists()
    g = robot.grid
    f = evaluate(geometry_from_robot(robot), g.xs[None, :], g.ys[:, None])
    assert summary["n_points"] == g.n_points
    assert summary["n_wcw"] == int(f["wcw"].sum())
    assert summary["n_wfw"] == int(f["wfw"].sum())
    assert 0 <= summary["wfw_coverage"] <= 1
    lmin, lmax = f["lambda_min"], f["lambda_max"]
    finite = np.isfinite(lmax)
    assert np.array_equal(finite, np.isfinite(lmin))
    # elastic K = J^T D J is symmetric positive semi-definite; the closed form may leave a
    # lambda_min of a rank-deficient K a few ulps of lambda_max below zero
    assert np.all(lmin[finite] >= -1e-12 * lmax[finite])
    assert np.all(lmin[finite] <= lmax[finite])
    # the disk is centred at 0 with r > 0: forces in every direction need wrench closure
    wcw, wfw = f["wcw"].astype(bool), f["wfw"].astype(bool)
    assert not np.any(wfw & ~wcw)
    assert np.all(finite[wcw])


@HYP
@given(robots(centred=False), st.integers(0, 2**32 - 1))
def test_random_robots_equal_reference(robot, seed):
    pts = random_points(robot, np.random.default_rng(seed), 20, lo=-1.5, hi=1.5, keep_away=1e-3)
    got = fields_at(robot, pts)
    tmin = [c.tmin for c in robot.cables]
    tmax = [c.tmax for c in robot.cables]
    for m, p in enumerate(pts):
        want = ref.point(robot, p)
        lmax = want["lambda_max"]
        assert got["lambda_max"][m] == pytest.approx(lmax, rel=1e-9)
        assert got["lambda_min"][m] == pytest.approx(want["lambda_min"], rel=1e-9, abs=1e-11 * lmax)
        w = -ref.jacobian(robot, p).T
        if min(np.hypot(*w)) < 1e-6:
            continue  # a nearly cancelling two-segment cable: its facet normal is rounding noise
        if abs(want["gap"] - math.pi) > 1e-9:
            assert bool(got["wcw"][m]) == want["wcw"], p
        # the margin's sign against the brute-force hull of the 2^n corner forces
        hull = ref.margin_hull(w, tmin, tmax, robot.force_center, robot.force_radius)
        margin = got["wfw_margin"][m]
        if hull is not None and abs(hull) > 1e-9:
            assert (margin >= 0) == (hull >= 0), (p, margin, hull)
            assert bool(got["wfw"][m]) == (hull >= 0)
        # the margin's value: a min over facets of the support function, rounding ~1e-15 / |w_j|
        assert margin == pytest.approx(want["wfw_margin"], abs=1e-8)


def test_segment_zonotope_is_bounded_at_its_ends():
    # Two cables pulling along the x axis: on the row y = 0 every column of W is parallel and
    # the available forces are the segment [-0.9, 0.9] x {0} (t in [0.1, 1]). A point force
    # far along that line is out of reach although it lies on both "facets".
    text = (
        "name: line\npoints: {A: [-1, 0], B: [1, 0]}\ncables: [[A, P], [B, P]]\n"
        "tension: {min: 0.1, max: 1.0}\nforce: {radius: 0, center: [5, 0]}\n"
    )
    robot = parse_robot(text)
    px = np.array([-0.5, 0.0, 0.5])
    got = evaluate(geometry_from_robot(robot), px, np.zeros(3))
    assert not got["wfw"].any()
    np.testing.assert_allclose(got["wfw_margin"], 0.9 - 5.0)  # to the segment's far end
    # a centre force inside the segment is available, but only on its line: margin 0, a
    # boundary point (issue 14: within the decision tolerance is neither inside nor outside)
    inside = parse_robot(text.replace("center: [5, 0]", "center: [0.5, 0]"))
    got = evaluate(geometry_from_robot(inside), px, np.zeros(3))
    assert not got["wfw"].any()
    np.testing.assert_array_equal(got["wfw_margin"], 0.0)
