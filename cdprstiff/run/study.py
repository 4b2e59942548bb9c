"""Design studies: every distinct cable routing of a family, swept, and the Pareto front.

A study file names a family; ``parse_study`` validates it (with the robot file's loader and
checks), ``enumerate_designs`` lists each distinct design once, ``evaluate_designs`` sweeps
them in parallel with the sweep's kernels and statistics (``sweep.evaluate_rows``,
``sweep.Statistics``), and ``pareto_front`` keeps the designs nothing beats on mean
lambda_min, mean ratio, WCW coverage and WFW coverage (all maximised).

The parts: ``study_plan`` (the family, its distinct cables and designs: which designs are
distinct is told there), ``study_schema`` (the study file), ``pareto`` (the front); this
module sweeps the designs and writes the study file (``run_study``), and names the parts'
public names too.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from contextlib import closing
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import CdprError
from ..kernels.geometry import Geometry, geometry_from_robot
from ..robot.model import Grid, Robot
from .chunks import DEFAULT_CHUNK, plan_chunks
from .pareto import OBJECTIVES, dominated_by, dominates, objective_matrix, pareto_front
from .statistics import STAT_FIELDS, Statistics, stat_fields
from .study_plan import (
    SHAPES,
    CableKey,
    Design,
    Family,
    Route,
    Study,
    cable_shape,
    congruent_designs,
    design_lower_bound,
    design_robot,
    design_yaml,
    enumerate_designs,
    family_cables,
    isometries,
    locate,
    route_names,
    route_text,
)
from .study_schema import load_study, parse_study, resolve_study
from .sweep import RowTask

__all__ = [
    "OBJECTIVES",
    "SHAPES",
    "SUMMARY_KEYS",
    "CableKey",
    "Design",
    "Family",
    "Route",
    "Study",
    "cable_shape",
    "congruent_designs",
    "converge_designs",
    "design_lower_bound",
    "design_robot",
    "design_summary",
    "design_yaml",
    "dominated_by",
    "dominates",
    "enumerate_designs",
    "evaluate_designs",
    "family_cables",
    "isometries",
    "load_study",
    "locate",
    "objective_matrix",
    "pareto_front",
    "parse_study",
    "resolve_study",
    "route_names",
    "route_text",
    "run_study",
    "summary_keys",
]

SUMMARY_KEYS = ("mean_lambda_min", "mean_lambda_max", "mean_ratio", "wcw_coverage", "wfw_coverage", "n_wcw", "n_wfw")


def summary_keys(robot_class: str = "planar_point") -> tuple[str, ...]:
    """The summary keys a study keeps of each design: SUMMARY_KEYS, then the means of the further
    fields of the class (``mean_lambda_mid`` of a spatial point mass), as a sweep's summary has them."""
    return (*SUMMARY_KEYS, *(f"mean_{s}" for s in stat_fields(robot_class) if s not in STAT_FIELDS))


def design_summary(geom: Geometry, grid: Grid, out: dict | None = None, chunk_size: int = DEFAULT_CHUNK):
    """The sweep summary of one design's grid (``sweep.Statistics``; memory bounded by the
    chunk), bitwise what ``sweep.run_sweep`` writes for the same robot."""
    stats = Statistics(grid.n_rows, grid.nx, stats=stat_fields(geom.robot_class))
    task = RowTask(geom, grid)
    for r0, r1 in plan_chunks(grid.n_rows, grid.nx, chunk_size):
        stats.add(task(r0, r1, out))
    return stats.summary()


def _design_range(geoms: tuple[Geometry, ...], grid: Grid, i0: int, i1: int, out=None) -> list[tuple[int, dict]]:
    # the task of the executors: (i0, i1) is a range of designs, not of grid rows
    return [(i, design_summary(geoms[i], grid)) for i in range(i0, i1)]


def _batches(n: int, workers: int) -> list[tuple[int, int]]:
    size = max(1, min(32, math.ceil(n / (8 * workers))))  # a few tasks per worker to balance the load
    return [(i, min(i + size, n)) for i in range(0, n, size)]


