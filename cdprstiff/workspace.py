"""Pure, batched workspace tests: wrench closure and wrench feasibility with its capacity margin.

Both use the cross products of the columns of W = -J^T, a_ji = w_j x w_i, which equal
J_j x J_i (the sign flips cancel). Only the upper triangle j < i is stored.
"""

from __future__ import annotations

import numpy as np


def column_crosses(jx, jy) -> dict[tuple[int, int], np.ndarray]:
    """a[(j, i)] = J_j x J_i for j < i, arrays of shape S (and a_ij = -a_ji)."""
    n = len(jx)
    return {(j, i): jx[j] * jy[i] - jy[j] * jx[i] for j in range(n) for i in range(j + 1, n)}


def wrench_closure(jx, jy, a) -> np.ndarray:
    """Exact positive-spanning test of the columns of W (Gouttefarde & Gosselin 2006).

    The columns positively span the plane iff no closed half-plane holds them all; such a
    half-plane can be turned until its edge lies along a non-zero column w_j, so it suffices
    that for every non-zero w_j other columns lie strictly on both sides of its line (and
    that some column is non-zero). For three columns this is the sign test: the three
    crosses w1 x w2, w2 x w3, w3 x w1 all strictly of one sign.

    Returns bool array, shape S.
    """
    n = len(jx)
    if n == 3:
        c01, c12, c02 = a[(0, 1)], a[(1, 2)], a[(0, 2)]
        return ((c01 > 0) & (c12 > 0) & (c02 < 0)) | ((c01 < 0) & (c12 < 0) & (c02 > 0))
    gt = {key: v > 0 for key, v in a.items()}
    lt = {key: v < 0 for key, v in a.items()}
    ok = None
    anyc = None
    for j in range(n):
        # w_i on the left of w_j: a_ji > 0, i.e. a[(j, i)] > 0 for i > j, a[(i, j)] < 0 for i < j
        left = [gt[(j, i)] if j < i else lt[(i, j)] for i in range(n) if i != j]
        right = [lt[(j, i)] if j < i else gt[(i, j)] for i in range(n) if i != j]
        both = np.logical_or.reduce(left) & np.logical_or.reduce(right)
        nonzero = (jx[j] != 0) | (jy[j] != 0)
        good = both | ~nonzero
        ok = good if ok is None else ok & good
        anyc = nonzero if anyc is None else anyc | nonzero
    return ok & anyc


def capacity_margin(jx, jy, a, tmin, tmax, center, radius) -> np.ndarray:
    """Signed capacity margin of the force disk in the available-force zonotope [N].

    Z = {W t : tmin <= t <= tmax} has facet normals +/- c_j = perp(w_j)/|w_j|; its support
    is h(c) = sum_i max(c.w_i tmin_i, c.w_i tmax_i). The margin is the smallest
    h(c) - c.c0 - r over the facets (hyperplane shifting; Bouchard et al. 2010, Guay et
    al. 2014): >= 0 exactly when the disk lies in Z. Both signs of column j together give,
    with tmid = (tmin + tmax)/2 and half = (tmax - tmin)/2,
    (sum_i half_i |a_ji| - |sum_i tmid_i a_ji - w_j x c0|) / |w_j| - r.

    Parameters
    ----------
    jx, jy : tuple of n arrays, shape S
    a : dict from ``column_crosses``
    tmin, tmax : ndarray, shape (n,) [N]
    center : ndarray, shape (2,) [N]
    radius : float [N]

    Returns float array, shape S; nan where every column is zero.
    """
    n = len(jx)
    tmid = 0.5 * (tmin + tmax)
    half = 0.5 * (tmax - tmin)
    same_mid = bool(np.all(tmid == tmid[0]))
    same_half = bool(np.all(half == half[0]))
    cx, cy = float(center[0]), float(center[1])
    absa = {key: np.abs(v) for key, v in a.items()}
    margin = None
    for j in range(n):
        u = v = None
        for i in range(n):
            if i == j:
                continue
            key, sign = ((j, i), 1.0) if j < i else ((i, j), -1.0)
            du = absa[key] if same_half else half[i] * absa[key]
            dv = a[key] if same_mid else tmid[i] * a[key]
            u = du if u is None else u + du
            if v is None:
                v = dv if sign > 0 else -dv
            else:
                v = v + dv if sign > 0 else v - dv
        if same_half:
            u = half[0] * u
        if same_mid:
            v = tmid[0] * v
        if cx or cy:
            v = v + (jx[j] * cy - jy[j] * cx)  # - w_j x c0, with w_j = -J_j
        norm = np.sqrt(jx[j] * jx[j] + jy[j] * jy[j])
        mj = (u - np.abs(v)) / norm
        # fmin skips the nan of a zero column (0/0): it spans no facet
        margin = mj if margin is None else np.fmin(margin, mj)
    return margin - radius
