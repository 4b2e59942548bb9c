"""The workspace part of the general kernels' tile, around the facets: the parameters (``params``),
the accumulators (``ws_buffers``, ``acc6``, ``acc9``), the columns' norms and the WCW margin's
weights (``column_norms``, ``wcw_weights``: ``wcw_scale`` then ``drop_twins``), and the close
(``finish``: margins, WCW and WFW, with the rank-loss fallback).

Zero columns (|J_i|^2 <= ZERO_COLUMN^2) are set to exactly zero before the facets: they
span no facet (their facets' normals are zero) and lie on no side of any. W has lost rank
("flat") where no facet has a non-zero normal or where the sum over d-subsets of |det| is
at most PARALLEL_RTOL times the sum of the products of their column lengths (Hadamard's
bound; the planar point mass's rule, in d dimensions)."""

from __future__ import annotations

import math

import numpy as np

from ._common import (
    N_PRM,
    P_POINT,
    P_RF,
    P_RM,
    P_TOL,
    P_WFW_TOL,
    P_ZERO_MARGIN,
    PARALLEL_RTOL,
    W_E,
    W_NB,
    W_SDET,
    W_WM,
    W_XB,
    ZERO_COLUMN2,
    fmin,
    jit,
    jit_inline,
    vmax,
)
from ._rankloss import flat_margin
from .closure import DECISION_RTOL, SAME_DIRECTION, ZERO_RTOL, wfw_tolerance


def zero_margin(geom) -> float:
    """The margin where every column of W is zero (Z = {0}): -(r_f + |c_f|) - (r_m + |c_m|)."""
    fc = np.asarray(geom.force_center, float)
    mc = np.asarray(geom.moment_center, float)
    value = -(float(geom.force_radius) + float(np.sqrt(np.sum(fc * fc))))
    if geom.dof > geom.dim:
        value -= float(geom.moment_radius) + float(np.sqrt(np.sum(mc * mc)))
    return value


def params(geom) -> np.ndarray:
    prm = np.zeros(N_PRM)
    prm[P_RF] = geom.force_radius
    prm[P_RM] = geom.moment_radius
    prm[P_ZERO_MARGIN] = zero_margin(geom)
    prm[P_TOL] = float(geom.singular_tol)  # singular: a segment shorter than this
    prm[P_POINT] = 0.0 if geom.rigid else 1.0
    prm[P_WFW_TOL] = wfw_tolerance(geom)
    return prm


@jit
def ws_buffers(T):
    """ws: N_WS separate (T,) arrays."""
    return (
        np.empty(T),
        np.empty(T),
        np.empty(T),
        np.empty(T),
        np.empty(T),
        np.empty(T),
        np.empty(T),
        np.empty(T),
        np.empty(T),
        np.empty(T),
        np.empty(T),
    )


@jit
def acc6(T):
    """acc of the 3-D facets: 8 separate (T,) arrays."""
    e = np.empty
    return (e(T), e(T), e(T), e(T), e(T), e(T), e(T), e(T))


@jit
def acc9(T):
    """acc of the 6-D facets: 11 separate (T,) arrays."""
    e = np.empty
    return (e(T), e(T), e(T), e(T), e(T), e(T), e(T), e(T), e(T), e(T), e(T))


@jit
def finish(bj, bnz, sing, n, dof, ndf, T, ws, tmid, half, c, prm, o_margin, o_wcm, o_wcw, o_wfw, o0):
    """Margins, WCW and WFW from the accumulated facets (ws), with the rank-loss fallback;
    the decisions are margin > tolerance (DECISION_RTOL for the WCW margin, prm[P_WFW_TOL]).

    margin = X / |n| of the best facet; a point whose best facet is still none (every
    facet's normal zero) is flat, as is one whose sum of |det| over the d-subsets is at most
    PARALLEL_RTOL times the sum of their Hadamard bounds (e_d of the column lengths).
    """
    xb = ws[W_XB]
    nb = ws[W_NB]
    wm = ws[W_WM]
    wfw_tol = prm[P_WFW_TOL]
    sdet = ws[W_SDET]
    bound = ws[W_E + dof - 1]
    e1 = ws[W_E]  # the sum of the non-zero columns' lengths: 0 where every column is zero
    rf = prm[P_RF] if prm[P_POINT] != 0.0 else 0.0  # point masses: r_f subtracted here
    zero_margin = prm[P_ZERO_MARGIN]
    o_margin, o_wcm, o_wcw, o_wfw = o_margin[o0:], o_wcm[o0:], o_wcw[o0:], o_wfw[o0:]
    # every point, vectorised; then the flat ones (rare) again with the rank-loss fallback
    nflat = 0
    for t in range(T):
        mg = xb[t] / math.sqrt(nb[t])
        anynz = e1[t] > 0.0
        ok = sing[t] == 0
        flat = (nb[t] != nb[t]) | (sdet[t] <= PARALLEL_RTOL * bound[t])
        nflat += 1 if flat & anynz & ok else 0
        mg = mg - rf if anynz else zero_margin
        w = wm[t]
        wcm = 0.0 if w == np.inf else w  # no facet: rank loss, a boundary point
        o_margin[t] = mg if ok else np.nan
        o_wcm[t] = wcm if ok else np.nan
        o_wcw[t] = (1 if wcm > DECISION_RTOL else 0) if ok else 0
        o_wfw[t] = (1 if mg > wfw_tol else 0) if ok else 0
    if nflat == 0:
        return
    jpt = np.empty((n, dof))
    nzp = np.empty(n, dtype=np.bool_)
    for t in range(T):
        flat = (nb[t] != nb[t]) | (sdet[t] <= PARALLEL_RTOL * bound[t])
        if flat and e1[t] > 0.0 and sing[t] == 0:
            for i in range(n):
                nzp[i] = bnz[i, t] != 0.0
                for q in range(dof):
                    jpt[i, q] = bj[i * dof + q, t]
            mg = fmin(xb[t] / math.sqrt(nb[t]), flat_margin(jpt, nzp, tmid, half, c, ndf, prm)) - rf
            o_margin[t] = mg
            o_wfw[t] = 1 if mg > wfw_tol else 0


