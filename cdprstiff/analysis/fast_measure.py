"""The boundary-accurate measure of ``measure.grid_measure``, compiled, for the sweep's summary.

The same Kuhn split of every cell (``simplices.kuhn_simplices``: corner 0 to the opposite
corner along every permutation of the axes), the same exact measure of {linear interpolant of
the margin > 0} in every simplex, the same bracket and NaN rules, without the field
integrals: a few nanoseconds a cell, so that every sweep can report it. Only the simplices a
region's boundary crosses need more than a comparison; their positive part has a closed form:
with vertex values f (p > 0 >= n), a triangle keeps p^2 / ((p - n1)(p - n2)) with one positive
vertex and 1 - n^2 / ((n - p1)(n - p2)) with two; a tetrahedron p^3 / prod(p - n_i) with one,
1 - n^3 / prod(n - p_i) with three, and with two positive vertices a, b and negative -c, -e
(a, b > 0, c, e >= 0)
[a^2 b^2 + a b (a + b)(c + e) + c e (a^2 + a b + b^2)] / ((a + c)(a + e)(b + c)(b + e)),
the form of sum_i f_i^3 / prod_(j != i)(f_i - f_j) without its cancellation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .compile_cache import install_compile_cache

install_compile_cache()  # before the first njit(cache=True): see compile_cache


@njit(cache=True, error_model="numpy", inline="always")
def _ratio(num, den, fallback):
    """num / den, a fraction in [0, 1]; ``fallback`` (the vertex count's share) where the
    corner values are so small that their products underflow (den = 0) or overflow."""
    r = num / den if den > 0.0 else fallback
    return r if 0.0 <= r <= 1.0 else fallback


@njit(cache=True, error_model="numpy", inline="always")
def _tri(f0, f1, f2):
    """Fraction of a triangle where the linear interpolant of its vertex values is > 0."""
    # counted with integers: numpy booleans would add as a logical or in plain Python
    # (NUMBA_DISABLE_JIT=1) and as an integer sum compiled
    k = (1 if f0 > 0 else 0) + (1 if f1 > 0 else 0) + (1 if f2 > 0 else 0)
    if k == 0:
        return 0.0
    if k == 3:
        return 1.0
    if k == 1:
        p, q, r = (f0, f1, f2) if f0 > 0 else ((f1, f0, f2) if f1 > 0 else (f2, f0, f1))
        return _ratio(p * p, (p - q) * (p - r), 1.0 / 3.0)
    n, a, b = (f0, f1, f2) if f0 <= 0 else ((f1, f0, f2) if f1 <= 0 else (f2, f0, f1))
    return 1.0 - _ratio(n * n, (n - a) * (n - b), 1.0 / 3.0)


@njit(cache=True, error_model="numpy", inline="always")
def _tet(f0, f1, f2, f3):
    """Fraction of a tetrahedron where the linear interpolant of its vertex values is > 0."""
    v = (f0, f1, f2, f3)
    k = (1 if f0 > 0 else 0) + (1 if f1 > 0 else 0) + (1 if f2 > 0 else 0) + (1 if f3 > 0 else 0)  # integers: see _tri
    if k == 0:
        return 0.0
    if k == 4:
        return 1.0
    pos = [0.0, 0.0, 0.0]
    neg = [0.0, 0.0, 0.0]
    ip = 0
    ineg = 0
    for x in v:
        if x > 0:
            pos[ip] = x
            ip += 1
        else:
            neg[ineg] = x
            ineg += 1
    if k == 1:
        p = pos[0]
        return _ratio(p * p * p, (p - neg[0]) * (p - neg[1]) * (p - neg[2]), 0.25)
    if k == 3:
        m = -neg[0]  # >= 0: n^3 / prod(n - p_i) with both signs turned, so that _ratio sees den > 0
        return 1.0 - _ratio(m * m * m, (m + pos[0]) * (m + pos[1]) * (m + pos[2]), 0.25)
    a, b, c, e = pos[0], pos[1], -neg[0], -neg[1]
    num = a * a * b * b + a * b * (a + b) * (c + e) + c * e * (a * a + a * b + b * b)
    return _ratio(num, (a + c) * (a + e) * (b + c) * (b + e), 0.5)


@njit(cache=True, error_model="numpy")
def _measure2(m, wy, wx, tol):
    """(measure, inner, outer, undefined) of a (ny, nx) margin with cell widths wy, wx."""
    ny, nx = m.shape
    measure = inner = outer = undefined = 0.0
    for i in range(ny - 1):
        for j in range(nx - 1):
            c0, c1, c2, c3 = m[i, j], m[i, j + 1], m[i + 1, j], m[i + 1, j + 1]
            vol = wy[i] * wx[j]
            nan = (c0 != c0) or (c1 != c1) or (c2 != c2) or (c3 != c3)
            if nan:
                outer += vol
                # simplices (0, 2, 3) and (0, 1, 3): the one without a NaN still counts
                for a, b in ((c2, c3), (c1, c3)):
                    s = (c0, a, b)
                    if s[0] != s[0] or s[1] != s[1] or s[2] != s[2]:
                        undefined += 0.5 * vol
                    else:
                        measure += 0.5 * vol * _tri(s[0], s[1], s[2])
                continue
            lo = min(min(c0, c1), min(c2, c3))
            hi = max(max(c0, c1), max(c2, c3))
            if lo > tol:
                inner += vol
            if hi >= -tol:
                outer += vol
            if lo > 0:
                measure += vol
            elif hi > 0:
                measure += 0.5 * vol * (_tri(c0, c2, c3) + _tri(c0, c1, c3))
    return measure, inner, outer, undefined


# corners of the six Kuhn tetrahedra of a cube, corner index 4 dz + 2 dy + dx
_TETS = np.array([(0, 4, 6, 7), (0, 4, 5, 7), (0, 2, 6, 7), (0, 2, 3, 7), (0, 1, 5, 7), (0, 1, 3, 7)], dtype=np.int64)


@njit(cache=True, error_model="numpy")
def _measure3(m, wz, wy, wx, tol, tets):
    """(measure, inner, outer, undefined) of a (nz, ny, nx) margin."""
    nz, ny, nx = m.shape
    measure = inner = outer = undefined = 0.0
    c = np.empty(8)
    for k in range(nz - 1):
        for i in range(ny - 1):
            for j in range(nx - 1):
                lo = math.inf
                hi = -math.inf
                nan = False
                for q in range(8):
                    v = m[k + (q >> 2), i + ((q >> 1) & 1), j + (q & 1)]
                    c[q] = v
                    if v != v:
                        nan = True
                    else:
                        lo = min(lo, v)
                        hi = max(hi, v)
                vol = wz[k] * wy[i] * wx[j]
                if nan:
                    outer += vol
                    for t in range(6):
                        f0, f1, f2, f3 = c[tets[t, 0]], c[tets[t, 1]], c[tets[t, 2]], c[tets[t, 3]]
                        if f0 != f0 or f1 != f1 or f2 != f2 or f3 != f3:
                            undefined += vol / 6.0
                        else:
                            measure += vol / 6.0 * _tet(f0, f1, f2, f3)
                    continue
                if lo > tol:
                    inner += vol
                if hi >= -tol:
                    outer += vol
                if lo > 0:
                    measure += vol
                elif hi > 0:
                    s = 0.0
                    for t in range(6):
                        s += _tet(c[tets[t, 0]], c[tets[t, 1]], c[tets[t, 2]], c[tets[t, 3]])
                    measure += vol / 6.0 * s
    return measure, inner, outer, undefined


def region_measure(margin: np.ndarray, axes, tol: float = 0.0) -> dict[str, float]:
    """``measure.grid_measure(margin, axes, tol=tol)``'s measure, bracket and undefined volume,
    compiled: {"measure", "inner", "outer", "undefined", "box"} [m^2 or m^3].

    margin : ndarray, shape (ny, nx) or (nz, ny, nx); axes : the d coordinate arrays, slowest
    first (or ``Grid.axes``).
    """
    ax = [np.asarray(a[1] if isinstance(a, tuple) else a, dtype=np.float64) for a in axes]
    m = np.ascontiguousarray(margin, dtype=np.float64)
    widths = [np.diff(a) for a in ax]
    if m.ndim == 2:
        out = _measure2(m, widths[0], widths[1], float(tol))
    elif m.ndim == 3:
        out = _measure3(m, widths[0], widths[1], widths[2], float(tol), _TETS)
    else:
        raise ValueError(f"a margin of shape {m.shape}: 2 or 3 axes")
    box = math.prod(float(a[-1] - a[0]) for a in ax)
    return dict(zip(("measure", "inner", "outer", "undefined"), (float(v) for v in out), strict=True), box=box)


SLAB = 256  # cells along the slowest axis per piece: the margin is read a piece at a time


def measure_in_slabs(read, axes, tol: float = 0.0, slab: int = SLAB) -> dict[str, float]:
    """``region_measure`` of a margin read a slab at a time along its slowest axis:
    ``read(i0, i1)`` returns margin[i0:i1] (grid lines i0 to i1 - 1). The slabs overlap by one
    grid line and are summed in order, so the result does not depend on where the margin
    lives (a file, memory): the sweep's file and the in-memory sweep give the same numbers.
    """
    ax = [np.asarray(a[1] if isinstance(a, tuple) else a, dtype=np.float64) for a in axes]
    n0 = ax[0].size
    total = {"measure": 0.0, "inner": 0.0, "outer": 0.0, "undefined": 0.0}
    for i0 in range(0, n0 - 1, slab):
        i1 = min(i0 + slab, n0 - 1) + 1  # the cells i0 .. i1 - 2 need grid lines i0 .. i1 - 1
        part = region_measure(read(i0, i1), [ax[0][i0:i1], *ax[1:]], tol)
        for key in total:
            total[key] += part[key]
    total["box"] = math.prod(float(a[-1] - a[0]) for a in ax)
    return total


def area_summary(name: str, measure: dict[str, float]) -> dict[str, float]:
    """The summary keys of a workspace's boundary-accurate measure, fractions of the box:
    ``<name>_area`` (the boundary located in every cell), ``<name>_area_inner`` (the cells
    inside at every corner) and ``<name>_area_outer`` (the cells that touch the region, or
    have an undecided corner)."""
    box = measure["box"]
    return {
        f"{name}_area": measure["measure"] / box,
        f"{name}_area_inner": measure["inner"] / box,
        f"{name}_area_outer": measure["outer"] / box,
    }
