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
def kuhn_simplices(d: int, mirror: int = 0) -> tuple[tuple[int, ...], ...]:
    """The d! simplices of the Kuhn (Freudenthal) split of a cell, as corner indices.

    Corner index sum_a o_a 2^(d-1-a) for the offset o in {0, 1}^d, axis a slowest first (so
    for a 2-D cell of a (ny, nx) field: 0 = (y0, x0), 1 = (y0, x1), 2 = (y1, x0), 3 = (y1, x1)).
    Every simplex runs from corner 0 to corner 2^d - 1 along the edges of one permutation of
    the axes; the same split in every cell is conforming (neighbouring cells share faces),
    so the piecewise linear interpolant is continuous over the grid. ``mirror`` (a bit mask
    of corner-index bits) mirrors the split along those axes: other diagonals, another rule
    for the same cell.
    """
    out = []
    for perm in permutations(range(d)):
        o = [0] * d
        verts = [0]
        for a in perm:
            o[a] = 1
            verts.append(sum(bit << (d - 1 - i) for i, bit in enumerate(o)))
        out.append(tuple(v ^ mirror for v in verts))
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
    q : ndarray, shape (d,) or (p, d) [m]
        The pole (or p poles), anywhere: inside, outside, on a vertex or a face.

    Returns
    -------
    ndarray, shape (m,) or (m, p) [m^(d-1)]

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
    q = np.asarray(q, dtype=float)
    single = q.ndim == 1
    Q = q.reshape(-1, X.shape[-1])
    m, nv, d = X.shape
    # every simplex against every pole, as rows (pole-major), coordinates relative to the pole
    Y = (X[None, :, :, :] - Q[:, None, None, :]).reshape(-1, nv, d)
    if d == 2:
        out = _inv_r_triangles(Y)
    elif d == 3:
        out = _inv_r_tetrahedra(Y)
    else:
        raise ValueError(f"simplices of dimension {d}: only 2 and 3")
    out = out.reshape(Q.shape[0], m).T
    return out[:, 0] if single else out


def _inv_r_triangles(Y: np.ndarray) -> np.ndarray:
    """The 2-D case, pole at the origin: Y (m, 3, 2)."""
    ax, ay, bx, by, cx, cy = Y[:, 0, 0], Y[:, 0, 1], Y[:, 1, 0], Y[:, 1, 1], Y[:, 2, 0], Y[:, 2, 1]
    orient = np.sign((bx - ax) * (cy - ay) - (by - ay) * (cx - ax))
    total = _edge_2d(ax, ay, bx, by) + _edge_2d(bx, by, cx, cy) + _edge_2d(cx, cy, ax, ay)
    return orient * total


def _edge_2d(x0, y0, x1, y1) -> np.ndarray:
    """h (asinh(t2/|h|) - asinh(t1/|h|)) for the edge p0 -> p1 (pole at the origin), with h
    the distance along the edge's right-hand normal (outward for a counter-clockwise
    triangle)."""
    ex, ey = x1 - x0, y1 - y0
    length = np.hypot(ex, ey)
    ok = length > 0
    safe = np.where(ok, length, 1.0)
    ex, ey = ex / safe, ey / safe
    h = x0 * ey - y0 * ex  # p0 . (ey, -ex)
    t1 = x0 * ex + y0 * ey
    t2 = x1 * ex + y1 * ey
    ah = np.abs(h)
    # h asinh(t/|h|) -> 0 as h -> 0: a pole on the edge's line adds nothing
    use = ok & (ah > 1e-300)
    ah = np.where(use, ah, 1.0)
    return np.where(use, h * (np.arcsinh(t2 / ah) - np.arcsinh(t1 / ah)), 0.0)


def _cross(a: tuple, b: tuple) -> tuple:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a: tuple, b: tuple) -> np.ndarray:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _sub(a: tuple, b: tuple) -> tuple:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _inv_r_tetrahedra(Y: np.ndarray) -> np.ndarray:
    """The 3-D case, pole at the origin: Y (m, 4, 3); structure of arrays inside."""
    P = [tuple(Y[:, i, k] for k in range(3)) for i in range(4)]
    vol = _dot(_sub(P[1], P[0]), _cross(_sub(P[2], P[0]), _sub(P[3], P[0])))
    total = np.zeros(Y.shape[0])
    for opp in range(4):
        a, b, c = (P[i] for i in range(4) if i != opp)
        total += _face_3d(a, b, c, P[opp])
    return 0.5 * np.where(vol != 0, total, 0.0)  # the faces' normals point outward already


def _face_3d(a: tuple, b: tuple, c: tuple, opposite: tuple) -> np.ndarray:
    """h_f times the integral of 1/r over the triangle (a, b, c), pole at the origin; h_f the
    signed distance from the pole to the face along the normal pointing away from the
    simplex's ``opposite`` vertex (positive when the pole is on the simplex's side)."""
    n = _cross(_sub(b, a), _sub(c, a))
    nn = np.sqrt(_dot(n, n))
    ok = nn > 0
    inv = 1.0 / np.where(ok, nn, 1.0)
    n = (n[0] * inv, n[1] * inv, n[2] * inv)
    # (a, b, c) is counter-clockwise about n by construction; make n point away from opposite
    sign = np.where(_dot(n, _sub(opposite, a)) > 0, -1.0, 1.0)
    n = (n[0] * sign, n[1] * sign, n[2] * sign)
    hf = _dot(a, n)  # (x_f - q) . n with q at the origin
    ah = np.abs(hf)
    foot = (hf * n[0], hf * n[1], hf * n[2])  # the pole's foot in the face plane
    total = np.zeros(hf.shape)
    for p0, p1 in ((a, b), (b, c), (c, a)):
        e = _sub(p1, p0)
        length = np.sqrt(_dot(e, e))
        eok = length > 0
        il = 1.0 / np.where(eok, length, 1.0)
        e = (e[0] * il, e[1] * il, e[2] * il)
        mvec = _cross(e, n)  # outward in-plane normal, scaled by the orientation below
        mvec = (mvec[0] * sign, mvec[1] * sign, mvec[2] * sign)
        r0v = _sub(p0, foot)
        de = _dot(r0v, mvec)
        t1 = _dot(r0v, e)
        t2 = _dot(_sub(p1, foot), e)
        r02 = de * de + ah * ah
        use = eok & (r02 > 1e-300)
        r02s = np.where(use, r02, 1.0)
        r0 = np.sqrt(r02s)
        r1 = np.sqrt(t1 * t1 + r02s)
        r2 = np.sqrt(t2 * t2 + r02s)
        term = de * (np.arcsinh(t2 / r0) - np.arcsinh(t1 / r0)) - ah * (
            np.arctan(de * t2 / (r02s + ah * r2)) - np.arctan(de * t1 / (r02s + ah * r1))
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
            pint[full] = inv_r_simplices(X[full], poles)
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
                pi += sign * inv_r_simplices(np.einsum("mij,mjk->mik", B, xs), poles)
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
