"""Compiled kernel of the planar 2-DOF point mass (the paper's robots): every field at once.

The per-point arithmetic is the numpy kernel's, operation for operation (``ux = dx * (1/l)``,
the sums in the same order, the margin's same_mid / same_half forms, np.fmin's NaN rule), so
the fields are bitwise equal to it (tests/reference_numpy.py keeps it as the reference).
The one difference is deliberate: the rank-loss test of the margin (every non-zero column
parallel) is evaluated per point, where the numpy kernel pre-filtered it with bounds taken
over its whole block of points (which made a borderline point's margin depend on its block).

Rules (documented behaviour, tested in tests/test_degenerate.py):

- a column of W with |w|^2 <= ZERO_COLUMN^2 is zero: on no side of any line, no facet;
- WCW: ``wcw_margin`` (the rule of ``closure``: unit columns, each direction once, per column
  j the least of sum max(0, +-perp(u_j).u_i), or the max where none is positive) above
  DECISION_RTOL; within it a boundary point (issue 14: the fields other than the decisions
  stay bitwise the numpy kernel's; the decisions differ only at ties);
- WFW: the capacity margin above ``closure.wfw_tolerance``;
- margin: min over the non-zero columns j of (h(+/-c_j) - c_j.c0) - r with
  c_j = perp(w_j)/|w_j|; where every non-zero column is parallel (rank 1) the two ends of
  the segment zonotope along the longest column count too; where every column is zero the
  margin is -(r + |c0|);
- singular: P within singular_tol of the ground point of an active segment: NaN stiffness
  and margin, outside both workspaces.

The contract: ``registry.KernelModule``; the twin test and the WCW weights are the general
kernels' (``_shared.wcw_scale``, ``_shared.drop_twins``). Its numpy twin (LP, full model,
point report) is ``planar_point_twin``.
"""

from __future__ import annotations

import numpy as np

from . import _shared as sh
from ._common import (
    NEAR2,
    PARALLEL_RTOL,
    TILE,
    ZERO_COLUMN2,
    as_f8,
    fmin,
    jit,
    jit_inline,
    pmax,
    pmin,
    tile_for,
    unpack3,
    vmax,
    vmin,
    weight_rows,
)
from .closure import DECISION_RTOL, wfw_tolerance

STIFFNESS_SCRATCH = 0

# Rows of prm, the kernel's float parameters (``kernel_args``).
PRM_SAME_MID, PRM_SAME_HALF, PRM_CX, PRM_CY, PRM_HAS_C, PRM_RADIUS, PRM_ZERO_MARGIN, PRM_TOL2, PRM_WFW_TOL = range(9)
N_PRM = 9

# Members of b_m, the tile's (T,) rows (separate allocations, see _shared.W_XB): K's entries
# (their rows reused by the segment ends of a flat tile), the facet pass's accumulators, the
# running margins and the rank-1 test's sums.
M_KXX, M_KXY, M_KYY = 0, 1, 2
M_ENDS, M_DX, M_DY, M_BEST, M_HM = 0, 1, 2, 7, 8  # ``_segment_ends`` (after K is done with)
M_WM, M_U, M_V, M_MARGIN, M_BIG, M_ZP, M_ZS, M_TOP, M_LOW, M_CROSSES, M_BOUND = 3, 4, 5, 6, 8, 9, 10, 11, 12, 13, 14
N_M = 15


# ---------------------------------------------------------------- the stages of a tile


@jit_inline
def _units(pxt, pyt, gx, gy, tol2, b_u, sing, T):
    """Unit vectors and lengths of the distinct segments (b_u = (ux, uy, l) (s, T)); sing = 1
    where P is within the singular tolerance of a ground point."""
    for t in range(T):
        sing[t] = 0
    for k in range(gx.size):
        ux = b_u[0][k]
        uy = b_u[1][k]
        ln = b_u[2][k]
        g0 = gx[k]
        g1 = gy[k]
        for t in range(T):
            dx = pxt[t] - g0
            dy = pyt[t] - g1
            d2 = dx * dx + dy * dy
            lng = np.sqrt(d2)
            inv = 1.0 / lng
            ux[t] = dx * inv
            uy[t] = dy * inv
            ln[t] = lng
            sing[t] = sing[t] | (1 if d2 < tol2 else 0)  # not a conditional store: see _common.vmax


