"""Index tables of the facets of the general kernels (built once per robot, in Python): which
subsets of columns a facet is made of, which determinant each of its other columns reads and
with which sign, in chunks of CHUNK columns (``_facets3``, ``_facets6``)."""

from __future__ import annotations

import itertools
import math

import numpy as np

from ._common import (
    CHUNK,
)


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


def n_facets(n: int, dof: int) -> int:
    """The facets of n columns in dof dimensions: the (dof - 1)-subsets."""
    return math.comb(n, dof - 1)
