"""The families of ``adaptive``: dyadic lattices, refinement, and the statistics with their errors.

A family is a cell (the parent) whose 2^d children have been evaluated: its 3^d half-lattice of
samples, the parent's estimate (coarse), the children's (fine) and the largest change of the
children's sum under a mirrored Kuhn split. The families tile the box; refining one replaces it
by its children's families (5^d - 3^d new samples).
"""

from __future__ import annotations

import math
from functools import cache
from itertools import product

import numpy as np

HIDDEN = 2.0  # a margin within this many times its deviation from linear may hide a zero
SEARCH_LEVELS = 4  # hidden zeros are looked for in cells down to the base size / 2^4

# mirrors of the Kuhn split (corner-index bit masks): with the split itself they hold every main
# diagonal of the cell (so a corner of the region on the diagonal from a sample is cut exactly
# by one of them) and flip every face orientation's diagonal at least once
_MIRRORS = {2: (1,), 3: (4, 2, 1)}


@cache
def lattice_tables(d: int):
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


class Families:
    """The family part of ``adaptive._Adaptive`` (a mixin: ``cells_q`` estimates cells)."""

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
