"""Signed, continuous workspace margins of a wrench matrix in any dimension, and tie-robust decisions.

The readable reference (numpy, vectorised over points) that compiled kernels are checked
against. Batch convention: a wrench matrix comes as ``W`` of shape ``(..., d, n)`` (the
columns w_i are the wrenches of unit tension in each cable; d = 2 planar point mass, 3
spatial point mass or planar rigid body, 6 spatial rigid body); margins come back with the
leading shape ``(...)``.

Facets. Both margins are minima over the same candidate facet normals: for every (d-1)-subset
S of the columns, the normal c_S of the hyperplane they span (d = 2: perp(w_j) = (w_jy, -w_jx);
d = 3: the cross product; in general the vector of signed (d-1) x (d-1) minors, the cofactors),
with both signs. A subset whose columns are (nearly) dependent has no hyperplane: its normal
counts as zero and the facet is skipped (|c_S| <= PARALLEL_RTOL x prod |w_s|). A column
shorter than ZERO_RTOL x max_j |w_j| is zero: it spans nothing and lies on no side (e.g. a
[B, P, E] cable with P on the segment BE, whose unit vectors cancel to rounding noise).
"""

from __future__ import annotations

from collections.abc import Iterator
from itertools import combinations

import numpy as np

# the kernels' own: a column shorter than ZERO_RTOL x the longest is zero; a facet normal shorter
# than PARALLEL_RTOL x the product of its columns is zero; margins within DECISION_RTOL x the
# problem's scale are boundary points; unit columns within SAME_DIRECTION are one direction
from ..kernels.closure import DECISION_RTOL, PARALLEL_RTOL, SAME_DIRECTION, ZERO_RTOL

INSIDE, BOUNDARY, OUTSIDE = 1, 0, -1


