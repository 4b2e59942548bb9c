"""J, K = J^T D J, its Schur complements and their eigenvalues, per tile (structure of arrays:
J as rows ``bj[i * d + c]``, cable i, pose coordinate c, of length T; K as its packed upper
triangle, rows in the order of ``sym_index``)."""

from __future__ import annotations

import numpy as np

from ._common import (
    SINGULAR_K_RTOL,
    eig_sym3,
    jit,
    jit_inline,
)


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
