"""Pure, batched workspace tests: wrench closure and wrench feasibility with its capacity margin.

Both use the cross products a_ij = w_j x w_i of the columns of W = -J^T (equal to J_j x J_i,
the sign flips cancel).
"""

from __future__ import annotations

import numpy as np

# A column of W shorter than this carries no direction (e.g. a two-segment cable with P on the
# line between its anchors, where the unit vectors cancel up to rounding).
ZERO_COLUMN = 1e-12


def column_crosses(jx, jy):
    """a[j][i] = J_j x J_i for i != j (a[j][j] is None); tuple of tuples of arrays."""
    n = len(jx)
    a = [[None] * n for _ in range(n)]
    for j in range(n):
        for i in range(j + 1, n):
            v = jx[j] * jy[i] - jy[j] * jx[i]
            a[j][i] = v
            a[i][j] = -v
    return a


def wrench_closure(jx, jy, a) -> np.ndarray:
    """Exact positive-spanning test of the columns of W (Gouttefarde & Gosselin 2006).

    The columns positively span the plane iff no closed half-plane holds them all; such a
    half-plane can be turned until its edge lies along a non-zero column w_j, so it suffices
    that for every non-zero w_j other columns lie strictly on both sides of it (and some
    column is non-zero).

    Returns bool array, shape S.
    """
    n = len(jx)
    ok = None
    anyc = None
    for j in range(n):
        nonzero = jx[j] * jx[j] + jy[j] * jy[j] > ZERO_COLUMN * ZERO_COLUMN
        others = [a[j][i] for i in range(n) if i != j]
        hi = others[0]
        lo = others[0]
        for v in others[1:]:
            hi = np.maximum(hi, v)
            lo = np.minimum(lo, v)
        good = ((hi > 0) & (lo < 0)) | ~nonzero
        ok = good if ok is None else ok & good
        anyc = nonzero if anyc is None else anyc | nonzero
    return ok & anyc


def capacity_margin(jx, jy, a, tmin, tmax, center, radius):
    """Signed capacity margin of the force disk in the available-force zonotope [N].

    Z = {W t : tmin <= t <= tmax} has facet normals +/- c_j = perp(w_j)/|w_j|; its support
    is h(c) = sum_i max(c.w_i tmin_i, c.w_i tmax_i). The margin is
    min over facets of h(c) - c.c0 - r (hyperplane shifting; Bouchard et al. 2010,
    Guay et al. 2014): >= 0 exactly when the disk lies in Z. Per column j, with
    tmid = (tmin + tmax)/2 and half = (tmax - tmin)/2, both signs together give
    (sum_i half_i |a_ij| - |sum_i tmid_i a_ij - w_j x c0|) / |w_j| - r.

    Parameters
    ----------
    tmin, tmax : ndarray, shape (n,) [N]
    center : ndarray, shape (2,) [N]
    radius : float [N]

    Returns float array, shape S; nan where every column is zero.
    """
    n = len(jx)
    tmid = 0.5 * (tmin + tmax)
    half = 0.5 * (tmax - tmin)
    cx, cy = float(center[0]), float(center[1])
    margin = None
    for j in range(n):
        u = 0.0
        v = 0.0
        for i in range(n):
            if i == j:
                continue
            u = u + half[i] * np.abs(a[j][i])
            v = v + tmid[i] * a[j][i]
        if cx or cy:
            # w_j x c0 with w_j = -J_j
            v = v + (jx[j] * cy - jy[j] * cx)
        norm = np.sqrt(jx[j] * jx[j] + jy[j] * jy[j])
        mj = (u - np.abs(v)) / norm
        # fmin skips the nan of a zero column (0/0): it has no facet
        margin = mj if margin is None else np.fmin(margin, mj)
    return margin - radius
