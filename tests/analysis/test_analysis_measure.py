"""analysis.simplices and analysis.measure: exact clipped measures, 1/r integrals, grid areas.

References: closed forms (the square's and the cube's 1/r integral about their centre, the
classic triangle's area 3 sqrt(3)/4, a tetrahedron's volume), complementarity and additivity,
a brute-force midpoint rule, and the observed order of convergence.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import case
from spatial import TETRAHEDRON, Spatial, tetrahedron_volume

from cdprstiff.analysis import grid_measure
from cdprstiff.analysis.planar import planar_margins
from cdprstiff.analysis.simplices import clip_simplices, inv_r_simplices, kuhn_simplices
from cdprstiff.kernels.fields import evaluate
from cdprstiff.kernels.kinematics import geometry_from_robot

TRIANGLE = 3 * math.sqrt(3) / 4  # Case 3's WCW, m^2


def cube_corners(d):
    return np.array([[(c >> (d - 1 - a)) & 1 for a in range(d)] for c in range(1 << d)], dtype=float)


def test_kuhn_split_tiles_the_cell():
    for d in (2, 3):
        corners = cube_corners(d)
        X = np.array([[corners[v] for v in s] for s in kuhn_simplices(d)])
        vols = np.abs(np.linalg.det(X[:, 1:] - X[:, :1])) / math.factorial(d)
        assert len(X) == math.factorial(d)
        assert vols.sum() == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize("d", [2, 3])
def test_clip_complement_and_linear_integrals(d):
    rng = np.random.default_rng(7 + d)
    f = rng.normal(size=(500, d + 1))
    v = rng.normal(size=(500, d + 1, 2))
    frac, vint, _ = clip_simplices(f, v)
    frac_neg, vint_neg, _ = clip_simplices(-f, v)
    np.testing.assert_allclose(frac + frac_neg, 1.0, atol=1e-14)  # {f > 0} and {-f > 0} tile it
    np.testing.assert_allclose(vint + vint_neg, v.mean(axis=1), atol=1e-14)
    # against the divided difference of x_+^d (exact in exact arithmetic, unstable near ties)
    dd = np.zeros(500)
    for i in range(d + 1):
        others = np.prod([f[:, i] - f[:, j] for j in range(d + 1) if j != i], axis=0)
        dd += np.where(f[:, i] > 0, f[:, i] ** d / others, 0.0)
    np.testing.assert_allclose(frac, dd, atol=1e-9)


def test_clip_against_a_midpoint_rule():
    rng = np.random.default_rng(3)
    bary = rng.dirichlet(np.ones(3), size=200_000)
    f = rng.normal(size=(4, 3))
    v = rng.normal(size=(4, 3, 1))
    frac, vint, _ = clip_simplices(f, v)
    for k in range(4):
        inside = bary @ f[k] > 0
        assert frac[k] == pytest.approx(inside.mean(), abs=5e-3)  # sampling error ~1e-3
        assert vint[k, 0] == pytest.approx((inside * (bary @ v[k, :, 0])).mean(), abs=1e-2)


def test_inverse_r_closed_forms():
    sq = np.array([[-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0], [1.0, 1.0]])
    tris = np.array([[sq[v] for v in s] for s in kuhn_simplices(2)])
    assert inv_r_simplices(tris, np.zeros(2)).sum() == pytest.approx(8 * math.log(1 + math.sqrt(2)), rel=1e-14)
    cube = 2 * cube_corners(3) - 1
    tets = np.array([[cube[v] for v in s] for s in kuhn_simplices(3)])
    unit_cube = 1.5 * math.log(2 + math.sqrt(3)) - math.pi / 4  # the unit cube about a corner
    assert inv_r_simplices(tets, np.zeros(3)).sum() == pytest.approx(8 * unit_cube, rel=1e-13)
    assert inv_r_simplices(tets, np.ones(3)).sum() == pytest.approx(4 * unit_cube, rel=1e-13)  # a corner
    # far away: volume / distance
    far = np.array([300.0, -400.0, 0.0])
    assert inv_r_simplices(tets, far).sum() == pytest.approx(8 / 500, rel=1e-4)


def test_inverse_r_against_a_midpoint_rule_and_clipping():
    n = 160
    u = (np.arange(n) + 0.5) / n * 2 - 1
    X, Y, Z = np.meshgrid(u, u, u, indexing="ij")
    cube = 2 * cube_corners(3) - 1
    tets = np.array([[cube[v] for v in s] for s in kuhn_simplices(3)])
    q = np.array([0.3, -0.2, 1.4])  # outside: the midpoint rule converges fast
    brute = (1 / np.sqrt((X - q[0]) ** 2 + (Y - q[1]) ** 2 + (Z - q[2]) ** 2)).sum() * (2 / n) ** 3
    assert inv_r_simplices(tets, q).sum() == pytest.approx(brute, rel=1e-4)
    # the clipped parts of {f > 0} and {f <= 0} add up to the whole, pole inside
    rng = np.random.default_rng(5)
    f = rng.normal(size=(6, 4))
    q = np.array([0.1, 0.05, -0.2])
    _, _, pos = clip_simplices(f, X=tets, poles=q[None])
    _, _, neg = clip_simplices(-f, X=tets, poles=q[None])
    np.testing.assert_allclose(pos[:, 0] + neg[:, 0], inv_r_simplices(tets, q), rtol=1e-12)


def case3_field(n):
    r = case("case3")
    g = geometry_from_robot(r)
    xs = np.linspace(-1, 1, n)
    m = planar_margins(g, xs[None, :], xs[:, None])["wcw_margin"]
    return xs, m, evaluate(g, xs[None, :], xs[:, None])


def test_case3_area_converges_like_h_squared():
    errors = []
    for n in (101, 201, 401):
        xs, m, _ = case3_field(n)
        gm = grid_measure(m, [xs, xs], tol=1e-12)
        assert gm.inner <= gm.measure <= gm.outer
        assert gm.inner <= TRIANGLE <= gm.outer  # the bracket holds the exact area
        errors.append(gm.measure - TRIANGLE)
    s1, s2, s3 = errors
    order = math.log2((s2 - s1) / (s3 - s2))
    assert 1.7 < order < 2.9  # measured 2.6; the count of grid points converges like h
    assert abs(s3) < 4e-5  # m^2, at n = 401 (the point count is off by 9e-3 there)


def test_grid_means_and_nan_corners():
    xs, m, f = case3_field(201)
    gm = grid_measure(m, [xs, xs], {"one": np.ones_like(m), "lambda_min": f["lambda_min"]})
    assert gm.undefined > 0  # B2 = (-1, 0) is a grid point: its cells are left out
    assert gm.mean("one") == pytest.approx(1.0, rel=1e-14)
    assert gm.supports["one"] == pytest.approx(gm.measure, rel=1e-14)
    assert gm.mean("lambda_min") == pytest.approx(7.41e-4, rel=1e-3)  # about the converged 7.4108e-4


def test_linear_margin_on_a_nonuniform_grid_is_exact():
    # a half-plane whose margin is linear: the interpolant is exact on any grid
    rng = np.random.default_rng(11)
    xs = np.sort(np.concatenate([[-1, 1], rng.uniform(-1, 1, 37)]))
    ys = np.sort(np.concatenate([[-1, 1], rng.uniform(-1, 1, 23)]))
    X, Y = np.meshgrid(xs, ys)
    m = 0.3 - 0.6 * X - 0.2 * Y  # 0.6 x + 0.2 y < 0.3
    gm = grid_measure(m, [ys, xs], {"x": X})
    # the part of the square left of y = 1.5 - 3 x: a trapezoid of widths 11/6 and 7/6
    assert gm.measure == pytest.approx(3.0, rel=1e-14)
    # its first moment: int_{-1}^{1} ((0.5 - y/3)^2 - 1) / 2 dy
    assert gm.integrals["x"] == pytest.approx(-0.75 + 1 / 27, rel=1e-13)


def test_tetrahedron_volume_converges_like_h_squared():
    # a spatial point mass with four classic cables: its WCW is the tetrahedron of its anchors
    ev = Spatial(TETRAHEDRON)
    exact = tetrahedron_volume(TETRAHEDRON)
    errors = []
    for n in (17, 33, 65):
        xs = np.linspace(-1, 1, n)
        Z, Y, X = np.meshgrid(xs, xs, xs, indexing="ij")
        m = ev.wcw(np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)).reshape(n, n, n)
        gm = grid_measure(m, [xs, xs, xs])
        assert gm.inner <= exact <= gm.outer
        errors.append(gm.measure - exact)
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(3.0 < r < 5.5 for r in ratios), ratios  # h^2: 4


def test_bad_input():
    with pytest.raises(ValueError, match="does not match"):
        grid_measure(np.zeros((3, 4)), [np.arange(3.0), np.arange(3.0)])
    with pytest.raises(ValueError, match="increasing"):
        grid_measure(np.zeros((3, 3)), [np.arange(3.0), np.array([0.0, 2.0, 1.0])])


# ---------------------------------------------------------------- the bracket where a margin touches its bounds


def bracket_by_cells(m, axes, tol):
    """(inner, outer) by the documented rule, cell by cell: inner the cells whose corners are
    all > tol, outer the cells with some corner >= -tol or NaN."""
    widths = [np.diff(a) for a in axes]
    inner = outer = 0.0
    for cell in np.ndindex(*(w.size for w in widths)):
        corners = m[tuple(slice(i, i + 2) for i in cell)].ravel()
        vol = math.prod(w[i] for w, i in zip(widths, cell, strict=True))
        nan = np.isnan(corners).any()
        inner += vol if not nan and (corners > tol).all() else 0.0
        outer += vol if nan or (corners >= -tol).any() else 0.0
    return inner, outer


def _touching_fields():
    """Margins that reach a bound exactly at grid points, from below or above, on uneven grids."""
    ys = np.array([0.0, 0.5, 1.5, 2.0, 3.5, 4.0, 5.0])
    xs = np.array([0.0, 1.0, 1.25, 2.0, 4.0, 4.5])
    Y, X = np.meshgrid(ys, xs, indexing="ij")
    zs = np.array([0.0, 0.5, 2.0, 2.5, 3.0])
    Z3, Y3, X3 = np.meshgrid(zs, ys[:5], xs[:5], indexing="ij")
    return [
        # a peak of height 0 at the grid point (x, y) = (2, 2): negative at every other point
        (-((X - 2.0) ** 2 + (Y - 2.0) ** 2), [ys, xs]),
        # 0 on the grid line x = 1.25, negative on both sides
        (-((X - 1.25) ** 2) * (1 + Y), [ys, xs]),
        # in space: a peak of 0 at (1.25, 1.5, 2)
        (-((X3 - 1.25) ** 2 + (Y3 - 1.5) ** 2 + (Z3 - 2.0) ** 2), [zs, ys[:5], xs[:5]]),
    ]


@pytest.mark.parametrize("k", range(3), ids=["peak", "line", "peak in space"])
@pytest.mark.parametrize("tol", [0.0, 0.0625, 0.25, 1.0])
def test_the_outer_bound_where_a_margin_touches_zero_from_below(k, tol):
    from cdprstiff.analysis.fast_measure import region_measure

    m, axes = _touching_fields()[k]
    assert m.max() == 0.0  # reached at grid points only: the region itself is empty
    outer = bracket_by_cells(m, axes, tol)[1]
    assert outer > 0.0
    touching = bracket_by_cells(m, axes, 0.0)[1]  # the cells with a corner at 0
    assert outer >= touching
    for got in (grid_measure(m, axes, tol=tol), region_measure(m, axes, tol)):
        get = got.__getitem__ if isinstance(got, dict) else lambda key, g=got: getattr(g, key)
        assert (get("measure"), get("inner"), get("undefined")) == (0.0, 0.0, 0.0)
        assert get("outer") == pytest.approx(outer, rel=1e-15), (tol, get("outer"), outer)
    # the corners exactly at -tol count: 0.25 and 1 are differences of the peak's squares
    if k == 0 and tol == 1.0:
        assert outer > bracket_by_cells(m, axes, 0.99)[1]


@pytest.mark.parametrize("tol", [0.0, 0.25, 1.0])
def test_the_inner_bound_where_a_margin_touches_tol_from_above(tol):
    from cdprstiff.analysis.fast_measure import region_measure

    m, axes = _touching_fields()[0]
    m = tol - m  # its least value, tol, at the grid point (2, 2): those four cells are not inner
    inner, outer = bracket_by_cells(m, axes, tol)
    box = math.prod(float(a[-1] - a[0]) for a in axes)
    assert 0.0 < inner < box
    assert outer == box
    for got in (grid_measure(m, axes, tol=tol), region_measure(m, axes, tol)):
        get = got.__getitem__ if isinstance(got, dict) else lambda key, g=got: getattr(g, key)
        assert get("inner") == pytest.approx(inner, rel=1e-15)
        assert get("outer") == pytest.approx(box, rel=1e-15)
        assert get("measure") == pytest.approx(box, rel=1e-15)  # {m > 0}: all but a point


def test_the_compiled_measure_counts_corners_the_same_in_plain_python():
    # numpy booleans add as a logical or in plain Python (NUMBA_DISABLE_JIT=1) and as integers
    # compiled: the corner counts must be integers both ways. References: the closed forms of
    # fast_measure's docstring, e.g. a square's triangle (1, 1, -1) keeps 1 - 1 / 4, a tetrahedron
    # (1, 1, -1, -1) half of itself (symmetry), (2, -1, -1, -1) 8 / 27
    from cdprstiff.analysis import fast_measure

    f = np.float64
    cases = [
        (fast_measure._tri, (f(1.0), f(1.0), f(-1.0)), 0.75),
        (fast_measure._tri, (f(-1.0), f(2.0), f(2.0)), 1.0 - 1.0 / 9.0),
        (fast_measure._tri, (f(1.0), f(-1.0), f(-1.0)), 0.25),
        (fast_measure._tet, (f(1.0), f(1.0), f(-1.0), f(-1.0)), 0.5),
        (fast_measure._tet, (f(-1.0), f(1.0), f(-1.0), f(1.0)), 0.5),
        (fast_measure._tet, (f(2.0), f(-1.0), f(-1.0), f(-1.0)), 8.0 / 27.0),
        (fast_measure._tet, (f(1.0), f(1.0), f(1.0), f(-2.0)), 1.0 - 8.0 / 27.0),
    ]
    for fn, args, want in cases:
        for call in {fn, getattr(fn, "py_func", fn)}:  # compiled (unless the JIT is off) and plain Python
            assert call(*args) == pytest.approx(want, rel=1e-15), (fn.__name__, args)


@pytest.mark.parametrize("d", [2, 3])
def test_the_sweeps_compiled_measure_is_grid_measure(d):
    # fast_measure.region_measure (the sweep's summary: wcw_area, wfw_area and their bracket) is
    # grid_measure without the integrals: the same Kuhn simplices, the same closed forms
    from cdprstiff.analysis.fast_measure import region_measure

    rng = np.random.default_rng(40 + d)
    axes = [np.sort(np.concatenate([[-1.0, 1.0], rng.uniform(-1, 1, 9 - d)])) for _ in range(d)]
    grids = np.meshgrid(*axes, indexing="ij")
    # a smooth margin with every sign pattern of a simplex's corners, and a NaN corner
    m = 0.6 - sum(g * g for g in grids) + 0.3 * np.sin(3 * grids[0]) * np.cos(2 * grids[-1])
    m.ravel()[7] = np.nan
    want = grid_measure(m, axes, tol=0.01)
    got = region_measure(m, axes, 0.01)
    for key in ("measure", "inner", "outer", "undefined", "box"):
        assert got[key] == pytest.approx(getattr(want, key), rel=1e-13, abs=1e-15), key
    assert 0 < got["inner"] < got["measure"] < got["outer"] < got["box"]


def test_a_spatial_sweeps_area_is_the_measure_of_its_field():
    # a spatial point mass hung from four anchors: its WCW is their tetrahedron (closed form, in
    # the bracket); the sweep's boundary-accurate volume is grid_measure of its own margin field
    from helpers import robot_from

    from cdprstiff import api

    robot = robot_from({
        "name": "tetra", "points": {f"A{i}": list(map(float, a)) for i, a in enumerate(TETRAHEDRON)},
        "cables": [[f"A{i}", "P"] for i in range(4)], "force": {"radius": 0.0}, "grid": {"n": 13},
    })  # fmt: skip
    ds = api.sweep(robot)
    s = ds.attrs
    gm = grid_measure(ds["wcw_margin"].values, [a for _, a in robot.grid.axes], tol=s["wcw_tolerance"])
    assert s["wcw_area"] == pytest.approx(gm.measure / gm.box, rel=1e-13)
    assert s["wcw_area_inner"] == pytest.approx(gm.inner / gm.box, rel=1e-13)
    assert s["wcw_area_outer"] == pytest.approx(gm.outer / gm.box, rel=1e-13)
    exact = tetrahedron_volume(TETRAHEDRON) / 8  # of the box [-1, 1]^3
    assert s["wcw_area_inner"] <= exact <= s["wcw_area_outer"]
