"""Compiled wrench-closure margin, any dimension: the rule of ``analysis.margins.wcw_margin``.

Per point, from the columns of J (J_i = -w_i; the margin takes both signs of every facet
normal, so it is the same for W and -W):

1. unit columns; a column shorter than ZERO_RTOL x the longest is zero (left out), and a
   unit column within SAME_DIRECTION of an earlier one is the same direction (left out);
2. for every (d-1)-subset S of the kept columns (a facet) with normal c_S (the cofactor
   vector: perp in 2-D, the cross product in 3-D) and both of its signs, over the kept
   columns i not in S: g(c) = sum_i max(0, c.u_i) if max_i c.u_i > 0, else max_i c.u_i;
3. the margin is the least g over the facets whose normal is longer than PARALLEL_RTOL (0
   when there is none: rank loss, a boundary point); NaN in J gives NaN.

> 0 exactly inside the WCW, 0 on its boundary; decisions are ``margin > DECISION_RTOL``
(unit columns: the margin's scale is 1). In 2-D and 3-D c_S.u_i is computed as the
reference does (normal, then dot). In d >= 4, c_S.u_i = +-det(u_{S+i}): the C(n, d)
determinants of d columns are computed once (LU with partial pivoting) and shared by the d
facets inside each; |c_S| >= |c_S.u_i|, so the exact |c_S| (its d minors) is needed only for
a facet whose every |c_S.u_i| is at most PARALLEL_RTOL, which is rare.

The constants are those of ``analysis.margins`` (a test checks that they are equal).
"""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np
from numba import njit

ZERO_RTOL = 1e-12
PARALLEL_RTOL = 1e-12
SAME_DIRECTION = 1e-12
DECISION_RTOL = 1e-12

jit = njit(cache=True, error_model="numpy")


