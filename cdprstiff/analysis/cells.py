"""Estimates of the cells of ``adaptive``: exact for the piecewise linear interpolant of the samples.

A cell is cut into its Kuhn simplices (``simplices.kuhn_simplices``), or fanned into simplices
from a singular point inside it; every simplex is clipped to {margin > 0} of each region
(``simplices.clip_simplices``, the crossings located by ``crossings``) and the mean fields are
integrated over the clipped part of the ``over`` region, the singular parts 1 / |x - q| exactly.
In space, a cell on one side of every boundary (each region's margin of one sign at all its
corners, every field finite, no singular point) has the same estimate in closed form: its
volume for the regions it is in, and for the fields the corner values weighted by the share of
the Kuhn simplices that hold each corner (``corner_weights``), several times faster. In the
plane every cell goes through the simplices, so that the plane's estimates stay bit for bit
those of before.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from .simplices import clip_simplices, kuhn_simplices

NUDGE = (1e-6, 1e-3)  # fractions of a cell's half-diagonal to step off a singular corner


class CellEstimates:
    """The cell-estimate part of ``adaptive._Adaptive`` (a mixin: the state is the integration's)."""

    def cells_q(self, corners: np.ndarray, lo: np.ndarray, size: np.ndarray, mirror: int = 0) -> np.ndarray:
        """Estimates Q (M, nq) of cells from their corner values (M, 2^d, nf), lattice lower
        corners (M, d) and sizes (M,) in lattice units; ``mirror``: with a mirrored split.

        In space, the cells on one side of every boundary in closed form (``plain_cells``,
        ``plain_q``), the others through their simplices (``simplex_cells_q``); in the plane,
        every cell through its simplices.
        """
        if self.d != 3 or self.poles.size:
            return self.simplex_cells_q(corners, lo, size, mirror)
        plain = self.plain_cells(corners, lo, size)
        if not plain.any():
            return self.simplex_cells_q(corners, lo, size, mirror)
        q = np.empty((corners.shape[0], self.nq))
        rest = np.flatnonzero(~plain)
        if rest.size:
            q[rest] = self.simplex_cells_q(corners[rest], lo[rest], size[rest], mirror)
        q[plain] = self.plain_q(corners[plain], size[plain], mirror)
        return q

    def plain_cells(self, corners: np.ndarray, lo: np.ndarray, size: np.ndarray) -> np.ndarray:
        """Cells (M,) whose corners are all finite and on one side of every region's boundary
        (margin > 0 at every corner, or <= 0 at every one), with no singular point in them:
        the piecewise linear interpolant has no zero inside, so no simplex needs clipping."""
        if np.isnan(corners).any():
            finite = ~np.isnan(corners).any(axis=(1, 2))
        else:
            finite = np.ones(corners.shape[0], dtype=bool)
        m = corners[:, :, : self.nr]
        one_side = ((m > 0).all(axis=1) | (m <= 0).all(axis=1)).all(axis=1)
        plain = finite & one_side
        if self.poles_all.size:
            fan, _ = self.pole_cells(lo, size)
            plain &= ~fan
        return plain

    def plain_q(self, corners: np.ndarray, size: np.ndarray, mirror: int = 0) -> np.ndarray:
        """Q of ``plain_cells``: the cell's volume for each region it is in, none undefined,
        and for the mean fields, inside the ``over`` region, the integral of the piecewise
        linear interpolant on the Kuhn simplices, sum_c w_c f_c x volume (``corner_weights``)."""
        vol = np.prod(size[:, None] * self.unit[None, :], axis=1)
        inside = corners[:, 0, : self.nr] > 0  # every corner alike
        q = np.zeros((corners.shape[0], self.nq))
        q[:, : self.nr] = vol[:, None] * inside
        w = corner_weights(self.d, mirror)
        fields = np.einsum("c,mck->mk", w, corners[:, :, self.nr :])
        q[:, self.nr + 1 :] = np.where(inside[:, self.over_col, None], vol[:, None] * fields, 0.0)
        return q

    def simplex_cells_q(self, corners: np.ndarray, lo: np.ndarray, size: np.ndarray, mirror: int = 0) -> np.ndarray:
        """``cells_q`` through the simplices of every cell.

        A cell is cut into its Kuhn simplices, or, where it holds a singular point other
        than at a corner, into a fan of simplices from that point to the Kuhn triangles of
        its faces, so that the singular point is a vertex of every simplex around it (the
        region's apex there is then not cut off by a chord, which weighted by 1/r would cost
        O(h) instead of O(h^2)). At a singular vertex each simplex takes the fields' limit
        from its own side.
        """
        d = self.d
        M = corners.shape[0]
        nc = 1 << d
        ints = lo[:, None, :] + size[:, None, None] * self.T["bits"][None, :, :]  # (M, 2^d, d)
        X = self.physical(ints)
        corners, nudged = self.fix_singular_corners(corners, X)
        # vertex ids for sharing edges between cells: lattice keys, or unique negative ids
        # for values of this cell alone (moved corners, singular points)
        ids = np.where(nudged, -1 - (np.arange(M)[:, None] * nc + np.arange(nc)[None, :]), self.lattice_keys(ints))
        fan, pole = self.pole_cells(lo, size)
        cell_vol = np.prod(size[:, None] * self.unit[None, :], axis=1)
        parts = []
        regular = np.flatnonzero(~fan)
        for s in kuhn_simplices(d, mirror):
            sl = list(s)
            parts.append(
                (
                    regular,
                    X[regular][:, sl, :],
                    corners[regular][:, sl, :],
                    ids[regular][:, sl],
                    cell_vol[regular] / math.factorial(d),
                )
            )
        cells = np.flatnonzero(fan)
        if cells.size:
            q_pos = self.poles_all[pole[cells]]  # (K, d)
            for face in _face_simplices(d, mirror):
                fl = list(face)
                Xs = np.concatenate([q_pos[:, None, :], X[cells][:, fl, :]], axis=1)
                vol = np.abs(_det_rows(Xs[:, 1:, :] - Xs[:, :1, :])) / math.factorial(d)
                centroid = Xs.mean(axis=1)
                Vs = np.concatenate([self.limits(q_pos, centroid)[:, None, :], corners[cells][:, fl, :]], axis=1)
                own = -(1 << 40) - self.fresh_ids(cells.size)  # its own values: never shared
                Is = np.concatenate([own[:, None], ids[cells][:, fl]], axis=1)
                parts.append((cells, Xs, Vs, Is, vol))
        owner = np.concatenate([p[0] for p in parts])
        Xs = np.concatenate([p[1] for p in parts])
        Vs = np.concatenate([p[2] for p in parts])
        Is = np.concatenate([p[3] for p in parts])
        vol = np.concatenate([p[4] for p in parts])
        return self.simplices_q(owner, M, Xs, Vs, Is, vol)

    def fresh_ids(self, n: int) -> np.ndarray:
        """n vertex ids never used before."""
        self._ids += n
        return np.arange(self._ids - n, self._ids, dtype=np.int64)

    def pole_cells(self, lo: np.ndarray, size: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cells that hold a singular point other than at a corner (closed cell), and which."""
        M = lo.shape[0]
        fan = np.zeros(M, dtype=bool)
        which = np.zeros(M, dtype=np.int64)
        for k, qi in enumerate(self.poles_lattice):
            inside = np.all((lo <= qi) & (qi <= lo + size[:, None]), axis=1)
            corner = np.all((qi == lo) | (qi == lo + size[:, None]), axis=1)
            new = inside & ~corner & ~fan
            fan |= new
            which[new] = k
        return fan, which

    def limits(self, q: np.ndarray, towards: np.ndarray) -> np.ndarray:
        """The fields at singular points q (K, d) as limits from the direction of ``towards``."""
        out = np.full((q.shape[0], len(self.keys)), np.nan)
        todo = np.arange(q.shape[0])
        for eta in NUDGE:
            if todo.size == 0:
                break
            out[todo] = self.call(q[todo] + eta * (towards[todo] - q[todo]))
            todo = todo[np.isnan(out[todo]).any(axis=1)]
        return out

    def simplices_q(
        self, owner: np.ndarray, M: int, X: np.ndarray, V: np.ndarray, ids: np.ndarray, vol: np.ndarray
    ) -> np.ndarray:
        """Q of M cells from their simplices: ``owner`` (m,) cell of each simplex, vertices X
        (m, d + 1, d), values V (m, d + 1, nf), vertex ids (m, d + 1) for shared edges,
        volumes (m,)."""
        q = np.zeros((M, self.nq))
        nm = len(self.means)
        bad = np.isnan(V[:, :, : self.nr]).any(axis=(1, 2))
        np.add.at(q[:, self.nr], owner[bad], vol[bad])
        good = np.flatnonzero(~bad)
        X, V, ids, vol, owner = X[good], V[good], ids[good], vol[good], owner[good]
        for r in range(self.nr):
            f = V[:, :, r]
            rows = np.flatnonzero((f > 0).any(axis=1))
            if rows.size == 0:
                continue
            t = self.simplex_crossings(X[rows], f[rows], ids[rows], r)
            g = owner[rows]
            if r == self.over_col and (nm or self.poles.size):
                v = V[rows][:, :, self.nr :] if nm else None
                vbad = np.isnan(v).any(axis=(1, 2)) if nm else np.zeros(rows.size, dtype=bool)
                if nm:
                    v = np.where(np.isnan(v), 0.0, v)
                frac, vint, pint = clip_simplices(
                    f[rows], v, X[rows] if self.poles.size else None, self.poles if self.poles.size else None, t
                )
                integral = np.zeros((rows.size, nm))
                if nm:
                    integral += vint * vol[rows, None]
                if self.poles.size:
                    integral += pint @ self.strength
                # inside the region with a field unknown: undefined, not zero
                integral[vbad] = 0.0
                np.add.at(q[:, self.nr], g[vbad], frac[vbad] * vol[rows][vbad])
                np.add.at(q[:, self.nr + 1 :], g, integral)
            else:
                frac, _, _ = clip_simplices(f[rows], t=t)
            np.add.at(q[:, r], g, frac * vol[rows])
        return q

    def fix_singular_corners(self, corners: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Corners with a NaN field (singular poses) take the values a little inside the
        cell, towards its centre: the limit of the fields along that direction. Returns the
        corners and which were moved (M, 2^d)."""
        bad = np.isnan(corners).any(axis=2)
        nudged = bad.copy()
        if not bad.any():
            return corners, nudged
        corners = corners.copy()
        centre = X.mean(axis=1, keepdims=True)
        for eta in NUDGE:
            cell, corner = np.nonzero(bad)
            if cell.size == 0:
                break
            pts = X[cell, corner] + eta * (centre[cell, 0] - X[cell, corner])
            corners[cell, corner] = self.call(pts)
            bad = np.isnan(corners).any(axis=2)
        return corners, nudged


@cache
def corner_weights(d: int, mirror: int = 0) -> np.ndarray:
    """(2^d,) w_c: the integral of the piecewise linear interpolant on a cell's Kuhn simplices
    (with ``mirror``) is its volume x sum_c w_c f_c, w_c the number of simplices that hold
    corner c over (d + 1) d!; the weights sum to 1."""
    w = np.zeros(1 << d)
    for s in kuhn_simplices(d, mirror):
        for v in s:
            w[v] += 1.0
    return w / ((d + 1) * math.factorial(d))


@cache
def _face_simplices(d: int, mirror: int = 0) -> tuple[tuple[int, ...], ...]:
    """The (d-1)-simplices of a cell's boundary, as corner indices: its faces cut as the Kuhn
    simplices of the neighbouring cells cut them (4 edges of a square; 12 triangles of a
    cube), so a fan of simplices from an inner point to them conforms to the neighbours."""
    out = set()
    for s in kuhn_simplices(d, mirror):
        for drop in range(d + 1):
            face = tuple(v for k, v in enumerate(s) if k != drop)
            # on the boundary: every corner of the face shares a coordinate bit
            for a in range(d):
                if len({(v >> (d - 1 - a)) & 1 for v in face}) == 1:
                    out.add(face)
    return tuple(sorted(out))


def _det_rows(A: np.ndarray) -> np.ndarray:
    """det of a stack of d x d matrices (m, d, d), d = 2 or 3."""
    if A.shape[-1] == 2:
        return A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
    return np.einsum("mi,mi->m", A[:, 0], np.cross(A[:, 1], A[:, 2]))
