"""Compiled helpers shared by the spatial point, planar rigid and spatial rigid kernels.

Tiles (see ``_common``): J is held as rows ``bj[i * d + c]`` (cable i, pose coordinate c) of
length T. The workspace part works in d = 3 (facets: pairs of columns, normals their cross
products) or d = 6 (facets: 5-subsets, normals the cofactor vectors of their 6 x 5 matrices,
built branch-free as incremental wedge products over the subsets' common prefixes).

Facet normals are computed from the columns of J (J_i = -w_i): with n a facet normal and
s_i = n.J_i = -(n.w_i), the margin of the facet, both signs together, is

    (sum_i half_i |s_i| - |sum_i tmid_i s_i + n.c| - r_f |n_f| - r_m |n_m|) / |n|

over the columns i not in the facet's subset (their own products are rounding noise), with
tmid, half the middle and half-range of the tension interval and c the required wrench's
centre (force, moment). For point masses |n_f| = |n| and r_f is subtracted once at the end.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numba import njit

from ._common import PARALLEL_RTOL, SINGULAR_K_RTOL, ZERO_COLUMN2, eig_sym3, fmin

jit = njit(cache=True, error_model="numpy")
jit_inline = njit(cache=True, error_model="numpy", inline="always")

# Rows of prm, the float parameters of every general kernel.
P_RF, P_RM, P_ZERO_MARGIN, P_TOL2, P_POINT = 0, 1, 2, 3, 4
N_PRM = 5


# ---------------------------------------------------------------- wedge tables (6-D)


def _wedge_tables(d: int = 6):
    """Extension tables of wedge products in R^d: level k -> k + 1 (k = 1 .. d - 2), each
    (n_target, k + 1, 3) int64 rows (source component, coordinate, sign); and the
    normal's table (d, 2): (component of the (d-1)-wedge, sign)."""
    tables = []
    for k in range(1, d - 1):
        src = {s: i for i, s in enumerate(itertools.combinations(range(d), k))}
        rows = []
        for target in itertools.combinations(range(d), k + 1):
            rows.append(
                [(src[tuple(x for x in target if x != e)], e, (-1) ** (p + k + 2)) for p, e in enumerate(target)]
            )
        tables.append(np.array(rows, dtype=np.int64))
    last = {s: i for i, s in enumerate(itertools.combinations(range(d), d - 1))}
    normal = np.array(
        [(last[tuple(x for x in range(d) if x != m)], (-1) ** (m + 1 + d)) for m in range(d)], dtype=np.int64
    )
    return tables, normal


WEDGE6 = _wedge_tables(6)


@jit_inline
def _extend(src, tab, bj, col, dof, dst, T):
    """dst[c] = sum over tab[c] of sign * src[component] * J[col, coordinate] (one wedge step)."""
    for c in range(tab.shape[0]):
        out = dst[c]
        for t in range(T):
            out[t] = 0.0
        for q in range(tab.shape[1]):
            s = src[tab[c, q, 0]]
            v = bj[col * dof + tab[c, q, 1]]
            sg = float(tab[c, q, 2])
            for t in range(T):
                out[t] += sg * s[t] * v[t]


# ---------------------------------------------------------------- one facet