@jit_inline
def _jacobian_rows(mult, n, b_u, b_j, T):
    """Rows of J and active lengths (b_j = (jx, jy, la) (n, T)), in the numpy kernel's order
    (first term, then +=)."""
    for i in range(n):
        jx = b_j[0][i]
        jy = b_j[1][i]
        la = b_j[2][i]
        first = True
        for k in range(mult.shape[1]):
            m = mult[i, k]
            if m == 0.0:
                continue
            ux = b_u[0][k]
            uy = b_u[1][k]
            ln = b_u[2][k]
            if first:
                for t in range(T):
                    jx[t] = m * ux[t]
                    jy[t] = m * uy[t]
                    la[t] = m * ln[t]
                first = False
            else:
                for t in range(T):
                    jx[t] += m * ux[t]
                    jy[t] += m * uy[t]
                    la[t] += m * ln[t]


@jit_inline
def _elastic_k(ea, passive, n, b_j, b_m, T):
    """K = J^T D J into the rows M_KXX, M_KXY, M_KYY of b_m, D = EA / whole length."""
    kxx = b_m[M_KXX]
    kxy = b_m[M_KXY]
    kyy = b_m[M_KYY]
    for t in range(T):
        kxx[t] = 0.0
        kxy[t] = 0.0
        kyy[t] = 0.0
    for i in range(n):
        jx = b_j[0][i]
        jy = b_j[1][i]
        la = b_j[2][i]
        e = ea[i]
        lp = passive[i]
        for t in range(T):
            ki = e / (la[t] + lp)
            kax = ki * jx[t]
            kxx[t] = kxx[t] + kax * jx[t]
            kxy[t] = kxy[t] + kax * jy[t]
            kyy[t] = kyy[t] + ki * jy[t] * jy[t]


@jit_inline
def stiffness_fields(bk, sing, T, scratch, o_f, o0, definite):
    """The stiffness fields from K (rows bk = (kxx, kxy, kyy), each (T,), or a (3, T) array)
    into o_f = (lambda_min, lambda_max, ratio) at o0 + t: the closed form
    m -/+ sqrt(((a - c)/2)^2 + b^2); NaN where ``sing``. ``scratch`` and ``definite``
    unused (the contract's signature: K = J^T D J is never indefinite here, the full model's
    eigenvalues are its numpy twin's)."""
    of_lmin = o_f[0][o0 : o0 + T]
    of_lmax = o_f[1][o0 : o0 + T]
    of_ratio = o_f[2][o0 : o0 + T]
    kxx = bk[0]
    kxy = bk[1]
    kyy = bk[2]
    for t in range(T):
        a = kxx[t]
        b = kxy[t]
        c = kyy[t]
        mm = 0.5 * (a + c)
        h = 0.5 * (a - c)
        d = np.sqrt(h * h + b * b)
        lmin = mm - d
        lmax = mm + d
        s = sing[t] != 0  # NaN here, not in a conditional store below
        of_lmin[t] = np.nan if s else lmin
        of_lmax[t] = np.nan if s else lmax
        of_ratio[t] = np.nan if s else lmin / lmax


@jit_inline
def _column_norms(b_j, b_s, n, T):
    """|J_j| (b_s[0]), the non-zero flags (b_s[1]) and |J_j| again into b_s[2], for the WCW
    margin's weights (``_shared.wcw_scale`` turns it into 1 / |J_j| in place)."""
    for j in range(n):
        jx = b_j[0][j]
        jy = b_j[1][j]
        nrm = b_s[0][j]
        nz = b_s[1][j]
        rj = b_s[2][j]
        for t in range(T):
            n2 = jx[t] * jx[t] + jy[t] * jy[t]
            nz[t] = 1.0 if n2 > ZERO_COLUMN2 else 0.0
            v = np.sqrt(n2)
            nrm[t] = v
            rj[t] = v


