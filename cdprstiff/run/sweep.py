"""Grid -> chunks of whole rows -> an executor -> results streamed into the store.

A grid is a tuple of named axes from the slowest to the fastest (``grid_axes``); a *row* is
one value of every leading axis (nx points along the last one), and a chunk is a range of
flat rows. The task that computes a chunk is ``task(r0, r1, out) -> Chunk``, with ``out``
arrays of shape (>= r1 - r0, nx, *extra) to write the fields into.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import CdprError, SweepError
from ..kernels.closure import wfw_tolerance
from ..kernels.compiled import empty_fields as empty_class_fields
from ..kernels.compiled import evaluate_rows as kernel_rows
from ..kernels.compiled import warm_up
from ..kernels.fields import FIELDS, SPECS, Options, empty_fields
from ..kernels.geometry import Geometry, geometry_from_robot
from ..kernels.registry import REGISTRY
from ..kernels.specs import field_specs
from ..options import MAX_POLYGON
from ..robot.schema import Robot
from . import interrupt
from .executors import default_workers, open_executor
from .files import partial_path

__all__ = [
    "choose_chunk_size",
    "default_workers",
    "evaluate_rows",
    "grid_axes",
    "iter_chunks",
    "plan_chunks",
    "run_sweep",
    "sweep_grid",
    "sweep_memory",
]

DEFAULT_CHUNK = 65536  # grid points per task
SOLVER_CHUNK = 2048  # at most this many per task when every point costs an LP or QP (about 0.5 s)
_BLOCK = 15000  # grid points per kernel call: arrays under 128 KiB stay off mmap and in cache
STAT_FIELDS = ("lambda_min", "lambda_max", "ratio")  # the paper's Table 3: every class has them
# The further fields of each class whose means over the WCW a sweep keeps.
CLASS_STATS = {name: rc.stats[len(STAT_FIELDS) :] for name, rc in REGISTRY.items()}


def stat_fields(robot_class: str = "planar_point") -> tuple[str, ...]:
    """The fields whose means over the WCW a sweep of this class reports, Table 3's first."""
    return (*STAT_FIELDS, *CLASS_STATS[robot_class])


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
    crc: np.ndarray | None = None  # (fields + 1,) uint32: store.checksums of the fields and the rows
    packed: dict | None = None  # the fields compressed as HDF5 chunks (store.Packer), instead of fields

    def rows(self) -> dict[str, np.ndarray]:
        """The per-row statistics by name, in the order of ``store.Layout.row_keys``."""
        return {
            "n_wcw": self.n_wcw,
            "n_wfw": self.n_wfw,
            **{f"sum_{k}": v for k, v in self.sums.items()},
            **self.counts,
        }


