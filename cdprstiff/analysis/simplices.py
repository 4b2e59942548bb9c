"""Exact measures of {linear interpolant > 0} in simplices: volume, integrals of linear fields, 1/r.

Batch convention: ``m`` simplices of dimension d (2: triangles, 3: tetrahedra) with the values
at their d + 1 vertices. Every quantity is computed on the *clipped pieces*: the part of a
simplex where the linear interpolant f of the vertex values is > 0 is itself a union of at
most three simplices (signed: whole minus a corner where one vertex is negative), whose
vertices are simplex vertices or zero crossings on edges. All piece volumes are products of
edge fractions in [0, 1], so nothing cancels.
"""

from __future__ import annotations

from functools import cache
from itertools import permutations

import numpy as np

# A vertex of a clipped piece: a simplex vertex (int, in the order positive vertices first)
# or the zero crossing on the edge (i, j): x_i + t (x_j - x_i), t = f_i / (f_i - f_j).
_PIECES = {
    # d = 2, k positive vertices: [(sign, vertices)]
    (2, 1): [(1.0, (0, (0, 1), (0, 2)))],
    (2, 2): [(1.0, (0, 1, 2)), (-1.0, (2, (2, 0), (2, 1)))],
    # d = 3: k = 2 is a triangular prism between edge 01 and the quadrilateral of crossings,
    # cut into three tetrahedra along a staircase of diagonals
    (3, 1): [(1.0, (0, (0, 1), (0, 2), (0, 3)))],
    (3, 2): [
        (1.0, (0, (0, 2), (0, 3), (1, 3))),
        (1.0, (0, (0, 2), (1, 2), (1, 3))),
        (1.0, (0, 1, (1, 2), (1, 3))),
    ],
    (3, 3): [(1.0, (0, 1, 2, 3)), (-1.0, (3, (3, 0), (3, 1), (3, 2)))],
}


@cache
def kuhn_simplices(d: int) -> tuple[tuple[int, ...], ...]:
    """The d! simplices of the Kuhn (Freudenthal) split of a cell, as corner indices.

    Corner index sum_a o_a 2^(d-1-a) for the offset o in {0, 1}^d, axis a slowest first (so
    for a 2-D cell of a (ny, nx) field: 0 = (y0, x0), 1 = (y0, x1), 2 = (y1, x0), 3 = (y1, x1)).
    Every simplex runs from corner 0 to corner 2^d - 1 along the edges of one permutation of
    the axes; the same split in every cell is conforming (neighbouring cells share faces),
    so the piecewise linear interpolant is continuous over the grid.
    """
    out = []
    for perm in permutations(range(d)):
        o = [0] * d
        verts = [0]
        for a in perm:
            o[a] = 1
            verts.append(sum(bit << (d - 1 - i) for i, bit in enumerate(o)))
        out.append(tuple(verts))
    return tuple(out)


def _det(B: np.ndarray) -> np.ndarray:
    """Determinants of a stack (m, n, n), n = 3 or 4, written out (faster than LAPACK here)."""
    if B.shape[-1] == 3:
        return (
            B[:, 0, 0] * (B[:, 1, 1] * B[:, 2, 2] - B[:, 1, 2] * B[:, 2, 1])
            - B[:, 0, 1] * (B[:, 1, 0] * B[:, 2, 2] - B[:, 1, 2] * B[:, 2, 0])
            + B[:, 0, 2] * (B[:, 1, 0] * B[:, 2, 1] - B[:, 1, 1] * B[:, 2, 0])
        )
    return np.linalg.det(B)


