"""analysis.adaptive and analysis.robots: converged statistics with honest error bars.

References: exact areas (the classic triangle 3 sqrt(3)/4 m^2, any classic 3-cable robot's
triangle, a tetrahedron), an exact 1/r integral, the value at a 10 times tighter tolerance
(the error bars must contain it), and Richardson extrapolation of the paper's grid statistics
(``run.paper.convergence`` at n = 101 ... 1601).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import CASES, case, robot_from
from spatial import TETRAHEDRON, Spatial, tetrahedron_volume

from cdprstiff.analysis import STATS, Singularity, integrate, integrate_robot
from cdprstiff.analysis import adaptive as adaptive_module
from cdprstiff.analysis.planar import singularities, zero_column_points
from cdprstiff.analysis.simplices import inv_r_simplices, kuhn_simplices
from cdprstiff.errors import CdprError
from cdprstiff.kernels.kinematics import geometry_from_robot

TRIANGLE_COVERAGE = 3 * math.sqrt(3) / 16  # Case 3's WCW / the square [-1, 1]^2


@pytest.fixture(scope="module")
def paper():
    """The six cases at rtol 1e-3 and at the 10 times tighter 1e-4."""
    return {name: {rtol: integrate_robot(case(name), rtol) for rtol in (1e-3, 1e-4)} for name in CASES}


def random_robot(seed: int):
    """A random planar robot of 3 to 5 cables of every shape (the harness of scripts/)."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(3, 7))
    points = {f"A{i}": [float(v) for v in np.round(rng.uniform(-1.6, 1.6, 2), 3)] for i in range(k)}
    names = list(points)
    cables = []
    for _ in range(int(rng.integers(3, 6))):
        shape = int(rng.integers(0, 4))
        a = [str(x) for x in rng.choice(names, 3, replace=False)]
        cables.append(
            [[a[0], "P"], [a[0], "P", a[1]], [a[0], "P", a[1], a[2], "P"], [a[0], "P", a[0], a[0], "P"]][shape]
        )
    force = {"radius": float(rng.uniform(0, 0.2))}
    return robot_from({"name": f"r{seed}", "points": points, "cables": cables, "force": force, "grid": {"n": 11}})


def test_case3_area_is_the_triangle(paper):
    res = paper["case3"][1e-3]
    e = res.stats["wcw_coverage"]
    assert res.converged
    assert e.contains(TRIANGLE_COVERAGE)
    assert e.error < 1e-4  # of the square: 0.01 percentage point
    assert abs(e.value - TRIANGLE_COVERAGE) < 1e-5
    assert res.points < 200_000  # the work behind it (0.3 s here; scripts/bench_integrate.py times it)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_any_classic_triangle(seed):
    rng = np.random.default_rng(seed)
    A = rng.uniform(-0.9, 0.9, size=(3, 2))
    (ax, ay), (bx, by) = A[1] - A[0], A[2] - A[0]
    area = 0.5 * abs(ax * by - ay * bx)
    points = {f"B{i}": [float(x), float(y)] for i, (x, y) in enumerate(A)}
    r = robot_from({"name": "tri", "points": points, "cables": [["B0", "P"], ["B1", "P"], ["B2", "P"]]})
    e = integrate_robot(r, 1e-3).stats["wcw_coverage"]
    assert e.contains(area / 4)
    assert e.error < 1e-4


def test_error_bars_contain_the_tighter_values(paper):
    for name in CASES:
        loose, tight = paper[name][1e-3], paper[name][1e-4]
        assert loose.converged, name
        assert tight.converged, name
        for key in STATS:
            e = loose.stats[key]
            assert e.error <= 1e-3 * abs(e.value), (name, key)
            assert e.contains(tight.stats[key].value), (name, key, e, tight.stats[key])


@pytest.mark.parametrize("seed", [9, 16])  # a cable's column vanishes at a point (9) and on a segment (16)
def test_error_bars_on_random_robots(seed):
    r = random_robot(seed)
    loose, tight = integrate_robot(r, 1e-2), integrate_robot(r, 1e-3)
    for key in STATS:
        assert loose.stats[key].contains(tight.stats[key].value), (key, loose.stats[key], tight.stats[key])


@pytest.mark.slow
def test_agrees_with_richardson_extrapolation_of_the_grids(paper):
    # today's `paper --converge`: grid statistics at n = 101 ... 1601, extrapolated from the
    # three finest; its uncertainty is its own correction (or the last step where the
    # differences do not shrink)
    from cdprstiff.run.paper import convergence
    from cdprstiff.views.paper import extrapolate

    series = convergence({name: case(name) for name in CASES}, workers=2)
    for name in CASES:
        for key in STATS:
            values = series[name][key]
            limit, order = extrapolate(values)
            spread = abs(limit - values[-1]) if order is not None else abs(values[-1] - values[-2])
            e = paper[name][1e-3].stats[key]
            assert abs(e.value - limit) <= e.error + spread, (name, key, e, limit, order)


