"""Adaptive integration of workspace statistics over a box of positions, with honest error bars.

The method (d = 2 or 3, any evaluator given as a callback):

- **Cells and families.** The box is cut into a base grid of cells, each refined by halving
  every axis. A *family* is a cell (the parent) whose 2^d children have been evaluated; the
  families tile the box. Every field is sampled at the corners of every cell (the parent's
  3^d half-lattice per family), on a dyadic lattice, so each refinement costs 5^d - 3^d new
  points per family (16 in the plane).
- **Estimates per cell** are exact for the piecewise linear interpolant on the cell's Kuhn
  simplices (``clip_simplices``): the volume of {margin > 0} for each workspace, and the
  integrals of the fields over the region of the ``over`` margin (the WCW). Where an edge's
  ends differ in sign, the zero crossing is found by root-finding of the margin along the
  edge (``roots``), so a kink or a jump of the margin at a boundary costs nothing.
- **Singular points.** Fields that grow like c / |x - q| near known points q (lambda_max of
  k = EA/l at the anchor of a cable with no passive length) are split: the evaluator's value
  minus sum_j c_j / |x - q_j| is bounded and is interpolated; the singular part is integrated
  exactly over the same clipped simplices (``inv_r_simplices``). A cell that holds a singular
  point (with or without strengths: anchors, points where a column vanishes) other than at a
  corner is fanned into simplices from it, so that a workspace's apex there is not cut off
  by chords. Where a sample falls on a singular point (NaN), each cell or simplex takes the
  value at a point 1e-6 of its size inside, the limit of the fields from its side.
- **Error estimate.** A family's error is the larger of |coarse - fine| (its parent's
  estimate against the sum of its children's) and |fine - fine cut along other diagonals|
  (mirrored Kuhn splits: a boundary detail that sits at the same place relative to a
  sample at both levels, such as a corner of a region, makes coarse and fine agree). The
  result is the sum of the children's estimates, so for a method of order 2 its error is
  about |coarse - fine| / 3; adding absolute values over families (which ignores
  cancellation between them) makes the bar conservative once more. A mean I / A changes
  with a family by (dI - mean dA) / A. A family whose samples of a margin show no sign change
  but come near zero compared with their deviation from linear (``suspicious``) counts its
  whole volume as unknown, down to SEARCH_LEVELS below the base. Families are refined,
  largest contributions first, until every statistic's error is below rtol x |value|.
- **Limits.** A feature of a region thinner than the lattice (a sliver, neck or cusp narrower
  than the base cell / 2^SEARCH_LEVELS) can be missed entirely: the error bars are honest
  for what the lattice resolves; raise ``base`` for such robots.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from functools import cache
from itertools import product

import numpy as np

from .simplices import clip_simplices, kuhn_simplices

Evaluator = Callable[[np.ndarray], Mapping[str, np.ndarray]]

DEFAULT_BASE = {2: 64, 3: 16}  # base cells along the longest axis of the box
NUDGE = (1e-6, 1e-3)  # fractions of a cell's half-diagonal to step off a singular corner
HIDDEN = 2.0  # a margin within this many times its deviation from linear may hide a zero
SEARCH_LEVELS = 4  # hidden zeros are looked for in cells down to the base size / 2^4
# a boundary crossing is located to 2e-2 h^2 / (box diagonal) on an edge of length h: well
# below the O(h^2) distance of a curved boundary from its chords in the cell
CROSSING_RTOL = 2e-2
_ROOT_STEPS = 80
_PARALLEL_MIN = 20000  # points worth sending to the worker processes


@dataclass(frozen=True)
class Singularity:
    """A point near which fields are singular: ``field ~ strengths[field] / |x - position|``.

    position : tuple of d floats [m]
    strengths : dict of field name -> c [field units x m]
        Fields whose singular part is subtracted and integrated exactly; a position without
        strengths only says that the fields are discontinuous there.
    """

    position: tuple[float, ...]
    strengths: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Estimate:
    """A statistic as value +- error."""

    value: float
    error: float

    def contains(self, other: float) -> bool:
        """Whether ``other`` lies within the error bar."""
        if math.isnan(self.value):
            return math.isnan(other)
        return abs(other - self.value) <= self.error


@dataclass(frozen=True)
class Integration:
    """What ``integrate`` found and what it took.

    stats : dict of name -> Estimate
        ``<region>_coverage`` (fraction of the box) for every region and ``mean_<field>``
        (integral over the ``over`` region / its volume) for every field.
    converged : bool
        Every error within its tolerance (False: the point budget or the finest level ran out).
    points : int
        Evaluator calls, counted in points (lattice points, root-finding, singular limits).
    levels : int
        Deepest refinement below the base grid.
    iterations : int
        Refinement passes.
    families : int
        Cells whose children are the final estimate.
    seconds : float
        Wall time.
    base : tuple of d int
        Base cells along each axis.
    box : tuple of d (lo, hi)
        The box [m], in the order of the point coordinates.
    """

    stats: dict[str, Estimate]
    rtol: float
    converged: bool
    points: int
    levels: int
    iterations: int
    families: int
    seconds: float
    base: tuple[int, ...]
    box: tuple[tuple[float, float], ...]
    volume: float  # the box's [m^d]


@cache
def _tables(d: int):
    """Index tables of the dyadic lattices (multi-indices slowest axis first)."""

    def flat(j, base):
        return sum(int(x) * base ** (d - 1 - a) for a, x in enumerate(j))

    bits = list(product((0, 1), repeat=d))  # corner c <-> bits[c], as in kuhn_simplices
    parent = np.array([flat([2 * b for b in o], 3) for o in bits])
    children = np.array([[flat([oc[a] + o[a] for a in range(d)], 3) for o in bits] for oc in bits])
    lat5 = list(product(range(5), repeat=d))
    known5 = np.array([flat([2 * x for x in j], 5) for j in product(range(3), repeat=d)])
    new5 = np.array([flat(j, 5) for j in lat5 if any(x % 2 for x in j)])
    new5_offsets = np.array([j for j in lat5 if any(x % 2 for x in j)], dtype=np.int64)
    lat3 = list(product(range(3), repeat=d))
    child5 = np.array([[flat([2 * oc[a] + k[a] for a in range(d)], 5) for k in lat3] for oc in bits])
    lat3_offsets = np.array(list(product(range(3), repeat=d)), dtype=np.int64)
    # multilinear interpolation of the parent's corners at its 3^d half-lattice points
    weights = {0: (1.0, 0.0), 1: (0.5, 0.5), 2: (0.0, 1.0)}
    interp = np.array([[math.prod(weights[int(j[a])][o[a]] for a in range(d)) for o in bits] for j in lat3_offsets])
    return {
        "interp": interp,
        "bits": np.array(bits, dtype=np.int64),
        "parent": parent,
        "children": children,
        "known5": known5,
        "new5": new5,
        "new5_offsets": new5_offsets,
        "child5": child5,
        "lat3_offsets": lat3_offsets,
    }


class _Adaptive:
    """The state of one integration (see the module docstring)."""

    def __init__(self, evaluate, box, regions, means, over, singular, base, max_level, workers):
        self.evaluate_fn = evaluate
        self.lo = np.array([b[0] for b in box], dtype=float)
        self.hi = np.array([b[1] for b in box], dtype=float)
        self.d = d = self.lo.size
        self.regions = dict(regions)
        self.region_names = list(self.regions)
        self.means = list(means)
        self.over = over
        self.keys = [self.regions[r] for r in self.region_names] + self.means
        self.over_col = self.region_names.index(over)
        self.nr = len(self.region_names)
        # Q = [volume of each region, undefined volume, integral of each mean field]
        self.nq = self.nr + 1 + len(self.means)
        self.poles = np.array([s.position for s in singular if s.strengths], dtype=float).reshape(-1, d)
        self.poles_all = np.array([s.position for s in singular], dtype=float).reshape(-1, d)
        self.strength = np.array(
            [[s.strengths.get(k, 0.0) for k in self.means] for s in singular if s.strengths], dtype=float
        ).reshape(len(self.poles), len(self.means))
        ext = self.hi - self.lo
        self.base = np.maximum(1, np.round(base * ext / ext.max())).astype(np.int64)
        limit = {2: 30, 3: 20}[d]  # lattice coordinates of every axis within 2^limit: keys fit int64
        top = math.floor(math.log2((1 << limit) / int(self.base.max())))
        self.L = min(max_level + 2, top) if max_level is not None else top
        self.max_level = self.L - 2  # a family's parent level: its grandchildren sit on the lattice
        self.scale = self.base * (1 << self.L)  # lattice units per box
        self.unit = ext / self.scale
        self.volume = float(np.prod(ext))
        self.diagonal = float(np.sqrt((ext**2).sum()))
        # singular points in lattice units, those in the closed box only
        inbox = np.all((self.poles_all >= self.lo) & (self.poles_all <= self.hi), axis=1)
        self.poles_all = self.poles_all[inbox]
        self.poles_lattice = (self.poles_all - self.lo) / self.unit
        self.points = 0
        self._ids = 0
        self.pool = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None
        self.workers = workers
        self.T = _tables(d)

    # ------------------------------------------------------------------ evaluation

    def physical(self, ints: np.ndarray) -> np.ndarray:
        """Lattice coordinates (..., d) -> positions [m] (the box's far faces exactly at hi)."""
        return self.lo + (self.hi - self.lo) * (ints / self.scale)

    def call(self, pts: np.ndarray) -> np.ndarray:
        """Evaluate at positions (P, d): fields in ``keys`` order (P, nf), the singular parts
        taken off the mean fields."""
        self.points += pts.shape[0]
        if pts.shape[0] == 0:
            return np.zeros((0, len(self.keys)))
        if self.pool is not None and pts.shape[0] >= _PARALLEL_MIN:
            parts = np.array_split(pts, self.workers)
            results = list(self.pool.map(self.evaluate_fn, parts))
            out = {k: np.concatenate([np.asarray(r[k], dtype=float).reshape(-1) for r in results]) for k in self.keys}
        else:
            res = self.evaluate_fn(pts)
            out = {k: np.asarray(res[k], dtype=float).reshape(-1) for k in self.keys}
        vals = np.stack([out[k] for k in self.keys], axis=1)
        if self.poles.size:
            for q, c in zip(self.poles, self.strength, strict=True):
                r = np.sqrt(((pts - q) ** 2).sum(axis=1))
                with np.errstate(divide="ignore", invalid="ignore"):  # r = 0: the pole itself, NaN anyway
                    vals[:, self.nr :] -= (1.0 / r)[:, None] * c[None, :]
        return vals

    def call_lattice(self, ints: np.ndarray) -> np.ndarray:
        """Evaluate at lattice points (P, d), each distinct point once."""
        _, first, inverse = np.unique(self.lattice_keys(ints), return_index=True, return_inverse=True)
        vals = self.call(self.physical(ints[first]))
        return vals[inverse.reshape(-1)]

    # ------------------------------------------------------------------ cell estimates

    def cells_q(self, corners: np.ndarray, lo: np.ndarray, size: np.ndarray, mirror: int = 0) -> np.ndarray:
        """Estimates Q (M, nq) of cells from their corner values (M, 2^d, nf), lattice lower
        corners (M, d) and sizes (M,) in lattice units; ``mirror``: with a mirrored split.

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

    def lattice_keys(self, ints: np.ndarray) -> np.ndarray:
        """One int64 per lattice point (..., d) -> (...)."""
        keys = np.zeros(ints.shape[:-1], dtype=np.int64)
        for a in range(self.d):
            keys = keys * (int(self.scale[a]) + 1) + ints[..., a]
        return keys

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

    # ------------------------------------------------------------------ families

    def children_q(self, lat: np.ndarray, lo: np.ndarray, level: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Q of the 2^d children of families (F, 2^d, nq) from their 3^d lattices, and, per
        component, the largest change of the children's sum under a mirrored split (F, nq)."""
        F = lat.shape[0]
        nc = 1 << self.d
        child_size = (np.int64(1) << (self.L - level - 1)).astype(np.int64)
        corners = lat[:, self.T["children"], :].reshape(F * nc, nc, -1)  # (F 2^d children, 2^d corners, nf)
        clo = (lo[:, None, :] + child_size[:, None, None] * self.T["bits"][None, :, :]).reshape(F * nc, self.d)
        sizes = np.repeat(child_size, nc)
        q = self.cells_q(corners, clo, sizes).reshape(F, nc, self.nq)
        fine = q.sum(axis=1)
        split = np.zeros_like(fine)
        for mirror in _MIRRORS[self.d]:
            alt = self.cells_q(corners, clo, sizes, mirror=mirror).reshape(F, nc, self.nq).sum(axis=1) - fine
            split = np.where(np.abs(alt) > np.abs(split), alt, split)
        return q, split

    def start(self):
        """The base grid's families: every base cell with its children evaluated."""
        d = self.d
        axes = [np.arange(2 * int(n) + 1, dtype=np.int64) * (np.int64(1) << (self.L - 1)) for n in self.base]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, d)
        vals = self.call(self.physical(grid)).reshape(*[a.size for a in axes], -1)
        cells = np.stack(np.meshgrid(*[np.arange(int(n)) for n in self.base], indexing="ij"), axis=-1).reshape(-1, d)
        lat_idx = 2 * cells[:, None, :] + self.T["lat3_offsets"][None, :, :]  # (F, 3^d, d)
        lat = vals[tuple(lat_idx[..., a] for a in range(d))]  # (F, 3^d, nf)
        lo = cells * (np.int64(1) << self.L)
        level = np.zeros(cells.shape[0], dtype=np.int64)
        parent_corners = lat[:, self.T["parent"], :]
        qc = self.cells_q(parent_corners, lo, np.full(cells.shape[0], np.int64(1) << self.L))
        qch, split = self.children_q(lat, lo, level)
        self.lo_f, self.level_f, self.lat_f, self.qc_f, self.qch_f, self.split_f = lo, level, lat, qc, qch, split

    def refine(self, sel: np.ndarray) -> None:
        """Replace the families ``sel`` by their children's families."""
        d, nc, T = self.d, 1 << self.d, self.T
        lo, level, lat, qch = self.lo_f[sel], self.level_f[sel], self.lat_f[sel], self.qch_f[sel]
        F = sel.size
        quarter = (np.int64(1) << (self.L - level - 2)).astype(np.int64)
        lat5 = np.empty((F, 5**d, lat.shape[2]))
        lat5[:, T["known5"], :] = lat
        new_pts = lo[:, None, :] + quarter[:, None, None] * T["new5_offsets"][None, :, :]
        lat5[:, T["new5"], :] = self.call_lattice(new_pts.reshape(-1, d)).reshape(F, T["new5"].size, -1)
        half = quarter * 2
        new_lo = lo[:, None, :] + half[:, None, None] * T["bits"][None, :, :]  # (F, 2^d, d)
        new_lat = lat5[:, T["child5"], :]  # (F, 2^d, 3^d, nf)
        new_level = np.repeat(level + 1, nc)
        new_lo = new_lo.reshape(F * nc, d)
        new_lat = new_lat.reshape(F * nc, 3**d, -1)
        new_qch, new_split = self.children_q(new_lat, new_lo, new_level)
        keep = np.ones(self.lo_f.shape[0], dtype=bool)
        keep[sel] = False
        self.lo_f = np.concatenate([self.lo_f[keep], new_lo])
        self.level_f = np.concatenate([self.level_f[keep], new_level])
        self.lat_f = np.concatenate([self.lat_f[keep], new_lat])
        self.qc_f = np.concatenate([self.qc_f[keep], qch.reshape(F * nc, self.nq)])
        self.qch_f = np.concatenate([self.qch_f[keep], new_qch])
        self.split_f = np.concatenate([self.split_f[keep], new_split])

    # ------------------------------------------------------------------ statistics

    def suspicious(self) -> np.ndarray:
        """Families (F, nr) where a region's margin may hide a zero the lattice does not show.

        No sign change among the family's 3^d samples, but the margin comes within HIDDEN
        times its deviation from the parent's multilinear interpolant of zero (or a sample
        is NaN): the linear picture is not to be trusted at the scale of the margin's
        distance to zero there, as beside a sliver, a neck or a cusp of the region thinner
        than the lattice, or at a point where the margin is discontinuous. Only in families
        less than SEARCH_LEVELS below the base: a margin that touches zero without crossing
        (a line where two columns are parallel) looks the same at every scale, and a feature
        thinner than the base cell / 2^SEARCH_LEVELS is not looked for.
        """
        m = self.lat_f[:, :, : self.nr]  # (F, 3^d, nr)
        corners = m[:, self.T["parent"], :]
        dev = np.abs(m - np.einsum("jc,fcr->fjr", self.T["interp"], corners)).max(axis=1)
        pos = (m > 0).any(axis=1)
        neg = (m <= 0).any(axis=1)
        nan = np.isnan(m).any(axis=1)
        a = np.abs(m)
        with np.errstate(invalid="ignore"):
            # samples at a zero of rounding size are on the boundary, which the estimates
            # see; the question is whether a zero hides between samples
            tiny = 1e-9 * np.nanmax(a, axis=1, keepdims=True)
            off = np.where(a > tiny, a, np.inf)
            near = np.nanmin(off, axis=1) < HIDDEN * dev
        shallow = (self.level_f < SEARCH_LEVELS)[:, None]
        return shallow & ((~(pos & neg) & near) | nan)

    def statistics(self):
        """Values, per-family error contributions (F, n_stats) and names of the statistics.

        A family contributes the larger of |coarse - fine| and |fine - fine with the mirrored
        split| of its estimates (for a mean, of the mean's numerator), or, where a region's margin
        is ``suspicious``, the whole volume of its cell to that region (the unseen part can
        be anywhere in it) until refinement resolves it.
        """
        fine = self.qch_f.sum(axis=1)  # (F, nq)
        # the larger of coarse - fine and fine with other diagonals - fine: the second
        # sees a boundary detail that sits at the same place relative to a lattice point at
        # both levels (a corner of the region near a sample), where coarse and fine agree
        delta_c = self.qc_f - fine
        delta_s = self.split_f
        delta = np.where(np.abs(delta_s) > np.abs(delta_c), delta_s, delta_c)
        total = fine.sum(axis=0)
        undefined = fine[:, self.nr]
        cell = np.prod(self.unit) * (2.0 ** (self.L - self.level_f)) ** self.d
        hidden = np.where(self.suspicious(), cell[:, None], 0.0)  # (F, nr)
        names, values, contrib = [], [], []
        for r, name in enumerate(self.region_names):
            names.append(f"{name}_coverage")
            values.append(total[r] / self.volume)
            contrib.append((np.maximum(np.abs(delta[:, r]), hidden[:, r]) + undefined) / self.volume)
        area = total[self.over_col]
        for k, name in enumerate(self.means):
            names.append(f"mean_{name}")
            col = self.nr + 1 + k
            if area > 0:
                mean = total[col] / area
                # a family moves the mean by (dI - mean dA) / A; an unknown volume could hold
                # values as large as the family's largest
                big = np.nanmax(np.abs(self.lat_f[:, :, self.nr + k]), axis=1, initial=0.0)
                big = np.where(np.isfinite(big), big, 0.0)
                unknown = undefined + hidden[:, self.over_col]
                values.append(mean)
                contrib.append(
                    (np.abs(delta[:, col] - mean * delta[:, self.over_col]) + unknown * (abs(mean) + big)) / area
                )
            else:
                values.append(math.nan)
                contrib.append(np.zeros(fine.shape[0]))
        return names, np.array(values), np.stack(contrib, axis=1)


