"""Rank loss: the margin of a flat (rank-deficient) W at one point, over virtual columns of zero
tension range that span the complement of its column space (``flat_margin``; the fallback of
``_workspace.finish``)."""

from __future__ import annotations

import math

import numpy as np

from ._common import (
    P_POINT,
    P_RF,
    P_RM,
    ZERO_COLUMN2,
    fmin,
    jit,
    jit_inline,
)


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