@jit_inline
def _crosses(b_j, b_s, b_a, n, crosses, bound, T):
    """The crosses a_ji = J_j x J_i (j < i, rows of b_a) and, in the same loop, the rank-1
    test's sums over the pairs: of |a_ji| and of their Hadamard bounds |J_j| |J_i|."""
    for t in range(T):
        crosses[t] = 0.0
        bound[t] = 0.0
    p = 0
    for j in range(n):
        jxj = b_j[0][j]
        jyj = b_j[1][j]
        nj = b_s[0][j]
        for i in range(j + 1, n):
            jxi = b_j[0][i]
            jyi = b_j[1][i]
            ni = b_s[0][i]
            aa = b_a[p]
            for t in range(T):
                x = jxj[t] * jyi[t] - jyj[t] * jxi[t]
                aa[t] = x
                crosses[t] = crosses[t] + abs(x)
                bound[t] = bound[t] + nj[t] * ni[t]
            p += 1


@jit_inline
def _near_pairs(b_a, rinv, n, T):
    """Points and pairs whose unit columns may be one direction: |u_i - u_j| >= sin of their
    angle = |a_ij| / (|J_i| |J_j|), so a pair is one only where that is within 2
    SAME_DIRECTION (rounding is far smaller); the exact test (``_shared.drop_twins``) runs only
    in a tile that has such a pair."""
    near = 0
    p = 0
    for j in range(n):
        rj = rinv[j]
        for i in range(j + 1, n):
            ri = rinv[i]
            aa = b_a[p]
            for t in range(T):
                sn = aa[t] * ri[t] * rj[t]
                near += 1 if (sn * sn <= NEAR2) & (ri[t] * rj[t] != 0.0) else 0
            p += 1
    return near


@jit_inline
def _wcw_weights(b_j, b_s, b_a, b_p, n, big, T):
    """The WCW margin's weights, b_s[2] in place: 1 / |J_i|, or 0 for a column shorter than
    ZERO_RTOL x the longest or the same direction as an earlier kept one (``closure``), by
    the general kernels' code (``_shared.wcw_scale``, ``_shared.drop_twins``, on J copied
    into their layout b_p (2 n, T) in the rare tile that needs the twin test)."""
    rinv = b_s[2]
    sh.wcw_scale(n, T, rinv, big)
    if _near_pairs(b_a, rinv, n, T) > 0:
        for i in range(n):
            jx = b_j[0][i]
            jy = b_j[1][i]
            px = b_p[2 * i]
            py = b_p[2 * i + 1]
            for t in range(T):
                px[t] = jx[t]
                py[t] = jy[t]
        sh.drop_twins(b_p, n, 2, T, rinv)


@jit_inline
def _fold_facet(j, b_a, b_m, b_w, same_mid, same_half, n, T):
    """Facet j (the normal perp(J_j)) over its other columns i, three a pass, in the numpy
    kernel's order: u = sum half_i |a_ji|, v = sum tmid_i a_ji (signed) and, of z_i = a_ji
    rinv_i over the columns the WCW margin keeps, their max (top), min (low) and the sums of
    max(0, z_i) (zp) and of min(0, z_i) (zs)."""
    u = b_m[M_U]
    v = b_m[M_V]
    zp = b_m[M_ZP]
    zs = b_m[M_ZS]
    top = b_m[M_TOP]
    low = b_m[M_LOW]
    tab, qs, hp, mp = b_w
    for t in range(T):
        u[t] = 0.0
        v[t] = 0.0
        zp[t] = 0.0
        zs[t] = 0.0  # here: the sum of min(0, z)
        top[t] = -np.inf
        low[t] = np.inf
    for h in range(tab.shape[1]):
        # a_ji = +-(row), the sign in the weight's row
        rows = tab[j, h]
        x0, x1, x2, h0, h1, h2, q0, q1, q2 = unpack3(b_a, rows, hp, qs)
        # multipliers, not selects in the loop (LLVM made those branches): 1 * x = x and
        # (-m) x = -(m x) exactly, so u and v get the numpy kernel's terms
        w0 = 1.0 if same_half else h0
        w1 = 1.0 if same_half else h1
        w2 = 1.0 if same_half else h2
        c0 = (1.0 if rows[0, 1] < n else -1.0) * (1.0 if same_mid else mp[rows[0, 2]])
        c1 = (1.0 if rows[1, 1] < n else -1.0) * (1.0 if same_mid else mp[rows[1, 2]])
        c2 = (1.0 if rows[2, 1] < n else -1.0) * (1.0 if same_mid else mp[rows[2, 2]])
        for t in range(T):
            a0 = x0[t]
            a1 = x1[t]
            a2 = x2[t]
            u[t] = ((u[t] + w0 * abs(a0)) + w1 * abs(a1)) + w2 * abs(a2)
            v[t] = ((v[t] + c0 * a0) + c1 * a1) + c2 * a2
            z0 = a0 * q0[t]
            z1 = a1 * q1[t]
            z2 = a2 * q2[t]
            top[t] = pmax(pmax(pmax(top[t], z0), z1), z2)
            low[t] = pmin(pmin(pmin(low[t], z0), z1), z2)
            zp[t] += (pmax(0.0, z0) + pmax(0.0, z1)) + pmax(0.0, z2)
            zs[t] += (pmin(0.0, z0) + pmin(0.0, z1)) + pmin(0.0, z2)


