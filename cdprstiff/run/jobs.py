"""The sweeps the API starts: workers and chunk size chosen, the output checked and guarded."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import CdprError, ResultFileError
from ..options import SweepOptions, WfwMethod

if TYPE_CHECKING:
    from ..robot.model import Robot

Note = Callable[[str], None]
Progress = Callable[[int, int], None] | None


def _grid_label(names, sizes) -> str:
    return " x ".join(str(s) for s in reversed(list(sizes))) + f" ({', '.join(reversed(list(names)))})"


def differs(out: Path, robot: Robot, options: SweepOptions) -> str | None:
    """Why the existing result ``out`` is not a result of this sweep (another robot, grid,
    model or WFW method), or None: then replacing it loses nothing that this sweep does not
    make again."""
    import numpy as np

    from . import store
    from .sweep import grid_axes

    try:
        row = store.read_summary(out)
        text = store.read_robot_yaml(out)
        axes = store.read_fields(out, ())
    except ResultFileError as exc:
        return f"and is not a cdprstiff result this sweep may replace ({exc})"
    if text != robot.source:
        where = f" from {row['robot_path']}" if row.get("robot_path") else ""
        return f"made from another robot file ({row['name']}{where})"
    mine = grid_axes(robot.grid)
    names = list(row.get("axes", ()))
    if names != [name for name, _ in mine] or not all(
        np.array_equal(axes[name], values) for name, values in mine if name in axes
    ):
        theirs = _grid_label(names, row.get("grid", ()))
        ours = _grid_label([n for n, _ in mine], [v.size for _, v in mine])
        return f"made on another grid ({theirs}, not {ours})"
    if row.get("model", "elastic") != str(options.model):
        return f"made with the {row.get('model')} model, not {options.model}"
    if row.get("wfw_method", "exact") != str(options.wfw_method):
        return f"made with --wfw-method {row.get('wfw_method', 'exact')}, not {options.wfw_method}"
    if options.wfw_method == WfwMethod.LP and row.get("polygon") != options.polygon:
        return f"made with --polygon {row.get('polygon')}, not {options.polygon}"
    return None


def guard(robot: Robot, options: SweepOptions, force: bool, note: Note, hint: str | None = None):
    """The check ``run_sweep`` makes once it holds the output's lock (``sweep_grid``): an
    interrupted sweep in the partial file is continued only with ``resume``, discarded only
    with ``force``; an existing result that ``differs`` is replaced only with ``force``."""

    def check(out: Path, resume: bool, unresumable: str | None = None) -> None:
        from . import store
        from .files import partial_path

        tmp = partial_path(out)
        if not resume and tmp.exists():
            record = store.partial_record(out)
            what = f"{record[0]} of {record[1]} chunks done" if record else "its record of chunks cannot be read"
            if record is None:
                unresumable = unresumable or "its record of chunks cannot be read"
            if not force and unresumable:  # --resume would be refused: say what works
                done = f" ({what})" if record else ""
                raise CdprError(
                    f"{tmp}: an interrupted sweep is there{done} that this one cannot continue ({unresumable}); "
                    "run the same command with --force to start over"
                )
            if not force:
                raise CdprError(
                    f"{tmp}: an interrupted sweep is there ({what}); run the same command with --resume to "
                    "continue it, or with --force to start over"
                )
            note(f"{tmp}: discarded ({what}); starting over (--force)")
        if not force and (out.exists() or out.is_symlink()):
            problem = differs(out, robot, options)
            if problem:
                advice = hint or "give another name with -o"
                raise CdprError(f"{out}: exists, {problem}; --force replaces it, or {advice}")

    return check


def workers_and_chunk(robot: Robot, options: SweepOptions) -> tuple[int, int]:
    """The worker processes (default: every core) and grid points per task of a sweep."""
    from .sweep import choose_chunk_size, default_workers

    workers = options.workers or default_workers()
    chunk = options.chunk_size or choose_chunk_size(robot, workers, options.compute)
    return workers, chunk


def sweep_to_file(
    robot: Robot,
    out: Path,
    options: SweepOptions,
    *,
    resume: bool = False,
    force: bool = False,
    progress: Progress = None,
    note: Note,
    hint: str | None = None,
) -> dict[str, float | int]:
    """Sweep ``robot``'s grid into the result file ``out`` (see ``api.sweep_file``); the summary.
    A signal that came too late to stop it (the result is complete) is a note."""
    from . import interrupt
    from .files import check_output, partial_path
    from .sweep import run_sweep

    check_output(out, hint=hint)
    if resume and not partial_path(out).exists():
        note(f"no {partial_path(out)} to resume; starting from the beginning")
        resume = False
    workers, chunk = workers_and_chunk(robot, options)
    before = interrupt.received()
    summary = run_sweep(
        robot,
        out,
        replace(options, workers=workers, chunk_size=chunk),
        resume=resume,
        progress=progress,
        note=note,
        guard=guard(robot, options, force, note, hint),
        check_space=not force,
    )
    if interrupt.received() and not before:  # only where the console script handles the signals
        note(f"{interrupt.signal_name()} came as the sweep finished; the result is complete in {out}")
    return summary


def sweep_in_memory(robot: Robot, options: SweepOptions, progress: Progress = None, force: bool = False):
    """Sweep ``robot``'s grid in memory (``run.sweep.MemorySweep``); fields larger than the
    memory available are refused unless ``force``."""
    from .sweep import sweep_memory

    workers, chunk = workers_and_chunk(robot, options)
    return sweep_memory(
        robot, replace(options, workers=workers, chunk_size=chunk), progress=progress, check_memory=not force
    )


def study_to_file(study, out: Path, *, workers: int, progress: Progress = None, scheduler=None, converged=None) -> dict:
    """Run a design study into the study file ``out`` (see ``api.study_file``); what the CLI prints."""
    from .study import run_study

    if out.is_dir():
        raise CdprError(f"{out}: is a directory; give a file name with -o")
    result = run_study(study, out, workers=workers, progress=progress, scheduler=scheduler, converged=converged)
    grid = study.grid
    shape = tuple(int(v) for v in grid.shape)
    return {"name": study.name, "file": str(out), "nx": grid.nx, "ny": grid.ny, "shape": shape, **result}
