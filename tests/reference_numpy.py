"""The numpy kernel of the planar point mass, as it was before the compiled kernels: the
reference the compiled ``planar_point`` kernel must equal bitwise (tests only).

Moved here unchanged from cdprstiff/kernels/{workspace,fields}.py (commit f144b77), so that
the package has one production path and the tests keep the numbers it has always given.
"""

from __future__ import annotations

import numpy as np

from cdprstiff.kernels.fields import empty_fields
from cdprstiff.kernels.geometry import Geometry
from cdprstiff.kernels.planar_point_twin import eigenvalues_sym2, elastic_stiffness, jacobian_rows, singular

# A column of W shorter than this is zero: e.g. a [B, P, E] cable with P on the segment BE,
# whose two unit vectors cancel up to rounding and leave a column of noise (about 1e-16)
# that must not count as a direction. Columns are sums of unit vectors, so O(1).
ZERO_COLUMN = 1e-12
# Columns whose crosses are below this, relative to the products of their lengths, are parallel.
PARALLEL_RTOL = 1e-12


def column_norms(jx, jy):
    """|w_j| for each column and whether it counts as non-zero: two tuples of n arrays."""
    norms, nonzero = [], []
    for ax, ay in zip(jx, jy, strict=True):
        n2 = ax * ax + ay * ay
        nonzero.append(n2 > ZERO_COLUMN * ZERO_COLUMN)
        norms.append(np.sqrt(n2))
    return tuple(norms), tuple(nonzero)


def column_crosses(jx, jy) -> dict[tuple[int, int], np.ndarray]:
    """a[(j, i)] = J_j x J_i for j < i, arrays of shape S (and a_ij = -a_ji)."""
    n = len(jx)
    return {(j, i): jx[j] * jy[i] - jy[j] * jx[i] for j in range(n) for i in range(j + 1, n)}


def wrench_closure(a, nonzero) -> np.ndarray:
    """Exact positive-spanning test of the columns of W (Gouttefarde & Gosselin 2006).

    The columns positively span the plane iff no closed half-plane holds them all; such a
    half-plane can be turned until its edge lies along a non-zero column w_j, so it suffices
    that for every non-zero w_j other columns lie strictly on both sides of its line (and
    that some column is non-zero). For three columns this is the sign test: the three
    crosses w1 x w2, w2 x w3, w3 x w1 all strictly of one sign.

    Parameters
    ----------
    a : dict from ``column_crosses``
    nonzero : tuple of n bool arrays, from ``column_norms``

    Returns bool array, shape S.
    """
    n = len(nonzero)
    if n == 3:
        # three columns cannot span with one of them zero
        c01, c12, c02 = a[(0, 1)], a[(1, 2)], a[(0, 2)]
        signs = ((c01 > 0) & (c12 > 0) & (c02 < 0)) | ((c01 < 0) & (c12 < 0) & (c02 > 0))
        return signs & nonzero[0] & nonzero[1] & nonzero[2]
    # the cross with a zero column is noise: it puts that column on no side
    both_nz = {(j, i): nonzero[j] & nonzero[i] for j, i in a}
    gt = {key: (v > 0) & both_nz[key] for key, v in a.items()}
    lt = {key: (v < 0) & both_nz[key] for key, v in a.items()}
    ok = None
    anyc = None
    for j in range(n):
        # w_i on the left of w_j: a_ji > 0, i.e. a[(j, i)] > 0 for i > j, a[(i, j)] < 0 for i < j
        left = [gt[(j, i)] if j < i else lt[(i, j)] for i in range(n) if i != j]
        right = [lt[(j, i)] if j < i else gt[(i, j)] for i in range(n) if i != j]
        both = np.logical_or.reduce(left) & np.logical_or.reduce(right)
        good = both | ~nonzero[j]
        ok = good if ok is None else ok & good
        anyc = nonzero[j] if anyc is None else anyc | nonzero[j]
    return ok & anyc