@jit_inline
def _facet(nrm, members, nsub, bj, bnorm, bnz, dof, ndf, n, T, tmid, half, c, prm, ws):
    """Fold the facet with normal rows nrm (dof, T) of the subset ``members[:nsub]`` into the
    workspace accumulators ws = (margin, ok, anyind, sdet, sbound, scratch...)."""
    margin = ws[0]
    ok = ws[1]
    anyind = ws[2]
    sdet = ws[3]
    sbound = ws[4]
    n2 = ws[5]
    pos = ws[6]
    neg = ws[7]
    uu = ws[8]
    vv = ws[9]
    nf2 = ws[10]
    rf = prm[P_RF]
    rm = prm[P_RM]
    point = prm[P_POINT] != 0.0
    for t in range(T):
        n2[t] = 0.0
        nf2[t] = 0.0
        pos[t] = 0.0
        neg[t] = 0.0
        uu[t] = 0.0
        vv[t] = 0.0
    for q in range(dof):
        r = nrm[q]
        cq = c[q]
        for t in range(T):
            x = r[t]
            n2[t] += x * x
            vv[t] += x * cq
        if q == ndf - 1:
            for t in range(T):
                nf2[t] = n2[t]
    for i in range(n):
        inside = False
        for q in range(nsub):
            if members[q] == i:
                inside = True
        if inside:
            continue
        hi = half[i]
        mi = tmid[i]
        nz = bnz[i]
        ni = bnorm[i]
        r0 = nrm[0]
        r1 = nrm[1]
        r2 = nrm[2]
        j0 = bj[i * dof]
        j1 = bj[i * dof + 1]
        j2 = bj[i * dof + 2]
        for t in range(T):
            if dof == 3:
                s = r0[t] * j0[t] + r1[t] * j1[t] + r2[t] * j2[t]
            else:
                s = 0.0
                for q in range(dof):
                    s += nrm[q, t] * bj[i * dof + q, t]
            a = abs(s)
            uu[t] += hi * a
            vv[t] += mi * s
            if nz[t] != 0.0 and s > 0.0:
                pos[t] = 1.0
            if nz[t] != 0.0 and s < 0.0:
                neg[t] = 1.0
            sdet[t] += a
            sbound[t] += ni[t]
    for t in range(T):
        ln = math.sqrt(n2[t])
        indep = n2[t] > ZERO_COLUMN2
        if point:
            val = (uu[t] - abs(vv[t])) / ln
        else:
            lf = math.sqrt(nf2[t])
            lm = math.sqrt(max(n2[t] - nf2[t], 0.0))
            val = (uu[t] - abs(vv[t]) - rf * lf - rm * lm) / ln
        if indep:
            margin[t] = fmin(margin[t], val)
            anyind[t] = 1.0
            if pos[t] == 0.0 or neg[t] == 0.0:
                ok[t] = 0.0


@jit_inline
def _facet_scaled(nrm, members, nsub, bj, bnorm, bnz, dof, ndf, n, T, tmid, half, c, prm, ws, tmp):
    """``_facet``, with the rank-loss bound: sbound += |n| sum_(i not in S) |J_i| (``_facet`` sums the |J_i|)."""
    sbound = ws[4]
    for t in range(T):
        tmp[t] = sbound[t]
        sbound[t] = 0.0
    _facet(nrm, members, nsub, bj, bnorm, bnz, dof, ndf, n, T, tmid, half, c, prm, ws)
    n2 = ws[5]
    for t in range(T):
        sbound[t] = tmp[t] + math.sqrt(n2[t]) * sbound[t]


@jit
def facets3(bj, bnorm, bnz, n, T, tmid, half, c, ndf, prm, ws, nrm, members, tmp):
    """Every facet of a 3-D wrench space (pairs of columns, normals J_a x J_b)."""
    for a in range(n):
        for b in range(a + 1, n):
            ax = bj[3 * a]
            ay = bj[3 * a + 1]
            az = bj[3 * a + 2]
            bx = bj[3 * b]
            by = bj[3 * b + 1]
            bz = bj[3 * b + 2]
            n0 = nrm[0]
            n1 = nrm[1]
            n2 = nrm[2]
            for t in range(T):
                n0[t] = ay[t] * bz[t] - az[t] * by[t]
                n1[t] = az[t] * bx[t] - ax[t] * bz[t]
                n2[t] = ax[t] * by[t] - ay[t] * bx[t]
            members[0] = a
            members[1] = b
            _facet_scaled(nrm, members, 2, bj, bnorm, bnz, 3, ndf, n, T, tmid, half, c, prm, ws, tmp)