@jit_inline
def _close_facet(j, b_j, b_s, b_m, half, tmid, same_mid, same_half, cx, cy, T):
    """Facet j's capacity margin (uu - |vv|) / |J_j| folded into the running margin (np.fmin)
    and its WCW value min(g(+c), g(-c)) rinv_j into the running WCW margin.

    The WCW value is the planar form of ``_shared._close_wcw`` (g_plus = zp + min(top, 0), the
    same value up to the sign of a zero): kept as it is, so that a tie's zero keeps its sign."""
    margin = b_m[M_MARGIN]
    wm = b_m[M_WM]
    u = b_m[M_U]
    v = b_m[M_V]
    zp = b_m[M_ZP]
    zs = b_m[M_ZS]
    top = b_m[M_TOP]
    low = b_m[M_LOW]
    jx = b_j[0][j]
    jy = b_j[1][j]
    nrm = b_s[0][j]
    nz = b_s[1][j]
    h0 = half[0] if same_half else 1.0  # multipliers, not selects: see _fold_facet
    m0 = tmid[0] if same_mid else 1.0
    # no load under a select (LLVM sinks it there and makes it a masked load): the
    # centre term is added with c = 0 too (a zero under abs), the NaN of a zero column
    # is added, and g_plus, g_minus are sums (the same values)
    for t in range(T):
        uu = h0 * u[t]
        vv = m0 * v[t]
        vv = vv + (jx[t] * cy - jy[t] * cx)
        mj = (uu - abs(vv)) / nrm[t]
        mj = mj + (np.nan if nz[t] == 0.0 else 0.0)
        old = margin[t]
        margin[t] = mj if (mj <= old) | (old != old) else old + 0.0  # fmin; + 0.0: see vmax
    rj = b_s[2][j]
    for t in range(T):
        g_plus = zp[t] + vmin(top[t], 0.0)  # zp if top > 0 (zp = 0 where top <= 0)
        g_minus = -(zs[t] + vmax(low[t], 0.0))  # -zs if low < 0 (zs = 0 where low >= 0)
        value = vmin(g_plus, g_minus) * rj[t]
        valid = (rj[t] > 0.0) & (top[t] > -np.inf)  # -inf: no column kept
        wm[t] = value if valid & (value < wm[t]) else wm[t] + 0.0  # + 0.0: see vmax


@jit_inline
def _facets(b_j, b_s, b_a, b_m, b_w, half, tmid, same_mid, same_half, cx, cy, n, T):
    """The capacity margin (hyperplane shifting over the columns' normals) and the WCW margin
    (the same facets, unit columns) in one pass over the pairs of columns."""
    margin = b_m[M_MARGIN]
    wm = b_m[M_WM]
    _tab, qs, hp, _mp = b_w
    weight_rows(b_s[2], half, n, T, qs, hp)  # NaN for a column left out: pmax ignores it
    for t in range(T):
        wm[t] = np.inf
        margin[t] = np.nan  # fmin(NaN, m) = m: no select on j == 0 (a masked load)
    for j in range(n):
        _fold_facet(j, b_a, b_m, b_w, same_mid, same_half, n, T)
        _close_facet(j, b_j, b_s, b_m, half, tmid, same_mid, same_half, cx, cy, T)