def capacity_margin(jx, jy, a, norms, nonzero, tmin, tmax, center, radius) -> np.ndarray:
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
    norms, nonzero : tuples of n arrays, from ``column_norms``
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
        mj = (u - np.abs(v)) / norms[j]
        # a zero column spans no facet: nan there, which fmin skips
        mj = np.where(nonzero[j], mj, np.nan)
        margin = mj if margin is None else np.fmin(margin, mj)
    # Where every non-zero column is parallel, Z is a segment: besides the two sides its
    # ends bound it too (a far centre force on the segment's line is out of reach). Parallel
    # to rounding: m u x u' is not exactly zero when m != 1. The crosses with column 0 alone,
    # against a bound of the norms, first keep the full test off the hot path.
    if absa:
        first = [(0, i) for i in range(1, n)]
        bound = float(np.max(norms[0])) * sum(float(np.max(norms[i])) for _, i in first)
        maybe = (sum(absa[key] for key in first) <= PARALLEL_RTOL * bound) | ~nonzero[0]
        if np.any(maybe):
            crosses = sum(absa.values())
            flat = maybe & (crosses <= PARALLEL_RTOL * sum(norms[j] * norms[i] for j, i in absa))
            ends = _segment_ends(jx, jy, norms, nonzero, tmin, tmax, cx, cy)
            margin = np.where(flat, np.fmin(margin, ends), margin)
    return margin - radius


def _segment_ends(jx, jy, norms, nonzero, tmin, tmax, cx, cy) -> np.ndarray:
    """h(+/-d) -/+ d.c0 along the direction d of the longest column, the smaller of the two:
    the margin of the two ends of Z where Z is a segment along d (before subtracting r)."""
    best = np.zeros(np.shape(norms[0]))
    dx = np.zeros_like(best)
    dy = np.zeros_like(best)
    for ax, ay, nj, nz in zip(jx, jy, norms, nonzero, strict=True):
        take = nz & (nj > best)
        dx = np.where(take, -ax / np.where(take, nj, 1.0), dx)  # w_j = -J_j
        dy = np.where(take, -ay / np.where(take, nj, 1.0), dy)
        best = np.where(take, nj, best)
    hp = hm = 0.0
    for ax, ay, lo, hi in zip(jx, jy, tmin, tmax, strict=True):
        s = -(ax * dx + ay * dy)  # d.w_i
        hp = hp + np.maximum(s * lo, s * hi)
        hm = hm + np.maximum(-s * lo, -s * hi)
    along = dx * cx + dy * cy
    return np.where(best > 0, np.minimum(hp - along, hm + along), np.nan)


def evaluate(
    geom: Geometry, px: np.ndarray, py: np.ndarray, out: dict[str, np.ndarray] | None = None
) -> dict[str, np.ndarray]:
    """Stiffness eigenvalues, WCW and WFW membership and capacity margin at points.

    Parameters
    ----------
    geom : Geometry
    px, py : ndarray, broadcastable to shape S [m]
    out : dict of arrays of shape S, optional
        Where to write the results (as made by ``empty_fields``).

    Returns
    -------
    dict of arrays of shape S, keys FIELDS: ``lambda_min``, ``lambda_max`` [N/m] and
    ``ratio`` of K = J^T D J with D = diag(E_i A_i / total length_i) (paper, Eq. 12 without
    the tension term); ``wcw``, ``wfw`` (uint8 0/1); ``wfw_margin`` [N]. Singular points
    (P on the ground point of an active segment) are outside both workspaces with nan
    stiffness and margin.
    """
    px = np.asarray(px, dtype=float)
    py = np.asarray(py, dtype=float)
    shape = np.broadcast_shapes(px.shape, py.shape)
    if out is None:
        out = empty_fields(shape)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        jx, jy, active = jacobian_rows(geom, px, py)
        k = [ea / (la + lp) if lp else ea / la for ea, la, lp in zip(geom.ea, active, geom.passive, strict=True)]
        lmin, lmax = eigenvalues_sym2(*elastic_stiffness(jx, jy, k))
        np.copyto(out["lambda_min"], lmin)
        np.copyto(out["lambda_max"], lmax)
        np.divide(lmin, lmax, out=out["ratio"])
        a = column_crosses(jx, jy)
        norms, nonzero = column_norms(jx, jy)
        np.copyto(out["wcw"], wrench_closure(a, nonzero))
        margin = capacity_margin(jx, jy, a, norms, nonzero, geom.tmin, geom.tmax, geom.center, geom.radius)
        if np.isnan(margin).any():
            # every column zero: the available forces are the origin alone
            margin = np.where(np.isnan(margin), -(geom.radius + np.hypot(*geom.center)), margin)
        np.copyto(out["wfw_margin"], margin)
        np.greater_equal(margin, 0.0, out=out["wfw"], casting="unsafe")
    sing = singular(geom, px, py)
    if sing is not None:
        sing = np.broadcast_to(sing, shape)
        for name in ("lambda_min", "lambda_max", "ratio", "wfw_margin"):
            out[name][sing] = np.nan
        out["wcw"][sing] = 0
        out["wfw"][sing] = 0
    return out