@jit
def facets6(
    bj, bnorm, bnz, n, T, tmid, half, c, ndf, prm, ws, nrm, members, tmp, t12, t23, t34, t45, tn, w2, w3, w4, w5
):
    """Every facet of the 6-D wrench space (5-subsets; normals from incremental wedges)."""
    for a in range(n - 4):
        w1 = bj[6 * a : 6 * a + 6]
        for b in range(a + 1, n - 3):
            _extend(w1, t12, bj, b, 6, w2, T)
            for cc in range(b + 1, n - 2):
                _extend(w2, t23, bj, cc, 6, w3, T)
                for d in range(cc + 1, n - 1):
                    _extend(w3, t34, bj, d, 6, w4, T)
                    for e in range(d + 1, n):
                        _extend(w4, t45, bj, e, 6, w5, T)
                        for m in range(6):
                            src = w5[tn[m, 0]]
                            sg = float(tn[m, 1])
                            dst = nrm[m]
                            for t in range(T):
                                dst[t] = sg * src[t]
                        members[0] = a
                        members[1] = b
                        members[2] = cc
                        members[3] = d
                        members[4] = e
                        _facet_scaled(nrm, members, 5, bj, bnorm, bnz, 6, ndf, n, T, tmid, half, c, prm, ws, tmp)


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


# ---------------------------------------------------------------- stiffness


@jit_inline
def elastic_k(bj, bla, ea, passive, n, dof, T, bk):
    """Upper triangle of K = J^T D J (row-major pairs c1 <= c2) into bk, D = EA / whole length."""
    for p in range(bk.shape[0]):
        r = bk[p]
        for t in range(T):
            r[t] = 0.0
    for i in range(n):
        la = bla[i]
        e = ea[i]
        lp = passive[i]
        p = 0
        for c1 in range(dof):
            a = bj[i * dof + c1]
            for c2 in range(c1, dof):
                b = bj[i * dof + c2]
                r = bk[p]
                for t in range(T):
                    r[t] += (e / (la[t] + lp)) * a[t] * b[t]
                p += 1


@jit_inline
def sym_index(c1, c2, dof):
    """Position of (c1, c2) in the upper-triangle order of ``elastic_k``."""
    if c1 > c2:
        c1, c2 = c2, c1
    return c1 * dof - (c1 * (c1 - 1)) // 2 + (c2 - c1)


@jit
def schur_fields(kk, dof, ndf):
    """Translational and rotational stiffness of a rigid body from K (dof x dof, in kk).

    Eliminates the rotational block (pivots in order) to get the translational Schur
    complement S_t = K_tt - K_tr K_rr^-1 K_rt, then S_t's own pivots; the pose is singular
    (NaN) where a pivot is at most SINGULAR_K_RTOL times its diagonal entry of K. The
    rotational complement S_r = K_rr - K_rt K_tt^-1 K_tr likewise. Writes lambda_min,
    (lambda_mid), lambda_max, ratio, rot (planar) or rot_min, rot_max into out[...][o0 + t].
    """
    nr = dof - ndf
    a = kk.copy()
    kr = kk.copy()
    singular = False
    # eliminate rotations (indices ndf .. dof - 1), then translations
    for order in range(2):
        b = kk.copy()
        first0 = ndf if order == 0 else 0
        nfirst = nr if order == 0 else ndf
        for k in range(first0, first0 + nfirst):
            piv = b[k, k]
            if not piv > SINGULAR_K_RTOL * kk[k, k] or not kk[k, k] > 0.0:
                singular = True
                break
            for r in range(dof):
                if r == k:
                    continue
                f = b[r, k] / piv
                for q in range(dof):
                    b[r, q] -= f * b[k, q]
            for q in range(dof):
                b[k, q] = 0.0
                b[q, k] = 0.0
        if singular:
            break
        if order == 0:
            a = b.copy()
            # S_t's own pivots complete the test of K
            c = b.copy()
            for k in range(ndf):
                piv = c[k, k]
                if not piv > SINGULAR_K_RTOL * kk[k, k]:
                    singular = True
                    break
                for r in range(k + 1, ndf):
                    f = c[r, k] / piv
                    for q in range(k, ndf):
                        c[r, q] -= f * c[k, q]
        else:
            kr = b
    nan = np.nan
    if singular:
        return nan, nan, nan, nan, nan, nan
    st = a  # translational complement in [:ndf, :ndf]
    if ndf == 2:
        m = 0.5 * (st[0, 0] + st[1, 1])
        h = 0.5 * (st[0, 0] - st[1, 1])
        dd = math.sqrt(h * h + st[0, 1] * st[0, 1])
        lmin = m - dd
        lmax = m + dd
        return lmin, lmax, lmin / lmax, kr[2, 2], nan, nan
    lo, mid, hi = eig_sym3(st[0, 0], st[0, 1], st[0, 2], st[1, 1], st[1, 2], st[2, 2])
    r0, _, r2 = eig_sym3(kr[3, 3], kr[3, 4], kr[3, 5], kr[4, 4], kr[4, 5], kr[5, 5])
    return lo, mid, hi, lo / hi, r0, r2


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
    prm[P_TOL2] = float(geom.singular_tol) * float(geom.singular_tol)
    prm[P_POINT] = 0.0 if geom.rigid else 1.0
    return prm


