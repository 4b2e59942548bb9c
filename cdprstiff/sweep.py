"""Grid -> chunks of whole rows -> executor -> results streamed into the store in grid order."""

from __future__ import annotations

import math
import mmap
import multiprocessing
import os
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .fields import DTYPES, FIELDS, empty_fields, evaluate
from .kinematics import Geometry, geometry_from_robot
from .robot import Robot

DEFAULT_CHUNK = 65536  # grid points per task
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


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def plan_chunks(ny: int, nx: int, chunk_size: int) -> list[tuple[int, int]]:
    """Row ranges of about ``chunk_size`` points each (at least one whole row)."""
    rows = max(1, chunk_size // nx)
    return [(r0, min(r0 + rows, ny)) for r0 in range(0, ny, rows)]


def evaluate_rows(
    geom: Geometry, xs: np.ndarray, ys: np.ndarray, r0: int, r1: int, out: dict[str, np.ndarray] | None = None
) -> Chunk:
    """Evaluate grid rows r0:r1 (``xs`` shape (nx,), ``ys`` shape (ny,), both [m]).

    ``out``, if given, holds arrays of shape (>= r1 - r0, nx) to write the fields into.
    """
    nx = xs.size
    rows = r1 - r0
    if out is None:
        out = empty_fields((rows, nx))
    fields = {name: out[name][:rows] for name in FIELDS}
    step = max(1, _BLOCK // nx)
    px = xs[None, :]
    for b0 in range(0, rows, step):
        b1 = min(b0 + step, rows)
        evaluate(geom, px, ys[r0 + b0 : r0 + b1, None], out={name: v[b0:b1] for name, v in fields.items()})
    wcw = fields["wcw"].view(bool)
    # Per-row sums: a row's sum does not depend on how rows are chunked, so the final
    # statistics (an exact fsum over rows) are bitwise the same for any chunk size.
    sums = {name: np.where(wcw, fields[name], 0.0).sum(axis=1) for name in STAT_FIELDS}
    return Chunk(
        r0=r0,
        r1=r1,
        fields=fields,
        n_wcw=np.count_nonzero(wcw, axis=1),
        n_wfw=np.count_nonzero(fields["wfw"], axis=1),
        sums=sums,
    )


class Statistics:
    """Accumulates per-row statistics; the summary of the paper's Tables 3 and 4."""

    def __init__(self, ny: int, nx: int):
        self.nx = nx
        self.n_wcw = np.zeros(ny, dtype=np.int64)
        self.n_wfw = np.zeros(ny, dtype=np.int64)
        self.sums = {name: np.zeros(ny) for name in STAT_FIELDS}

    def add(self, chunk: Chunk) -> None:
        sl = slice(chunk.r0, chunk.r1)
        self.n_wcw[sl] = chunk.n_wcw
        self.n_wfw[sl] = chunk.n_wfw
        for name in STAT_FIELDS:
            self.sums[name][sl] = chunk.sums[name]

    def summary(self) -> dict[str, float | int]:
        """Means over the WCW points (nan when it is empty) and coverages of all points."""
        n_points = self.n_wcw.size * self.nx
        n_wcw = int(self.n_wcw.sum())
        n_wfw = int(self.n_wfw.sum())
        out: dict[str, float | int] = {}
        for name in STAT_FIELDS:
            out[f"mean_{name}"] = math.fsum(self.sums[name].tolist()) / n_wcw if n_wcw else math.nan
        out.update(
            wcw_coverage=n_wcw / n_points,
            wfw_coverage=n_wfw / n_points,
            n_points=n_points,
            n_wcw=n_wcw,
            n_wfw=n_wfw,
        )
        return out


class _Slots:
    """Output buffers shared with forked workers: a worker writes a chunk's fields into a
    slot and returns only its statistics, so no field data is pickled through a pipe."""

    def __init__(self, count: int, rows: int, nx: int):
        self.shapes = (rows, nx)
        self.size = sum(rows * nx * np.dtype(DTYPES[name]).itemsize for name in FIELDS)
        self.buf = mmap.mmap(-1, count * self.size)  # anonymous and MAP_SHARED: inherited by fork

    def views(self, slot: int) -> dict[str, np.ndarray]:
        out, offset = {}, slot * self.size
        for name in FIELDS:
            dtype = np.dtype(DTYPES[name])
            count = self.shapes[0] * self.shapes[1]
            out[name] = np.frombuffer(self.buf, dtype, count, offset).reshape(self.shapes)
            offset += count * dtype.itemsize
        return out


# Worker state, set once per process by the pool initializer.
_WORKER: dict = {}


def _init_worker(geom: Geometry, xs: np.ndarray, ys: np.ndarray, slots: _Slots | None) -> None:
    _WORKER.update(geom=geom, xs=xs, ys=ys, slots=slots)


def _run_chunk(r0: int, r1: int, slot: int) -> Chunk:
    slots = _WORKER["slots"]
    out = slots.views(slot) if slots is not None else None
    chunk = evaluate_rows(_WORKER["geom"], _WORKER["xs"], _WORKER["ys"], r0, r1, out)
    if slots is not None:
        chunk.fields = {}  # the data is in the shared slot
    return chunk


def iter_chunks(geom: Geometry, xs: np.ndarray, ys: np.ndarray, workers: int, chunk_size: int):
    """Yield every Chunk of the grid, in any order, with at most 2 x workers in flight.

    A yielded chunk's fields may live in a shared buffer that is reused once the consumer
    asks for the next chunk: write them out (or copy them) before that.
    """
    plan = plan_chunks(ys.size, xs.size, chunk_size)
    workers = max(1, min(workers, len(plan)))
    if workers == 1:
        rows = plan[0][1] - plan[0][0]
        out = empty_fields((rows, xs.size))
        for r0, r1 in plan:
            yield evaluate_rows(geom, xs, ys, r0, r1, out)
        return
    fork = "fork" in multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("fork" if fork else "spawn")
    nslots = 2 * workers
    slots = _Slots(nslots, plan[0][1] - plan[0][0], xs.size) if fork else None
    free = list(range(nslots))
    initargs = (geom, xs, ys, slots)
    with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker, initargs=initargs) as pool:
        todo = iter(plan)
        pending: dict = {}
        try:
            while True:
                while free:
                    nxt = next(todo, None)
                    if nxt is None:
                        break
                    slot = free.pop()
                    pending[pool.submit(_run_chunk, *nxt, slot)] = slot
                if not pending:
                    break
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    slot = pending.pop(fut)
                    chunk = fut.result()
                    if slots is not None:
                        chunk.fields = {k: v[: chunk.r1 - chunk.r0] for k, v in slots.views(slot).items()}
                    yield chunk
                    free.append(slot)
        except BaseException:
            for fut in pending:
                fut.cancel()
            raise


def run_sweep(
    robot: Robot,
    out: Path,
    *,
    workers: int = 1,
    chunk_size: int = DEFAULT_CHUNK,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, float | int]:
    """Sweep the robot's grid and write the result file ``out``; returns the summary.

    The file appears only when complete. Results do not depend on ``workers`` or
    ``chunk_size``.
    """
    from . import store

    geom = geometry_from_robot(robot)
    xs, ys = robot.grid.xs, robot.grid.ys
    stats = Statistics(ys.size, xs.size)
    done = 0
    with store.SweepWriter(out, robot, xs, ys) as writer:
        for chunk in iter_chunks(geom, xs, ys, workers, chunk_size):
            writer.write_rows(chunk.r0, chunk.fields)
            stats.add(chunk)
            done += chunk.fields["wcw"].size
            if progress:
                progress(done, xs.size * ys.size)
        summary = stats.summary()
        writer.finish(summary)
    return summary
