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
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._common import (
    PARALLEL_RTOL,
    TILE,
    ZERO_COLUMN2,
    as_f8,
    fmin,
    pmax,
    pmin,
    tile_for,
    unpack3,
    vmax,
    vmin,
    weight_rows,
)
from .closure import DECISION_RTOL, SAME_DIRECTION, ZERO_RTOL, wfw_tolerance

FIELD_NAMES = ("lambda_min", "lambda_max", "ratio", "wcw", "wfw", "wfw_margin", "wcw_margin")


@njit(cache=True, error_model="numpy")
def _tile(
    px,
    py,
    t0,
    t1,
    gx,
    gy,
    mult,
    ea,
    passive,
    tmin,
    tmax,
    tmid,
    half,
    prm,
    b_u,
    b_j,
    b_a,
    b_s,
    b_m,
    b_i,
    b_w,
    o_f,
    o_b,
    o0,
):
    """Fields of points t0:t1 of px, py into the 1-D outputs o_f = (lmin, lmax, ratio, margin)
    and o_b = (wcw, wfw) at o0 + 0 .. o0 + (t1 - t0). prm = (same_mid, same_half, cx, cy, has_c (unused here), radius,
    zero_margin, tol2, wfw_tol). Buffers (tuples of separate arrays, so that LLVM vectorises the loops
    that write several of them; see _shared.W_XB): b_u = (ux, uy, l) (s, T) unit vectors and
    lengths, b_j = (jx, jy, l) (n, T) J rows and active lengths, b_a (npairs, T) crosses,
    b_s = (norm, non-zero) (n, T), b_m 15 (T,) rows, b_i 2 (T,) flags, b_w the facet pass's
    tables (``_chunks``)."""
    s = gx.size
    n = ea.size
    T = t1 - t0
    same_mid = prm[0] != 0.0
    same_half = prm[1] != 0.0
    cx = prm[2]
    cy = prm[3]
    radius = prm[5]
    zero_margin = prm[6]
    tol2 = prm[7]
    wfw_tol = prm[8]
    sing = b_i[0]
    for t in range(T):
        sing[t] = 0
    # views from 0: an index t0 + t is not provably >= 0, and numba's wraparound on it
    # turns the loads into scalar gathers
    pxt = px[t0:t1]
    pyt = py[t0:t1]
    of_lmin = o_f[0][o0 : o0 + T]
    of_lmax = o_f[1][o0 : o0 + T]
    of_ratio = o_f[2][o0 : o0 + T]
    of_margin = o_f[3][o0 : o0 + T]
    of_wcm = o_f[4][o0 : o0 + T]
    ob_wcw = o_b[0][o0 : o0 + T]
    ob_wfw = o_b[1][o0 : o0 + T]
    # unit vectors and lengths of the distinct segments
    for k in range(s):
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
    # rows of J and active lengths, in the numpy kernel's order (first term, then +=)
    for i in range(n):
        jx = b_j[0][i]
        jy = b_j[1][i]
        la = b_j[2][i]
        first = True
        for k in range(s):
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
    # K = J^T D J and its eigenvalues
    kxx = b_m[0]
    kxy = b_m[1]
    kyy = b_m[2]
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
    # column norms; crosses a_ji = J_j x J_i (j < i) and, in the same loop, the rank-1
    # test's sums over the pairs: of |a_ji| and of their Hadamard bounds |J_j| |J_i|
    for j in range(n):
        jx = b_j[0][j]
        jy = b_j[1][j]
        nrm = b_s[0][j]
        nz = b_s[1][j]
        for t in range(T):
            n2 = jx[t] * jx[t] + jy[t] * jy[t]
            nz[t] = 1.0 if n2 > ZERO_COLUMN2 else 0.0
            nrm[t] = np.sqrt(n2)
    crosses = b_m[13]
    bound = b_m[14]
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
    # the WCW margin's weights: 1 / |J_i|, or 0 for a column shorter than ZERO_RTOL x the
    # longest or the same direction as an earlier kept one (see ``closure``)
    rinv = b_s[2]
    big = b_m[8]
    for t in range(T):
        big[t] = 0.0
    for j in range(n):
        nrm = b_s[0][j]
        for t in range(T):
            big[t] = vmax(big[t], nrm[t])
    for j in range(n):
        nrm = b_s[0][j]
        rj = rinv[j]
        for t in range(T):
            rj[t] = 1.0 / nrm[t] if nrm[t] > ZERO_RTOL * big[t] else 0.0
    # twins are rare: |u_i - u_j| >= sin of their angle = |a_ij| / (|J_i| |J_j|), so a pair
    # is one only where that is within 2 SAME_DIRECTION (rounding is far smaller), and the
    # exact test runs only in a tile holding such a pair
    near = 0
    p = 0
    for j in range(n):
        rj = rinv[j]
        for i in range(j + 1, n):
            ri = rinv[i]
            aa = b_a[p]
            for t in range(T):
                sn = aa[t] * ri[t] * rj[t]
                near += 1 if (sn * sn <= 4.0 * SAME_DIRECTION * SAME_DIRECTION) & (ri[t] * rj[t] != 0.0) else 0
            p += 1
    for i in range(1, n if near > 0 else 0):
        jxi = b_j[0][i]
        jyi = b_j[1][i]
        ri = rinv[i]
        for j in range(i):
            jxj = b_j[0][j]
            jyj = b_j[1][j]
            rj = rinv[j]
            for t in range(T):
                dx = jxi[t] * ri[t] - jxj[t] * rj[t]
                dy = jyi[t] * ri[t] - jyj[t] * rj[t]
                same = (ri[t] != 0.0) & (rj[t] != 0.0) & (dx * dx + dy * dy <= SAME_DIRECTION * SAME_DIRECTION)
                ri[t] = 0.0 if same else ri[t] + 0.0  # + 0.0: see _common.vmax
    # the capacity margin (hyperplane shifting over the columns' normals) and the WCW
    # margin (the same facets, unit columns), in one pass over the pairs of columns
    margin = b_m[6]
    u = b_m[4]
    v = b_m[5]
    zp = b_m[9]
    zs = b_m[10]
    top = b_m[11]
    low = b_m[12]
    wm = b_m[3]
    tab, qs, hp, mp = b_w
    weight_rows(rinv, half, n, T, qs, hp)  # NaN for a column left out: pmax ignores it
    for t in range(T):
        wm[t] = np.inf
        margin[t] = np.nan  # fmin(NaN, m) = m: no select on j == 0 (a masked load)
    for j in range(n):
        for t in range(T):
            u[t] = 0.0
            v[t] = 0.0
            zp[t] = 0.0
            zs[t] = 0.0  # here: the sum of min(0, z)
            top[t] = -np.inf
            low[t] = np.inf
        for h in range(tab.shape[1]):
            # three columns i a pass, in the numpy kernel's order; a_ji = +-(row), the sign
            # in the weight's row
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
        jx = b_j[0][j]
        jy = b_j[1][j]
        nrm = b_s[0][j]
        nz = b_s[1][j]
        h0 = half[0] if same_half else 1.0  # multipliers, not selects: see the pass above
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
        rj = rinv[j]
        for t in range(T):
            g_plus = zp[t] + vmin(top[t], 0.0)  # zp if top > 0 (zp = 0 where top <= 0)
            g_minus = -(zs[t] + vmax(low[t], 0.0))  # -zs if low < 0 (zs = 0 where low >= 0)
            value = vmin(g_plus, g_minus) * rj[t]
            valid = (rj[t] > 0.0) & (top[t] > -np.inf)  # -inf: no column kept
            wm[t] = value if valid & (value < wm[t]) else wm[t] + 0.0  # + 0.0: see vmax
    # rank 1 (every non-zero column parallel) or 0: the segment's ends bound Z too
    nflat = 0
    for t in range(T):
        nflat += 1 if crosses[t] <= PARALLEL_RTOL * bound[t] else 0
    if nflat > 0:
        # vectorised over the tile (a degenerate design is flat at every point), taken
        # only where the point is flat
        _segment_ends_tile(b_j, b_s, n, T, tmin, tmax, cx, cy, b_m)
        ends = b_m[0]
        for t in range(T):
            flat = crosses[t] <= PARALLEL_RTOL * bound[t]
            margin[t] = fmin(margin[t], ends[t]) if flat else margin[t] + 0.0  # + 0.0: see vmax
    for t in range(T):
        mg = margin[t] - radius
        mg = zero_margin if mg != mg else mg
        w = wm[t]
        wcm = 0.0 if w == np.inf else w  # no facet: rank loss, a boundary point
        ok = sing[t] == 0  # singular: NaN and 0 (selects, not conditional stores)
        of_margin[t] = mg if ok else np.nan
        of_wcm[t] = wcm if ok else np.nan
        ob_wcw[t] = (1 if wcm > DECISION_RTOL else 0) if ok else 0
        ob_wfw[t] = (1 if mg > wfw_tol else 0) if ok else 0


