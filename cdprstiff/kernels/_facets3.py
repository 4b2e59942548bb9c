"""The facets of a 3-D wrench space (the spatial point mass, the planar rigid body), per tile.

Facets are pairs of columns (a, b), their normals the cross products J_a x J_b; a facet's
margin and WCW value are folded over its other columns in chunks of CHUNK (``_chunk``, then
``_close3``, which also keeps the best facet and the running WCW margin in ws). Facet normals
come from the columns of J (J_i = -w_i): with n a facet normal and s_i = n.J_i = -(n.w_i),
the margin of the facet, both signs together, is

    X / |n|,  X = sum_i half_i |s_i| - |sum_i tmid_i s_i + n.c| - r_f |n_f| - r_m |n_m|

over the columns i not in the facet's subset, with tmid, half the middle and half-range of
the tension interval and c the required wrench's centre (force, moment). For point masses
|n_f| = |n| and r_f is subtracted once at the end (``_workspace.finish``). s_i is a d x d
determinant of d columns (the facet's and i), the same number for each of the d facets
inside those d columns up to its sign: it is computed once per d-subset (``dd``) and shared.
The smallest X / |n| is found without a square root or a division per facet: X / |n| <
X' / |n'| iff X |X| |n'|^2 < X' |X'| |n|^2."""

from __future__ import annotations

import math

import numpy as np

from ._common import (
    NEAR2,
    P_RF,
    P_RM,
    PARALLEL_RTOL,
    W_NB,
    W_SDET,
    W_WM,
    W_XB,
    ZERO_COLUMN2,
    jit,
    jit_inline,
    pmax,
    pmin,
    unpack3,
    vmin,
    weight_rows,
)
from ._workspace import drop_twins, reset_best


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
