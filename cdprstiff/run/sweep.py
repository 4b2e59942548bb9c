"""Grid -> chunks of whole rows -> an executor -> results streamed into the store."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np

from ..kernels.compiled import evaluate_rows as kernel_rows
from ..kernels.compiled import warm_up
from ..kernels.fields import FIELDS, SPECS, Options, empty_fields, evaluate_options
from ..kernels.kinematics import Geometry, geometry_from_robot
from ..robot.schema import Robot
from .executors import default_workers, run_dask, run_local

__all__ = ["default_workers", "evaluate_rows", "iter_chunks", "plan_chunks", "run_sweep"]

DEFAULT_CHUNK = 65536  # grid points per task
SOLVER_CHUNK = 2048  # at most this many per task when every point costs an LP or QP (about 0.5 s)
_BLOCK = 15000  # grid points per kernel call: arrays under 128 KiB stay off mmap and in cache
STAT_FIELDS = ("lambda_min", "lambda_max", "ratio")


@dataclass
class Chunk:
    """Rows r0:r1 of the grid, every field (shape (r1 - r0, nx)), and per-row statistics."""

    r0: int
    r1: int
    fields: dict[str, np.ndarray]
    n_wcw: np.ndarray  # (rows,) int64
    n_wfw: np.ndarray  # (rows,) int64
    sums: dict[str, np.ndarray]  # (rows,) sums over the WCW points of each row
    counts: dict[str, np.ndarray] = field(default_factory=dict)  # (rows,) int64, with Options


def rows_per_chunk(nx: int, chunk_size: int) -> int:
    """Whole rows in a chunk of about ``chunk_size`` points (at least one)."""
    return max(1, chunk_size // nx)


def plan_chunks(ny: int, nx: int, chunk_size: int, rows: int | None = None) -> list[tuple[int, int]]:
    """Row ranges of ``rows`` rows (default: about ``chunk_size`` points) each."""
    rows = rows or rows_per_chunk(nx, chunk_size)
    return [(r0, min(r0 + rows, ny)) for r0 in range(0, ny, rows)]


def evaluate_rows(
    geom: Geometry,
    xs: np.ndarray,
    ys: np.ndarray,
    r0: int,
    r1: int,
    out: dict[str, np.ndarray] | None = None,
    *,
    options: Options | None = None,
    solvers=None,
) -> Chunk:
    """Evaluate grid rows r0:r1 (``xs`` shape (nx,), ``ys`` shape (ny,), both [m]).

    ``out``, if given, holds arrays of shape (>= r1 - r0, nx) to write the fields into.
    ``options`` other than the default need their ``solvers`` (``Options.solver_set``).
    """
    if options is not None and not options.plain:
        return _evaluate_rows_options(geom, xs, ys, r0, r1, out, options, solvers)
    nx = xs.size
    rows = r1 - r0
    if out is None:
        out = empty_fields((rows, nx))
    fields = {name: out[name][:rows] for name in FIELDS}
    kernel_rows(geom, xs, {"y": ys[r0:r1]}, fields)  # compiled, tiles in reused buffers
    return _chunk(r0, r1, fields, fields["wcw"].view(bool))


def _chunk(r0: int, r1: int, fields: dict[str, np.ndarray], mask: np.ndarray, counts: dict | None = None) -> Chunk:
    """A Chunk with its per-row statistics; the stiffness means run over the points of ``mask``."""
    # Per-row sums: a row's sum does not depend on how rows are chunked, so the final
    # statistics (an exact fsum over rows) are bitwise the same for any chunk size.
    return Chunk(
        r0=r0,
        r1=r1,
        fields=fields,
        n_wcw=np.count_nonzero(fields["wcw"], axis=1),
        n_wfw=np.count_nonzero(fields["wfw"], axis=1),
        sums={name: np.where(mask, fields[name], 0.0).sum(axis=1) for name in STAT_FIELDS},
        counts={k: v.astype(np.int64) for k, v in (counts or {}).items()},
    )


def _evaluate_rows_options(geom, xs, ys, r0, r1, out, options: Options, solvers) -> Chunk:
    """``evaluate_rows`` with LP wrench feasibility and/or the full model (``evaluate_options``).

    The statistics' sums run over the WCW points, and with the full model over the WCW
    points that have feasible tensions (the others have no stiffness).
    """
    nx = xs.size
    rows = r1 - r0
    specs = options.specs(geom.n_cables)
    if out is None:
        out = {name: np.empty((rows, nx, *s.extra), dtype=s.dtype) for name, s in specs.items()}
    fields = {name: out[name][:rows] for name in specs}
    step = max(1, _BLOCK // nx)
    px = xs[None, :]
    for b0 in range(0, rows, step):
        b1 = min(b0 + step, rows)
        block = {name: v[b0:b1] for name, v in fields.items()}
        evaluate_options(geom, px, ys[r0 + b0 : r0 + b1, None], options, solvers, block)
    wcw = fields["wcw"].view(bool)
    mask = wcw & fields["tension_feasible"].view(bool) if options.model == "full" else wcw
    unsolved = fields["unsolved"]
    counts = {"n_mean": np.count_nonzero(mask, axis=1)}
    if options.wfw_method == "lp":
        counts["n_lp_unsolved"] = np.count_nonzero(unsolved & 1, axis=1)
        counts["n_wfw_exact"] = np.count_nonzero(fields["wfw_margin"] >= 0.0, axis=1)
    if options.model == "full":
        counts["n_qp_unsolved"] = np.count_nonzero(unsolved & 2, axis=1)
        counts["n_tension_feasible"] = np.count_nonzero(fields["tension_feasible"], axis=1)
    return _chunk(r0, r1, fields, mask, counts)


def count_keys(options: Options | None) -> tuple[str, ...]:
    """The per-row counts that chunks of a sweep with ``options`` carry (none by default)."""
    if options is None or options.plain:
        return ()
    keys = ["n_mean"]
    if options.wfw_method == "lp":
        keys += ["n_lp_unsolved", "n_wfw_exact"]
    if options.model == "full":
        keys += ["n_qp_unsolved", "n_tension_feasible"]
    return tuple(keys)


class Statistics:
    """Accumulates per-row statistics; the summary of the paper's Tables 3 and 4.

    ``counts`` names further per-row counts (``count_keys``); the summary then holds their
    totals, means are over the ``n_mean`` points, and ``n_wfw_exact`` gives
    ``wfw_exact_coverage``.
    """

    def __init__(self, ny: int, nx: int, counts: tuple[str, ...] = ()):
        self.nx = nx
        self.n_wcw = np.zeros(ny, dtype=np.int64)
        self.n_wfw = np.zeros(ny, dtype=np.int64)
        self.sums = {name: np.zeros(ny) for name in STAT_FIELDS}
        self.counts = {name: np.zeros(ny, dtype=np.int64) for name in counts}

    def add(self, chunk: Chunk) -> None:
        sl = slice(chunk.r0, chunk.r1)
        self.n_wcw[sl] = chunk.n_wcw
        self.n_wfw[sl] = chunk.n_wfw
        for name in STAT_FIELDS:
            self.sums[name][sl] = chunk.sums[name]
        for name, values in self.counts.items():
            values[sl] = chunk.counts[name]

    def rows(self) -> dict[str, np.ndarray]:
        """The per-row arrays, by name (what a partial file keeps)."""
        return {
            "n_wcw": self.n_wcw,
            "n_wfw": self.n_wfw,
            **{f"sum_{k}": v for k, v in self.sums.items()},
            **self.counts,
        }

    def load_rows(self, rows: dict[str, np.ndarray]) -> None:
        """Restore the per-row arrays saved by ``rows``."""
        self.n_wcw[:] = rows["n_wcw"]
        self.n_wfw[:] = rows["n_wfw"]
        for name in STAT_FIELDS:
            self.sums[name][:] = rows[f"sum_{name}"]
        for name, values in self.counts.items():
            values[:] = rows[name]

    def summary(self) -> dict[str, float | int]:
        """Means over the WCW points (nan when it is empty) and coverages of all points."""
        n_points = self.n_wcw.size * self.nx
        n_wcw = int(self.n_wcw.sum())
        n_wfw = int(self.n_wfw.sum())
        totals = {name: int(values.sum()) for name, values in self.counts.items()}
        n_mean = totals.get("n_mean", n_wcw)
        out: dict[str, float | int] = {}
        for name in STAT_FIELDS:
            out[f"mean_{name}"] = math.fsum(self.sums[name].tolist()) / n_mean if n_mean else math.nan
        out.update(
            wcw_coverage=n_wcw / n_points,
            wfw_coverage=n_wfw / n_points,
            n_points=n_points,
            n_wcw=n_wcw,
            n_wfw=n_wfw,
        )
        out.update(totals)
        if "n_wfw_exact" in totals:
            out["wfw_exact_coverage"] = totals["n_wfw_exact"] / n_points
        return out


def _task_and_specs(geom: Geometry, xs, ys, options: Options | None):
    """The picklable chunk task and the stored fields of a sweep with ``options``."""
    if options is None or options.plain:
        return partial(evaluate_rows, geom, xs, ys), SPECS
    task = partial(evaluate_rows, geom, xs, ys, options=options, solvers=options.solver_set(geom))
    return task, options.specs(geom.n_cables)


def solver_chunk(chunk_size: int, options: Options | None, n_cables: int) -> int:
    """``chunk_size``, capped at SOLVER_CHUNK when every point costs a solver call (results
    do not depend on the chunking; small tasks keep the progress display and the load even)."""
    if options is not None and options.solves_per_point(n_cables):
        return min(chunk_size, SOLVER_CHUNK)
    return chunk_size


def iter_chunks(
    geom: Geometry,
    xs: np.ndarray,
    ys: np.ndarray,
    workers: int,
    chunk_size: int = DEFAULT_CHUNK,
    options: Options | None = None,
):
    """Yield every Chunk of the grid from a local pool (in memory; any order).

    A yielded chunk's fields may live in a shared buffer that is reused once the consumer
    asks for the next chunk: use them (or copy them) before that.
    """
    task, specs = _task_and_specs(geom, xs, ys, options)
    chunk_size = solver_chunk(chunk_size, options, geom.n_cables)
    warm_up(geom)  # load the compiled kernels before the pool forks
    yield from run_local(task, plan_chunks(ys.size, xs.size, chunk_size), workers, specs, xs.size)


def run_sweep(
    robot: Robot,
    out: Path,
    *,
    workers: int = 1,
    chunk_size: int = DEFAULT_CHUNK,
    progress: Callable[[int, int], None] | None = None,
    executor: str = "local",
    scheduler: str | None = None,
    resume: bool = False,
    wfw_method: str = "exact",
    polygon: int = 32,
    model: str = "elastic",
) -> dict[str, float | int]:
    """Sweep the robot's grid into the result file ``out``; returns the summary.

    ``wfw_method`` "lp" decides the WFW by one LP per point (a ``polygon``-gon about the
    force disk); ``model`` "full" adds the tension term to K (see ``fields.evaluate_options``).
    Both need clarabel; a missing or failing solver raises SolverError before the file is made.

    Finished chunks go into ``out.partial`` as they arrive, with a record of which are done;
    the file is renamed to ``out`` when every chunk is in. With ``resume`` the chunks already
    in the partial file are kept (the file must come from the same robot, grid and model).
    Results do not depend on ``workers``, ``chunk_size``, the executor or resuming.
    """
    from . import store

    geom = geometry_from_robot(robot)
    xs, ys = robot.grid.xs, robot.grid.ys
    options = Options(wfw_method=wfw_method, polygon=polygon, model=model)
    options.check()
    extra = {}
    if not options.plain:
        from ..kernels.solvers import solver_version

        # start the solvers here once, so that a missing or failing one stops the sweep now
        options.solver_set(geom).start()
        extra = {"wfw_method": wfw_method, "solver": solver_version()}
        if wfw_method == "lp":
            extra["polygon"] = polygon
    counts = count_keys(options)
    stats = Statistics(ys.size, xs.size, counts)
    chunk_size = solver_chunk(chunk_size, options, geom.n_cables)
    rows = rows_per_chunk(xs.size, chunk_size)
    specs = options.specs(geom.n_cables)
    with store.SweepWriter(
        out, robot, xs, ys, specs, rows, model=model, resume=resume, attrs=extra, counts=counts
    ) as writer:
        if writer.rows_per_chunk != rows:  # a resumed file keeps its own chunking
            rows = writer.rows_per_chunk
        plan = plan_chunks(ys.size, xs.size, chunk_size, rows)
        done = writer.done_chunks()
        if done:
            stats.load_rows(writer.saved_rows())
        todo = [rc for i, rc in enumerate(plan) if i not in done]
        task, _ = _task_and_specs(geom, xs, ys, options)
        warm_up(geom)  # load the compiled kernels before the pool forks
        if executor == "dask" or scheduler:
            chunks = run_dask(task, todo, workers, scheduler)
        else:
            chunks = run_local(task, todo, workers, specs, xs.size)
        count = sum(min(r1, ys.size) - r0 for i, (r0, r1) in enumerate(plan) if i in done) * xs.size
        total = xs.size * ys.size
        if progress:
            progress(count, total)
        for chunk in chunks:
            stats.add(chunk)
            writer.write_chunk(chunk.r0 // rows, chunk.r0, chunk.fields, stats.rows())
            count += chunk.fields["wcw"].size
            if progress:
                progress(count, total)
        summary = stats.summary()
        writer.finish(summary)
    return summary