@njit(cache=True, error_model="numpy", inline="always")
def _pair(j, i, n):
    """Index of the pair (j, i), j < i, in lexicographic order."""
    return j * n - (j * (j + 1)) // 2 + (i - j - 1)


@njit(cache=True, error_model="numpy")
def _segment_ends_tile(b_j, b_s, n, T, tmin, tmax, cx, cy, b_m):
    """Every point of the tile, into b_m[0]: h(+/-d) -/+ d.c0 along the longest column's
    direction d, the smaller of the two (before subtracting r); NaN where every column is
    zero. b_m[1, 2, 7, 8]: scratch."""
    ends = b_m[0]
    dx = b_m[1]
    dy = b_m[2]
    best = b_m[7]
    hm = b_m[8]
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


@njit(cache=True, error_model="numpy", inline="always")
def _npmax(a, b):
    """np.maximum (NaN propagates)."""
    if a != a or b != b:
        return np.nan
    return a if a > b else b


@njit(cache=True, error_model="numpy", inline="always")
def _npmin(a, b):
    if a != a or b != b:
        return np.nan
    return a if a < b else b


@njit(cache=True, error_model="numpy")
def _rows(xs, ys, gx, gy, mult, ea, passive, tmin, tmax, tmid, half, prm, T, lmin, lmax, ratio, margin, wcm, wcw, wfw):
    """Grid rows: y = ys[r] across xs, into the (rows, nx) outputs."""
    nx = xs.size
    b_u, b_j, b_a, b_s, b_m, b_i, b_w = _buffers(gx.size, ea.size, T, half, tmid)
    py = np.empty(nx)
    for r in range(ys.size):
        py[:] = ys[r]
        o_f = (lmin[r], lmax[r], ratio[r], margin[r], wcm[r])
        o_b = (wcw[r], wfw[r])
        for x0 in range(0, nx, T):
            x1 = min(x0 + T, nx)
            _tile(
                xs,
                py,
                x0,
                x1,
                gx,
                gy,
                mult,
                ea,
                passive,
                tmin,
                tmax,
                tmid,
                half,
                prm,
                b_u,
                b_j,
                b_a,
                b_s,
                b_m,
                b_i,
                b_w,
                o_f,
                o_b,
                x0,
            )