# mirrors of the Kuhn split (corner-index bit masks): with the split itself they hold every main
# diagonal of the cell (so a corner of the region on the diagonal from a sample is cut exactly
# by one of them) and flip every face orientation's diagonal at least once
_MIRRORS = {2: (1,), 3: (4, 2, 1)}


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


def _run(state: _Adaptive, rtol: float, atol: float, max_points: int):
    """Refine until every statistic meets its tolerance (or the budget or the lattice ends)."""
    state.start()
    iterations = 0
    while True:
        names, values, contrib = state.statistics()
        errors = contrib.sum(axis=0)
        targets = np.where(
            [n.endswith("_coverage") for n in names],
            np.maximum(rtol * np.abs(values), atol),
            rtol * np.abs(np.nan_to_num(values)),
        )
        todo = errors > targets
        converged = not todo.any()
        if converged or state.points >= max_points:
            break
        refinable = state.level_f < state.max_level
        marked = np.zeros(refinable.size, dtype=bool)
        for s in np.flatnonzero(todo):
            c = np.where(refinable, contrib[:, s], 0.0)
            order = np.argsort(-c, kind="stable")
            # the largest contributions first, until what is left is half the target
            left = errors[s] - np.cumsum(c[order])
            n_mark = int(np.searchsorted(-left, -0.5 * targets[s])) + 1
            marked[order[: min(n_mark, order.size)]] = True
        marked &= refinable
        if not marked.any():
            break
        state.refine(np.flatnonzero(marked))
        iterations += 1
    return names, values, errors, converged, iterations


