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
  value at a point 1e-6 of its size inside, the limit of the fields from its side
  (``cells.NUDGE``).
- **Error estimate.** A family's error is the larger of |coarse - fine| (its parent's
  estimate against the sum of its children's) and |fine - fine cut along other diagonals|
  (mirrored Kuhn splits: a boundary detail that sits at the same place relative to a
  sample at both levels, such as a corner of a region, makes coarse and fine agree). The
  result is the sum of the children's estimates, so for a method of order 2 its error is
  about |coarse - fine| / 3; adding absolute values over families (which ignores
  cancellation between them) makes the bar conservative once more. A mean I / A changes
  with a family by (dI - mean dA) / A. A family whose samples of a margin show no sign change
  but come near zero compared with their deviation from linear (``suspicious``) counts its
  whole volume as unknown, down to ``families.SEARCH_LEVELS`` below the base. Families are
  refined, largest contributions first, until every statistic's error is below rtol x |value|.
- **Limits.** A feature of a region thinner than the lattice (a sliver, neck or cusp narrower
  than the base cell / 2^SEARCH_LEVELS) can be missed entirely: the error bars are honest
  for what the lattice resolves; raise ``base`` for such robots.
- **Coordinates.** The box's axes need not be lengths: a planar rigid body's orientation phi
  [rad] is a third axis like z. ``base`` then gives the cells along each axis.

The parts: this module holds the evaluations and the refinement loop; ``cells`` the cell
estimates, ``crossings`` the boundary crossings, ``families`` the lattice, the families and
the statistics with their errors.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from .cells import CellEstimates
from .crossings import Crossings
from .families import Families, lattice_tables

Evaluator = Callable[[np.ndarray], Mapping[str, np.ndarray]]

DEFAULT_BASE = {2: 64, 3: 16}  # base cells along the longest axis of the box
_PARALLEL_MIN = 20000  # points worth sending to the worker processes
ROUNDING = 1e-11  # relative rounding of a statistic summed over up to ~1e6 cells: the smallest error bar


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
        The box [m; rad for an angle], in the order of the point coordinates.
    volume : float
        The box's [the product of the axes' units].
    axes : tuple of d str
        The coordinates' names (``integrate``'s ``axes``; default x, y[, z]).
    fixed : tuple of (name, value)
        Coordinates of the pose held fixed, not integrated over (a rigid body's orientation:
        ("phi", 0.0), or ("roll", ...), ("pitch", ...), ("yaw", ...) [rad]); empty otherwise.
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
    volume: float
    axes: tuple[str, ...] = ()
    fixed: tuple[tuple[str, float], ...] = ()


class _Adaptive(Families, CellEstimates, Crossings):
    """The state of one integration (see the module docstring): the evaluations here, the cell
    estimates in ``cells`` and ``crossings``, the families and statistics in ``families``."""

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
        if np.ndim(base):  # cells along each axis
            self.base = np.maximum(1, np.asarray(base)).astype(np.int64)
        else:  # along the longest axis, the others in proportion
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
        self.T = lattice_tables(d)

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

    def lattice_keys(self, ints: np.ndarray) -> np.ndarray:
        """One int64 per lattice point (..., d) -> (...)."""
        keys = np.zeros(ints.shape[:-1], dtype=np.int64)
        for a in range(self.d):
            keys = keys * (int(self.scale[a]) + 1) + ints[..., a]
        return keys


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
    base: int | Sequence[int] | None = None,
    axes: Sequence[str] | None = None,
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
        The box of poses (d = 2 or 3) in the order of the point coordinates (x, y[, z], or
        x, y, phi), e.g. a robot's grid extent.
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
    base : int or sequence of d int
        Base cells along the box's longest axis, the others in proportion (default 64 in the
        plane, 16 in space); or the cells along each axis (for axes of different units).
    axes : sequence of d str
        Names of the coordinates, for the result (default "x", "y"[, "z"]).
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
    axes = tuple(axes) if axes is not None else ("x", "y", "z")[:d]
    if len(axes) != d:
        raise ValueError(f"{len(axes)} axis names {axes} for a box of dimension {d}")
    if np.ndim(base) and (len(base) != d or min(base) < 1):
        raise ValueError(f"base {tuple(base)}: {d} cell counts of at least 1, one per axis")
    if not (0 < rtol < 1):
        raise ValueError(f"rtol must lie in (0, 1), got {rtol}")
    regions = dict(regions) if regions is not None else {"wcw": "wcw_margin", "wfw": "wfw_margin"}
    if over not in regions:
        raise ValueError(f"over={over!r} is not one of the regions {list(regions)}")
    from ..options import check_workers

    workers = check_workers(workers)  # CdprError beyond the documented bound: a pool of that many forks
    t0 = time.perf_counter()
    if base is None or (not np.ndim(base) and not base):
        base = DEFAULT_BASE[d]
    state = _Adaptive(evaluate, box, regions, means, over, singular, base, max_level, workers)
    try:
        names, values, errors, converged, iterations = _run(state, rtol, atol, max_points)
    finally:
        if state.pool is not None:
            state.pool.shutdown()
    stats = {}
    for n, v, e in zip(names, values, errors, strict=True):
        if n.endswith("_coverage"):  # a fraction of the box, whatever the rounding of its sum
            v = min(max(float(v), 0.0), 1.0)
        # no bar below the rounding of the sums over the cells
        stats[n] = Estimate(float(v), max(float(e), ROUNDING * abs(float(v))))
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
        axes=axes,
    )
