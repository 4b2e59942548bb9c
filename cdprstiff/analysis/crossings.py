"""Where a margin crosses zero on the edges of simplices: root-finding, for ``adaptive``'s estimates."""

from __future__ import annotations

import numpy as np

# a boundary crossing is located to 2e-2 h^2 / (box diagonal) on an edge of length h: well
# below the O(h^2) distance of a curved boundary from its chords in the cell
CROSSING_RTOL = 2e-2
_ROOT_STEPS = 80


class Crossings:
    """The root-finding part of ``adaptive._Adaptive`` (a mixin: ``call`` evaluates the fields)."""

    def simplex_crossings(self, X: np.ndarray, f: np.ndarray, ids: np.ndarray, col: int) -> np.ndarray:
        """Where the margin ``col`` crosses zero on the edges of simplices (m, d + 1, ...).

        Found by root-finding along each edge whose ends differ in sign (``roots``), so that
        a kink or a jump of the margin at the boundary (where columns of different lengths
        are antiparallel, or a column changes sign through zero) is located as well as a
        smooth crossing; an edge shared by simplices (same vertex ids) is solved once.

        Returns t (m, d + 1, d + 1) for ``clip_simplices``: t[:, i, j] the crossing from
        vertex i towards j (NaN where the edge has no sign change).
        """
        m, nv = f.shape
        t = np.full((m, nv, nv), np.nan)
        pos = f > 0  # NaN counts as not inside
        pairs = [(i, j) for i in range(nv) for j in range(i + 1, nv)]
        pi = np.array([i for i, _ in pairs])
        pj = np.array([j for _, j in pairs])
        row, e = np.nonzero(pos[:, pi] != pos[:, pj])
        if row.size == 0:
            return t
        i, j = pi[e], pj[e]
        a, b = ids[row, i], ids[row, j]
        flip = a > b
        ident = np.stack([np.where(flip, b, a), np.where(flip, a, b)], axis=1)
        _, first, inverse = np.unique(ident, axis=0, return_index=True, return_inverse=True)
        r0, i0, j0 = row[first], i[first], j[first]
        f0 = flip[first]
        # solve from the lower id, as every sharer sees it
        ia, ib = np.where(f0, j0, i0), np.where(f0, i0, j0)
        tu = self.roots(X[r0, ia], X[r0, ib], f[r0, ia], f[r0, ib], col)
        tt = tu[inverse.reshape(-1)]
        tij = np.where(flip, 1.0 - tt, tt)
        t[row, i, j] = tij
        t[row, j, i] = 1.0 - tij
        return t

    def roots(self, xa: np.ndarray, xb: np.ndarray, fa: np.ndarray, fb: np.ndarray, col: int) -> np.ndarray:
        """Zero crossings of field ``col`` on segments xa -> xb (E, d) whose end values fa, fb
        differ in sign (> 0 against <= 0): the fraction t from xa, vectorised over segments.

        Illinois regula falsi with a bisection whenever the bracket fails to halve in two
        steps (so a kink or a jump costs no more than bisection); a segment is done when its
        bracket is below the tolerance or the field at the estimate is within it on the
        scale of |fa - fb|. NaN values count as not inside.
        """
        length = np.sqrt(((xb - xa) ** 2).sum(axis=1))
        tol = CROSSING_RTOL * length / self.diagonal
        lo = np.zeros(length.size)
        hi = np.ones(length.size)
        pos_lo = fa > 0
        flo = np.where(np.isnan(fa), -1.0, fa)
        fhi = np.where(np.isnan(fb), -1.0, fb)
        ftol = tol * np.abs(flo - fhi)
        best = np.full(length.size, np.nan)
        # regula falsi weights (halved at the end that stays, the Illinois rule)
        wlo, whi = flo.copy(), fhi.copy()
        last = np.zeros(length.size, dtype=np.int8)  # which end moved last: -1 lo, +1 hi
        width_old = np.full(length.size, 2.0)
        width_older = np.full(length.size, 2.0)
        active = np.flatnonzero(hi - lo > tol)
        for _ in range(_ROOT_STEPS):
            if active.size == 0:
                break
            i = active
            w = hi[i] - lo[i]
            with np.errstate(invalid="ignore", divide="ignore"):
                t = lo[i] + w * wlo[i] / (wlo[i] - whi[i])
            bisect = ~np.isfinite(t) | (t <= lo[i] + 1e-3 * w) | (t >= hi[i] - 1e-3 * w) | (w > 0.5 * width_older[i])
            t = np.where(bisect, lo[i] + 0.5 * w, t)
            fm = self.call(xa[i] + t[:, None] * (xb[i] - xa[i]))[:, col]
            same_as_lo = (fm > 0) == pos_lo[i]
            close = np.abs(fm) <= ftol[i]  # NaN: not close
            best[i[close]] = t[close]
            fm = np.where(np.isnan(fm), -abs(np.nan_to_num(flo[i])) - 1.0, fm)  # NaN: not inside
            # the end on fm's side moves to t
            j, k = i[same_as_lo], i[~same_as_lo]
            lo[j], flo[j], wlo[j] = t[same_as_lo], fm[same_as_lo], fm[same_as_lo]
            whi[j] = np.where(last[j] == -1, 0.5 * whi[j], whi[j])
            hi[k], fhi[k], whi[k] = t[~same_as_lo], fm[~same_as_lo], fm[~same_as_lo]
            wlo[k] = np.where(last[k] == 1, 0.5 * wlo[k], wlo[k])
            last[j], last[k] = -1, 1
            width_older[i], width_old[i] = width_old[i], hi[i] - lo[i]
            active = i[(hi[i] - lo[i] > tol[i]) & ~close]
        return np.where(np.isnan(best), 0.5 * (lo + hi), best)
