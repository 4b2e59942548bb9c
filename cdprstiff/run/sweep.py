"""Grid -> chunks of whole rows -> an executor -> results streamed into the store.

A grid is a tuple of named axes from the slowest to the fastest (``grid_axes``); a *row* is
one value of every leading axis (nx points along the last one), and a chunk is a range of
flat rows. The task that computes a chunk is ``task(r0, r1, out) -> Chunk``, with ``out``
arrays of shape (>= r1 - r0, nx, *extra) to write the fields into.

This module holds the chunk tasks of a robot's sweep (the compiled kernels on grid rows:
``evaluate_rows``, ``RowTask``, ``OptionsTask``) and the three ways to run them: into a
result file (``run_sweep``), in memory (``sweep_memory``) and chunk by chunk
(``iter_chunks``). The rest is one module a topic, and named here too: ``chunks`` (the grid
cut into chunks, their size chosen), ``statistics`` (per-row sums, the summary, the areas),
``chunk_work`` (the executors' work for a chunk), ``file_sweep`` (``sweep_grid``: the order
of things that makes a file sweep resumable).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from ..classes import class_of
from ..kernels.closure import wfw_tolerance
from ..kernels.compiled import empty_fields as empty_class_fields
from ..kernels.compiled import evaluate_rows as kernel_rows
from ..kernels.compiled import warm_up
from ..kernels.fields import FIELDS, SPECS, check_compute, empty_fields, option_specs, solver_set
from ..kernels.geometry import Geometry, geometry_from_robot
from ..kernels.specs import field_specs
from ..options import MAX_POLYGON as MAX_POLYGON
from ..options import Compute, SweepOptions
from ..robot.schema import Robot
from .chunk_work import ChunkWork as ChunkWork
from .chunk_work import output_buffers as output_buffers
from .chunks import DEFAULT_CHUNK as DEFAULT_CHUNK
from .chunks import MIN_TASK_POINTS as MIN_TASK_POINTS
from .chunks import SOLVER_CHUNK as SOLVER_CHUNK
from .chunks import TASKS_PER_WORKER as TASKS_PER_WORKER
from .chunks import Chunk as Chunk
from .chunks import choose_chunk_size, grid_axes, plan_chunks, rows_per_chunk, solver_chunk
from .executors import default_workers, open_executor
from .file_sweep import sweep_grid
from .statistics import CLASS_STATS as CLASS_STATS
from .statistics import STAT_FIELDS as STAT_FIELDS
from .statistics import Statistics as Statistics
from .statistics import count_keys as count_keys
from .statistics import make_chunk, region_areas, stat_fields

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

_BLOCK = 15000  # grid points per kernel call: arrays under 128 KiB stay off mmap and in cache


def evaluate_rows(
    geom: Geometry,
    xs: np.ndarray,
    ys: np.ndarray,
    r0: int,
    r1: int,
    out: dict[str, np.ndarray] | None = None,
    *,
    options: Compute | None = None,
    solvers=None,
) -> Chunk:
    """Evaluate grid rows r0:r1 (``xs`` shape (nx,), ``ys`` shape (ny,), both [m]).

    ``out``, if given, holds arrays of shape (>= r1 - r0, nx) to write the fields into.
    ``options`` other than the default need their ``solvers`` (``fields.solver_set``).
    """
    if options is not None and not options.plain:
        return _evaluate_rows_options(geom, xs, ys, r0, r1, out, options, solvers)
    nx = xs.size
    rows = r1 - r0
    if out is None:
        out = empty_fields((rows, nx))
    fields = {name: out[name][:rows] for name in FIELDS}
    kernel_rows(geom, xs, {"y": ys[r0:r1]}, fields)  # compiled, tiles in reused buffers
    return make_chunk(r0, r1, fields, fields["wcw"].view(bool))


def _evaluate_rows_options(geom, xs, ys, r0, r1, out, options: Compute, solvers) -> Chunk:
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
    options: Compute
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
        specs = option_specs(options, geom.n_cables, geom.robot_class)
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
        return make_chunk(r0, r1, fields, mask, counts, stats=stat_fields(geom.robot_class))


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
        return make_chunk(r0, r1, fields, fields["wcw"].view(bool), stats=stat_fields(cls))


def _task_and_specs(geom: Geometry, xs, ys, options: Compute | None, grid=None, solvers=None):
    """The picklable chunk task and the stored fields of a sweep with ``options`` (``grid``:
    the robot's grid, or None for a planar grid given by ``xs`` and ``ys`` alone; ``solvers``:
    the solver set, default ``fields.solver_set(options, geom)``)."""
    # a class with its own numpy twin (the planar point mass) sweeps its grid's xs and ys through
    # evaluate_rows, the task the fault tests and tests/fault_driver.py slow down or break
    by_axes = grid is None or class_of(geom).twin is not None
    if not by_axes and (options is None or options.plain):
        return RowTask(geom, grid), field_specs(geom.robot_class)
    if options is None or options.plain:
        return partial(evaluate_rows, geom, xs, ys), SPECS
    solvers = solvers if solvers is not None else solver_set(options, geom)
    if by_axes:  # a planar grid given by its axes
        task = OptionsTask(geom, None, options, solvers, xs=xs, ys=ys)
    else:
        task = OptionsTask(geom, grid, options, solvers)
    return task, option_specs(options, geom.n_cables, geom.robot_class)


def iter_chunks(
    geom: Geometry,
    xs: np.ndarray,
    ys: np.ndarray,
    workers: int,
    chunk_size: int = DEFAULT_CHUNK,
    options: Compute | None = None,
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


def _solver_set(geom: Geometry, compute: Compute):
    """The solver set of a sweep with options ``compute``, started (a missing or failing
    solver raises SolverError now, before any file), and the root attributes that describe
    it; (None, {}) for the plain sweep. ``compute.solver``: a cvxpy solver for the LP
    (``--solver``)."""
    if compute.plain:
        return None, {}
    from ..kernels import solvers as solver_mod

    solvers = solver_set(compute, geom)
    version = solver_mod.solver_version()
    if compute.solver:
        name = solver_mod.cvxpy_solver(compute.solver)
        solvers = solver_mod.CvxpySolverSet(solvers, name)
        version = solver_mod.cvxpy_version(name) + (f", {version}" if compute.model == "full" else "")
    solvers.start()
    extra = {"wfw_method": str(compute.wfw_method), "solver": version}
    if compute.wfw_method == "lp":
        extra["polygon"] = compute.polygon
    return solvers, extra


def _sweep_options(options: SweepOptions | None = None, **keywords: Any) -> SweepOptions:
    """The options of ``run_sweep`` and ``sweep_memory``: ``options``, or a ``SweepOptions``
    of the old keyword arguments (those not None: workers, chunk_size, executor, scheduler,
    wfw_method, polygon, model, compress, solver), checked as the CLI checks them. TypeError
    for both."""
    given = {name: value for name, value in keywords.items() if value is not None}
    if options is None:
        return SweepOptions(**given)
    if given:
        raise TypeError(f"give the options or the keyword arguments {', '.join(given)}, not both")
    return options


def run_sweep(
    robot: Robot,
    out: Path,
    options: SweepOptions | None = None,
    *,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    note: Callable[[str], None] | None = None,
    guard: Callable[[Path, bool, str | None], None] | None = None,
    check_space: bool = True,
    workers: int | None = None,
    chunk_size: int | None = None,
    executor: str | None = None,
    scheduler: str | None = None,
    wfw_method: str | None = None,
    polygon: int | None = None,
    model: str | None = None,
    compress: str | None = None,
    solver: str | None = None,
) -> dict[str, float | int]:
    """Sweep the robot's grid into the result file ``out``; returns the summary.

    ``options`` (a ``SweepOptions``, checked when it was made; default: the defaults) say
    what is computed and how it runs; ``workers`` None runs in this process and
    ``chunk_size`` None is DEFAULT_CHUNK (the API chooses both: ``api.sweep_file``). The old
    keyword arguments (workers, chunk_size, executor, scheduler, wfw_method, polygon, model,
    compress, solver) still work in place of ``options`` (``_sweep_options``).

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

    options = _sweep_options(
        options,
        workers=workers,
        chunk_size=chunk_size,
        executor=executor,
        scheduler=scheduler,
        wfw_method=wfw_method,
        polygon=polygon,
        model=model,
        compress=compress,
        solver=solver,
    )
    compute, run = options.compute, options.execution
    if run.scheduler:
        from .executors import check_scheduler

        check_scheduler(run.scheduler)  # a malformed address fails before anything starts
    geom = geometry_from_robot(robot)
    xs, ys = robot.grid.xs, robot.grid.ys
    check_compute(compute, geom)
    solvers, extra = _solver_set(geom, compute)
    task, specs = _task_and_specs(geom, xs, ys, compute, robot.grid, solvers)
    warm_up(geom)  # load the compiled kernels before the pool forks
    return sweep_grid(
        out,
        grid_axes(robot.grid),
        task,
        specs,
        store.run_attrs(robot, str(compute.model), extra),
        stats=stat_fields(robot.robot_class),
        totals=getattr(robot.grid, "phi", None) is not None,
        counts=count_keys(compute),
        chunk_size=solver_chunk(run.chunk_size or DEFAULT_CHUNK, compute, geom.n_cables, geom.dof),
        workers=run.workers or 1,
        executor=str(run.executor),
        scheduler=run.scheduler,
        resume=resume,
        compress=None if run.compress is None else str(run.compress),
        progress=progress,
        note=note,
        guard=guard,
        check_space=check_space,
    )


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
    options: SweepOptions | None = None,
    *,
    progress: Callable[[int, int], None] | None = None,
    check_memory: bool = True,
    workers: int | None = None,
    chunk_size: int | None = None,
    executor: str | None = None,
    scheduler: str | None = None,
    wfw_method: str | None = None,
    polygon: int | None = None,
    model: str | None = None,
    solver: str | None = None,
) -> MemorySweep:
    """``run_sweep`` without a file: the same tasks, executors and statistics, the fields
    gathered into arrays of the grid's shape. Every field and the summary are bitwise those
    of the file ``run_sweep`` writes for the same options (its ``compress`` does not apply
    here). ``options`` and the old keyword arguments as for ``run_sweep``. Nothing is
    written; an interrupt (KeyboardInterrupt) loses everything. ``check_memory``: refuse
    fields larger than the memory available (CdprError) before anything runs."""
    from . import store
    from .executors import check_memory as memory_check
    from .executors import check_scheduler

    options = _sweep_options(
        options,
        workers=workers,
        chunk_size=chunk_size,
        executor=executor,
        scheduler=scheduler,
        wfw_method=wfw_method,
        polygon=polygon,
        model=model,
        solver=solver,
    )
    compute, run = options.compute, options.execution
    executor, scheduler, workers = str(run.executor), run.scheduler, run.workers or 1
    if scheduler:
        check_scheduler(scheduler)
    geom = geometry_from_robot(robot)
    xs, ys = robot.grid.xs, robot.grid.ys
    check_compute(compute, geom)
    solvers, extra = _solver_set(geom, compute)
    task, specs = _task_and_specs(geom, xs, ys, compute, robot.grid, solvers)
    warm_up(geom)
    axes = grid_axes(robot.grid)
    layout = store.Layout(
        tuple(axes),
        dict(specs),
        rows_per_chunk(xs.size, solver_chunk(run.chunk_size or DEFAULT_CHUNK, compute, geom.n_cables, geom.dof)),
        count_keys(compute),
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
    attrs = store.run_attrs(robot, str(compute.model), extra)
    statistics.areas = region_areas(layout, lambda name, i0, i1: fields[name][i0:i1], attrs)
    summary = statistics.summary()
    summary = {key: summary[key] for key in layout.summary_keys()}
    return MemorySweep(tuple(axes), fields, out_specs, attrs, summary)
