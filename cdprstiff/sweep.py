"""Grid -> chunks of whole rows -> an executor -> results streamed into the store."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from .executors import default_workers, run_dask, run_local
from .fields import FIELDS, SPECS, empty_fields, evaluate
from .kinematics import Geometry, geometry_from_robot
from .robot import Robot

__all__ = ["default_workers", "evaluate_rows", "iter_chunks", "plan_chunks", "run_sweep"]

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


def rows_per_chunk(nx: int, chunk_size: int) -> int:
    """Whole rows in a chunk of about ``chunk_size`` points (at least one)."""
    return max(1, chunk_size // nx)


def plan_chunks(ny: int, nx: int, chunk_size: int, rows: int | None = None) -> list[tuple[int, int]]:
    """Row ranges of ``rows`` rows (default: about ``chunk_size`` points) each."""
    rows = rows or rows_per_chunk(nx, chunk_size)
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

    def rows(self) -> dict[str, np.ndarray]:
        """The per-row arrays, by name (what a partial file keeps)."""
        return {"n_wcw": self.n_wcw, "n_wfw": self.n_wfw, **{f"sum_{k}": v for k, v in self.sums.items()}}

    def load_rows(self, rows: dict[str, np.ndarray]) -> None:
        """Restore the per-row arrays saved by ``rows``."""
        self.n_wcw[:] = rows["n_wcw"]
        self.n_wfw[:] = rows["n_wfw"]
        for name in STAT_FIELDS:
            self.sums[name][:] = rows[f"sum_{name}"]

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


def iter_chunks(geom: Geometry, xs: np.ndarray, ys: np.ndarray, workers: int, chunk_size: int = DEFAULT_CHUNK):
    """Yield every Chunk of the grid from a local pool (in memory; any order).

    A yielded chunk's fields may live in a shared buffer that is reused once the consumer
    asks for the next chunk: use them (or copy them) before that.
    """
    task = partial(evaluate_rows, geom, xs, ys)
    yield from run_local(task, plan_chunks(ys.size, xs.size, chunk_size), workers, SPECS, xs.size)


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
) -> dict[str, float | int]:
    """Sweep the robot's grid into the result file ``out``; returns the summary.

    Finished chunks go into ``out.partial`` as they arrive, with a record of which are done;
    the file is renamed to ``out`` when every chunk is in. With ``resume`` the chunks already
    in the partial file are kept (the file must come from the same robot, grid and model).
    Results do not depend on ``workers``, ``chunk_size``, the executor or resuming.
    """
    from . import store

    geom = geometry_from_robot(robot)
    xs, ys = robot.grid.xs, robot.grid.ys
    stats = Statistics(ys.size, xs.size)
    rows = rows_per_chunk(xs.size, chunk_size)
    with store.SweepWriter(out, robot, xs, ys, SPECS, rows, resume=resume) as writer:
        if writer.rows_per_chunk != rows:  # a resumed file keeps its own chunking
            rows = writer.rows_per_chunk
        plan = plan_chunks(ys.size, xs.size, chunk_size, rows)
        done = writer.done_chunks()
        if done:
            stats.load_rows(writer.saved_rows())
        todo = [rc for i, rc in enumerate(plan) if i not in done]
        task = partial(evaluate_rows, geom, xs, ys)
        if executor == "dask" or scheduler:
            chunks = run_dask(task, todo, workers, scheduler)
        else:
            chunks = run_local(task, todo, workers, SPECS, xs.size)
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