def inv_r_simplices(X: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Exact integral of 1 / |x - q| over each simplex.

    Parameters
    ----------
    X : ndarray, shape (m, d + 1, d) [m]
        Vertices of m triangles (d = 2) or tetrahedra (d = 3).
    q : ndarray, shape (d,) [m]
        The pole, anywhere (inside, outside, on a vertex or a face).

    Returns
    -------
    ndarray, shape (m,) [m^(d-1)]

    Notes
    -----
    By the divergence theorem with div((x - q)/|x - q|) = (d - 1)/|x - q|, the integral is
    1/(d - 1) times the sum over faces of h_f times the integral of 1/r over the face, h_f
    the signed distance from q to the face's plane. In 2-D an edge gives
    h (asinh(t2/|h|) - asinh(t1/|h|)), t1, t2 the edge's ends along its direction from the
    foot of q; in 3-D a triangular face at height h gives, per edge at in-plane distance
    d_e, d_e (asinh(t2/R0) - asinh(t1/R0)) - |h| (atan(d_e t2 / (R0^2 + |h| R2)) -
    atan(d_e t1 / (R0^2 + |h| R1))), R0^2 = d_e^2 + h^2, Ri^2 = ti^2 + R0^2 (the potential
    of a uniform triangle; Wilton et al., IEEE T-AP 32(3), 1984).
    """
    X = np.asarray(X, dtype=float)
    d = X.shape[-1]
    Y = X - np.asarray(q, dtype=float)
    if d == 2:
        a, b, c = Y[:, 0], Y[:, 1], Y[:, 2]
        orient = np.sign((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
        total = np.zeros(Y.shape[0])
        for p0, p1 in ((a, b), (b, c), (c, a)):
            total += _edge_2d(p0, p1)
        return orient * total
    if d == 3:
        orient = np.sign(_det(np.stack([Y[:, 1] - Y[:, 0], Y[:, 2] - Y[:, 0], Y[:, 3] - Y[:, 0]], axis=1)))
        total = np.zeros(Y.shape[0])
        for opp in range(4):
            face = [i for i in range(4) if i != opp]
            total += _face_3d(Y[:, face[0]], Y[:, face[1]], Y[:, face[2]], Y[:, opp])
        return 0.5 * np.abs(orient) * total  # the faces' normals point outward already; 0 if flat
    raise ValueError(f"simplices of dimension {d}: only 2 and 3")


def _edge_2d(p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """h (asinh(t2/|h|) - asinh(t1/|h|)) for the edge p0 -> p1 (pole at the origin), with h
    the distance along the edge's right-hand normal (outward for a counter-clockwise
    triangle)."""
    e = p1 - p0
    length = np.hypot(e[:, 0], e[:, 1])
    ok = length > 0
    safe = np.where(ok, length, 1.0)
    ex, ey = e[:, 0] / safe, e[:, 1] / safe
    h = p0[:, 0] * ey - p0[:, 1] * ex  # p0 . (ey, -ex)
    t1 = p0[:, 0] * ex + p0[:, 1] * ey
    t2 = p1[:, 0] * ex + p1[:, 1] * ey
    ah = np.abs(h)
    # h asinh(t/|h|) -> 0 as h -> 0: a pole on the edge's line adds nothing
    use = ok & (ah > 1e-300)
    ah = np.where(use, ah, 1.0)
    return np.where(use, h * (np.arcsinh(t2 / ah) - np.arcsinh(t1 / ah)), 0.0)


def _face_3d(a: np.ndarray, b: np.ndarray, c: np.ndarray, opposite: np.ndarray) -> np.ndarray:
    """h_f times the integral of 1/r over the triangle (a, b, c), pole at the origin; h_f the
    signed distance from the pole to the face along the normal pointing away from the
    simplex's ``opposite`` vertex (positive when the pole is on the simplex's side)."""
    n = np.cross(b - a, c - a)
    nn = np.linalg.norm(n, axis=1)
    ok = nn > 0
    n = n / np.where(ok, nn, 1.0)[:, None]
    flip = np.einsum("md,md->m", n, opposite - a) > 0
    n = np.where(flip[:, None], -n, n)
    hf = np.einsum("md,md->m", a, n)  # (x_f - q) . n with q at the origin
    ah = np.abs(hf)
    qp = hf[:, None] * n  # the pole's foot in the face plane, relative to the pole
    # in-plane outward edge normals: e x n for a face counter-clockwise about n
    ccw = np.sign(np.einsum("md,md->m", np.cross(b - a, c - a), n))
    total = np.zeros(a.shape[0])
    for p0, p1 in ((a, b), (b, c), (c, a)):
        e = p1 - p0
        length = np.linalg.norm(e, axis=1)
        eok = length > 0
        e = e / np.where(eok, length, 1.0)[:, None]
        m = ccw[:, None] * np.cross(e, n)
        r0v = p0 - qp
        de = np.einsum("md,md->m", r0v, m)
        t1 = np.einsum("md,md->m", r0v, e)
        t2 = np.einsum("md,md->m", p1 - qp, e)
        r02 = de * de + ah * ah
        use = eok & (r02 > 1e-300)
        r0 = np.sqrt(np.where(use, r02, 1.0))
        r1 = np.sqrt(t1 * t1 + r02)
        r2 = np.sqrt(t2 * t2 + r02)
        den1 = np.where(use, r02 + ah * r1, 1.0)
        den2 = np.where(use, r02 + ah * r2, 1.0)
        term = de * (np.arcsinh(t2 / r0) - np.arcsinh(t1 / r0)) - ah * (
            np.arctan(de * t2 / den2) - np.arctan(de * t1 / den1)
        )
        total += np.where(use, term, 0.0)
    return np.where(ok, hf * total, 0.0)


def clip_simplices(
    f: np.ndarray,
    v: np.ndarray | None = None,
    X: np.ndarray | None = None,
    poles: np.ndarray | None = None,
    t: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """The part of each simplex where the linear interpolant of ``f`` is > 0.

    Parameters
    ----------
    f : ndarray, shape (m, d + 1)
        Values at the vertices (finite; NaN rows are the caller's to leave out). A vertex
        value of exactly 0 counts as not positive; the measure is continuous in the values,
        so that choice (and rounding noise at ties) changes nothing but O(noise) volumes.
    v : ndarray, shape (m, d + 1, k), optional
        Fields to integrate over that part, linearly interpolated in the simplex.
    X : ndarray, shape (m, d + 1, d), optional
        Vertex coordinates [m]; needed with ``poles``.
    poles : ndarray, shape (p, d), optional
        Points q_j whose 1/|x - q_j| is integrated exactly over the part.
    t : ndarray, shape (m, d + 1, d + 1), optional
        Where the zero crossings are, if known better than by linear interpolation (e.g.
        found by root-finding along the edges): t[:, i, j] is the crossing on the edge from
        vertex i to vertex j as a fraction of the way (t[:, j, i] = 1 - t[:, i, j]); read
        only for edges whose ends differ in sign. Default f_i / (f_i - f_j).

    Returns
    -------
    frac : ndarray, shape (m,)
        Volume of the part / volume of the simplex, in [0, 1].
    vint : ndarray, shape (m, k), or None
        Integral of the interpolated v over the part / volume of the simplex.
    pint : ndarray, shape (m, p), or None
        Integral of 1/|x - q_j| over the part [m^(d-1)] (absolute, not relative).
    """
    f = np.asarray(f, dtype=float)
    m, nv = f.shape
    d = nv - 1
    pos = f > 0
    npos = pos.sum(axis=1)
    frac = (npos == nv).astype(float)
    vint = None if v is None else np.zeros((m, v.shape[2]))
    pint = None if poles is None else np.zeros((m, len(poles)))
    full = np.flatnonzero(npos == nv)
    if full.size:
        if v is not None:
            vint[full] = v[full].mean(axis=1)
        if poles is not None:
            for j, q in enumerate(poles):
                pint[full, j] = inv_r_simplices(X[full], q)
    order = np.argsort(~pos, axis=1, kind="stable")  # positive vertices first
    for k in range(1, nv):
        rows = np.flatnonzero(npos == k)
        if rows.size == 0:
            continue
        o = order[rows]
        fs = np.take_along_axis(f[rows], o, axis=1)
        vs = None if v is None else np.take_along_axis(v[rows], o[:, :, None], axis=1)
        xs = None if poles is None else np.take_along_axis(X[rows], o[:, :, None], axis=1)
        ts = None
        if t is not None:
            ts = np.take_along_axis(np.take_along_axis(t[rows], o[:, :, None], axis=1), o[:, None, :], axis=2)
        fr = np.zeros(rows.size)
        vi = None if v is None else np.zeros((rows.size, v.shape[2]))
        pi = None if poles is None else np.zeros((rows.size, len(poles)))
        for sign, verts in _PIECES[(d, k)]:
            B = _barycentric(fs, verts, ts)
            vol = np.abs(_det(B))
            fr += sign * vol
            if v is not None:
                vi += sign * vol[:, None] * np.einsum("mij,mjk->mk", B, vs) / nv
            if poles is not None:
                Xp = np.einsum("mij,mjk->mik", B, xs)
                for j, q in enumerate(poles):
                    pi[:, j] += sign * inv_r_simplices(Xp, q)
        frac[rows] = np.clip(fr, 0.0, 1.0)
        if v is not None:
            vint[rows] = vi
        if poles is not None:
            pint[rows] = pi
    return frac, vint, pint


def _barycentric(fs: np.ndarray, verts, ts: np.ndarray | None = None) -> np.ndarray:
    """Barycentric coordinates (m, d + 1, d + 1) of a piece's vertices (rows)."""
    m, nv = fs.shape
    B = np.zeros((m, len(verts), nv))
    for r, vert in enumerate(verts):
        if isinstance(vert, int):
            B[:, r, vert] = 1.0
        else:
            i, j = vert
            if ts is None:
                t = fs[:, i] / (fs[:, i] - fs[:, j])  # one of f_i, f_j is > 0, the other <= 0
            else:
                t = ts[:, i, j]
            B[:, r, i] = 1.0 - t
            B[:, r, j] = t
    return B
