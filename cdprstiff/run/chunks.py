"""A grid cut into chunks of whole rows: the grid as named axes (``grid_axes``), the chunks'
row ranges (``plan_chunks``), their size chosen from the work per point and the worker count
(``choose_chunk_size``), and what a task gives back for one (``Chunk``).

A grid is a tuple of named axes from the slowest to the fastest; a *row* is one value of
every leading axis (nx points along the last one), and a chunk is a range of flat rows.
Results never depend on the chunking.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..options import Compute
from ..robot.model import Robot

DEFAULT_CHUNK = 65536  # grid points per task
SOLVER_CHUNK = 2048  # at most this many per task when every point costs an LP or QP (about 0.5 s)


@dataclass
class Chunk:
    """Rows r0:r1 of the grid, every field (shape (r1 - r0, nx)), and per-row statistics."""

    r0: int
    r1: int
    fields: dict[str, np.ndarray]
    n_wcw: np.ndarray  # (rows,) int64
    n_wfw: np.ndarray  # (rows,) int64
    sums: dict[str, np.ndarray]  # (rows,) sums over the WCW points of each row
    counts: dict[str, np.ndarray] = field(default_factory=dict)  # (rows,) int64, with options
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


def solver_chunk(chunk_size: int, options: Compute | None, n_cables: int, dof: int = 2) -> int:
    """``chunk_size``, capped at SOLVER_CHUNK when every point costs a solver call (results
    do not depend on the chunking; small tasks keep the progress display and the load even)."""
    if options is not None and options.solves_per_point(n_cables, dof):
        return min(chunk_size, SOLVER_CHUNK)
    return chunk_size


# ---------------------------------------------------------------- the chunking, chosen


TASKS_PER_WORKER = 4  # tasks a worker gets at least, where the grid allows: the load stays even
MIN_TASK_POINTS = 8192  # the compiled kernels: below, a task costs more in messages than in work


def choose_chunk_size(
    robot: Robot,
    workers: int,
    compute: Compute | str | None = None,
    model: str = "elastic",
    *,
    wfw_method: str = "exact",
) -> int:
    """Grid points per task for a sweep with options ``compute`` (a ``Compute``; default:
    the plain one) of ``robot``'s grid on ``workers`` processes, from the work per point:
    about TASKS_PER_WORKER tasks per worker (so that every core is busy to the end, on small
    grids too), at most DEFAULT_CHUNK points per task, and at most SOLVER_CHUNK where every
    point costs an LP or QP (about 0.5 s a task); at least MIN_TASK_POINTS points (one row
    with a solver). Results do not depend on it. The old form ``choose_chunk_size(robot,
    workers, wfw_method, model)`` (texts in place of ``compute``) still works."""
    if not isinstance(compute, Compute):
        compute = Compute(wfw_method=wfw_method if compute is None else compute, model=model)
    solves = compute.solves_per_point(robot.n_cables, robot.dof)
    cap = SOLVER_CHUNK if solves else DEFAULT_CHUNK
    if workers <= 1:
        return cap
    least = robot.grid.nx if solves else MIN_TASK_POINTS
    share = -(-robot.grid.n_points // (workers * TASKS_PER_WORKER))
    return max(least, min(cap, share))
