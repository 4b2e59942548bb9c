"""Compiled helpers shared by the spatial point, planar rigid and spatial rigid kernels.

Tiles (see ``_common``): J is held as rows ``bj[i * d + c]`` (cable i, pose coordinate c) of
length T, every loop over the T points of a tile simple enough for LLVM to vectorise (few
arrays written, branches as selects). The workspace part works in d = 3 (facets: pairs of
columns, normals their cross products) or d = 6 (facets: 5-subsets, normals the cofactor
vectors of their 6 x 5 matrices, built as incremental wedge products over the subsets'
common prefixes).

Facet normals are computed from the columns of J (J_i = -w_i): with n a facet normal and
s_i = n.J_i = -(n.w_i), the margin of the facet, both signs together, is

    X / |n|,  X = sum_i half_i |s_i| - |sum_i tmid_i s_i + n.c| - r_f |n_f| - r_m |n_m|

over the columns i not in the facet's subset, with tmid, half the middle and half-range of
the tension interval and c the required wrench's centre (force, moment). For point masses
|n_f| = |n| and r_f is subtracted once at the end. s_i is a d x d determinant of d columns
(the facet's and i), the same number for each of the d facets inside those d columns up to
its sign: it is computed once per d-subset (``dd``) and shared, a third (3-D) or a sixth
(6-D) of the products of a facet-by-facet evaluation. The smallest X / |n| is found without
a square root or a division per facet: X / |n| < X' / |n'| iff X |X| |n'|^2 < X' |X'| |n|^2.

Zero columns (|J_i|^2 <= ZERO_COLUMN^2) are set to exactly zero before the facets: they
span no facet (their facets' normals are zero) and lie on no side of any. W has lost rank
("flat") where no facet has a non-zero normal or where the sum over d-subsets of |det| is
at most PARALLEL_RTOL times the sum of the products of their column lengths (Hadamard's
bound; the planar point mass's rule, in d dimensions).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numba import njit

from ._common import (
    PARALLEL_RTOL,
    SINGULAR_K_RTOL,
    ZERO_COLUMN2,
    eig_sym3,
    fmin,
    pmax,
    pmin,
    unpack3,
    vmax,
    vmin,
    weight_rows,
)
from .closure import DECISION_RTOL, SAME_DIRECTION, ZERO_RTOL, wfw_tolerance

jit = njit(cache=True, error_model="numpy")
jit_inline = njit(cache=True, error_model="numpy", inline="always")

# Rows of prm, the float parameters of every general kernel.
P_RF, P_RM, P_ZERO_MARGIN, P_TOL, P_POINT, P_WFW_TOL = 0, 1, 2, 3, 4, 5
N_PRM = 6

# Members of ws, the workspace accumulators of a tile (a tuple of separate (T,) arrays: LLVM
# vectorises a loop that writes several of them only when they are distinct allocations,
# not rows of one 2-D array): the best facet so far (X, |n|^2), the running WCW margin (the
# least facet value so far, ``_close_wcw``), the sum of |det| over the d-subsets, the
# elementary symmetric sums e_1 .. e_d of the column lengths (e_d: the sum of the d-subsets'
# Hadamard bounds) and a scratch row.
W_XB, W_NB, W_WM, W_SDET, W_E = 0, 1, 2, 3, 4
W_SC = W_E + 6  # scratch: a facet's product of rinv (6-D)
N_WS = W_SC + 1
CHUNK = 3  # columns folded into a facet's accumulators per pass
# twins are rare: |u_a - u_b| >= sin of their angle = |J_a x J_b| / (|J_a| |J_b|), so the exact
# twin test (``drop_twins``) runs only in a tile where some pair's sine is within 2
# SAME_DIRECTION (rounding is far smaller), counted in the facets' close (``facets3``)
NEAR2 = 4.0 * SAME_DIRECTION * SAME_DIRECTION


# ---------------------------------------------------------------- index tables


def _signed_row(sign: int, i: int, n: int) -> int:
    """The row of ``weight_rows``'s table for column i with the sign of s_i: i or n + i."""
    return i if sign > 0 else n + i