def rows_per_chunk(nx: int, chunk_size: int) -> int:
    """Whole rows in a chunk of about ``chunk_size`` points (at least one)."""
    return max(1, chunk_size // nx)


def plan_chunks(n_rows: int, nx: int, chunk_size: int, rows: int | None = None) -> list[tuple[int, int]]:
    """Flat row ranges of ``rows`` rows (default: about ``chunk_size`` points) each."""
    rows = rows or rows_per_chunk(nx, chunk_size)
    return [(r0, min(r0 + rows, n_rows)) for r0 in range(0, n_rows, rows)]


def grid_axes(grid) -> tuple[tuple[str, np.ndarray], ...]:
    """The grid as named axes from the slowest to the fastest: ``grid.axes`` where the robot
    model has it (spatial and rigid-body grids), else ``(("y", ys), ("x", xs))``."""
    axes = getattr(grid, "axes", None)
    if axes is not None:
        return tuple((str(name), np.asarray(values, dtype=float)) for name, values in axes)
    return (("y", grid.ys), ("x", grid.xs))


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


def _chunk(
    r0: int,
    r1: int,
    fields: dict[str, np.ndarray],
    mask: np.ndarray,
    counts: dict | None = None,
    stats: tuple[str, ...] = STAT_FIELDS,
) -> Chunk:
    """A Chunk with its per-row statistics; the means of ``stats`` run over the points of ``mask``."""
    # Per-row sums: a row's sum does not depend on how rows are chunked, so the final
    # statistics (an exact fsum over rows) are bitwise the same for any chunk size.
    return Chunk(
        r0=r0,
        r1=r1,
        fields=fields,
        n_wcw=np.count_nonzero(fields["wcw"], axis=1),
        n_wfw=np.count_nonzero(fields["wfw"], axis=1),
        sums={name: np.where(mask, fields[name], 0.0).sum(axis=1) for name in stats},
        counts={k: v.astype(np.int64) for k, v in (counts or {}).items()},
    )


def _evaluate_rows_options(geom, xs, ys, r0, r1, out, options: Options, solvers) -> Chunk:
    """``evaluate_rows`` with LP wrench feasibility and/or the full model: ``OptionsTask`` on a
    planar grid of abscissae ``xs`` and ordinates ``ys``."""
    return OptionsTask(geom, None, options, solvers, xs=xs, ys=ys)(r0, r1, out)


@dataclass(frozen=True)
class OptionsTask:
    """The chunk task of a sweep with options (LP wrench feasibility, the full model) of a
    robot of any class: flat rows r0:r1 of ``grid`` through ``fields.evaluate_options_rows``,
    in blocks of at most _BLOCK points (the solvers' temporaries stay small), with the
    per-row statistics. The sums of the means run over the WCW points, and with the full
    model over the WCW points that have feasible tensions (the others have no stiffness).
    ``xs``, ``ys`` replace ``grid`` for a planar grid given by its axes. Picklable."""

    geom: Geometry
    grid: Any  # robot.model.Grid, or None with xs and ys
    options: Options
    solvers: Any
    xs: np.ndarray | None = None
    ys: np.ndarray | None = None

    def _axes(self, r0: int, r1: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        if self.grid is None:
            return self.xs, {"y": self.ys[r0:r1]}
        return self.grid.xs, self.grid.row_coords(r0, r1)

    def __call__(self, r0: int, r1: int, out: dict[str, np.ndarray] | None = None) -> Chunk:
        from ..kernels.fields import evaluate_options_rows

        geom, options = self.geom, self.options
        xs, coords = self._axes(r0, r1)
        nx, rows = xs.size, r1 - r0
        specs = options.specs(geom.n_cables, geom.robot_class)
        if out is None:
            out = {name: np.empty((rows, nx, *s.extra), dtype=s.dtype) for name, s in specs.items()}
        fields = {name: out[name][:rows] for name in specs}
        step = max(1, _BLOCK // nx)
        for b0 in range(0, rows, step):
            b1 = min(b0 + step, rows)
            block = {name: v[b0:b1] for name, v in fields.items()}
            evaluate_options_rows(geom, xs, {k: v[b0:b1] for k, v in coords.items()}, options, self.solvers, block)
        wcw = fields["wcw"].view(bool)
        mask = wcw & fields["tension_feasible"].view(bool) if options.model == "full" else wcw
        unsolved = fields["unsolved"]
        counts = {"n_mean": np.count_nonzero(mask, axis=1)}
        if options.wfw_method == "lp":
            counts["n_lp_unsolved"] = np.count_nonzero(unsolved & 1, axis=1)
            counts["n_wfw_exact"] = np.count_nonzero(fields["wfw_margin"] > wfw_tolerance(geom), axis=1)
        if options.model == "full":
            counts["n_qp_unsolved"] = np.count_nonzero(unsolved & 2, axis=1)
            counts["n_tension_feasible"] = np.count_nonzero(fields["tension_feasible"], axis=1)
        return _chunk(r0, r1, fields, mask, counts, stats=stat_fields(geom.robot_class))


def region_areas(layout, read, attrs: dict) -> dict[str, float | int]:
    """The boundary-accurate measures of the workspaces of a sweep (``layout.areas``) from
    their margin fields, ``read(name, i0, i1)`` giving grid lines i0:i1 of a field along its
    slowest axis: ``<w>_area`` and its bracket ``<w>_area_inner``, ``<w>_area_outer``
    (fractions of the grid's box; ``analysis.fast_measure``), and ``n_<w>_boundary``, the
    grid points within the decision tolerance (``attrs["<w>_tolerance"]``) of the boundary.
    The same numbers from a file and from memory."""
    from ..analysis.fast_measure import area_summary, measure_in_slabs

    out: dict[str, float | int] = {}
    for w in layout.areas:
        name = f"{w}_margin"
        tol = float(attrs.get(f"{w}_tolerance", 0.0))
        seen = {"boundary": 0, "next": 0}  # the slabs overlap by a grid line: count each once

        def lines(i0, i1, name=name, tol=tol, seen=seen):
            block = read(name, i0, i1)
            seen["boundary"] += int(np.count_nonzero(np.abs(block[seen["next"] - i0 :]) <= tol))
            seen["next"] = i1
            return block

        out.update(area_summary(w, measure_in_slabs(lines, layout.axes, tol)))
        out[f"n_{w}_boundary"] = seen["boundary"]
    return out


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

    def __init__(self, n_rows: int, nx: int, counts: tuple[str, ...] = (), stats: tuple[str, ...] = STAT_FIELDS):
        self.nx = nx
        self.n_wcw = np.zeros(n_rows, dtype=np.int64)
        self.n_wfw = np.zeros(n_rows, dtype=np.int64)
        self.sums = {name: np.zeros(n_rows) for name in stats}
        self.counts = {name: np.zeros(n_rows, dtype=np.int64) for name in counts}
        self.extra: dict[str, int] = {}  # counts added at the end (the total-orientation workspaces)
        self.areas: dict[str, float] = {}  # the boundary-accurate measures, added at the end (``region_areas``)

    def add(self, chunk: Chunk) -> None:
        sl = slice(chunk.r0, chunk.r1)
        self.n_wcw[sl] = chunk.n_wcw
        self.n_wfw[sl] = chunk.n_wfw
        for name in self.sums:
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
        """Restore the per-row arrays saved by ``rows`` (those of a resumed partial file)."""
        self.n_wcw[:] = rows["n_wcw"]
        self.n_wfw[:] = rows["n_wfw"]
        for name in self.sums:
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
        for name in self.sums:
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
        out.update(self.areas)
        if self.extra:  # an orientation sweep: coverages of the (ny, nx) positions
            positions = n_points // self.n_phi
            out.update(self.extra)
            out["wcw_total_coverage"] = self.extra["n_wcw_total"] / positions
            out["wfw_total_coverage"] = self.extra["n_wfw_total"] / positions
        return out

    n_phi = 1  # set with ``extra``: the orientations an orientation sweep samples


@dataclass(frozen=True)
class RowTask:
    """The chunk task of a plain sweep (exact WFW, elastic K) of a robot of any class: flat
    rows r0:r1 of ``grid`` through the compiled kernels, with their per-row statistics.
    Picklable (the executors send it to their workers once)."""

    geom: Geometry
    grid: Any  # robot.model.Grid

    def __call__(self, r0: int, r1: int, out: dict[str, np.ndarray] | None = None) -> Chunk:
        cls = self.geom.robot_class
        specs = field_specs(cls)
        rows = r1 - r0
        if out is None:
            out = empty_class_fields(cls, (rows, self.grid.nx))
        fields = {name: out[name][:rows] for name in specs}
        kernel_rows(self.geom, self.grid.xs, self.grid.row_coords(r0, r1), fields)
        return _chunk(r0, r1, fields, fields["wcw"].view(bool), stats=stat_fields(cls))


def _task_and_specs(geom: Geometry, xs, ys, options: Options | None, grid=None, solvers=None):
    """The picklable chunk task and the stored fields of a sweep with ``options`` (``grid``:
    the robot's grid, or None for a planar grid given by ``xs`` and ``ys`` alone; ``solvers``:
    the solver set, default ``options.solver_set(geom)``)."""
    if grid is not None and (options is None or options.plain):
        return RowTask(geom, grid), field_specs(geom.robot_class)
    if options is None or options.plain:
        return partial(evaluate_rows, geom, xs, ys), SPECS
    solvers = solvers if solvers is not None else options.solver_set(geom)
    if grid is None:  # a planar grid given by its axes (iter_chunks)
        task = OptionsTask(geom, None, options, solvers, xs=xs, ys=ys)
    else:
        task = OptionsTask(geom, grid, options, solvers)
    return task, options.specs(geom.n_cables, geom.robot_class)


def solver_chunk(chunk_size: int, options: Options | None, n_cables: int, dof: int = 2) -> int:
    """``chunk_size``, capped at SOLVER_CHUNK when every point costs a solver call (results
    do not depend on the chunking; small tasks keep the progress display and the load even)."""
    if options is not None and options.solves_per_point(n_cables, dof):
        return min(chunk_size, SOLVER_CHUNK)
    return chunk_size


# ---------------------------------------------------------------- the work of one chunk


def _free(buffers: dict[str, np.ndarray]) -> bool:
    # nothing but the pool refers to these arrays: no chunk's fields are views of them
    return all(sys.getrefcount(a) <= _FREE_REFS for a in buffers.values())


_FREE_REFS = max(sys.getrefcount(a) for a in {"probe": np.empty(1)}.values())
_MAX_BUFFERS = 8


def output_buffers(state: dict, rows: int, nx: int, specs: dict) -> dict[str, np.ndarray]:
    """Output arrays (rows, nx, *extra) for a task, reused from ``state`` when no result
    still refers to them (a dask worker may hold a few results until they are fetched):
    fresh whole-chunk arrays cost page faults on every task."""
    pool = state.setdefault("buffers", {}).setdefault((rows, nx, tuple(specs)), [])
    for buffers in pool:
        if _free(buffers):
            return buffers
    buffers = {name: np.empty((rows, nx, *s.extra), dtype=s.dtype) for name, s in specs.items()}
    if len(pool) < _MAX_BUFFERS:
        pool.append(buffers)
    return buffers


@dataclass(frozen=True)
class ChunkWork:
    """The executors' work for a sweep: run ``task`` on rows r0:r1 into a reused buffer (or
    the shared ``slot``), add the chunk's checksums, and write its fields through the
    ``sink`` of the worker's state when there is one (the worker writes its own chunks into
    the result file). Returns the Chunk, with its fields unless they were written or are in
    the slot."""

    task: Callable
    rows: int
    nx: int
    specs: dict
    checksum: bool = True  # in memory (iter_chunks) there is nothing to check later
    packer: Any = None  # a store.Packer: compress the fields here, in parallel, for the main process to store

    def __call__(self, r0: int, r1: int, state: dict, slot: int | None = None) -> Chunk:
        from .store import checksums

        if slot is not None:
            out = state["slots"].views(slot)
        else:
            out = output_buffers(state, self.rows, self.nx, self.specs)
        chunk = self.task(r0, r1, out)
        if self.checksum:
            chunk.crc = checksums([chunk.fields[name] for name in self.specs], list(chunk.rows().values()))
        sink = state.get("sink")
        if self.packer is not None:
            chunk.packed = self.packer.pack(state, chunk.fields)
            chunk.fields = {}
        elif sink is not None:
            sink.write(r0, chunk.fields)
            chunk.fields = {}
        elif slot is not None:
            chunk.fields = {}  # the data is in the shared slot
        return chunk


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
    chunk_size = solver_chunk(chunk_size, options, geom.n_cables, geom.dof)
    plan = plan_chunks(ys.size, xs.size, chunk_size)
    rows = max(r1 - r0 for r0, r1 in plan)
    warm_up(geom)  # load the compiled kernels before the pool forks
    work = ChunkWork(task, rows, xs.size, specs, checksum=False)
    with open_executor("local", work, min(workers, len(plan)), slots=(rows, xs.size, specs)) as pool:
        yield from pool.map(plan)


# ---------------------------------------------------------------- a sweep into a file


def _kept(tmp: Path, done: int, total: int) -> str:
    if not done:
        return f"no chunk was finished ({tmp} keeps the grid's layout)"
    return f"the {done} finished chunk{'s' if done != 1 else ''} of {total} are kept in {tmp}"


def sweep_grid(
    out: Path,
    axes: tuple[tuple[str, np.ndarray], ...],
    task: Callable,
    specs: dict,
    attrs: dict,
    *,
    counts: tuple[str, ...] = (),
    chunk_size: int = DEFAULT_CHUNK,
    workers: int = 1,
    executor: str = "local",
    scheduler: str | None = None,
    resume: bool = False,
    compress: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    note: Callable[[str], None] | None = None,
    stats: tuple[str, ...] = STAT_FIELDS,
    totals: bool = False,
    guard: Callable[[Path, bool, str | None], None] | None = None,
    check_space: bool = True,
) -> dict[str, float | int]:
    """Sweep a grid given as named ``axes`` (slowest to fastest) into the result file ``out``
    with ``task(r0, r1, out) -> Chunk`` on flat rows; returns the summary. ``attrs`` are the
    root attributes describing the run (``store.run_attrs``), ``counts`` the further per-row
    counts of the chunks (``count_keys``), ``stats`` the fields whose means over the WCW the
    chunks sum (``stat_fields``); ``totals``: the leading axis is an orientation phi, and the
    workspaces for every phi are added at the end (``store.SweepWriter.totals``).

    The order of things is what makes every interruption resumable: check the output; take
    its lock (a second writer is refused here, before it touches anything); with
    ``resume``, read and verify the partial file (read-only); start the executor (the
    workers fork before the result file is opened, so none holds it); create or reopen the
    partial file; stream the chunks into it (the local pool's workers write their own
    fields); finish (summary, rename); release the lock. ``note`` is told what the user
    should know (a stale lock taken over, damaged chunks computed again, the chunks a resumed
    file gives back). ``guard(out, resume, unresumable)``, called once the lock is held and
    before anything is written, may refuse the output by raising CdprError (an existing
    result of another robot, a partial file that a run without ``resume`` would discard);
    ``unresumable`` says why a partial file there could not be resumed (None: it could, or
    there is none, or this run resumes).
    ``check_space``: refuse an uncompressed result larger than the free space (``--force``
    goes on anyway; a compressed one's size is not known in advance: a full disk stops it
    with its partial file kept).

    Raises CdprError (exit code 2) for a bad output, a busy lock or a partial file that
    cannot be resumed; SweepError (exit code 1) naming the chunk when a chunk fails, a
    worker dies or the disk is full (the partial file is kept); ``interrupt.Interrupted``
    saying what is kept on Ctrl-C or SIGTERM. A signal that arrives once the final step has
    begun does not stop it: the sweep completes (``interrupt.received()`` tells that one
    came; ``interrupt.absorb``).
    """
    from . import files, store

    out = Path(out)
    if compress is not None and compress not in store.COMPRESSIONS:
        raise CdprError(f"--compress: unknown compression {compress!r}; choose one of {', '.join(store.COMPRESSIONS)}")
    files.check_output(out)
    nx = len(axes[-1][1])
    layout = store.Layout(
        tuple(axes), dict(specs), rows_per_chunk(nx, chunk_size), tuple(counts), compress, tuple(stats), totals
    )
    tmp = partial_path(out)
    writer: store.SweepWriter | None = None
    state = None
    finished = False
    try:
        with files.OutputLock(out, note) as lock:
            if guard is not None:
                unresumable = None if resume or not tmp.exists() else store.resume_problem(out, layout, attrs)
                guard(out, resume, unresumable)
            if resume:
                state = store.inspect_partial(out, layout, attrs)
                if state.compress != compress and note:
                    kept = f"compressed with {state.compress}" if state.compress else "uncompressed"
                    asked = f"--compress {compress}" if compress else "no --compress"
                    note(
                        f"{tmp}: the partial file is {kept} and the resumed sweep keeps it so ({asked} does not apply "
                        "to it); run with --force instead of --resume to start over with it"
                    )
                layout = replace(layout, rows_per_chunk=state.rows_per_chunk, compress=state.compress)
                if state.damaged and note:
                    ranges = ", ".join(f"{r0}:{r1}" for r0, r1 in state.damaged[:5])
                    more = f" and {len(state.damaged) - 5} more" if len(state.damaged) > 5 else ""
                    note(
                        f"{tmp}: {len(state.damaged)} finished chunk(s) failed their checksum (rows {ranges}{more}); "
                        "they are computed again"
                    )
                if note:
                    kept = len(state.done)
                    total = -(-layout.n_rows // state.rows_per_chunk)
                    note(f"{tmp}: resuming: {kept} of {total} chunk{'s' if total != 1 else ''} recovered")
            if check_space and not layout.compress:
                files.check_space(out, layout.data_bytes(), tmp if state else None)
            plan = layout.plan()
            done = state.done if state else set()
            todo = [rc for i, rc in enumerate(plan) if i not in done]
            workers = max(1, min(workers, len(todo)))  # no idle worker is forked
            statistics = Statistics(layout.n_rows, nx, layout.counts, layout.stats)
            if state:
                statistics.load_rows(state.rows)
            packer = store.Packer(layout) if store.packs_chunks(layout) else None
            work = ChunkWork(task, layout.rows_per_chunk, nx, layout.specs, packer=packer)
            slots = (layout.rows_per_chunk, nx, layout.specs) if layout.compress and packer is None else None
            with open_executor(executor, work, workers, scheduler, slots=slots, close_fds=(lock.fd,)) as ex:
                writer = store.SweepWriter(out, layout, attrs, state)
                with writer:
                    sink = writer.sink()
                    local = executor != "dask" and not scheduler
                    if sink is not None and local:
                        ex.configure(sink=sink)  # the workers write their chunks themselves
                    total = layout.n_rows * nx
                    count = sum(r1 - r0 for i, (r0, r1) in enumerate(plan) if i in done) * nx
                    if progress:
                        progress(count, total)
                    for chunk in ex.map(todo):
                        try:
                            if chunk.packed:
                                writer.write_packed(chunk.r0, chunk.packed)
                            elif chunk.fields:
                                writer.write_fields(chunk.r0, chunk.fields, sink)
                            statistics.add(chunk)
                            writer.add(chunk.r0 // layout.rows_per_chunk, chunk.crc, statistics.rows())
                        except OSError as exc:
                            raise _write_failed(tmp, chunk.r0, chunk.r1, exc) from None
                        count += (chunk.r1 - chunk.r0) * nx
                        if progress:
                            progress(count, total)
                    interrupt.absorb()  # the last step: a signal now does not stop it
                    try:
                        if layout.totals:
                            statistics.extra, statistics.n_phi = writer.totals(), layout.leading[0]
                        statistics.areas = region_areas(layout, writer.read_lines, attrs)
                    except OSError as exc:
                        raise _write_failed(tmp, None, None, exc) from None
                    summary = statistics.summary()
                    try:
                        writer.finish(summary)
                    except OSError as exc:
                        raise _write_failed(tmp, None, None, exc) from None
                    finished = True
                    if len(axes) == 3:
                        _sidecar(out, note)
    except KeyboardInterrupt as exc:
        if finished:  # it came while the workers stopped, after the result was in place
            return summary
        signum = getattr(exc, "signum", 2)
        if writer is not None and (writer.created or state is not None):
            kept = _kept(tmp, writer.n_done, layout.n_chunks)
            raise interrupt.Interrupted(signum, kept, resumable=True) from None
        if state is not None:
            raise interrupt.Interrupted(signum, f"{tmp} is unchanged", resumable=True) from None
        raise interrupt.Interrupted(signum, "nothing was written") from None
    except SweepError as exc:
        failure = getattr(exc, "failure", None)
        if failure is not None and failure.errno is not None and files.disk_full(OSError(failure.errno, "")):
            exc = _write_failed(tmp, *exc.where, OSError(failure.errno, failure.message))
        kept = _kept(tmp, writer.n_done if writer is not None else 0, layout.n_chunks)
        if getattr(exc, "disk_full", False):
            raise SweepError(f"{exc}; {kept}: free some space and run the same command with --resume") from None
        raise SweepError(f"{exc}; {kept} (--resume continues)") from None
    finally:
        interrupt.release()
    return summary


def _sidecar(out: Path, note: Callable[[str], None] | None) -> None:
    """The XDMF sidecar of a finished 3-D result (ParaView); a failure is a note, not an error:
    the result itself is complete."""
    from . import store

    try:
        store.write_xdmf(out)
    except (OSError, CdprError) as exc:
        if note:
            note(f"{store.xdmf_path(out)}: not written ({exc}); the result {out} is complete")


def _solver_set(geom: Geometry, options: Options, solver: str | None = None):
    """The solver set of a sweep with ``options``, started (a missing or failing solver
    raises SolverError now, before any file), and the root attributes that describe it;
    (None, {}) for the plain sweep. ``solver``: a cvxpy solver for the LP (``--solver``)."""
    if options.plain:
        if solver:
            raise CdprError("--solver: names the solver of the LP; use it with --wfw-method lp")
        return None, {}
    from ..kernels import solvers as solver_mod

    solvers = options.solver_set(geom)
    version = solver_mod.solver_version()
    if solver:
        if options.wfw_method != "lp":
            raise CdprError("--solver: names the solver of the LP; use it with --wfw-method lp")
        name = solver_mod.cvxpy_solver(solver)
        solvers = solver_mod.CvxpySolverSet(solvers, name)
        version = solver_mod.cvxpy_version(name) + (f", {version}" if options.model == "full" else "")
    solvers.start()
    extra = {"wfw_method": options.wfw_method, "solver": version}
    if options.wfw_method == "lp":
        extra["polygon"] = options.polygon
    return solvers, extra


def _write_failed(tmp: Path, r0: int | None, r1: int | None, exc: OSError) -> SweepError:
    from .files import describe, disk_full

    where = f"writing the chunk of rows {r0}:{r1}" if r0 is not None else "in the final step"
    if disk_full(exc):
        err = SweepError(f"{tmp}: the disk is full ({where})")
        err.disk_full = True  # type: ignore[attr-defined]
        return err
    return SweepError(f"{tmp}: cannot write ({where}): {describe(exc)}")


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
    compress: str | None = None,
    note: Callable[[str], None] | None = None,
    guard: Callable[[Path, bool, str | None], None] | None = None,
    solver: str | None = None,
    check_space: bool = True,
) -> dict[str, float | int]:
    """Sweep the robot's grid into the result file ``out``; returns the summary.

    ``wfw_method`` "lp" decides the WFW by one LP per point (a ``polygon``-gon about the
    force disk, at most MAX_POLYGON vertices); ``model`` "full" adds the tension term to K
    (see ``fields.evaluate_options``). Both need clarabel; a missing or failing solver
    raises SolverError before the file is made. ``solver`` names a cvxpy solver that solves
    the LP instead of clarabel's native API (``_solver_set``). ``compress`` ("lzf", "gzip")
    stores the fields compressed.

    Finished chunks go into ``out.partial`` as they arrive, with a record of which are done;
    the file is renamed to ``out`` when every chunk is in. With ``resume`` the chunks already
    in the partial file are kept (the file must come from the same robot, grid and model;
    chunks whose checksum fails are computed again). Results do not depend on ``workers``,
    ``chunk_size``, the executor, the compression or resuming. See ``sweep_grid``.
    """
    from . import store

    if executor not in ("local", "dask"):
        raise CdprError(f"--executor: unknown executor {executor!r}; choose one of local, dask")
    if scheduler:
        from .executors import check_scheduler

        check_scheduler(scheduler)  # a malformed address fails before anything starts
    if wfw_method == "lp" and polygon > MAX_POLYGON:
        raise CdprError(
            f"--polygon: at most {MAX_POLYGON} vertices, got {polygon} (with {MAX_POLYGON} the polygon is already "
            "within 5e-6 of the force disk's radius)"
        )
    geom = geometry_from_robot(robot)
    xs, ys = robot.grid.xs, robot.grid.ys
    options = Options(wfw_method=wfw_method, polygon=polygon, model=model)
    options.check(geom)
    solvers, extra = _solver_set(geom, options, solver)
    task, specs = _task_and_specs(geom, xs, ys, options, robot.grid, solvers)
    warm_up(geom)  # load the compiled kernels before the pool forks
    return sweep_grid(
        out,
        grid_axes(robot.grid),
        task,
        specs,
        store.run_attrs(robot, model, extra),
        stats=stat_fields(robot.robot_class),
        totals=getattr(robot.grid, "phi", None) is not None,
        counts=count_keys(options),
        chunk_size=solver_chunk(chunk_size, options, geom.n_cables, geom.dof),
        workers=workers,
        executor=executor,
        scheduler=scheduler,
        resume=resume,
        compress=compress,
        progress=progress,
        note=note,
        guard=guard,
        check_space=check_space,
    )


# ---------------------------------------------------------------- the chunking, chosen


TASKS_PER_WORKER = 4  # tasks a worker gets at least, where the grid allows: the load stays even
MIN_TASK_POINTS = 8192  # the compiled kernels: below, a task costs more in messages than in work


def choose_chunk_size(robot: Robot, workers: int, wfw_method: str = "exact", model: str = "elastic") -> int:
    """Grid points per task for a sweep of ``robot``'s grid on ``workers`` processes, from
    the work per point: about TASKS_PER_WORKER tasks per worker (so that every core is busy
    to the end, on small grids too), at most DEFAULT_CHUNK points per task, and at most
    SOLVER_CHUNK where every point costs an LP or QP (about 0.5 s a task); at least
    MIN_TASK_POINTS points (one row with a solver). Results do not depend on it."""
    options = Options(wfw_method=str(wfw_method), polygon=32, model=str(model))
    solves = options.solves_per_point(robot.n_cables, robot.dof)
    cap = SOLVER_CHUNK if solves else DEFAULT_CHUNK
    if workers <= 1:
        return cap
    least = robot.grid.nx if solves else MIN_TASK_POINTS
    share = -(-robot.grid.n_points // (workers * TASKS_PER_WORKER))
    return max(least, min(cap, share))


# ---------------------------------------------------------------- a sweep in memory


@dataclass
class MemorySweep:
    """A sweep's result in memory, as a result file holds it.

    axes : tuple of (name, values), slowest to fastest
    fields : dict of name -> ndarray, shape (*grid, *extra), the file's fields (and the
        total-orientation workspaces ``wcw_total``, ``wfw_total`` (ny, nx) of a phi sweep)
    specs : dict of name -> FieldSpec, the units and descriptions of ``fields``
    attrs : dict, the root attributes the file would have (``store.run_attrs``)
    summary : dict, the summary the file would have
    """

    axes: tuple[tuple[str, np.ndarray], ...]
    fields: dict[str, np.ndarray]
    specs: dict
    attrs: dict[str, Any]
    summary: dict[str, float | int]


def sweep_memory(
    robot: Robot,
    *,
    workers: int = 1,
    chunk_size: int = DEFAULT_CHUNK,
    progress: Callable[[int, int], None] | None = None,
    executor: str = "local",
    scheduler: str | None = None,
    wfw_method: str = "exact",
    polygon: int = 32,
    model: str = "elastic",
    solver: str | None = None,
    check_memory: bool = True,
) -> MemorySweep:
    """``run_sweep`` without a file: the same tasks, executors and statistics, the fields
    gathered into arrays of the grid's shape. Every field and the summary are bitwise those
    of the file ``run_sweep`` writes for the same arguments. Nothing is written; an
    interrupt (KeyboardInterrupt) loses everything. ``check_memory``: refuse fields larger
    than the memory available (CdprError) before anything runs."""
    from . import store
    from .executors import check_memory as memory_check
    from .executors import check_scheduler

    if executor not in ("local", "dask"):
        raise CdprError(f"--executor: unknown executor {executor!r}; choose one of local, dask")
    if scheduler:
        check_scheduler(scheduler)
    if wfw_method == "lp" and polygon > MAX_POLYGON:
        raise CdprError(f"--polygon: at most {MAX_POLYGON} vertices, got {polygon}")
    geom = geometry_from_robot(robot)
    xs, ys = robot.grid.xs, robot.grid.ys
    options = Options(wfw_method=wfw_method, polygon=polygon, model=model)
    options.check(geom)
    solvers, extra = _solver_set(geom, options, solver)
    task, specs = _task_and_specs(geom, xs, ys, options, robot.grid, solvers)
    warm_up(geom)
    axes = grid_axes(robot.grid)
    layout = store.Layout(
        tuple(axes),
        dict(specs),
        rows_per_chunk(xs.size, solver_chunk(chunk_size, options, geom.n_cables, geom.dof)),
        count_keys(options),
        None,
        stat_fields(robot.robot_class),
        getattr(robot.grid, "phi", None) is not None,
    )
    nx, n_rows = layout.nx, layout.n_rows
    if check_memory:
        hint = "give output= to sweep into a file, or a coarser grid (force=True goes on anyway)"
        memory_check(layout.data_bytes(), f"the sweep of {robot.name} in memory", hint)
    fields = {name: np.empty((*layout.shape, *s.extra), dtype=s.dtype) for name, s in specs.items()}
    flat = {name: a.reshape(n_rows, nx, *a.shape[len(layout.shape) :]) for name, a in fields.items()}
    statistics = Statistics(n_rows, nx, layout.counts, layout.stats)
    rows = layout.rows_per_chunk
    work = ChunkWork(task, rows, nx, specs, checksum=False)
    local = executor != "dask" and not scheduler
    slots = (rows, nx, specs) if local else None
    total, count = n_rows * nx, 0
    if progress:
        progress(0, total)
    with open_executor(executor, work, max(1, min(workers, layout.n_chunks)), scheduler, slots=slots) as ex:
        for chunk in ex.map(layout.plan()):
            for name, block in chunk.fields.items():
                flat[name][chunk.r0 : chunk.r1] = block  # a copy: a slot is reused for the next chunk
            statistics.add(chunk)
            count += (chunk.r1 - chunk.r0) * nx
            if progress:
                progress(count, total)
    out_specs = dict(specs)
    if layout.totals:  # inside for every phi, as SweepWriter.totals
        from ..kernels.specs import FieldSpec

        counts = {}
        for name, total_name in (("wcw", "wcw_total"), ("wfw", "wfw_total")):
            acc = np.ones(layout.shape[1:], dtype=bool)
            for i in range(layout.shape[0]):
                acc &= fields[name][i].astype(bool)
            fields[total_name] = acc.astype(np.uint8)
            counts[f"n_{total_name}"] = int(np.count_nonzero(acc))
            what = "wrench-closure" if name == "wcw" else "wrench-feasible"
            out_specs[total_name] = FieldSpec(
                np.uint8, "1", f"1 where the pose is in the {what} workspace for every sampled phi"
            )
        statistics.extra, statistics.n_phi = counts, layout.leading[0]
    attrs = store.run_attrs(robot, model, extra)
    statistics.areas = region_areas(layout, lambda name, i0, i1: fields[name][i0:i1], attrs)
    summary = statistics.summary()
    summary = {key: summary[key] for key in layout.summary_keys()}
    return MemorySweep(tuple(axes), fields, out_specs, attrs, summary)