@jit_inline
def _rank_loss(b_j, b_s, b_m, n, tmin, tmax, cx, cy, T):
    """Rank 1 (every non-zero column parallel) or 0: the segment's ends bound Z too, taken
    into the margin where the point is flat."""
    crosses = b_m[M_CROSSES]
    bound = b_m[M_BOUND]
    margin = b_m[M_MARGIN]
    nflat = 0
    for t in range(T):
        nflat += 1 if crosses[t] <= PARALLEL_RTOL * bound[t] else 0
    if nflat > 0:
        # vectorised over the tile (a degenerate design is flat at every point), taken
        # only where the point is flat
        _segment_ends_tile(b_j, b_s, n, T, tmin, tmax, cx, cy, b_m)
        ends = b_m[M_ENDS]
        for t in range(T):
            flat = crosses[t] <= PARALLEL_RTOL * bound[t]
            margin[t] = fmin(margin[t], ends[t]) if flat else margin[t] + 0.0  # + 0.0: see vmax


@jit_inline
def _finish(b_m, sing, radius, zero_margin, wfw_tol, of_margin, of_wcm, ob_wcw, ob_wfw, T):
    """The margins and both workspaces: margin - r (``zero_margin`` where every column is
    zero), the WCW margin (0 where no facet: rank loss, a boundary point); NaN and outside
    where singular (selects, not conditional stores)."""
    margin = b_m[M_MARGIN]
    wm = b_m[M_WM]
    for t in range(T):
        mg = margin[t] - radius
        mg = zero_margin if mg != mg else mg
        w = wm[t]
        wcm = 0.0 if w == np.inf else w  # no facet: rank loss, a boundary point
        ok = sing[t] == 0
        of_margin[t] = mg if ok else np.nan
        of_wcm[t] = wcm if ok else np.nan
        ob_wcw[t] = (1 if wcm > DECISION_RTOL else 0) if ok else 0
        ob_wfw[t] = (1 if mg > wfw_tol else 0) if ok else 0


@jit
def _tile(px, py, t0, t1, args, bufs, o_f, o_b, o0):
    """Fields of points t0:t1 of px, py into the 1-D outputs o_f = (lmin, lmax, ratio, margin,
    wcw margin) and o_b = (wcw, wfw) at o0 + 0 .. o0 + (t1 - t0), stage by stage. ``args``:
    ``kernel_args``; ``bufs``: ``_buffers`` (tuples of separate arrays, so that LLVM vectorises
    the loops that write several of them; see _shared.W_XB): b_u = (ux, uy, l) (s, T) unit
    vectors and lengths, b_j = (jx, jy, l) (n, T) J rows and active lengths, b_a (npairs + 1,
    T) crosses, b_s = (norm, non-zero, WCW weight) (n, T), b_m N_M (T,) rows (M_*), b_i 2
    (T,) flags, b_w the facet pass's tables (``_chunks``), b_p (2 n, T) J for the twin test."""
    gx, gy, mult, ea, passive, tmin, tmax, tmid, half, prm, _ = args
    b_u, b_j, b_a, b_s, b_m, b_i, b_w, b_p = bufs
    n = ea.size
    T = t1 - t0
    same_mid = prm[PRM_SAME_MID] != 0.0
    same_half = prm[PRM_SAME_HALF] != 0.0
    cx = prm[PRM_CX]
    cy = prm[PRM_CY]
    sing = b_i[0]
    # views from 0: an index t0 + t is not provably >= 0, and numba's wraparound on it
    # turns the loads into scalar gathers
    pxt = px[t0:t1]
    pyt = py[t0:t1]
    _units(pxt, pyt, gx, gy, prm[PRM_TOL2], b_u, sing, T)
    _jacobian_rows(mult, n, b_u, b_j, T)
    _elastic_k(ea, passive, n, b_j, b_m, T)
    stiffness_fields(b_m, sing, T, b_m, o_f, o0, True)
    _column_norms(b_j, b_s, n, T)
    _crosses(b_j, b_s, b_a, n, b_m[M_CROSSES], b_m[M_BOUND], T)
    _wcw_weights(b_j, b_s, b_a, b_p, n, b_m[M_BIG], T)
    _facets(b_j, b_s, b_a, b_m, b_w, half, tmid, same_mid, same_half, cx, cy, n, T)
    _rank_loss(b_j, b_s, b_m, n, tmin, tmax, cx, cy, T)
    of_margin = o_f[3][o0 : o0 + T]
    of_wcm = o_f[4][o0 : o0 + T]
    ob_wcw = o_b[0][o0 : o0 + T]
    ob_wfw = o_b[1][o0 : o0 + T]
    _finish(b_m, sing, prm[PRM_RADIUS], prm[PRM_ZERO_MARGIN], prm[PRM_WFW_TOL], of_margin, of_wcm, ob_wcw, ob_wfw, T)