def _chunked(rows: list, width: int, n: int) -> np.ndarray:
    """Rows of one facet's incidences, padded to whole chunks of CHUNK with entries that add
    nothing: determinant row 0, weight row 2 n (NaN), half range n (0), flag 0."""
    nch = max(1, -(-len(rows) // CHUNK))
    out = np.zeros((nch, CHUNK, width), dtype=np.int64)
    out[:, :, 1] = 2 * n
    out[:, :, 2] = n
    for r, row in enumerate(rows):
        out[r // CHUNK, r % CHUNK] = row
    return out


def tables3(n: int):
    """Index tables of the 3-D facets of n columns.

    pairs (npairs, 2): the facets (a < b), lexicographic; trips (ntrips, 2): per 3-subset
    a < b < c, (index of the pair (a, b), c); inc (npairs, nchunks, CHUNK, 3): per facet and
    column i not in it, (3-subset of {a, b, i}, row of ``weight_rows`` (i, or n + i where s_i
    is minus its determinant), i), padded (``_chunked``).
    """
    pairs = list(itertools.combinations(range(n), 2))
    pidx = {p: k for k, p in enumerate(pairs)}
    trips = list(itertools.combinations(range(n), 3))
    tidx = {t: k for k, t in enumerate(trips)}
    inc = []
    for a, b in pairs:
        # det(J_a, J_b, J_i) against det of the sorted triple: one transposition when a < i < b
        rows = [
            (tidx[tuple(sorted((a, b, i)))], _signed_row(-1 if a < i < b else 1, i, n), i)
            for i in range(n)
            if i not in (a, b)
        ]
        inc.append(_chunked(rows, 3, n))
    return (
        np.array(pairs, dtype=np.int64).reshape(-1, 2),
        np.array([(pidx[(a, b)], c) for a, b, c in trips], dtype=np.int64).reshape(-1, 2),
        np.array(inc, dtype=np.int64).reshape(len(pairs), -1, CHUNK, 3),
    )


def _wedge_tables(d: int = 6):
    """Extension tables of wedge products in R^d: level k -> k + 1 (k = 1 .. d - 2), each
    (n_target, k + 1, 2) int64 rows (source component, coordinate), the term p of a target
    having the sign (-1)^(p + k); and the normal's table (d, 2): (component of the
    (d-1)-wedge, sign), so that n.x = det(columns, x)."""
    tables = []
    for k in range(1, d - 1):
        src = {s: i for i, s in enumerate(itertools.combinations(range(d), k))}
        rows = []
        for target in itertools.combinations(range(d), k + 1):
            rows.append([(src[tuple(x for x in target if x != e)], e) for e in target])
        tables.append(np.array(rows, dtype=np.int64))
    last = {s: i for i, s in enumerate(itertools.combinations(range(d), d - 1))}
    normal = np.array(
        [(last[tuple(x for x in range(d) if x != m)], (-1) ** (m + 1 + d)) for m in range(d)], dtype=np.int64
    )
    return tables, normal


WEDGE6 = _wedge_tables(6)


def tables6(n: int):
    """Per 5-subset S (lexicographic), in chunks of CHUNK, per column i not in S: (6-subset
    S + i, row of ``weight_rows`` (i, or n + i where s_i is minus its determinant), i, 1 if
    i is the largest of S + i (the determinant is computed at this facet, n_S . J_i), else 0
    (at an earlier facet)), padded (``_chunked``). Shape (C(n, 5), nchunks, CHUNK, 4)."""
    subs = list(itertools.combinations(range(n), 5))
    six = {u: k for k, u in enumerate(itertools.combinations(range(n), 6))}
    inc = []
    for s in subs:
        rows = []
        for i in (i for i in range(n) if i not in s):
            # det(J_S, J_i) = (-1)^(number of members above i) det(J_(S + i), sorted)
            above = sum(1 for x in s if x > i)
            sign = -1 if above % 2 else 1
            rows.append((six[tuple(sorted((*s, i)))], _signed_row(sign, i, n), i, 1 if i > s[-1] else 0))
        inc.append(_chunked(rows, 4, n))
    return np.array(inc, dtype=np.int64).reshape(len(subs), -1, CHUNK, 4)


# ---------------------------------------------------------------- facets, both dimensions


@jit_inline
def _terms(a0, a1, a2, h0, h1, h2, q0, q1, q2, top, low):
    """One point's share of a chunk, a_i its columns' determinants, q_i their signed WCW
    weights: (sum half_i |a_i|, max(top, z_i), min(low, z_i), sum max(0, z_i),
    sum min(0, z_i)) over z_i = a_i q_i = s_i rinv_i. A left-out column or a pad has
    q = NaN: pmax/pmin with the NaN second ignore it, with no branch or select."""
    add = (h0 * abs(a0) + h1 * abs(a1)) + h2 * abs(a2)
    z0 = a0 * q0
    z1 = a1 * q1
    z2 = a2 * q2
    hi = pmax(pmax(pmax(top, z0), z1), z2)
    lo = pmin(pmin(pmin(low, z0), z1), z2)
    zp = (pmax(0.0, z0) + pmax(0.0, z1)) + pmax(0.0, z2)
    zn = (pmin(0.0, z0) + pmin(0.0, z1)) + pmin(0.0, z2)
    return add, hi, lo, zp, zn


@jit_inline
def _chunk(dd, rows, hp, qs, acc, T, first):
    """Fold CHUNK columns into a facet's accumulators (separate arrays), assigning when
    ``first``: acc[0] = sum half_i |s_i| (the WFW margin) and, over the columns the WCW
    margin keeps, of z_i = s_i rinv_i: acc[1] = max z_i (-inf if none), acc[2] = min z_i
    (inf), acc[-2] = sum max(0, z_i), acc[-1] = sum min(0, z_i). rows (CHUNK, >= 3): (dd
    row, qs row, hp index) (``_common.unpack3``)."""
    x0, x1, x2, h0, h1, h2, q0, q1, q2 = unpack3(dd, rows, hp, qs)
    uu = acc[0]
    top = acc[1]
    low = acc[2]
    zp = acc[len(acc) - 2]
    zn = acc[len(acc) - 1]
    # two copies of the loop: one with a select on ``first`` did not vectorise
    if first:
        for t in range(T):
            add, hi, lo, zpa, zna = _terms(x0[t], x1[t], x2[t], h0, h1, h2, q0[t], q1[t], q2[t], -np.inf, np.inf)
            uu[t] = add
            top[t] = hi
            low[t] = lo
            zp[t] = zpa
            zn[t] = zna
    else:
        for t in range(T):
            add, hi, lo, zpa, zna = _terms(x0[t], x1[t], x2[t], h0, h1, h2, q0[t], q1[t], q2[t], top[t], low[t])
            uu[t] += add
            top[t] = hi
            low[t] = lo
            zp[t] += zpa
            zn[t] += zna


@jit_inline
def _close_wcw(top, low, zp, zn, sc, nn, wm, t):
    """Fold the facet's WCW value into the running margin wm[t]: top, low, zp, zn its
    accumulators at t (``_chunk``), sc = the product of its members' rinv (0 if one is left
    out), nn = |n|^2 of its normal (of J's columns)."""
    g_plus = zp if top > 0.0 else top
    g_minus = -zn if low < 0.0 else -low
    value = vmin(g_plus, g_minus) * sc
    # the unit columns' normal is |n| sc: no hyperplane where it is at most PARALLEL_RTOL;
    # top is -inf where the WCW margin keeps no column outside the facet
    valid = (sc > 0.0) & (top > -np.inf) & (nn * (sc * sc) > PARALLEL_RTOL * PARALLEL_RTOL)
    old = wm[t]
    wm[t] = value if valid & (value < old) else old + 0.0  # + 0.0: see _common.vmax


@jit_inline
def centre_rows(bj, n, dof, T, tmid, c, g):
    """g = c + sum_i tmid_i J_i (dof rows): n.g is a facet's sum_i tmid_i s_i + n.c, its own
    columns adding only rounding (n.J_a = 0 for a member a)."""
    for q in range(dof):
        r = g[q]
        cq = c[q]
        for t in range(T):
            r[t] = cq
        for i in range(n):
            m = tmid[i]
            j = bj[i * dof + q]
            for t in range(T):
                r[t] += m * j[t]


@jit_inline
def _keep_best(x, nn, xb, nb, t):
    """Whether the facet (x, nn = |n|^2) beats the best so far (xb, nb): x / |n| < xb / |nb|,
    compared as x |x| nb < xb |xb| nn (no root, no division); any non-zero normal beats none."""
    return (nn > ZERO_COLUMN2) & (((x * abs(x)) * nb < (xb * abs(xb)) * nn) | (nb != nb))


@jit_inline
def _close3(dd, rows0, rows1, two, fresh, hp, qs, ra, rb, n0, n1, n2, g, rf, rm, point, acc, ws, T):
    """The facet's last CHUNK columns (rows1), and before them rows0's if ``two`` (as
    ``_chunk``, onto the accumulators of the earlier ones, or of none if ``fresh``) and, in
    the same loop, its X folded into the best facet and its WCW value into the WCW margin;
    ra, rb: rinv of the facet's two columns. Two chunks in one loop save the accumulators'
    stores and loads between them (8 cables: a facet's 6 other columns, no ``_chunk``);
    ``two``, ``fresh`` and ``point`` are constants in each inlined copy (``_fold_widths``).
    Returns the count of points where the facet's unit columns are within NEAR2 of parallel
    (their sine squared: |n|^2 ra^2 rb^2)."""
    y0, y1, y2, k0, k1, k2, r0, r1, r2 = unpack3(dd, rows0, hp, qs)
    x0, x1, x2, h0, h1, h2, q0, q1, q2 = unpack3(dd, rows1, hp, qs)
    uu = acc[0]
    top = acc[1]
    low = acc[2]
    zp = acc[6]
    zn = acc[7]
    g0 = g[0]
    g1 = g[1]
    g2 = g[2]
    xb = ws[W_XB]
    nb = ws[W_NB]
    wm = ws[W_WM]
    rf_ = 0.0 if point else rf
    rm_ = 0.0 if point else rm
    near = 0
    for t in range(T):
        # the values of none where fresh (no select remains: fresh is a constant)
        u = 0.0 if fresh else uu[t]
        tp = -np.inf if fresh else top[t]
        lw = np.inf if fresh else low[t]
        zpv = 0.0 if fresh else zp[t]
        znv = 0.0 if fresh else zn[t]
        if two:
            add, tp, lw, zpa, zna = _terms(y0[t], y1[t], y2[t], k0, k1, k2, r0[t], r1[t], r2[t], tp, lw)
            u = u + add
            zpv = zpv + zpa
            znv = znv + zna
        add, tp, lw, zpa, zna = _terms(x0[t], x1[t], x2[t], h0, h1, h2, q0[t], q1[t], q2[t], tp, lw)
        u = u + add
        zpv = zpv + zpa
        znv = znv + zna
        w0 = n0[t]
        w1 = n1[t]
        w2 = n2[t]
        nf = w0 * w0 + w1 * w1
        nn = nf + w2 * w2
        x = u - abs(w0 * g0[t] + w1 * g1[t] + w2 * g2[t])
        # rigid: the force disk (n_f = (w0, w1)) and the moment interval (n_m = w2)
        x = x if point else x - rf_ * math.sqrt(nf) - rm_ * abs(w2)
        b0 = xb[t]
        b1 = nb[t]
        take = _keep_best(x, nn, b0, b1, t)
        xb[t] = x if take else b0 + 0.0  # + 0.0: see _common.vmax
        nb[t] = nn if take else b1 + 0.0
        sc = ra[t] * rb[t]
        _close_wcw(tp, lw, zpv, znv, sc, nn, wm, t)
        near += 1 if (sc > 0.0) & (nn * (sc * sc) <= NEAR2) else 0
    return near


@jit
def facets3_point(bj, n, T, tmid, half, c, prm, ws, cr, dd, acc, pairs, trips, inc, rinv):
    """``facets3`` of a spatial point mass (|n_f| = |n|: its close has no square root)."""
    facets3(bj, n, T, tmid, half, c, prm, ws, cr, dd, acc, pairs, trips, inc, rinv, True)


@jit
def facets3_rigid(bj, n, T, tmid, half, c, prm, ws, cr, dd, acc, pairs, trips, inc, rinv):
    """``facets3`` of a planar rigid body (n = (n_f (2), n_m (1)))."""
    facets3(bj, n, T, tmid, half, c, prm, ws, cr, dd, acc, pairs, trips, inc, rinv, False)


@jit_inline
def facets3(bj, n, T, tmid, half, c, prm, ws, cr, dd, acc, pairs, trips, inc, rinv, point):
    """Every facet of a 3-D wrench space (pairs of columns, normals J_a x J_b) folded into ws.

    cr = 3 arrays (npairs, T): the normals' components; dd (ntrips, T): det(J_a, J_b, J_c)
    of each 3-subset; acc 6 arrays (T,) scratch; rinv (n, T) the WCW weights without the
    twin test (``wcw_scale``), which runs here (``NEAR2``). ``point`` (a spatial point mass,
    else a planar rigid body) a constant in each inlined copy (``facets3_point``,
    ``facets3_rigid``): numba then types and compiles only that class's folds.
    """
    g = acc[3:6]
    centre_rows(bj, n, 3, T, tmid, c, g)
    rf = prm[P_RF]
    rm = prm[P_RM]
    npairs = pairs.shape[0]
    sdet = ws[W_SDET]
    q = 0
    for p in range(npairs):
        a = pairs[p, 0]
        b = pairs[p, 1]
        ax = bj[3 * a]
        ay = bj[3 * a + 1]
        az = bj[3 * a + 2]
        bx = bj[3 * b]
        by = bj[3 * b + 1]
        bz = bj[3 * b + 2]
        n0 = cr[0][p]
        n1 = cr[1][p]
        n2 = cr[2][p]
        for t in range(T):
            n0[t] = ay[t] * bz[t] - az[t] * by[t]
            n1[t] = az[t] * bx[t] - ax[t] * bz[t]
            n2[t] = ax[t] * by[t] - ay[t] * bx[t]
        # the 3-subsets (a, b, k), k > b, next (trips is in this order): the normal still in L1
        while q < trips.shape[0] and trips[q, 0] == p:
            k = trips[q, 1]
            j0 = bj[3 * k]
            j1 = bj[3 * k + 1]
            j2 = bj[3 * k + 2]
            dq = dd[q]
            for t in range(T):
                v = n0[t] * j0[t] + n1[t] * j1[t] + n2[t] * j2[t]
                dq[t] = v
                sdet[t] += abs(v)
            q += 1
    qs = np.empty((2 * n + 1, T))
    hp = np.empty(n + 1)
    weight_rows(rinv, half, n, T, qs, hp)
    # The twin test runs only in a tile where the fold met a pair within 2 SAME_DIRECTION
    # of parallel (NEAR2; rare): then the twins are dropped and the facets folded again.
    for again in range(2):
        if again:
            drop_twins(bj, n, 3, T, rinv)
            weight_rows(rinv, half, n, T, qs, hp)
            reset_best(ws, T)
        # the point masses' close has no square root
        near = _fold_widths(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, point, acc, ws, T)
        if near == 0:
            break


@jit_inline
def _fold_widths(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, point, acc, ws, T):
    """``_fold3`` with its close's flags constant: of the last two chunks where a facet has
    more than one, starting from none where there is no chunk before it. Each is a function of
    its own, not inlined: numba's time on one function grows much faster than its size (the
    six copies inlined into one took 13 minutes to compile, against 1.5 here)."""
    nch = inc.shape[1]
    if point:
        if nch == 1:
            return _fold_p1(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, acc, ws, T)
        if nch == 2:
            return _fold_p2(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, acc, ws, T)
        return _fold_pn(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, acc, ws, T)
    if nch == 1:
        return _fold_r1(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, acc, ws, T)
    if nch == 2:
        return _fold_r2(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, acc, ws, T)
    return _fold_rn(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, acc, ws, T)


# _fold3 with constant flags (point, two, fresh): p point mass, r rigid body; 1, 2 chunks a
# facet (a fresh close), n more (the close after _chunk's). Written out; a factory of closures
# would also cache (numba keys a closure on its cell contents) but names none of them.
@jit
def _fold_p1(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, acc, ws, T):
    return _fold3(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, True, False, True, acc, ws, T)


@jit
def _fold_p2(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, acc, ws, T):
    return _fold3(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, True, True, True, acc, ws, T)


@jit
def _fold_pn(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, acc, ws, T):
    return _fold3(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, True, True, False, acc, ws, T)


@jit
def _fold_r1(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, acc, ws, T):
    return _fold3(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, False, False, True, acc, ws, T)


@jit
def _fold_r2(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, acc, ws, T):
    return _fold3(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, False, True, True, acc, ws, T)


@jit
def _fold_rn(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, acc, ws, T):
    return _fold3(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, False, True, False, acc, ws, T)


@jit_inline
def _fold3(dd, inc, hp, qs, rinv, pairs, cr, g, rf, rm, point, two, fresh, acc, ws, T):
    """Every facet's chunks and close (``_chunk``, ``_close3``, of the last two chunks if
    ``two``) in turn; returns the count of (facet, point) within NEAR2 of parallel."""
    nch = inc.shape[1]
    near = 0
    for p in range(pairs.shape[0]):
        for h in range(nch - 2 if two else 0):
            _chunk(dd, inc[p, h], hp, qs, acc, T, h == 0)
        ra = rinv[pairs[p, 0]]
        rb = rinv[pairs[p, 1]]
        r1 = inc[p, nch - 1]
        r0 = inc[p, nch - 2] if two else r1
        n0, n1, n2 = cr[0][p], cr[1][p], cr[2][p]
        near += _close3(dd, r0, r1, two, fresh, hp, qs, ra, rb, n0, n1, n2, g, rf, rm, point, acc, ws, T)
    return near


@jit_inline
def _wedge2(ja, jb, tab, dst, T):
    """dst[c] = det of rows (r0, r1) of (J_a, J_b), c over the 15 pairs of coordinates."""
    for c in range(tab.shape[0]):
        r0 = tab[c, 0, 1]
        r1 = tab[c, 1, 1]
        a0 = ja[r0]
        a1 = ja[r1]
        b0 = jb[r0]
        b1 = jb[r1]
        out = dst[c]
        for t in range(T):
            out[t] = a0[t] * b1[t] - a1[t] * b0[t]


@jit_inline
def _extend3(src, tab, x, dst, T):
    """3-wedges from 2-wedges and a column x: sum_p (-1)^(p + 2) src[R - r_p] x[r_p]."""
    for c in range(tab.shape[0]):
        s0 = src[tab[c, 0, 0]]
        s1 = src[tab[c, 1, 0]]
        s2 = src[tab[c, 2, 0]]
        x0 = x[tab[c, 0, 1]]
        x1 = x[tab[c, 1, 1]]
        x2 = x[tab[c, 2, 1]]
        out = dst[c]
        for t in range(T):
            out[t] = s0[t] * x0[t] - s1[t] * x1[t] + s2[t] * x2[t]


@jit_inline
def _extend4(src, tab, x, dst, T):
    """4-wedges: sum_p (-1)^(p + 3) src[R - r_p] x[r_p]."""
    for c in range(tab.shape[0]):
        s0 = src[tab[c, 0, 0]]
        s1 = src[tab[c, 1, 0]]
        s2 = src[tab[c, 2, 0]]
        s3 = src[tab[c, 3, 0]]
        x0 = x[tab[c, 0, 1]]
        x1 = x[tab[c, 1, 1]]
        x2 = x[tab[c, 2, 1]]
        x3 = x[tab[c, 3, 1]]
        out = dst[c]
        for t in range(T):
            out[t] = (s1[t] * x1[t] - s0[t] * x0[t]) + (s3[t] * x3[t] - s2[t] * x2[t])


@jit_inline
def _normal6(src, tab, tn, x, dst, T):
    """The facet normal n (6 rows) from 4-wedges and the fifth column x: n_m = sign_m w5[not m],
    w5[R] = sum_p (-1)^p src[R - r_p] x[r_p]."""
    for m in range(6):
        c = tn[m, 0]
        s0 = src[tab[c, 0, 0]]
        s1 = src[tab[c, 1, 0]]
        s2 = src[tab[c, 2, 0]]
        s3 = src[tab[c, 3, 0]]
        s4 = src[tab[c, 4, 0]]
        x0 = x[tab[c, 0, 1]]
        x1 = x[tab[c, 1, 1]]
        x2 = x[tab[c, 2, 1]]
        x3 = x[tab[c, 3, 1]]
        x4 = x[tab[c, 4, 1]]
        out = dst[m]
        if tn[m, 1] > 0:
            for t in range(T):
                out[t] = (s0[t] * x0[t] - s1[t] * x1[t]) + (s2[t] * x2[t] - s3[t] * x3[t]) + s4[t] * x4[t]
        else:
            for t in range(T):
                out[t] = (s1[t] * x1[t] - s0[t] * x0[t]) + (s3[t] * x3[t] - s2[t] * x2[t]) - s4[t] * x4[t]


@jit_inline
def _facet6(nrm, f, bj, T, c, prm, ws, dd, acc, inc, hp, qs, sc):
    """Fold the facet f (normal nrm (6, T)) into ws; sc (T,): the product of its members' rinv."""
    n0 = nrm[0]
    n1 = nrm[1]
    n2 = nrm[2]
    n3 = nrm[3]
    n4 = nrm[4]
    n5 = nrm[5]
    sdet = ws[W_SDET]
    for h in range(inc.shape[1]):
        for r in range(CHUNK):
            if inc[f, h, r, 3] != 0:  # det(S + i) computed here: n . J_i (a pad: 0)
                i = inc[f, h, r, 2]
                dq = dd[inc[f, h, r, 0]]
                j = bj[6 * i : 6 * i + 6]
                j0 = j[0]
                j1 = j[1]
                j2 = j[2]
                j3 = j[3]
                j4 = j[4]
                j5 = j[5]
                for t in range(T):
                    v = (n0[t] * j0[t] + n1[t] * j1[t] + n2[t] * j2[t]) + (
                        n3[t] * j3[t] + n4[t] * j4[t] + n5[t] * j5[t]
                    )
                    dq[t] = v
                    sdet[t] += abs(v)
        _chunk(dd, inc[f, h], hp, qs, acc, T, h == 0)
    rf = prm[P_RF]
    rm = prm[P_RM]
    g = acc[3:9]
    g0 = g[0]
    g1 = g[1]
    g2 = g[2]
    g3 = g[3]
    g4 = g[4]
    g5 = g[5]
    uu = acc[0]
    xb = ws[W_XB]
    nb = ws[W_NB]
    wm = ws[W_WM]
    top = acc[1]
    low = acc[2]
    zp = acc[9]
    zn = acc[10]
    for t in range(T):
        w0 = n0[t]
        w1 = n1[t]
        w2 = n2[t]
        w3 = n3[t]
        w4 = n4[t]
        w5 = n5[t]
        nf = w0 * w0 + w1 * w1 + w2 * w2
        nm = w3 * w3 + w4 * w4 + w5 * w5
        nn = nf + nm
        vt = (w0 * g0[t] + w1 * g1[t] + w2 * g2[t]) + (w3 * g3[t] + w4 * g4[t] + w5 * g5[t])
        x = uu[t] - abs(vt) - rf * math.sqrt(nf) - rm * math.sqrt(nm)
        b0 = xb[t]
        b1 = nb[t]
        take = _keep_best(x, nn, b0, b1, t)
        xb[t] = x if take else b0 + 0.0  # + 0.0: see _common.vmax
        nb[t] = nn if take else b1 + 0.0
        _close_wcw(top[t], low[t], zp[t], zn[t], sc[t], nn, wm, t)


@jit
def facets6(bj, n, T, tmid, half, c, prm, ws, dd, acc, inc, tabs, wb, rinv, sc):
    """Every facet of the 6-D wrench space (5-subsets, lexicographic; normals from the
    incremental wedges of their prefixes) folded into ws. wb = (w2 (15, T), w3 (20, T),
    w4 (15, T), nrm (6, T)); dd (C(n, 6), T) the 6 x 6 determinants; acc (9, T) scratch."""
    t12, t23, t34, t45, tn = tabs
    w2, w3, w4, nrm = wb
    centre_rows(bj, n, 6, T, tmid, c, acc[3:9])
    qs = np.empty((2 * n + 1, T))
    hp = np.empty(n + 1)
    weight_rows(rinv, half, n, T, qs, hp)
    f = 0
    for a in range(n - 4):
        ja = bj[6 * a : 6 * a + 6]
        for b in range(a + 1, n - 3):
            _wedge2(ja, bj[6 * b : 6 * b + 6], t12, w2, T)
            for cc in range(b + 1, n - 2):
                _extend3(w2, t23, bj[6 * cc : 6 * cc + 6], w3, T)
                for d in range(cc + 1, n - 1):
                    _extend4(w3, t34, bj[6 * d : 6 * d + 6], w4, T)
                    ra = rinv[a]
                    rb = rinv[b]
                    rc = rinv[cc]
                    rd = rinv[d]
                    for e in range(d + 1, n):
                        _normal6(w4, t45, tn, bj[6 * e : 6 * e + 6], nrm, T)
                        re = rinv[e]
                        for t in range(T):
                            sc[t] = ((ra[t] * rb[t]) * (rc[t] * rd[t])) * re[t]
                        _facet6(nrm, f, bj, T, c, prm, ws, dd, acc, inc, hp, qs, sc)
                        f += 1


# ---------------------------------------------------------------- rank loss: virtual columns


@jit
def _det(a, m):
    """Determinant of the leading m x m block of ``a`` (a copy is eliminated; partial pivoting)."""
    b = a[:m, :m].copy()
    det = 1.0
    for k in range(m):
        p = k
        for r in range(k + 1, m):
            if abs(b[r, k]) > abs(b[p, k]):
                p = r
        if b[p, k] == 0.0:
            return 0.0
        if p != k:
            for q in range(m):
                tmp = b[k, q]
                b[k, q] = b[p, q]
                b[p, q] = tmp
            det = -det
        det *= b[k, k]
        for r in range(k + 1, m):
            f = b[r, k] / b[k, k]
            for q in range(k, m):
                b[r, q] -= f * b[k, q]
    return det


@jit_inline
def _dot(a, b):
    s = 0.0
    for i in range(a.size):
        s += a[i] * b[i]
    return s


@jit
def flat_margin(jpt, nz, tmid, half, c, ndf, prm):
    """Margin over the extra facets of a rank-deficient W at one point (before subtracting r
    for point masses): virtual columns of zero tension range spanning the orthogonal
    complement of the column space make the flat zonotope's facets those of a full-rank one.

    jpt (n, d): the rows of J at the point; nz (n,) non-zero flags. Returns the smallest
    facet value over the (d-1)-subsets holding at least one virtual column (NaN if none).
    """
    n, d = jpt.shape
    rf = prm[P_RF]
    rm = prm[P_RM]
    point = prm[P_POINT] != 0.0
    # orthonormal basis of the column space (Gram-Schmidt, largest residual first)
    q = np.zeros((d, d))
    rank = 0
    res = jpt.copy()
    scale = 0.0
    for i in range(n):
        if nz[i]:
            scale = max(scale, math.sqrt(_dot(jpt[i], jpt[i])))
    while rank < d:
        best = -1
        bn = 0.0
        for i in range(n):
            if not nz[i]:
                continue
            v = math.sqrt(_dot(res[i], res[i]))
            if v > bn:
                bn = v
                best = i
        if best < 0 or bn <= 1e-6 * scale:
            break
        q[rank] = res[best] / bn
        for i in range(n):
            f = _dot(res[i], q[rank])
            for j in range(d):
                res[i, j] -= f * q[rank, j]
        rank += 1
    # complement from the coordinate axes
    nvirt = 0
    virt = np.zeros((d, d))
    for k in range(d):
        if rank + nvirt >= d:
            break
        e = np.zeros(d)
        e[k] = 1.0
        for _ in range(2):
            for r in range(rank):
                f = _dot(e, q[r])
                for j in range(d):
                    e[j] -= f * q[r, j]
            for r in range(nvirt):
                f = _dot(e, virt[r])
                for j in range(d):
                    e[j] -= f * virt[r, j]
        en = math.sqrt(_dot(e, e))
        if en > 0.5:
            virt[nvirt] = e / en
            nvirt += 1
    # the augmented columns: the non-zero real ones, then the virtual ones
    idx = np.empty(n, dtype=np.int64)
    nreal = 0
    for i in range(n):
        if nz[i]:
            idx[nreal] = i
            nreal += 1
    total = nreal + nvirt
    cols = np.zeros((total, d))
    for a in range(nreal):
        cols[a] = jpt[idx[a]]
    for a in range(nvirt):
        cols[nreal + a] = virt[a]
    k = d - 1
    best = np.nan
    if total < k:
        return best
    comb = np.arange(k)
    mat = np.empty((k, k))
    nvec = np.empty(d)
    while True:
        if comb[k - 1] >= nreal:  # holds a virtual column (the largest index is one)
            for m in range(d):
                rr = 0
                for row in range(d):
                    if row == m:
                        continue
                    for col in range(k):
                        mat[rr, col] = cols[comb[col], row]
                    rr += 1
                nvec[m] = (-1.0 if (m + d + 1) % 2 else 1.0) * _det(mat, k)
            n2 = _dot(nvec, nvec)
            if n2 > ZERO_COLUMN2:
                u = 0.0
                v = _dot(nvec, c)
                for i in range(n):
                    mine = False
                    for col in range(k):
                        if comb[col] < nreal and idx[comb[col]] == i:
                            mine = True
                    if mine:
                        continue
                    s = _dot(nvec, jpt[i])
                    u += half[i] * abs(s)
                    v += tmid[i] * s
                ln = math.sqrt(n2)
                if point:
                    val = (u - abs(v)) / ln
                else:
                    nf2 = _dot(nvec[:ndf], nvec[:ndf])
                    val = (u - abs(v) - rf * math.sqrt(nf2) - rm * math.sqrt(max(n2 - nf2, 0.0))) / ln
                best = fmin(best, val)
        # next combination
        j = k - 1
        while j >= 0 and comb[j] == total - k + j:
            j -= 1
        if j < 0:
            break
        comb[j] += 1
        for r in range(j + 1, k):
            comb[r] = comb[r - 1] + 1
    return best


# ---------------------------------------------------------------- J and K


@jit_inline
def mark_singular(ln, tol, sing, T):
    """sing = 1 where a segment's length ln is under the singular tolerance."""
    for t in range(T):
        sing[t] = sing[t] | (1 if ln[t] < tol else 0)  # no select on sing[t]: see _common.vmax


@jit_inline
def rows_of_j(bu, mult, n, dof, T, bj, bla):
    """J rows and active lengths: per cable, the sums over its active segments of their rows
    bu[q][k] (bu: dof + 1 arrays (s, T); q < dof: the segment's row of J, q = dof: its length)."""
    s = mult.shape[1]
    for i in range(n):
        first = True
        for k in range(s):
            m = mult[i, k]
            if m == 0.0:
                continue
            for q in range(dof + 1):
                src = bu[q][k]
                dst = bj[dof * i + q] if q < dof else bla[i]
                if first:
                    for t in range(T):
                        dst[t] = m * src[t]
                else:
                    for t in range(T):
                        dst[t] += m * src[t]
            first = False
        if first:  # a cable without active segments
            for q in range(dof):
                bj[dof * i + q, :T] = 0.0
            bla[i, :T] = 0.0


@jit_inline
def elastic_k(bj, bla, ea, passive, n, dof, T, bk, kj):
    """Upper triangle of K = J^T D J (row-major pairs c1 <= c2) into bk, D = EA / whole length;
    kj (dof + 1, T) scratch (k_i J_i and k_i)."""
    kin = kj[dof]
    for i in range(n):
        la = bla[i]
        e = ea[i]
        lp = passive[i]
        for t in range(T):
            kin[t] = e / (la[t] + lp)
        for c1 in range(dof):
            a = bj[i * dof + c1]
            r = kj[c1]
            for t in range(T):
                r[t] = kin[t] * a[t]
        p = 0
        for c1 in range(dof):
            a = kj[c1]
            for c2 in range(c1, dof):
                b = bj[i * dof + c2]
                r = bk[p]
                if i == 0:
                    for t in range(T):
                        r[t] = a[t] * b[t]
                else:
                    for t in range(T):
                        r[t] += a[t] * b[t]
                p += 1


@jit_inline
def sym_index(c1, c2, dof):
    """Position of (c1, c2) in the upper-triangle order of ``elastic_k``."""
    if c1 > c2:
        c1, c2 = c2, c1
    return c1 * dof - (c1 * (c1 - 1)) // 2 + (c2 - c1)


@jit_inline
def _eliminate(a, k, rest, nrest, dof, T, inv):
    """One step of symmetric Gaussian elimination on the packed rows a: pivot k, updating
    a[i, j] -= a[i, k] a[k, j] / a[k, k] for i <= j in ``rest[:nrest]``."""
    pk = a[sym_index(k, k, dof)]
    for t in range(T):
        inv[t] = 1.0 / pk[t]
    for x in range(nrest):
        i = rest[x]
        aik = a[sym_index(i, k, dof)]
        for y in range(x, nrest):
            j = rest[y]
            akj = a[sym_index(k, j, dof)]
            aij = a[sym_index(i, j, dof)]
            for t in range(T):
                aij[t] -= aik[t] * inv[t] * akj[t]


@jit_inline
def _pivot_ok(a, k, bk, dof, T, bad, definite):
    """bad = 1 where the pivot a[k, k] is at most SINGULAR_K_RTOL times K's diagonal entry
    (``definite``: K must be positive definite) or, for an indefinite K (the full model of a
    rigid body), where |pivot| is at most SINGULAR_K_RTOL |K_kk|."""
    p = a[sym_index(k, k, dof)]
    d = bk[sym_index(k, k, dof)]
    if definite:
        for t in range(T):
            good = (p[t] > SINGULAR_K_RTOL * d[t]) & (d[t] > 0.0)
            bad[t] = bad[t] + 0.0 if good else 1.0  # + 0.0: see _common.vmax
    else:
        for t in range(T):
            good = (abs(p[t]) > SINGULAR_K_RTOL * abs(d[t])) & (d[t] != 0.0)
            bad[t] = bad[t] + 0.0 if good else 1.0


@jit
def schur_soa(bk, dof, ndf, T, work, inv, bad, definite):
    """Translational and rotational Schur complements of K (packed rows bk (npack, T)).

    work (2 npack, T): the first npack rows end with S_t = K_tt - K_tr K_rr^-1 K_rt in their
    translational entries (rotations eliminated in order, then S_t's own pivots checked on
    a copy in the second half, which then holds S_r = K_rr - K_rt K_tt^-1 K_tr in its
    rotational entries, translations eliminated in order). bad (T,) = 1 where any pivot of
    either elimination (or of S_t) is at most SINGULAR_K_RTOL times its diagonal entry of K
    (``_pivot_ok``).
    """
    npack = bk.shape[0]
    nr = dof - ndf
    rest = np.empty(dof, dtype=np.int64)
    for t in range(T):
        bad[t] = 0.0
    for h in range(2):
        for p in range(npack):
            src = bk[p]
            dst = work[h * npack + p]
            for t in range(T):
                dst[t] = src[t]
    st = work[:npack]
    sr = work[npack:]
    # S_t: eliminate the rotations ndf .. dof - 1
    for k in range(ndf, dof):
        _pivot_ok(st, k, bk, dof, T, bad, definite)
        nrest = 0
        for i in range(dof):
            if i > k or i < ndf:
                rest[nrest] = i
                nrest += 1
        _eliminate(st, k, rest, nrest, dof, T, inv)
    # S_t's own pivots, on the copy (which becomes S_r below)
    for p in range(npack):
        src = st[p]
        dst = sr[p]
        for t in range(T):
            dst[t] = src[t]
    for k in range(ndf):
        _pivot_ok(sr, k, bk, dof, T, bad, definite)
        nrest = 0
        for i in range(k + 1, ndf):
            rest[nrest] = i
            nrest += 1
        _eliminate(sr, k, rest, nrest, dof, T, inv)
    # S_r: eliminate the translations 0 .. ndf - 1 of K
    for p in range(npack):
        src = bk[p]
        dst = sr[p]
        for t in range(T):
            dst[t] = src[t]
    for k in range(ndf):
        _pivot_ok(sr, k, bk, dof, T, bad, definite)
        nrest = 0
        for i in range(k + 1, dof):
            rest[nrest] = i
            nrest += 1
        _eliminate(sr, k, rest, nrest, dof, T, inv)
    return nr


@jit
def eig3_rows(a00, a01, a02, a11, a12, a22, lo, mid, hi, T):
    """Ascending eigenvalues of symmetric 3 x 3 matrices given as rows (T,): ``eig_sym3``."""
    for t in range(T):
        e0, e1, e2 = eig_sym3(a00[t], a01[t], a02[t], a11[t], a12[t], a22[t])
        lo[t] = e0
        mid[t] = e1
        hi[t] = e2


# ---------------------------------------------------------------- buffers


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


def n_facets(n: int, dof: int) -> int:
    return math.comb(n, dof - 1)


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