def integrate(
    evaluate: Evaluator,
    box: Sequence[tuple[float, float]],
    *,
    regions: Mapping[str, str] | None = None,
    means: Sequence[str] = ("lambda_min", "lambda_max", "ratio"),
    over: str = "wcw",
    singular: Sequence[Singularity] = (),
    rtol: float = 1e-3,
    atol: float = 1e-9,
    base: int | None = None,
    max_level: int | None = None,
    max_points: int = 50_000_000,
    workers: int = 1,
) -> Integration:
    """Coverages of workspaces and means of fields over one of them, adaptively, with error bars.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(points)`` with points of shape (P, d) [m] returns a mapping from names to
        arrays of shape (P,): the margins named in ``regions`` (> 0 inside; continuous, e.g.
        ``wcw_margin``, the capacity margin) and the fields in ``means``; NaN at singular
        poses. It must be picklable when ``workers`` > 1.
    box : sequence of d (lo, hi) pairs [m]
        The box of positions (d = 2 or 3) in the order of the point coordinates (x, y[, z]),
        e.g. a robot's grid extent.
    regions : dict of region name -> margin name
        Default ``{"wcw": "wcw_margin", "wfw": "wfw_margin"}``.
    means : sequence of field names
        Fields whose mean over the region ``over`` is wanted.
    over : str
        The region of the means (a key of ``regions``).
    singular : sequence of Singularity
        Known singular points (anchors); see the module docstring.
    rtol : float
        Relative tolerance of every statistic (the error bar of each is below rtol x |value|
        when ``converged``).
    atol : float
        Absolute tolerance of the coverages (a floor for empty or tiny regions).
    base : int
        Base cells along the box's longest axis (default 64 in the plane, 16 in space).
    max_level : int
        Deepest refinement below the base grid (default: as deep as the lattice allows).
    max_points : int
        Evaluation budget; beyond it the result is returned with ``converged`` False.
    workers : int
        Processes that share the evaluations (1: in-process).

    Returns
    -------
    Integration
    """
    box = tuple((float(a), float(b)) for a, b in box)
    d = len(box)
    if d not in (2, 3):
        raise ValueError(f"a box of dimension {d}: only 2 and 3")
    if any(not (b > a) for a, b in box):
        raise ValueError(f"empty box {box}")
    if not (0 < rtol < 1):
        raise ValueError(f"rtol must lie in (0, 1), got {rtol}")
    regions = dict(regions) if regions is not None else {"wcw": "wcw_margin", "wfw": "wfw_margin"}
    if over not in regions:
        raise ValueError(f"over={over!r} is not one of the regions {list(regions)}")
    from ..options import check_workers

    workers = check_workers(workers)  # CdprError beyond the documented bound: a pool of that many forks
    t0 = time.perf_counter()
    state = _Adaptive(evaluate, box, regions, means, over, singular, base or DEFAULT_BASE[d], max_level, workers)
    try:
        names, values, errors, converged, iterations = _run(state, rtol, atol, max_points)
    finally:
        if state.pool is not None:
            state.pool.shutdown()
    stats = {n: Estimate(float(v), float(e)) for n, v, e in zip(names, values, errors, strict=True)}
    return Integration(
        stats=stats,
        rtol=rtol,
        converged=bool(converged),
        points=int(state.points),
        levels=int(state.level_f.max()) + 1,
        iterations=iterations,
        families=int(state.level_f.size),
        seconds=time.perf_counter() - t0,
        base=tuple(int(n) for n in state.base),
        box=box,
        volume=state.volume,
    )