@jit_inline
def reset_best(ws, T):
    """No facet yet at the tile's points: the best facet's X and |n|^2 NaN, the WCW margin inf."""
    for t in range(T):
        ws[W_XB][t] = np.nan
        ws[W_NB][t] = np.nan
        ws[W_WM][t] = np.inf


@jit_inline
def column_norms(bj, n, dof, T, bnorm, bnz, ws):
    """|J_i| and the non-zero flags, zero columns set to exactly 0; ws (a tuple of N_WS
    (T,) arrays) initialised, with e_1 .. e_dof the elementary symmetric sums of the column
    lengths."""
    reset_best(ws, T)
    for t in range(T):
        ws[W_SDET][t] = 0.0
    for k in range(dof):
        e = ws[W_E + k]
        for t in range(T):
            e[t] = 0.0
    for i in range(n):
        nr = bnorm[i]
        nz = bnz[i]
        nzero = 0
        for t in range(T):
            s = 0.0
            for q in range(dof):  # inlined: dof a constant, this loop unrolled
                x = bj[i * dof + q, t]
                s += x * x
            keep = s > ZERO_COLUMN2
            nz[t] = 1.0 if keep else 0.0
            nr[t] = math.sqrt(s) if keep else 0.0
            nzero += 0 if keep else 1
        if nzero > 0:  # rare: the select below is a masked load
            for q in range(dof):
                r = bj[i * dof + q]
                for t in range(T):
                    r[t] = r[t] + 0.0 if nz[t] != 0.0 else 0.0  # + 0.0: see _common.vmax
        for k in range(dof - 1, 0, -1):  # e_k += e_(k-1) x, highest first
            e = ws[W_E + k]
            lo = ws[W_E + k - 1]
            for t in range(T):
                e[t] += lo[t] * nr[t]
        e = ws[W_E]
        for t in range(T):
            e[t] += nr[t]


@jit_inline
def wcw_weights(bj, n, dof, T, bnorm, work):
    """Turn the column lengths bnorm (n, T) into the WCW margin's weights, in place: 1 / |J_i|
    for the columns it keeps, 0 for one shorter than ZERO_RTOL x the longest or the same
    direction as an earlier kept one (within SAME_DIRECTION; see ``closure``): ``wcw_scale``
    then ``drop_twins``. work: (T,) scratch."""
    wcw_scale(n, T, bnorm, work)
    drop_twins(bj, n, dof, T, bnorm)


@jit_inline
def wcw_scale(n, T, bnorm, work):
    """bnorm (n, T) -> 1 / |J_i|, in place, 0 for a column shorter than ZERO_RTOL x the
    longest (``wcw_weights`` without its twin test). work: (T,) scratch."""
    for t in range(T):
        work[t] = 0.0
    for i in range(n):
        r = bnorm[i]
        for t in range(T):
            work[t] = vmax(work[t], r[t])
    for i in range(n):
        r = bnorm[i]
        for t in range(T):
            x = r[t]
            r[t] = 1.0 / x if x > ZERO_RTOL * work[t] else 0.0


@jit_inline
def drop_twins(bj, n, dof, T, rinv):
    """rinv_i = 0 for a column in the same direction as an earlier kept one (its unit
    vector within SAME_DIRECTION). Inlined: dof is then a constant, so that the loops over
    the points vectorise around the loops over it."""
    tol2 = SAME_DIRECTION * SAME_DIRECTION
    for i in range(1, n):
        ri = rinv[i]
        for j in range(i):
            rj = rinv[j]
            for t in range(T):
                w = 0.0
                for q in range(dof):
                    d = bj[i * dof + q, t] * ri[t] - bj[j * dof + q, t] * rj[t]
                    w += d * d
                # a later twin of a kept column goes (an earlier one left out already is 0 here)
                same = (ri[t] != 0.0) & (rj[t] != 0.0) & (w <= tol2)
                ri[t] = 0.0 if same else ri[t] + 0.0  # + 0.0: see _common.vmax