def test_the_max_column_is_converged(paper):
    # lambda_max ~ EA m / r at the anchors of Cases 2, 3, 5, 6: the singular part is integrated
    # exactly; converged, Case 2 is 3 x Case 3 as the paper says, and mirror images agree
    m2 = paper["case2"][1e-4].stats["mean_lambda_max"]
    m3 = paper["case3"][1e-4].stats["mean_lambda_max"]
    assert abs(m2.value - 3 * m3.value) <= m2.error + 3 * m3.error
    for a, b in (("case2", "case5"), ("case3", "case6")):
        for key in STATS:
            x, y = paper[a][1e-4].stats[key], paper[b][1e-4].stats[key]
            assert abs(x.value - y.value) <= x.error + y.error, (a, b, key)


@pytest.mark.parametrize("d", [2, 3])
def test_singular_part_is_integrated_exactly(d):
    # a field c / |x - q| + 1 over the cube [-0.5, 0.5]^d (margin 0.5 - max|x|), q inside
    q = np.array([0.1, 0.2, -0.15][:d])
    c = 0.01

    def evaluate(p):
        r = np.sqrt(((p - q) ** 2).sum(axis=1))
        with np.errstate(divide="ignore"):
            return {"m": 0.5 - np.abs(p).max(axis=1), "f": c / r + 1.0}

    corners = np.array([[(k >> (d - 1 - a)) & 1 for a in range(d)] for k in range(1 << d)]) - 0.5
    cube = np.array([corners[list(s)] for s in kuhn_simplices(d)])
    exact = 1.0 + c * inv_r_simplices(cube, q).sum()  # the mean over a cube of volume 1
    rtol = 1e-4 if d == 2 else 1e-2
    res = integrate(
        evaluate, [(-1, 1)] * d, regions={"r": "m"}, means=("f",), over="r",
        singular=[Singularity(tuple(q), {"f": c})], rtol=rtol, base=64 if d == 2 else 8,
    )  # fmt: skip
    e = res.stats["mean_f"]
    assert e.contains(exact)
    assert e.error < rtol * exact
    # the rest f - c/r = 1 is interpolated exactly; what is left comes from the corners of the
    # cube, where all but one sample of a cell have margin 0 (converging like h^2)
    assert abs(e.value - exact) < 0.1 * rtol * exact


def test_singular_points_of_the_cases():
    ea = 1.0 * 0.001
    s2 = singularities(geometry_from_robot(case("case2")))
    s3 = singularities(geometry_from_robot(case("case3")))
    s1 = singularities(geometry_from_robot(case("case1")))
    assert [s.strengths for s in s3] == [{"lambda_max": ea}] * 3  # classic: EA / r
    assert [s.strengths for s in s2] == [{"lambda_max": pytest.approx(3 * ea)}] * 3  # superposed: 3 EA / r
    assert all(not s.strengths for s in s1)  # passive segments keep k finite
    assert len(s1) == 9  # nine anchors, no isolated zero column (the Fermat points are anchors)


def test_zero_column_points():
    # a [B, P, E, M, P] cable: its column vanishes at the Fermat point of B, E, M
    r = robot_from(
        {
            "name": "fermat",
            "points": {"B": [-0.8, -0.5], "E": [0.9, -0.4], "M": [0.1, 0.9]},
            "cables": [["B", "P", "E", "M", "P"], ["B", "P"], ["E", "P"]],
        }
    )
    g = geometry_from_robot(r)
    (p,) = zero_column_points(g)
    u = [(p - a) / np.linalg.norm(p - a) for a in g.anchors]
    assert np.linalg.norm(sum(u)) < 1e-9
    for i in range(3):  # 120 degrees between every pair
        assert u[i] @ u[(i + 1) % 3] == pytest.approx(-0.5, abs=1e-9)


def test_spatial_tetrahedron_volume():
    # the integrator in 3-D: four classic cables in space, WCW = the anchors' tetrahedron
    ev = Spatial(TETRAHEDRON)
    exact = tetrahedron_volume(TETRAHEDRON) / 8
    sing = [Singularity(tuple(a)) for a in TETRAHEDRON]
    res = integrate(
        lambda p: {"wcw_margin": ev.wcw(p)}, [(-1, 1)] * 3, regions={"wcw": "wcw_margin"}, means=(),
        singular=sing, rtol=1e-2, base=8,
    )  # fmt: skip
    e = res.stats["wcw_coverage"]
    assert res.converged
    assert e.contains(exact)
    assert e.error <= 1e-2 * exact


def test_workers_give_the_same_result(monkeypatch):
    monkeypatch.setattr(adaptive_module, "_PARALLEL_MIN", 1000)  # send every batch to the pool
    r = case("case1")
    one = integrate_robot(r, 1e-2, workers=1)
    two = integrate_robot(r, 1e-2, workers=2)
    assert one.stats == two.stats  # the evaluations are pointwise: bitwise equal
    assert one.points == two.points