def _columns(W: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """W as (m, d, n) with its zero columns set to exactly zero; the column norms (m, n),
    which columns are non-zero (m, n) and which points have a NaN in W (m,)."""
    W = np.asarray(W, dtype=float)
    if W.ndim < 2:
        raise ValueError(f"W must have shape (..., d, n), got {W.shape}")
    d, n = W.shape[-2:]
    W = W.reshape(-1, d, n)
    norms = np.sqrt(np.einsum("mdn,mdn->mn", W, W))
    with np.errstate(invalid="ignore"):
        nonzero = norms > ZERO_RTOL * np.max(norms, axis=1, keepdims=True)
    bad = np.isnan(W).any(axis=(1, 2))
    W = np.where(nonzero[:, None, :], W, 0.0)
    return W, np.where(nonzero, norms, 0.0), nonzero, bad


def _cofactor_normal(M: np.ndarray) -> np.ndarray:
    """Normal of the hyperplane spanned by the d-1 columns of M (m, d, d-1): component k is
    (-1)^k times the minor of M without row k (perp in 2-D, the cross product in 3-D)."""
    d = M.shape[1]
    if d == 2:
        return np.stack([M[:, 1, 0], -M[:, 0, 0]], axis=1)
    if d == 3:
        return np.cross(M[:, :, 0], M[:, :, 1])
    rows = np.arange(d)
    return np.stack([(-1) ** k * np.linalg.det(M[:, rows != k, :]) for k in range(d)], axis=1)


def facets(W: np.ndarray) -> Iterator[tuple[tuple[int, ...], np.ndarray, np.ndarray, np.ndarray]]:
    """Every candidate facet of the columns of W.

    Parameters
    ----------
    W : ndarray, shape (m, d, n), zero columns already zeroed (see ``_columns``)

    Yields
    ------
    S : tuple of d - 1 column indices
    c : ndarray, shape (m, d)
        The facet normal c_S (zero where the subset spans no hyperplane).
    cnorm : ndarray, shape (m,)
        |c_S|, 0 where the facet is skipped.
    dots : ndarray, shape (m, n)
        c_S . w_i, with 0 for the columns of S themselves (exactly 0 in exact arithmetic).
    """
    _, d, n = W.shape
    norms = np.sqrt(np.einsum("mdn,mdn->mn", W, W))
    for S in combinations(range(n), d - 1):
        idx = list(S)
        c = _cofactor_normal(W[:, :, idx])
        cnorm = np.sqrt(np.einsum("md,md->m", c, c))
        scale = np.prod(norms[:, idx], axis=1)
        with np.errstate(invalid="ignore"):
            degenerate = ~(cnorm > PARALLEL_RTOL * scale)  # nan-safe: nan columns stay nan below
        cnorm = np.where(degenerate & ~np.isnan(cnorm), 0.0, cnorm)
        dots = np.einsum("md,mdn->mn", c, W)
        dots[:, idx] = 0.0
        yield S, c, cnorm, dots


def wcw_margin(W: np.ndarray) -> np.ndarray:
    """Signed, continuous wrench-closure margin of the columns of W.

    The rule. Take the columns as unit vectors w_i (the WCW depends on their directions
    only; zero columns are left out, see below). For every facet normal c = c_S of d - 1
    of them (the cofactor vector: perp in the plane, the cross product in space; not
    normalised) and each of its two signs, over the columns i not in S::

        g(c) = sum_i max(0, c.w_i)   if max_i c.w_i > 0
             = max_i c.w_i  (<= 0)   otherwise

    and ``wcw_margin = min over facets of g(c)``. g > 0 for every facet exactly when every
    facet hyperplane has columns strictly on both sides, i.e. the columns positively span
    R^d (Gouttefarde & Gosselin 2006): the margin is > 0 exactly inside the WCW, 0 on its
    boundary and < 0 outside. In the plane |c| = 1, so g = g / |c|: the distance from the
    origin to the nearest facet of the zonotope {sum_i t_i w_i : 0 <= t_i <= 1} inside, and
    minus the sine of the smallest angle a column must turn to cross its facet line outside.
    Both branches vanish together, so the margin is continuous where the facet set is
    stable (no column passing through zero, no subset becoming dependent).

    Why unit columns and no division by |c|: on a boundary several facets vanish at once
    (in the plane the two lines of a pair of antiparallel columns; in space the three
    planes of three coplanar columns) and the min takes one of them inside and another
    outside. Their values must have equal slopes there, or the margin has a kink on the
    boundary and linear interpolation between grid points places the boundary O(h) off
    (measured: first-order convergence of the Case 1 area with W's own columns, whose
    lengths differ). With unit columns and the undivided cofactor, those facets all equal
    the same determinant. In space the price is that g of a facet whose two columns are
    nearly parallel is small: the margin dips towards 0 (never below) where two columns
    are parallel inside the WCW.

    Conventions:

    - Ties are exact zeros: a point with two antiparallel columns on a facet line and all
      others on one side (P on the segment between two anchors) has margin 0, a boundary
      point. Decide with ``classify`` and ``wcw_tolerance``, never by the sign of rounding.
    - Rank loss: where the columns span less than R^d, a facet normal orthogonal to all of
      them leaves margin 0: boundary, never inside; if no facet has a non-zero normal (e.g.
      every column zero) the margin is 0 too.
    - A direction counts once: unit columns within SAME_DIRECTION of each other (two cables
      from one anchor, or P on the line through two anchors beyond both) are one column.
      Otherwise the copy lies on its twin's facet with c.w = 0 and the max in g cannot go
      below 0: columns spanning only a quadrant would read as a boundary point. Near such
      a line (columns nearly parallel) the margin still dips towards 0 from below.
    - Zero columns (shorter than ZERO_RTOL x the longest) are left out entirely: they span
      no facet and count on no side (a cable with no direction cannot pull). Where a column
      passes through zero the margin may jump: along the segment BE of a [B, P, E] cable, or
      at an isolated point (the weighted geometric median of a cable's anchors).
    - NaN anywhere in a point's W (a singular pose, P on an anchor) gives NaN.

    Parameters
    ----------
    W : ndarray, shape (..., d, n)
        Wrench matrix; only the directions of its columns matter.

    Returns
    -------
    ndarray, shape (...)
        The margin [-]; > 0 exactly inside the WCW, in [-1, n - 1] in the plane.
    """
    W = np.asarray(W, dtype=float)
    if W.ndim < 2:
        raise ValueError(f"W must have shape (..., d, n), got {W.shape}")
    lead, (d, n) = W.shape[:-2], W.shape[-2:]
    flat = W.reshape(-1, d, n)
    out = np.empty(flat.shape[0])
    for b0 in range(0, flat.shape[0], _BLOCK):
        # structure of arrays over a block that stays in cache: Wt[a, i] is row a of column i
        Wt = np.ascontiguousarray(flat[b0 : b0 + _BLOCK].transpose(1, 2, 0))
        out[b0 : b0 + _BLOCK] = _wcw_block(Wt)
    return out.reshape(lead)


_BLOCK = 8192  # points per block of the margins


def _wcw_block(Wt: np.ndarray) -> np.ndarray:
    """``wcw_margin`` of a block, W as (d, n, m)."""
    d, n, m = Wt.shape
    bad = np.isnan(Wt).any(axis=(0, 1))
    norms = np.sqrt(np.einsum("anm,anm->nm", Wt, Wt))
    with np.errstate(invalid="ignore"):
        nonzero = norms > ZERO_RTOL * norms.max(axis=0)
    any_zero = not nonzero.all()
    # unit columns: the WCW depends on directions only, and equal lengths give the facets
    # that vanish together on the boundary equal slopes there (no kink, see the docstring)
    with np.errstate(invalid="ignore", divide="ignore"):
        Wt = np.where(nonzero[None], Wt / np.where(nonzero, norms, 1.0)[None], 0.0)
    # a direction counts once: a copy would sit on its twin's facet and hold g at 0 outside
    for i in range(1, n):
        for j in range(i):
            diff = Wt[:, i, :] - Wt[:, j, :]
            same = nonzero[i] & nonzero[j] & (np.einsum("am,am->m", diff, diff) <= SAME_DIRECTION**2)
            if same.any():
                nonzero[i] &= ~same
                Wt[:, i, :] = np.where(same[None], 0.0, Wt[:, i, :])
                any_zero = True
    norms = nonzero.astype(float)
    margin = np.full(m, np.inf)
    for S in combinations(range(n), d - 1):
        idx = list(S)
        c = _cofactor_normal(Wt[:, idx, :].transpose(2, 0, 1)).T  # (d, m)
        cnorm = np.sqrt(np.einsum("am,am->m", c, c))
        with np.errstate(invalid="ignore"):
            ok = cnorm > PARALLEL_RTOL * np.prod(norms[idx], axis=0)
        # over the non-zero columns i not in S: sum of positive parts, sum, max and min of c.w_i
        spos = np.zeros(m)
        ssum = np.zeros(m)
        top = np.full(m, -np.inf)
        low = np.full(m, np.inf)
        for i in range(n):
            if i in S:
                continue
            dot = np.einsum("am,am->m", c, Wt[:, i, :])
            spos += np.maximum(dot, 0.0)
            ssum += dot
            if any_zero:
                np.maximum(top, np.where(nonzero[i], dot, -np.inf), out=top)
                np.minimum(low, np.where(nonzero[i], dot, np.inf), out=low)
            else:
                np.maximum(top, dot, out=top)
                np.minimum(low, dot, out=low)
        g_plus = np.where(top > 0, spos, top)  # sign +c
        g_minus = np.where(low < 0, spos - ssum, -low)  # sign -c: sum max(0, -dot) = spos - ssum
        # not divided by |c|: with unit columns the facets that vanish together on the
        # boundary then share one value (in 3-D the triple product det(w_a, w_b, w_k) of the
        # three coplanar columns, which /|c| would scale differently per facet: a kink); in
        # the plane |c| = 1 anyway
        value = np.minimum(g_plus, g_minus)
        # a skipped facet: no hyperplane, or no other non-zero column to bound
        value = np.where(ok & (top > -np.inf), value, np.inf)
        np.minimum(margin, value, out=margin)
    margin[np.isinf(margin)] = 0.0  # no facet: rank loss, a boundary point
    margin[bad] = np.nan
    return margin


def wfw_margin(
    W: np.ndarray,
    tmin: np.ndarray,
    tmax: np.ndarray,
    force_center: np.ndarray,
    force_radius: float,
    moment_center: np.ndarray | None = None,
    moment_radius: float = 0.0,
) -> np.ndarray:
    """Signed capacity margin of the required wrench set in the available one, any dimension [N].

    Hyperplane shifting (Bouchard et al. 2010; Gouttefarde & Krut 2010): the available
    wrenches Z = {W t : tmin <= t <= tmax} have their facet normals among the c_S (both
    signs), with support h_Z(c) = sum_i max(tmin_i c.w_i, tmax_i c.w_i) (the columns of S
    contribute zero). The required set R is a force ball (centre f0, radius r_f) times a
    moment ball (m0, r_m), support h_R(c) = c_f.f0 + r_f |c_f| + c_m.m0 + r_m |c_m| with c
    split into its first k = len(f0) (force) and remaining (moment) components. The margin
    is min over facets of (h_Z(c) - h_R(c)) / |c|: >= 0 exactly when R lies in Z (Guay et
    al. 2014's capacity margin); for a point mass and a disk it equals the 2-D kernel's
    ``capacity_margin``.

    Conventions: zero columns and dependent subsets as in ``wcw_margin``. Where W has rank
    < d, Z is flat; a facet normal orthogonal to its span gives margin <= -(r_f + r_m), so
    such a point is never inside a ball of positive radius (the planar kernel also measures
    the ends of a segment-shaped Z, which can be more negative). With no facet at all
    (every column zero) the margin is -(|f0| + r_f + |m0| + r_m). NaN in W gives NaN.

    Parameters
    ----------
    W : ndarray, shape (..., d, n)
    tmin, tmax : array_like, shape (n,) [N]
    force_center : array_like, shape (k,) [N]; k = d for point masses
    force_radius : float [N]
    moment_center : array_like, shape (d - k,) [N m], optional
    moment_radius : float [N m]

    Returns
    -------
    ndarray, shape (...) [N]
    """
    W = np.asarray(W, dtype=float)
    lead = W.shape[:-2]
    tmin = np.asarray(tmin, dtype=float)
    tmax = np.asarray(tmax, dtype=float)
    f0 = np.atleast_1d(np.asarray(force_center, dtype=float))
    m0 = np.zeros(0) if moment_center is None else np.atleast_1d(np.asarray(moment_center, dtype=float))
    k = f0.size
    center = np.concatenate([f0, m0])
    Wm, _, nonzero, bad = _columns(W)
    m, d, _ = Wm.shape
    if center.size != d:
        raise ValueError(f"force and moment centres have {center.size} components, W has {d} rows")
    margin = np.full(m, np.inf)
    for _, c, cnorm, dots in facets(Wm):
        ok = cnorm > 0
        for sign in (1.0, -1.0):
            p = np.where(nonzero, sign * dots, 0.0)
            hz = np.maximum(p * tmin, p * tmax).sum(axis=1)
            cs = sign * c
            hr = cs @ center + force_radius * np.linalg.norm(cs[:, :k], axis=1)
            if d > k:
                hr = hr + moment_radius * np.linalg.norm(cs[:, k:], axis=1)
            with np.errstate(invalid="ignore", divide="ignore"):
                value = np.where(ok, (hz - hr) / np.where(ok, cnorm, 1.0), np.inf)
            margin = np.minimum(margin, value)
    none = -(np.linalg.norm(f0) + force_radius + np.linalg.norm(m0) + moment_radius)
    margin = np.where(np.isinf(margin), none, margin)
    margin = np.where(bad, np.nan, margin)
    return margin.reshape(lead)


def wcw_tolerance(W: np.ndarray) -> np.ndarray:
    """Decision tolerance of ``wcw_margin``: DECISION_RTOL x the margin's scale, shape (...).

    The margin is made of unit columns, so its scale is 1 (= max_i |w_i| of the unit
    columns; 0 where every column is zero): rounding in it, and in the unit vectors that
    make the columns, is a few ulps, far below 1e-12, while a point 1e-12 x (robot size)
    inside a real boundary is beyond any grid's resolution."""
    W = np.asarray(W, dtype=float)
    norms = np.sqrt(np.einsum("...dn,...dn->...n", W, W))
    with np.errstate(invalid="ignore"):
        any_column = (norms > 0).any(axis=-1)
    return np.where(any_column, DECISION_RTOL, 0.0)


def wfw_tolerance(
    W: np.ndarray,
    tmax: np.ndarray,
    force_center: np.ndarray,
    force_radius: float,
    moment_center: np.ndarray | None = None,
    moment_radius: float = 0.0,
) -> np.ndarray:
    """Decision tolerance of the WFW margin [N]: DECISION_RTOL x (sum_i tmax_i |w_i| + |f0| +
    r_f + |m0| + r_m), shape (...): the size of the terms whose differences make the margin."""
    W = np.asarray(W, dtype=float)
    cols = np.sqrt(np.einsum("...dn,...dn->...n", W, W))
    scale = (cols * np.asarray(tmax, dtype=float)).sum(axis=-1)
    scale = scale + np.linalg.norm(np.atleast_1d(force_center)) + force_radius + moment_radius
    if moment_center is not None:
        scale = scale + np.linalg.norm(np.atleast_1d(moment_center))
    return DECISION_RTOL * scale


def classify(margin: np.ndarray, tol: np.ndarray | float) -> np.ndarray:
    """Tie-robust decision: INSIDE (1) where margin > tol, BOUNDARY (0) where |margin| <= tol,
    OUTSIDE (-1) where margin < -tol or NaN (singular poses are outside, as in the sweep).

    Returns int8 array of the broadcast shape."""
    margin = np.asarray(margin, dtype=float)
    tol = np.asarray(tol, dtype=float)
    out = np.full(np.broadcast_shapes(margin.shape, tol.shape), OUTSIDE, dtype=np.int8)
    with np.errstate(invalid="ignore"):
        out[margin > tol] = INSIDE
        out[np.abs(margin) <= tol] = BOUNDARY
    return out