def evaluate_designs(
    study: Study,
    designs: list[Design],
    *,
    workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
    scheduler: str | None = None,
) -> list[dict[str, float | int]]:
    """Sweep every design on the study's grid; their summaries, in the order of ``designs``.

    Designs are spread over ``workers`` processes (1 runs in-process), or over the
    dask.distributed cluster at ``scheduler`` (``tcp://host:port``, the sweep's dask
    executor); each design's grid is evaluated whole by one worker, so only the small
    Geometry goes out and the summary comes back. The summaries are those
    ``sweep.run_sweep`` writes for the same robot, bitwise.
    """
    grid = study.grid
    geoms = [geometry_from_robot(design_robot(study, d)) for d in designs]
    from .executors import run_dask, run_local

    task = partial(_design_range, tuple(geoms), grid)
    if geoms:
        from ..kernels.compiled import warm_up

        warm_up(geoms[0])  # load the compiled kernels before the pool forks
    plan = _batches(len(geoms), max(1, workers) if not scheduler else 8)  # a cluster's size is unknown here
    if progress:
        progress(0, len(designs) * grid.n_points)
    if scheduler:
        batches = run_dask(task, plan, max(1, workers), scheduler, what="designs")
    else:
        batches = run_local(task, plan, max(1, workers), what="designs")
    return _gather(batches, len(designs), progress, grid.n_points)


def _gather(batches, count: int, progress, weight: int) -> list:
    """The results of an executor's batches of designs [(design, result), ...], in design
    order; ``progress(done, count x weight)`` after each batch. The executor's workers stop
    when this returns, however it returns."""
    out: list = [None] * count
    done = 0
    with closing(batches):
        for results in batches:
            for i, result in results:
                out[i] = result
            done += len(results) * weight
            if progress:
                progress(done, count * weight)
    return out


# ---------------------------------------------------------------- the Pareto front, and the whole study


def _converged_range(robots: tuple[Robot, ...], rtol: float, i0: int, i1: int, out=None) -> list[tuple[int, dict]]:
    # the task of the executors: (i0, i1) a range of designs, integrated to rtol
    from ..analysis import integrate_robot

    results = []
    for i in range(i0, i1):
        res = integrate_robot(robots[i], rtol)
        results.append((i, {k: (e.value, e.error) for k, e in res.stats.items()} | {"points": res.points}))
    return results


def converge_designs(
    study: Study, designs: list[Design], rtol: float, *, workers: int = 1, progress=None
) -> list[dict[str, Any]]:
    """Every design's statistics converged to ``rtol`` (``analysis.integrate_robot``):
    {statistic: (value, error bar)} and ``points`` (the evaluations it took), in the order of
    ``designs``, spread over ``workers`` processes like ``evaluate_designs``."""
    from .executors import run_local

    robots = tuple(design_robot(study, d) for d in designs)
    if progress:
        progress(0, len(designs))
    task = partial(_converged_range, robots, rtol)
    batches = run_local(task, _batches(len(robots), max(1, workers)), max(1, workers), what="designs")
    return _gather(batches, len(designs), progress, 1)