def tables(n: int, d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index tables of the margin of n columns in d dimensions.

    Returns
    -------
    facets : int64 (C(n, d-1), d-1), the facets' columns, in ``combinations`` order
    subsets : int64 (C(n, d), d), the d-subsets (d >= 4; else shape (0, d))
    others : int64 (C(n, d-1), n-d+1, 3), per facet and column i not in it: (index of the
        d-subset S + i in ``subsets``, sign of c_S.u_i relative to its determinant, i)
    """
    facets = np.array(list(combinations(range(n), d - 1)), dtype=np.int64).reshape(-1, d - 1)
    subsets = list(combinations(range(n), d)) if d >= 4 else []
    index = {s: q for q, s in enumerate(subsets)}
    others = np.zeros((len(facets), n - d + 1, 3), dtype=np.int64)
    for f, S in enumerate(facets):
        rest = [i for i in range(n) if i not in S]
        for k, i in enumerate(rest):
            # det([u_S, u_i]) = (-1)^(members of S after i) det(sorted S + i)
            after = sum(1 for s in S if s > i)
            q = index.get(tuple(sorted((*S, i))), 0)
            others[f, k] = (q, 1 if after % 2 == 0 else -1, i)
    return facets, np.array(subsets, dtype=np.int64).reshape(-1, d), others


def work(n: int, d: int, n_subsets: int) -> tuple:
    """Scratch arrays of ``point_margin`` (allocate once per tile, not per point)."""
    return (np.empty((d, n)), np.empty(n, dtype=np.bool_), np.empty(max(n_subsets, 1)), np.empty((d, d)))


@jit
def _det(m, a):
    """Determinant of the leading m x m block of ``a``, eliminated in place (partial pivoting)."""
    det = 1.0
    for k in range(m):
        p = k
        for r in range(k + 1, m):
            if abs(a[r, k]) > abs(a[p, k]):
                p = r
        piv = a[p, k]
        if piv == 0.0:
            return 0.0
        if p != k:
            for q in range(k, m):
                tmp = a[k, q]
                a[k, q] = a[p, q]
                a[p, q] = tmp
            det = -det
        det *= piv
        for r in range(k + 1, m):
            f = a[r, k] / piv
            for q in range(k + 1, m):
                a[r, q] -= f * a[k, q]
    return det


@jit
def _cofactor_norm(U, S, d, sq):
    """|c_S| of the facet S: the norm of the vector of its d signed (d-1) x (d-1) minors."""
    s = 0.0
    for k in range(d):
        for r in range(d - 1):
            rr = r if r < k else r + 1
            for j in range(d - 1):
                sq[r, j] = U[rr, S[j]]
        m = _det(d - 1, sq)
        s += m * m
    return math.sqrt(s)


@jit
def point_margin(U, d, n, facets, subsets, others, keep, dets, sq):
    """The wrench-closure margin of one point whose n columns (any sign) are in U (d, n),
    which is overwritten (unit columns); keep, dets, sq: scratch (``work``)."""
    big = 0.0
    for i in range(n):
        s = 0.0
        for a in range(d):
            s += U[a, i] * U[a, i]
        if s != s:
            return np.nan
        big = max(big, math.sqrt(s))
    for i in range(n):
        s = 0.0
        for a in range(d):
            s += U[a, i] * U[a, i]
        r = math.sqrt(s)
        keep[i] = r > ZERO_RTOL * big
        for a in range(d):
            U[a, i] = U[a, i] / r if keep[i] else 0.0
    # a direction counts once: a copy would sit on its twin's facets and hold g at 0 outside
    for i in range(1, n):
        if not keep[i]:
            continue
        for j in range(i):
            if keep[j]:
                s = 0.0
                for a in range(d):
                    x = U[a, i] - U[a, j]
                    s += x * x
                if s <= SAME_DIRECTION * SAME_DIRECTION:
                    keep[i] = False
                    for a in range(d):
                        U[a, i] = 0.0
                    break
    if d >= 4:
        for q in range(subsets.shape[0]):
            dead = False
            for j in range(d):
                dead = dead or not keep[subsets[q, j]]
            if dead:
                dets[q] = 0.0
                continue
            for a in range(d):
                for j in range(d):
                    sq[a, j] = U[a, subsets[q, j]]
            dets[q] = _det(d, sq)
    margin = np.inf
    c0 = 0.0
    c1 = 0.0
    c2 = 0.0
    for f in range(facets.shape[0]):
        dead = False
        for j in range(d - 1):
            dead = dead or not keep[facets[f, j]]
        if dead:
            continue  # a zero or repeated column: no hyperplane
        cn = 0.0
        if d == 2:
            a0 = facets[f, 0]
            c0 = U[1, a0]
            c1 = -U[0, a0]
            cn = math.sqrt(c0 * c0 + c1 * c1)
        elif d == 3:
            a0 = facets[f, 0]
            a1 = facets[f, 1]
            c0 = U[1, a0] * U[2, a1] - U[2, a0] * U[1, a1]
            c1 = U[2, a0] * U[0, a1] - U[0, a0] * U[2, a1]
            c2 = U[0, a0] * U[1, a1] - U[1, a0] * U[0, a1]
            cn = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
            if not cn > PARALLEL_RTOL:
                continue
        spos = 0.0
        ssum = 0.0
        top = -np.inf
        low = np.inf
        amax = 0.0
        for k in range(others.shape[1]):
            i = others[f, k, 2]
            if not keep[i]:
                continue
            if d == 2:
                z = c0 * U[0, i] + c1 * U[1, i]
            elif d == 3:
                z = c0 * U[0, i] + c1 * U[1, i] + c2 * U[2, i]
            else:
                z = others[f, k, 1] * dets[others[f, k, 0]]
            spos += max(z, 0.0)
            ssum += z
            top = max(top, z)
            low = min(low, z)
            amax = max(amax, abs(z))
        if top == -np.inf:
            continue  # no other column to bound
        if d >= 4 and not amax > PARALLEL_RTOL and not _cofactor_norm(U, facets[f], d, sq) > PARALLEL_RTOL:
            continue  # dependent columns: no hyperplane
        g_plus = spos if top > 0.0 else top
        g_minus = spos - ssum if low < 0.0 else -low
        margin = min(margin, min(g_plus, g_minus))
    return 0.0 if margin == np.inf else margin


@jit
def margins(J, facets, subsets, others):
    """``point_margin`` of many points: J (m, d, n) -> (m,) (tests and the numpy path)."""
    m, d, n = J.shape
    out = np.empty(m)
    U, keep, dets, sq = (
        np.empty((d, n)),
        np.empty(n, dtype=np.bool_),
        np.empty(max(subsets.shape[0], 1)),
        np.empty((d, d)),
    )
    for p in range(m):
        for a in range(d):
            for i in range(n):
                U[a, i] = J[p, a, i]
        out[p] = point_margin(U, d, n, facets, subsets, others, keep, dets, sq)
    return out


def wcw_margin(W: np.ndarray) -> np.ndarray:
    """The compiled margin of W (..., d, n) -> (...): equal to ``analysis.margins.wcw_margin``
    to rounding."""
    W = np.ascontiguousarray(W, dtype=np.float64)
    lead, (d, n) = W.shape[:-2], W.shape[-2:]
    facets, subsets, others = tables(n, d)
    return margins(W.reshape(-1, d, n), facets, subsets, others).reshape(lead)


def wfw_tolerance(geom) -> float:
    """Decision tolerance of the WFW margin [N]: DECISION_RTOL x (sum_i tmax_i c_i + |f0| + r_f
    + |m0| + r_m), c_i = sum_k mult_ik sqrt(1 + |b_k|^2) >= |w_i| at every pose (unit force
    parts, moment parts |R b_k x u| <= |b_k|): the size of the terms whose differences make
    the margin, one number per robot so that the boundary can be told from the stored field."""
    body = np.asarray(geom.body, float)
    seg = np.sqrt(1.0 + np.sum(body * body, axis=1)) if body.size else np.ones(np.shape(geom.mult)[1])
    cmax = np.abs(np.asarray(geom.mult, float)) @ seg
    scale = float(np.dot(np.asarray(geom.tmax, float), cmax))
    scale += float(np.linalg.norm(geom.force_center)) + float(geom.force_radius)
    if geom.dof > geom.dim:
        scale += float(np.linalg.norm(geom.moment_center)) + float(geom.moment_radius)
    return DECISION_RTOL * scale