@njit(cache=True, error_model="numpy")
def _points(
    px, py, gx, gy, mult, ea, passive, tmin, tmax, tmid, half, prm, T, lmin, lmax, ratio, margin, wcm, wcw, wfw
):
    """Arbitrary points px, py (N,) into the (N,) outputs."""
    N = px.size
    b_u, b_j, b_a, b_s, b_m, b_i, b_w = _buffers(gx.size, ea.size, T, half, tmid)
    o_f = (lmin, lmax, ratio, margin, wcm)
    o_b = (wcw, wfw)
    for x0 in range(0, N, T):
        x1 = min(x0 + T, N)
        _tile(
            px,
            py,
            x0,
            x1,
            gx,
            gy,
            mult,
            ea,
            passive,
            tmin,
            tmax,
            tmid,
            half,
            prm,
            b_u,
            b_j,
            b_a,
            b_s,
            b_m,
            b_i,
            b_w,
            o_f,
            o_b,
            x0,
        )


@njit(cache=True, error_model="numpy")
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
    )


@njit(cache=True, error_model="numpy")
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


def kernel_args(geom) -> tuple:
    """The compiled kernel's arrays and parameters for a planar point-mass Geometry."""
    tmin, tmax = as_f8(geom.tmin), as_f8(geom.tmax)
    tmid = 0.5 * (tmin + tmax)
    half = 0.5 * (tmax - tmin)
    cx, cy = float(geom.force_center[0]), float(geom.force_center[1])
    radius = float(geom.force_radius)
    tol = float(geom.singular_tol)
    prm = np.array(
        [
            float(np.all(tmid == tmid[0])),
            float(np.all(half == half[0])),
            cx,
            cy,
            float(bool(cx or cy)),
            radius,
            -(radius + float(np.hypot(cx, cy))),
            tol * tol,
            wfw_tolerance(geom),
        ]
    )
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


ORDER = ("lambda_min", "lambda_max", "ratio", "wfw_margin", "wcw_margin", "wcw", "wfw")


def rows(geom, xs, coords: dict, out: dict, args: tuple | None = None) -> None:
    """Fields of grid rows: y = coords["y"] (rows,) [m] across xs (nx,) [m], written into
    ``out`` (FIELD_NAMES -> C-contiguous arrays (rows, nx), float64 / uint8 as FIELD_SPECS)."""
    args = args or kernel_args(geom)
    _rows(as_f8(xs), as_f8(coords["y"]).reshape(-1), *args, *(out[name] for name in ORDER))


def points(geom, poses: dict, out: dict, args: tuple | None = None) -> None:
    """Fields at arbitrary points: poses["x"], poses["y"] (N,) [m], into ``out`` (arrays (N,))."""
    args = args or kernel_args(geom)
    px, py = as_f8(poses["x"]).reshape(-1), as_f8(poses["y"]).reshape(-1)
    _points(px, py, *args, *(out[name] for name in ORDER))