@jit_inline
def _pair(j, i, n):
    """Index of the pair (j, i), j < i, in lexicographic order."""
    return j * n - (j * (j + 1)) // 2 + (i - j - 1)


@jit
def _segment_ends_tile(b_j, b_s, n, T, tmin, tmax, cx, cy, b_m):
    """Every point of the tile, into b_m[M_ENDS]: h(+/-d) -/+ d.c0 along the longest column's
    direction d, the smaller of the two (before subtracting r); NaN where every column is
    zero. b_m[M_DX, M_DY, M_BEST, M_HM]: scratch."""
    ends = b_m[M_ENDS]
    dx = b_m[M_DX]
    dy = b_m[M_DY]
    best = b_m[M_BEST]
    hm = b_m[M_HM]
    for t in range(T):
        best[t] = 0.0
        dx[t] = 0.0
        dy[t] = 0.0
    for j in range(n):
        jx = b_j[0][j]
        jy = b_j[1][j]
        nrm = b_s[0][j]
        nz = b_s[1][j]
        for t in range(T):
            nj = nrm[t]
            take = (nz[t] != 0.0) & (nj > best[t])
            dx[t] = -jx[t] / nj if take else dx[t] + 0.0  # + 0.0: see _common.vmax
            dy[t] = -jy[t] / nj if take else dy[t] + 0.0
            best[t] = nj if take else best[t] + 0.0
    for t in range(T):
        ends[t] = 0.0  # h(+d) so far
        hm[t] = 0.0
    for i in range(n):
        jx = b_j[0][i]
        jy = b_j[1][i]
        lo = tmin[i]
        hi = tmax[i]
        for t in range(T):
            sv = -(jx[t] * dx[t] + jy[t] * dy[t])
            ends[t] = ends[t] + _npmax(sv * lo, sv * hi)
            hm[t] = hm[t] + _npmax(-sv * lo, -sv * hi)
    for t in range(T):
        along = dx[t] * cx + dy[t] * cy
        ends[t] = _npmin(ends[t] - along, hm[t] + along) if best[t] > 0 else np.nan


@jit_inline
def _npmax(a, b):
    """np.maximum (NaN propagates)."""
    if a != a or b != b:
        return np.nan
    return a if a > b else b


@jit_inline
def _npmin(a, b):
    if a != a or b != b:
        return np.nan
    return a if a < b else b


# ---------------------------------------------------------------- rows, points, buffers


@jit
def _rows(xs, ys, args, outs):
    """Grid rows: y = ys[r] across xs, into the (rows, nx) outputs ``outs``
    (``RobotClass.kernel_order``)."""
    gx, _gy, _mult, ea, _passive, _tmin, _tmax, tmid, half, _prm, T = args
    lmin, lmax, ratio, margin, wcm, wcw, wfw = outs
    nx = xs.size
    bufs = _buffers(gx.size, ea.size, T, half, tmid)
    py = np.empty(nx)
    for r in range(ys.size):
        py[:] = ys[r]
        o_f = (lmin[r], lmax[r], ratio[r], margin[r], wcm[r])
        o_b = (wcw[r], wfw[r])
        for x0 in range(0, nx, T):
            x1 = min(x0 + T, nx)
            _tile(xs, py, x0, x1, args, bufs, o_f, o_b, x0)


@jit
def _points(px, py, args, outs):
    """Arbitrary points px, py (N,) into the (N,) outputs ``outs``."""
    gx, _gy, _mult, ea, _passive, _tmin, _tmax, tmid, half, _prm, T = args
    lmin, lmax, ratio, margin, wcm, wcw, wfw = outs
    N = px.size
    bufs = _buffers(gx.size, ea.size, T, half, tmid)
    o_f = (lmin, lmax, ratio, margin, wcm)
    o_b = (wcw, wfw)
    for x0 in range(0, N, T):
        x1 = min(x0 + T, N)
        _tile(px, py, x0, x1, args, bufs, o_f, o_b, x0)