def n_facets(n: int, dof: int) -> int:
    return math.comb(n, dof - 1)


@jit
def finish(bj, bla, bnorm, bnz, sing, n, dof, ndf, T, ws, tmid, half, c, prm, o_margin, o_wcw, o_wfw, o0):
    """Margin, WCW and WFW from the accumulated facets (ws), with the rank-loss fallback."""
    margin = ws[0]
    ok = ws[1]
    anyind = ws[2]
    sdet = ws[3]
    sbound = ws[4]
    point = prm[P_POINT] != 0.0
    jpt = np.empty((n, dof))
    nzp = np.empty(n, dtype=np.bool_)
    for t in range(T):
        anynz = False
        for i in range(n):
            if bnz[i, t] != 0.0:
                anynz = True
        flat = anyind[t] == 0.0 or sdet[t] <= PARALLEL_RTOL * sbound[t]
        mg = margin[t]
        if not anynz:
            mg = prm[P_ZERO_MARGIN]
        else:
            if flat and sing[t] == 0:
                for i in range(n):
                    nzp[i] = bnz[i, t] != 0.0
                    for q in range(dof):
                        jpt[i, q] = bj[i * dof + q, t]
                mg = fmin(mg, flat_margin(jpt, nzp, tmid, half, c, ndf, prm))
            if point:
                mg = mg - prm[P_RF]
        wcw = ok[t] != 0.0 and anyind[t] != 0.0 and not flat
        if sing[t] != 0:
            o_margin[o0 + t] = np.nan
            o_wcw[o0 + t] = 0
            o_wfw[o0 + t] = 0
        else:
            o_margin[o0 + t] = mg
            o_wcw[o0 + t] = 1 if wcw else 0
            o_wfw[o0 + t] = 1 if mg >= 0.0 else 0


@jit
def column_norms(bj, n, dof, T, bnorm, bnz):
    for i in range(n):
        nr = bnorm[i]
        nz = bnz[i]
        for t in range(T):
            s = 0.0
            for q in range(dof):
                x = bj[i * dof + q, t]
                s += x * x
            nr[t] = math.sqrt(s)
            nz[t] = 1.0 if s > ZERO_COLUMN2 else 0.0


@jit
def init_ws(ws, T):
    for t in range(T):
        ws[0][t] = np.nan  # margin
        ws[1][t] = 1.0  # ok
        ws[2][t] = 0.0  # any independent facet
        ws[3][t] = 0.0  # sum |det|
        ws[4][t] = 0.0  # sum |n| |J_i|
