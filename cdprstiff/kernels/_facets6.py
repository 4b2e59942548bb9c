"""The facets of the 6-D wrench space (the spatial rigid body), per tile: 5-subsets of columns
(lexicographic), their normals the cofactor vectors of their 6 x 5 matrices, built as
incremental wedge products over the subsets' common prefixes; the folds of ``_facets3``
(``_chunk``, ``_close_wcw``, ``_keep_best``) per facet."""

from __future__ import annotations

import math

import numpy as np

from ._common import (
    CHUNK,
    P_RF,
    P_RM,
    W_NB,
    W_SDET,
    W_WM,
    W_XB,
    jit,
    jit_inline,
    weight_rows,
)
from ._facets3 import _chunk, _close_wcw, _keep_best, centre_rows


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