@jit
def _buffers(s, n, T, half, tmid):
    npairs = n * (n - 1) // 2
    e = np.empty
    b_a = e((npairs + 1, T))
    b_a[npairs] = 0.0  # the pads' row (``_chunks``)
    return (
        (e((s, T)), e((s, T)), e((s, T))),
        (e((n, T)), e((n, T)), e((n, T))),
        b_a,
        (e((n, T)), e((n, T)), e((n, T))),
        (e(T), e(T), e(T), e(T), e(T), e(T), e(T), e(T), e(T), e(T), e(T), e(T), e(T), e(T), e(T)),
        (e(T, dtype=np.uint8), e(T, dtype=np.uint8)),
        _chunks(n, T, half, tmid),
        e((2 * n, T)),
    )


@jit
def _chunks(n, T, half, tmid):
    """The facet pass's tables: tab (n, nch, 3, 3) per facet j, its columns i != j in order
    (the numpy kernel's order of the sums), in chunks of 3: (row of b_a holding a_ji up to
    sign, row of qs: i where a_ji is that row, n + i where it is minus it, column i), padded
    with (the zero row npairs, the NaN row 2 n, n); qs (2 n + 1, T), hp (n + 1,) the signed
    WCW weights and the half ranges (``_common.weight_rows``, per tile); mp (n + 1,) the
    middles, 0 for the pads."""
    npairs = n * (n - 1) // 2
    nch = max(1, (n - 1 + 2) // 3)
    tab = np.empty((n, nch, 3, 3), dtype=np.int64)
    for j in range(n):
        for k in range(nch * 3):
            tab[j, k // 3, k % 3, 0] = npairs
            tab[j, k // 3, k % 3, 1] = 2 * n
            tab[j, k // 3, k % 3, 2] = n
        k = 0
        for i in range(n):
            if i == j:
                continue
            tab[j, k // 3, k % 3, 0] = _pair(j, i, n) if j < i else _pair(i, j, n)
            tab[j, k // 3, k % 3, 1] = i if j < i else n + i
            tab[j, k // 3, k % 3, 2] = i
            k += 1
    qs = np.empty((2 * n + 1, T))
    hp = np.empty(n + 1)  # qs and hp: filled per tile (``_common.weight_rows``)
    mp = np.zeros(n + 1)
    mp[:n] = tmid
    return tab, qs, hp, mp


# ---------------------------------------------------------------- the contract's Python side


def kernel_args(geom) -> tuple:
    """The compiled kernel's arrays and parameters for a planar point-mass Geometry: (gx, gy,
    mult, ea, passive, tmin, tmax, tmid, half, prm (N_PRM,), T)."""
    tmin, tmax = as_f8(geom.tmin), as_f8(geom.tmax)
    tmid = 0.5 * (tmin + tmax)
    half = 0.5 * (tmax - tmin)
    cx, cy = float(geom.force_center[0]), float(geom.force_center[1])
    radius = float(geom.force_radius)
    tol = float(geom.singular_tol)
    prm = np.empty(N_PRM)
    prm[PRM_SAME_MID] = float(np.all(tmid == tmid[0]))
    prm[PRM_SAME_HALF] = float(np.all(half == half[0]))
    prm[PRM_CX] = cx
    prm[PRM_CY] = cy
    prm[PRM_HAS_C] = float(bool(cx or cy))  # unused by the kernel
    prm[PRM_RADIUS] = radius
    prm[PRM_ZERO_MARGIN] = -(radius + float(np.hypot(cx, cy)))
    prm[PRM_TOL2] = tol * tol
    prm[PRM_WFW_TOL] = wfw_tolerance(geom)
    ground = as_f8(geom.ground)
    n = geom.n_cables
    T = tile_for(n, n * (n - 1) // 2, cap=8 * TILE)  # measured: Case 1 about 15 % faster than at 2 TILE
    return (
        as_f8(ground[:, 0]),
        as_f8(ground[:, 1]),
        as_f8(geom.mult),
        as_f8(geom.ea),
        as_f8(geom.passive),
        tmin,
        tmax,
        tmid,
        half,
        prm,
        T,
    )


def row_inputs(geom, xs, coords: dict) -> tuple:
    """Grid rows: y = coords["y"] (rows,) [m] across xs (nx,) [m]."""
    return as_f8(xs), as_f8(coords["y"]).reshape(-1)


def point_inputs(geom, poses: dict) -> tuple:
    """Arbitrary points: poses["x"], poses["y"] (N,) [m]."""
    return as_f8(poses["x"]).reshape(-1), as_f8(poses["y"]).reshape(-1)
