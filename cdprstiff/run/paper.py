"""The paper's job: Cases 1 to 6 swept into result files with both stiffness models, the
grid-convergence study and the converged statistics (``views.paper`` sets them beside the
published values)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import CdprError
from ..options import Model, SweepOptions

if TYPE_CHECKING:
    from ..robot.model import Robot

CASES = tuple(f"case{i}" for i in range(1, 7))
# Table 4 to a few tenths of a point in about a second for the six cases. Not 1001: that grid
# puts a point 25 um from the anchors (cos(pi/3), +/-sin(pi/3)) of Cases 1 to 3, where
# k = EA/l is huge, and that single point moves the mean max stiffness by 8 % (see --converge).
DEFAULT_N = 801
CONVERGE_NS = (101, 201, 401, 801, 1601)  # the grid spacing halves from one to the next
CONVERGED_RTOL = 1e-3
OUTPUT = Path("results") / "paper"  # where `cdprstiff paper` (and so `make paper`) writes
HINT = "give another directory with -o"  # the advice of every message about an output it cannot use

Progress = Callable[[int, int], None] | None


def result_files(root: Path) -> list[Path]:
    """``root/*.h5``, then ``root/paper/*.h5`` (this job's), each sorted by name; CdprError if none."""
    paths = sorted(root.glob("*.h5")) + sorted((root / OUTPUT.name).glob("*.h5"))
    if not paths:
        raise CdprError(
            f"no result files given and {root}/*.h5 and {root}/{OUTPUT.name}/*.h5 match nothing; "
            "run `cdprstiff sweep` or `cdprstiff paper` first"
        )
    return paths


def sweep_cases(
    robots: dict[str, Robot],
    out: Path,
    n: int,
    *,
    workers: int,
    force: bool = False,
    progress: Callable[[str], Progress] = lambda label: None,
    note: Callable[[str], None],
) -> tuple[dict[str, dict], dict[str, dict]]:
    """Sweep every robot on an ``n`` x ``n`` grid into ``out/<case>.h5`` (the elastic model)
    and ``out/<case>_full.h5`` (the full model); their summaries, {case: summary} of each.

    ``progress(label)`` gives each sweep's progress callback (closed after the sweep if it has
    a ``close``); ``force`` and ``note`` as for ``api.sweep_file``.
    """
    from .jobs import sweep_to_file

    if out.exists() and not out.is_dir():
        raise CdprError(f"{out}: -o names the directory for the result files, and this is not one; {HINT}")
    elastic: dict[str, dict] = {}
    full: dict[str, dict] = {}
    for summaries, label, suffix, model in (
        (elastic, "", "", Model.ELASTIC),
        (full, " (full model)", "_full", Model.FULL),
    ):
        options = SweepOptions(model=model, workers=workers)
        for case, robot in robots.items():
            show = progress(f"sweep {case}{label}")
            try:
                summaries[case] = sweep_to_file(
                    robot.with_grid(n=n),
                    out / f"{case}{suffix}.h5",
                    options,
                    force=force,
                    progress=show,
                    note=note,
                    hint=HINT,
                )
            finally:
                close = getattr(show, "close", None)
                if close is not None:
                    close()
    return elastic, full


def convergence(robots: dict[str, Robot], workers: int, ns: tuple[int, ...] = CONVERGE_NS) -> dict:
    """Summary statistics of every robot at each grid size (in memory, no files).

    Returns {case: {summary key: [value at each n]}}.
    """
    from ..analysis.robots import STATS
    from ..kernels.kinematics import geometry_from_robot
    from .sweep import DEFAULT_CHUNK, Statistics, iter_chunks

    out: dict[str, dict[str, list[float]]] = {}
    for case, robot in robots.items():
        series: dict[str, list[float]] = {key: [] for key in STATS}
        for n in ns:
            r = robot.with_grid(n=n)
            xs, ys = r.grid.xs, r.grid.ys
            stats = Statistics(ys.size, xs.size)
            for chunk in iter_chunks(geometry_from_robot(r), xs, ys, workers, DEFAULT_CHUNK):
                stats.add(chunk)
            summary = stats.summary()
            for key in STATS:
                series[key].append(float(summary[key]))
        out[case] = series
    return out


def converged(robots: dict[str, Robot], rtol: float = CONVERGED_RTOL, workers: int = 1) -> dict:
    """Every case's statistics of Tables 3 and 4 converged to ``rtol`` with error bars
    (``analysis.integrate_robot``): {case: Integration}."""
    from ..analysis import integrate_robot

    return {case: integrate_robot(robot, rtol, workers=workers) for case, robot in robots.items()}