def run_study(
    study: Study,
    out: Path,
    *,
    workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
    scheduler: str | None = None,
    converged: float | None = None,
    converged_progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Enumerate, sweep, find the front and locate the reference cases; write ``out``.

    With ``converged`` (a relative tolerance), also integrate every design to it and find
    the front of the converged statistics (columns ``<objective>_converged`` and
    ``<objective>_error``, ``pareto_converged``; attributes ``converged_rtol``,
    ``n_front_converged``, ``n_front_changes``: the designs whose front membership differs).

    Returns the numbers the CLI prints: ``n_designs``, ``n_front`` and ``cases``
    [(name, design number or None, on the front, dominating design number or None, why not)]
    (and ``n_front_converged``, ``front_changes``: the designs that joined or left the front).
    """
    from ..version import __version__
    from . import store

    if converged is not None:
        from ..options import real

        converged = real(converged, "--rtol")
    if converged is not None and not (0 < converged < 1):
        raise CdprError(f"--rtol: the relative tolerance must lie in (0, 1), got {converged}")
    if converged is not None and study.dim != 2:
        raise CdprError(
            f"{study.path}: study --converged: integrate supports planar point masses; this family is spatial"
        )
    designs = enumerate_designs(study)
    summaries = evaluate_designs(study, designs, workers=workers, progress=progress, scheduler=scheduler)
    values = objective_matrix(summaries)
    front = pareto_front(values)
    beaten_by = dominated_by(values, front)
    index = {d.key: i for i, d in enumerate(designs)}
    case_of = [""] * len(designs)
    cases = []
    for robot in study.cases:
        found, why = locate(study, robot, index)
        if found is not None:
            case_of[found] = f"{case_of[found]},{robot.name}" if case_of[found] else robot.name
        cases.append((robot.name, robot.path, found, why))
    columns: dict[str, np.ndarray] = {
        "routes": np.array([[route_text(study, r) for r in d.routes] for d in designs], dtype=object).reshape(
            len(designs), study.n_cables
        ),
        "shape": np.array([d.shape for d in designs], dtype=object),
        **{
            k: np.array([s[k] for s in summaries], dtype=np.int64 if k.startswith("n_") else float)
            for k in summary_keys(study.robot_class)
        },
        "pareto": front.astype(np.uint8),
        "dominated_by": beaten_by,
        "case": np.array(case_of, dtype=object),
        "congruent": congruent_designs(study, designs),
    }
    extra: dict[str, Any] = {}
    changes: list[int] = []
    if converged is not None:
        conv = converge_designs(study, designs, converged, workers=workers, progress=converged_progress)
        cvalues = np.array([[c[k][0] for k in OBJECTIVES] for c in conv], dtype=float).reshape(-1, len(OBJECTIVES))
        cfront = pareto_front(cvalues)
        for k in OBJECTIVES:
            columns[f"{k}_converged"] = np.array([c[k][0] for c in conv], dtype=float)
            columns[f"{k}_error"] = np.array([c[k][1] for c in conv], dtype=float)
        columns["pareto_converged"] = cfront.astype(np.uint8)
        changes = [int(i) for i in np.flatnonzero(cfront != front)]
        extra = {
            "converged_rtol": float(converged),
            "n_front_converged": int(cfront.sum()),
            "n_front_changes": len(changes),
        }
    order = np.flatnonzero(front)
    order = order[np.argsort(-np.nan_to_num(values[order, 0], nan=-np.inf), kind="stable")]
    attrs = {
        "name": study.name,
        "description": study.description,
        "study_yaml": study.source,
        "study_path": study.path,
        "robot_class": study.robot_class,
        "model": "elastic",
        "cdprstiff_version": __version__,
        "n_designs": len(designs),
        "n_cables": study.n_cables,
        "shapes": list(study.shapes),
        "symmetry": study.symmetry,
        "mirror": study.mirror,
        "objectives": list(OBJECTIVES),
        "nx": study.grid.nx,
        "ny": study.grid.ny,
        "grid_x": list(study.grid.x),
        "grid_y": list(study.grid.y),
        **({"nz": study.grid.nz, "grid_z": list(study.grid.z)} if study.grid.z is not None else {}),
        "n_points": study.grid.n_points,
        "n_front": int(front.sum()),
        **extra,
    }
    case_columns = {
        "name": np.array([c[0] for c in cases], dtype=object),
        "path": np.array([c[1] for c in cases], dtype=object),
        "design": np.array([-1 if c[2] is None else c[2] for c in cases], dtype=np.int64),
        "note": np.array([c[3] for c in cases], dtype=object),
    }
    store.write_study(
        out, attrs, np.array(study.anchors, dtype=float), list(study.anchor_names), columns, order, case_columns
    )
    placed = [
        (name, found, found is not None and bool(front[found]), None if found is None else int(beaten_by[found]), why)
        for name, _, found, why in cases
    ]
    result = {"n_designs": len(designs), "n_front": int(front.sum()), "cases": placed}
    if converged is not None:
        result.update(n_front_converged=extra["n_front_converged"], front_changes=changes, converged_rtol=converged)
    return result