def test_budget_and_bad_input():
    res = integrate_robot(case("case3"), 1e-6, max_points=30_000)
    assert not res.converged
    assert all(e.error > 0 for e in res.stats.values())
    spatial = integrate_robot(case_spatial(), 0.3, max_points=1, base=2)  # every class: a small base grid alone
    assert spatial.axes == ("x", "y", "z")
    assert not spatial.converged
    with pytest.raises(CdprError, match="--rtol"):
        integrate_robot(case("case3"), 1.5)
    evaluate = Spatial(TETRAHEDRON)
    with pytest.raises(ValueError, match="dimension"):
        integrate(evaluate, [(-1, 1)])
    with pytest.raises(ValueError, match="empty box"):
        integrate(evaluate, [(1, -1), (0, 1)])
    with pytest.raises(ValueError, match="over"):
        integrate(evaluate, [(-1, 1)] * 2, over="nowhere")


def case_spatial():
    from helpers import CONFIGS

    from cdprstiff.robot import load_robot

    return load_robot(CONFIGS / "spatial_point8.yaml")


# ---------------------------------------------------------------- the promises on every closed form

# An ellipse off the centre of the square [-1, 1]^2, (x - 0.1)^2 / 0.6^2 + (y + 0.2)^2 / 0.4^2 < 1:
# area pi a b; over it the mean of x is 0.1, of y -0.2, of x^2 0.1^2 + a^2 / 4.
ELLIPSE = (0.1, -0.2, 0.6, 0.4)


def ellipse_fields(points):
    cx, cy, a, b = ELLIPSE
    x, y = points[:, 0], points[:, 1]
    return {"margin": 1 - ((x - cx) / a) ** 2 - ((y - cy) / b) ** 2, "x": x, "y": y, "x2": x * x}


def ellipse_exact() -> dict[str, float]:
    cx, cy, a, b = ELLIPSE
    return {"e_coverage": math.pi * a * b / 4, "mean_x": cx, "mean_y": cy, "mean_x2": cx * cx + a * a / 4}


def meets(res, rtol: float, atol: float) -> dict[str, bool]:
    """Whether each statistic is within the tolerance ``integrate`` was given: rtol x |value|
    (and at least atol for a coverage)."""
    out = {}
    for key, e in res.stats.items():
        target = max(rtol * abs(e.value), atol) if key.endswith("_coverage") else rtol * abs(e.value)
        out[key] = e.error <= target
    return out


@pytest.mark.parametrize("rtol", [1e-2, 1e-3, 3e-4])
def test_ellipse_error_bars_contain_its_exact_statistics(rtol):
    res = integrate(ellipse_fields, [(-1, 1), (-1, 1)], regions={"e": "margin"}, means=("x", "y", "x2"), over="e",
                    rtol=rtol)  # fmt: skip
    exact = ellipse_exact()
    assert set(res.stats) == set(exact)
    assert res.converged
    assert all(meets(res, rtol, 1e-9).values()), (meets(res, rtol, 1e-9), res.stats)
    for key, value in exact.items():
        assert res.stats[key].contains(value), (key, res.stats[key], value)
        assert res.stats[key].error > 0, key


@pytest.mark.parametrize("name", ["case3", "case6"])  # congruent triangles of anchors: 3 sqrt(3)/16 of the square
@pytest.mark.parametrize("rtol", [1e-2, 1e-3])
def test_case_triangles_are_contained_and_converged_means_meet_rtol(name, rtol):
    res = integrate_robot(case(name), rtol)
    assert res.converged
    assert res.rtol == rtol
    assert all(meets(res, rtol, 1e-9).values()), (meets(res, rtol, 1e-9), res.stats)
    assert res.stats["wcw_coverage"].contains(TRIANGLE_COVERAGE), res.stats["wcw_coverage"]


def test_converged_means_every_tolerance_is_met_and_only_then():
    # a tiny disc (area 1e-4 of the box) with an absolute floor atol = 1e-6 on its coverage
    def disc(points):
        r2 = np.sum((points - 0.3) ** 2, axis=1)
        return {"margin": 0.0113**2 - r2, "x": points[:, 0]}

    exact = math.pi * 0.0113**2 / 4
    for atol in (1e-6, 1e-7):
        res = integrate(disc, [(-1, 1), (-1, 1)], regions={"d": "margin"}, means=("x",), over="d", rtol=1e-2,
                        atol=atol)  # fmt: skip
        assert res.converged
        assert all(meets(res, 1e-2, atol).values()), res.stats
        assert res.stats["d_coverage"].contains(exact), (res.stats["d_coverage"], exact)
        assert res.stats["mean_x"].contains(0.3), res.stats["mean_x"]
    # out of budget: not converged, and then some statistic is outside its tolerance
    res = integrate(ellipse_fields, [(-1, 1), (-1, 1)], regions={"e": "margin"}, means=("x",), over="e", rtol=1e-6,
                    max_points=20_000)  # fmt: skip
    assert not res.converged
    assert not all(meets(res, 1e-6, 1e-9).values())
    assert res.stats["e_coverage"].contains(ellipse_exact()["e_coverage"])  # still honest error bars
    assert res.stats["mean_x"].contains(ELLIPSE[0])
