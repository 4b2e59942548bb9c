"""The Python API of cdprstiff, the one facade the CLI calls: robots, sweeps, poses, results,
tables, figures, converged statistics, design studies and the paper's job.

Every function takes a robot as a ``Robot`` or as anything ``load_robot`` reads (a path, a
bundled name such as ``"case1"``, YAML text or a mapping). Errors are the CLI's: a
``CdprError`` (``RobotFileError``, ``ResultFileError``, ``SweepError``, ...) whose message is
the one line the CLI prints. Notes the CLI prints as ``note: ...`` (a stale lock taken over,
the chunks a resumed sweep recovered) go to the ``logging`` logger ``"cdprstiff"``.

Units: positions in m, angles in rad, forces and tensions in N, moments in N m, stiffness
in N/m (translational) and N m/rad (rotational). Importing this module imports nothing heavy:
xarray (and pandas) come with the functions that return a Dataset, numpy with the others.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

from .errors import CdprError, ResultFileError
from .options import DEFAULT_POLYGON, Model, SweepOptions, TableFormat, WfwMethod, check_workers, cores
from .progress import Progress
from .run.dataset import IN_MEMORY
from .run.dataset import as_path as _path
from .run.paper import DEFAULT_N as PAPER_N
from .run.paper import OUTPUT as PAPER_DIR
from .run.poses import WfwProblem
from .views.paper import PaperResult
from .views.probe import PointResult
from .views.report import solver_note, summary_line  # now: nothing is imported once a sweep's workers run

if TYPE_CHECKING:
    import xarray as xr

    from .analysis.adaptive import Integration
    from .robot.model import Robot
    from .run.study import Study

__all__ = [
    "PaperResult",
    "PointResult",
    "WfwProblem",
    "evaluate",
    "integrate",
    "load_robot",
    "load_study",
    "open_result",
    "open_study",
    "paper",
    "plot",
    "point",
    "show",
    "study",
    "study_file",
    "summary",
    "sweep",
    "sweep_file",
    "table",
    "wfw_lp_problem",
]

RobotSource = Union["Robot", str, os.PathLike, Mapping[str, Any]]
ProgressArg = bool | Callable[[int, int], None] | None
_log_note = logging.getLogger("cdprstiff").warning


def _progress(progress: ProgressArg, label: str) -> Callable[[int, int], None] | None:
    if progress is None or progress is False:
        return None
    if progress is True:
        return Progress(label)
    if not callable(progress):
        raise CdprError(f"progress: expected True, False or a callable progress(done, total), got {progress!r:.40}")
    return progress


@contextmanager
def _shown(progress: ProgressArg, label: str) -> Iterator[Callable[[int, int], None] | None]:
    """The progress callback of ``progress`` for a job, closed after it if made here."""
    show = _progress(progress, label)
    try:
        yield show
    finally:
        if show is not progress and show is not None:
            show.close()


# ---------------------------------------------------------------- the command line's needs


def install_signal_handlers() -> None:
    """From now on Ctrl-C and SIGTERM stop a sweep in order (``run.interrupt``; the console script's first step)."""
    from .run import interrupt

    interrupt.install()


def expression(text: str, option: str) -> float:
    """The value of an arithmetic expression as robot files write them (``deg(10)``,
    ``cos(pi/4)``); CdprError naming ``option`` otherwise."""
    from .robot.expr import ExpressionError
    from .robot.expr import evaluate as value

    try:
        return value(text)
    except ExpressionError as exc:
        raise CdprError(f"{option}: {exc}") from None


def result_files(root: str | os.PathLike = "results") -> list[Path]:
    """The result files ``cdprstiff table`` reads when given none: ``root/*.h5`` (what
    ``cdprstiff sweep`` writes), then ``root/paper/*.h5`` (what ``cdprstiff paper`` and ``make
    paper`` write), each sorted by name. CdprError if there are none."""
    from .run.paper import result_files as found

    return found(Path(root))


# ---------------------------------------------------------------- robots


def _load(source, kind: type, parse, load_name, load_path, who: str):
    """``source`` as a ``kind`` (Robot, Study): itself, parsed from a mapping or YAML text
    (several lines, or a flow mapping), or loaded from a bundled name or a path."""
    if isinstance(source, kind):
        return source
    if isinstance(source, Mapping):
        from .robot.edit import dump

        return parse(dump(source), "<mapping>")
    if isinstance(source, str):
        text = "\n" in source or source.lstrip().startswith("{")
        return parse(source, "<text>") if text else load_name(source)
    if isinstance(source, os.PathLike):
        return load_path(Path(source))
    raise TypeError(f"{who}: expected a path, a bundled name, YAML text or a mapping, got {type(source).__name__}")


def load_robot(source: RobotSource) -> Robot:
    """The validated, immutable robot of a robot file, a bundled robot, YAML text or a mapping.

    Parameters
    ----------
    source : Robot, str, path or mapping
        A path (``"my_robot.yaml"``, a ``Path``); the name of a bundled robot (``"case1"`` ...
        ``"case6"``, ``"planar_rigid5"``, ``"spatial_point8"``, ``"spatial_rigid8"``,
        ``"spatial_differential"``); robot YAML text (several lines, or a ``{...}`` flow
        mapping); or a mapping with a robot file's keys (``name``, ``points``, ``cables``,
        ...). A ``Robot`` is returned as it is.

    Returns
    -------
    Robot
        Frozen; ``robot.replace(...)`` makes validated changed copies, ``robot.to_yaml()``
        writes it as a robot file.

    Raises
    ------
    RobotFileError
        Naming the file, the key and (for files) the line, as the CLI does.
    """
    from .robot.bundled import resolve
    from .robot.model import Robot
    from .robot.schema import load_robot as load_file
    from .robot.schema import parse_robot

    return _load(source, Robot, parse_robot, lambda path: load_file(resolve(path)), load_file, "load_robot")


def _grid_robot(robot: RobotSource, n: int | None) -> Robot:
    out = load_robot(robot)
    return out.with_grid(n=n) if n is not None else out


# ---------------------------------------------------------------- sweeps


def sweep_file(
    robot: RobotSource,
    output: str | os.PathLike,
    options: SweepOptions | None = None,
    *,
    n: int | None = None,
    resume: bool = False,
    force: bool = False,
    progress: ProgressArg = None,
    note: Callable[[str], None] | None = None,
    output_hint: str | None = None,
) -> dict[str, float | int]:
    """Sweep a robot's grid into the result file ``output``, as ``cdprstiff sweep`` does; the summary.

    ``options`` (a ``SweepOptions``: model, WFW method, polygon, solver, executor, workers,
    chunk size, compression) default to the CLI's defaults; ``n`` overrides the grid's
    points per axis. The file is ``output`` once complete (written as ``output.partial``,
    see the README's "Output file"). ``resume`` continues an interrupted sweep from the
    partial file; without it, an existing partial file is refused, and so is an existing
    result of another robot, grid, model or WFW method, unless ``force``, and so is a result
    larger than the free disk space (``force`` goes on anyway). ``note`` receives what the
    CLI prints as ``note:`` lines (default: the ``cdprstiff`` logger); ``output_hint`` what a
    message about an unusable output advises (default: another name with ``-o``).

    Returns the summary: means over the WCW (``mean_lambda_min`` ... [N/m]), coverages
    (fractions of the grid points), counts.
    """
    from .run.jobs import sweep_to_file

    options = options or SweepOptions()
    note = note or _log_note
    model = _grid_robot(robot, n)
    out = _path(output)
    with _shown(progress, f"sweep {model.name}") as show:
        return sweep_to_file(
            model, out, options, resume=resume, force=force, progress=show, note=note, hint=output_hint
        )


def sweep(
    robot: RobotSource,
    *,
    n: int | None = None,
    workers: int | None = None,
    model: Model | str = "elastic",
    wfw_method: WfwMethod | str = "exact",
    polygon: int = DEFAULT_POLYGON,
    output: str | os.PathLike | None = None,
    progress: ProgressArg = False,
    solver: str | None = None,
    chunk_size: int | None = None,
    executor: str = "local",
    scheduler: str | None = None,
    compress: str | None = None,
    resume: bool = False,
    force: bool = False,
) -> xr.Dataset:
    """Sweep a robot's grid: every field at every grid point, as an ``xarray.Dataset``.

    Parameters
    ----------
    robot : Robot or anything ``load_robot`` reads
    n : int, optional
        Grid points per axis (the robot's grid otherwise; same extent).
    workers : int, optional
        Processes (default: every core; 1 runs in this process).
    model : "elastic" or "full"
        K = J^T D J, or with the tension term at the tension distribution (Eq. 12).
    wfw_method : "exact" or "lp"; polygon : int
        The WFW by the capacity margin, or by one LP per point against a ``polygon``-gon
        circumscribed about the force disk.
    output : path, optional
        None: in memory, no file is written. A path: the result file is written as
        ``cdprstiff sweep -o output`` writes it (``resume`` and ``force`` as there) and
        returned opened (``open_result``). In memory, fields larger than the memory
        available are refused (CdprError) unless ``force``; into a file, a result larger
        than the free disk space is.
    progress : bool or callable
        True: progress on stderr; a callable is called as ``progress(done, total)`` points.
    solver, chunk_size, executor, scheduler, compress
        As the CLI's ``--solver``, ``--chunk-size``, ``--executor``, ``--scheduler`` and
        ``--compress`` (``compress`` needs ``output``).

    Returns
    -------
    xarray.Dataset
        Dimensions: the grid's axes, slowest first (``y, x``; ``z, y, x``; ``phi, y, x``;
        ``cable`` for ``tension``), coordinates in m (``phi`` in rad). Data variables: the
        fields of the robot's class (``lambda_min``, ``lambda_max`` [N/m], ``ratio``,
        ``wcw``, ``wfw`` (uint8 0/1), ``wfw_margin`` [N]; ``lambda_mid``, ``rot`` ...
        where the class has them; ``wfw_alpha``, ``tension`` [N], ``tension_feasible``,
        ``unsolved`` with the options), each with ``units`` and ``long_name``. Attributes:
        the file's root attributes (``name``, ``robot_class``, ``robot_yaml``, ``model``,
        ...) and its summary (``mean_lambda_min``, ``wcw_coverage``, ``n_points``, ...;
        ``summary(ds)`` collects them). The fields and the summary are bitwise those of
        the file ``cdprstiff sweep`` writes.
    """
    options = SweepOptions(
        model=model,
        wfw_method=wfw_method,
        polygon=polygon,
        solver=solver,
        executor=executor,
        scheduler=scheduler,
        workers=workers,
        chunk_size=chunk_size,
        compress=compress,
    )
    if output is not None:
        sweep_file(robot, output, options, n=n, resume=resume, force=force, progress=progress)
        return open_result(output)
    if compress is not None or resume:
        raise CdprError("compress and resume are for a sweep into a file: give output=")
    from .run.dataset import memory_dataset
    from .run.jobs import sweep_in_memory

    model = _grid_robot(robot, n)
    with _shown(progress, f"sweep {model.name}") as show:
        return memory_dataset(sweep_in_memory(model, options, show, force=force))


# ---------------------------------------------------------------- results


def open_result(path: str | os.PathLike, *, verify: bool = True) -> xr.Dataset:
    """A result file of ``cdprstiff sweep`` (or ``sweep(output=...)``) as an ``xarray.Dataset``.

    The variables are the file's fields (read lazily, through h5netcdf), the attributes
    its root attributes and its summary (``summary(ds)`` collects them), as ``sweep``
    returns them. A file that is missing, incomplete, damaged or not a cdprstiff result
    raises ResultFileError (the CLI's one-line message). ``verify`` first checks every
    field against the CRC-32 the sweep recorded for each chunk (one pass over the file;
    ``False`` skips it).
    """
    from .run.dataset import open_dataset

    return open_dataset(_path(path, ResultFileError), verify=verify)


def summary(result: xr.Dataset | str | os.PathLike | Mapping[str, Any]) -> dict[str, Any]:
    """A result's root attributes (without the robot file's text) and summary statistics.

    ``result`` is a result file, a Dataset of ``sweep``/``open_result``, or a summary
    already read (returned as a copy). The keys are those of ``cdprstiff table --format
    json`` (NaN stays NaN here): ``name``, ``robot_class``, ``model``, ``axes``, ``grid``
    (points per axis, slowest first), ``file``, the means over the WCW
    (``mean_lambda_min``, ``mean_lambda_max`` [N/m], ``mean_ratio``, ...), the coverages
    (``wcw_coverage``, ``wfw_coverage``: fractions of the grid points) and the counts
    (``n_points``, ``n_wcw``, ``n_wfw``, ...).
    """
    from .run.dataset import summary_of

    return summary_of(result)


def summary_text(summary: Mapping[str, Any]) -> str:
    """What ``cdprstiff sweep`` prints of a sweep's summary (and an LP sweep's solver note)."""
    return summary_line(summary) + (f"\n{solver_note(summary)}" if "n_mean" in summary else "")


def table(results, fmt: TableFormat | str = "text") -> str:
    """The paper's Tables 3 and 4 for results, as ``cdprstiff table`` prints them.

    ``results``: one result or an iterable of them (file paths, Datasets, summaries);
    ``fmt``: ``text``, ``markdown``, ``csv``, ``json`` or ``latex``.
    """
    from .run.dataset import table_rows
    from .views.report import render

    fmt = TableFormat.parse(fmt, "--format")
    return render(table_rows(results), str(fmt))


# ---------------------------------------------------------------- figures and text


def _pose(pose: str | tuple[float, ...] | None) -> tuple[float, ...] | None:
    """A pose given as ``"X,Y[,Z]"`` text (expressions work) or as numbers."""
    from .views.plot import parse_pose

    return parse_pose(pose) if isinstance(pose, str) else pose


def plot(
    result: str | os.PathLike,
    field: str = "lambda_min",
    output: str | os.PathLike | None = None,
    *,
    robot: bool = True,
    where: str | None = None,
    cable: int | None = None,
    vmin: float | None = None,
    vmax: float | None = None,
    log: bool = False,
    dpi: float = 150,
    pose: str | tuple[float, ...] | None = None,
) -> Path:
    """Draw a field of a result file, as ``cdprstiff plot`` does; the image file written.

    ``output``: .png, .pdf or .svg (default: ``RESULT_FIELD.png`` beside the result);
    ``where``: one slice, ``"z=0.8"`` or ``"phi=deg(10)"`` (default: up to 6 side by side);
    ``cable``: one cable of a per-cable field; ``vmin``, ``vmax``, ``log``: the colour scale;
    ``pose``: where the robot is drawn, (x, y) or (x, y, z) [m] or that as text ``"X,Y"``.
    """
    from .views.plot import plot_result

    at = _pose(pose)
    out = None if output is None else _path(output)
    kwargs = {"robot": robot, "where": where, "cable": cable, "vmin": vmin, "vmax": vmax, "log": log, "dpi": dpi}
    return plot_result(_path(result, ResultFileError), field, out, pose=at, **kwargs)


def show(
    robot: RobotSource,
    plot: str | os.PathLike | None = None,
    *,
    pose: str | tuple[float, ...] | None = None,
    phi: float | str | None = None,
    orientation: tuple[float | str, float | str, float | str] | None = None,
    dpi: float = 150,
) -> str:
    """A robot as ``cdprstiff show`` prints it: points, cable routes (active and passive
    segments), material and tension data, grid; also drawn into the image file ``plot``
    (.png, .pdf, .svg) with P (the platform origin) at ``pose`` ((x, y) or (x, y, z) [m]), a
    planar rigid body at ``phi``, a spatial one at ``orientation`` (roll, pitch, yaw) [rad];
    each also as text, as the command line takes it (``"0.1,-0.2"``, ``"deg(10)"``)."""
    from .views.show import show_robot

    out = None if plot is None else _path(plot)
    return show_robot(load_robot(robot), out, pose=pose, phi=phi, orientation=orientation, dpi=dpi)


# ---------------------------------------------------------------- poses


def evaluate(
    robot: RobotSource,
    x,
    y,
    z=None,
    *,
    phi=None,
    orientation=None,
    model: Model | str = "elastic",
    wfw_method: WfwMethod | str = "exact",
    polygon: int = DEFAULT_POLYGON,
) -> xr.Dataset:
    """Every field at arbitrary poses (a trajectory, a scattered sample, a grid), with the
    sweep's own kernels: at a grid point, bitwise the value a sweep stores.

    Parameters
    ----------
    robot : Robot or anything ``load_robot`` reads
    x, y : array_like [m]
        Position of P (point masses) or of the platform origin (rigid bodies).
    z : array_like [m]
        Spatial classes only (required there).
    phi : array_like [rad], optional
        Planar rigid bodies: the orientation (default: the robot's).
    orientation : (roll, pitch, yaw) of array_likes, or array (..., 3) [rad], optional
        Spatial rigid bodies: R = Rz(yaw) Ry(pitch) Rx(roll) (default: the robot's).
    model, wfw_method, polygon
        As ``sweep``: the full model (tensions and the tension term) and the LP wrench
        feasibility, for every class.

    The inputs broadcast against each other: numpy arrays by numpy's rules (the result has
    the dimensions ``pose`` for one axis, ``pose_0``, ``pose_1``, ... for more), xarray
    DataArrays by their dimension names (``x`` along ``"x"`` and ``y`` along ``"y"`` give
    a grid). Returns an ``xarray.Dataset`` of the class's fields (as ``sweep``), the pose
    inputs as coordinates.
    """
    from .run.poses import evaluate_poses

    robot = load_robot(robot)
    options = SweepOptions(model=model, wfw_method=wfw_method, polygon=polygon)
    return evaluate_poses(robot, x, y, z, phi, orientation, options)


def point(
    robot: RobotSource,
    x: float,
    y: float,
    z: float | None = None,
    *,
    phi: float | None = None,
    orientation: tuple[float, float, float] | None = None,
    model: Model | str = "elastic",
) -> PointResult:
    """Everything at one pose, with the sweep's own kernel (``cdprstiff point``).

    ``x``, ``y`` (``z`` for spatial robots) [m]: P, or the platform origin; ``phi`` [rad]
    (planar rigid bodies) or ``orientation`` (roll, pitch, yaw) [rad] (spatial ones), the
    robot's own by default; ``model`` "elastic" or "full" (then the tensions too). Returns a
    ``PointResult``; ``to_dict()`` is what ``point --json`` prints.
    """
    from .run.probe import point_report

    model = Model.parse(model, "--model")
    report = point_report(load_robot(robot), x, y, str(model), z=z, phi=phi, orientation=orientation)
    return PointResult.from_report(report)


def wfw_lp_problem(
    robot: RobotSource,
    x: float,
    y: float,
    z: float | None = None,
    *,
    phi: float | None = None,
    orientation: tuple[float, float, float] | None = None,
    polygon: int = DEFAULT_POLYGON,
) -> WfwProblem:
    """The wrench-feasibility LP of ``--wfw-method lp`` at one pose, as a cvxpy model you
    can add constraints to (``WfwProblem.with_constraints``) and solve with any solver.

    The pose as for ``point``; ``polygon``: vertices of the polygon circumscribed about the
    force disk (the other classes: the polytope about their required wrench set that the
    sweep uses, ``kernels.polytope.required_vertices``). Example: may the pose keep the
    whole force disk if cable 1 pulls at most 0.6 N (whatever the force)?

    >>> lp = cdprstiff.wfw_lp_problem("case1", -0.2, 0.1)
    >>> lp.solve() >= 1, lp.with_constraints(lp.t[0] <= 0.6).solve() >= 1
    """
    from .run.poses import wfw_problem

    return wfw_problem(load_robot(robot), x, y, z, phi, orientation, polygon)


# ---------------------------------------------------------------- converged statistics


def integrate(robot: RobotSource, rtol: float = 1e-3, *, workers: int | None = None) -> Integration:
    """The statistics of Tables 3 and 4 converged to ``rtol`` over the robot's grid box, each
    as value +- error (``cdprstiff integrate``): coverages as fractions of the box, means over
    the WCW. ``workers``: processes sharing the evaluations (default: every core; 1 runs in
    this process). Returns an ``analysis.Integration`` (``stats``: {name: Estimate(value,
    error)}, ``points``, ``seconds``, ...); ``integration_text`` prints it."""
    from .analysis.robots import integrate_robot

    workers = cores() if workers is None else workers
    return integrate_robot(load_robot(robot), rtol, workers=workers)


def integration_text(name: str, result: Integration, *, as_json: bool = False) -> str:
    """What ``cdprstiff integrate`` prints for ``result`` of the robot ``name`` (``--json``:
    one JSON object, fractions, nan as null)."""
    from .analysis.report import format_integration, integration_json

    return integration_json(name, result) if as_json else format_integration(name, result)


# ---------------------------------------------------------------- design studies


def load_study(source: Study | str | os.PathLike | Mapping[str, Any]) -> Study:
    """A validated study file: a path, a bundled study (``"study_paper_family"``), YAML text
    or a mapping (as ``load_robot``). RobotFileError names the file, the key and the line."""
    from .run.study import Study, parse_study, resolve_study
    from .run.study import load_study as load_file

    return _load(source, Study, parse_study, lambda name: load_file(resolve_study(name)), load_file, "load_study")


def study_file(
    source,
    output: str | os.PathLike,
    *,
    n: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: ProgressArg = None,
    converged: float | None = None,
) -> dict[str, Any]:
    """Run a design study into the study file ``output``, as ``cdprstiff study`` does.

    Returns ``name``, ``file``, ``nx``, ``ny``, ``shape`` (the grid's points per axis, slowest
    first), ``n_designs``, ``n_front`` and ``cases``
    [(name, design number or None, on the front, dominating design or None, why not)].
    ``converged`` (a relative tolerance, ``study --converged --rtol``): also the front of the
    designs' converged statistics, ``n_front_converged`` and ``front_changes`` (the designs
    whose front membership differs from the grid's), the file's ``*_converged`` columns.
    """
    from .run.jobs import study_to_file

    workers = check_workers(workers) if workers is not None else cores()
    spec = load_study(source)
    if n is not None:
        spec = spec.with_grid(n)
    out = _path(output)
    with _shown(progress, f"study {spec.name}") as show:
        return study_to_file(spec, out, workers=workers, progress=show, scheduler=scheduler, converged=converged)


def study(
    source,
    *,
    n: int | None = None,
    workers: int | None = None,
    output: str | os.PathLike | None = None,
    scheduler: str | None = None,
    progress: ProgressArg = False,
) -> xr.Dataset:
    """Sweep every distinct design of a family; the designs and the Pareto front as a Dataset.

    ``source``: a study file, a bundled study (``"study_paper_family"``), YAML text or a
    mapping; ``n`` overrides its grid; ``output`` also keeps the study file (as ``cdprstiff
    study -o``), else nothing is written.

    Returns an ``xarray.Dataset`` (see ``open_study``).
    """
    if output is not None:
        study_file(source, output, n=n, workers=workers, scheduler=scheduler, progress=progress)
        return open_study(output)
    import tempfile

    with tempfile.TemporaryDirectory(prefix="cdprstiff-study-") as tmp:
        path = Path(tmp) / "study.h5"
        study_file(source, path, n=n, workers=workers, scheduler=scheduler, progress=progress)
        return open_study(path).assign_attrs(file=IN_MEMORY)


def open_study(path: str | os.PathLike) -> xr.Dataset:
    """A study file as an ``xarray.Dataset``, in memory.

    Dimensions ``design`` (N designs, numbered 0 ... N-1), ``cable`` (1 ... n), ``rank`` (the
    M front designs, stiffest first), ``reference`` (the reference cases, by name) and
    ``anchor`` (by name). Variables along ``design``: ``routes`` (design, cable) text,
    ``shape``, ``mean_lambda_min``, ``mean_lambda_max`` [N/m], ``mean_ratio``,
    ``wcw_coverage``, ``wfw_coverage`` (fractions), ``n_wcw``, ``n_wfw``, ``pareto`` (1 on
    the front), ``dominated_by`` (-1 on the front), ``case`` (the reference cases it is),
    ``congruent``; ``front`` (rank): design numbers; ``reference_design`` (-1: not in the
    family), ``reference_path``, ``reference_note``; ``anchors`` (anchor, axis) [m], axis
    ``x``, ``y`` (and ``z`` for a spatial family). The
    attributes are the file's (``n_designs``, ``n_front``, the grid, ``study_yaml``, ...).
    The front, stiffest first, as a pandas DataFrame: ``ds.sel(design=ds.front)[["shape",
    "mean_lambda_min", "mean_ratio", "wcw_coverage", "wfw_coverage"]].to_dataframe()``.
    """
    from .run import store
    from .run.dataset import study_dataset

    return study_dataset(store.read_study(_path(path, ResultFileError)), path)


def study_report(path: str | os.PathLike, fmt: str = "text", *, plot: str | os.PathLike | None = None) -> str:
    """The Pareto front of a study file as ``cdprstiff study --report`` prints it (``fmt``:
    text, markdown, csv or json); ``plot``: also drawn into this image file (``--plot``: mean
    lambda_min against WCW and WFW coverage, every design, the front and the cases)."""
    from .run import store
    from .views.report import render_study

    data = store.read_study(_path(path, ResultFileError))
    if plot is not None:
        from .views.study_figure import plot_study

        plot_study(data, _path(plot))
    return render_study(data, fmt)


# ---------------------------------------------------------------- the paper


def paper(
    n: int = PAPER_N,
    output: str | os.PathLike = PAPER_DIR,
    *,
    check: bool = False,
    converge: bool = False,
    converged: bool = True,
    figures: bool = False,
    workers: int | None = None,
    force: bool = False,
    progress: bool | Callable[[str], Callable[[int, int], None] | None] = False,
    note: Callable[[str], None] | None = None,
    echo: Callable[[str], None] | None = None,
) -> PaperResult:
    """Reproduce the paper (``cdprstiff paper``): Cases 1 to 6 swept on ``n`` x ``n`` grids with
    both models into ``output``/case1.h5 ... case6_full.h5; Tables 3 and 4 beside the published
    values (``check``: their tolerances); ``converged``: the statistics converged to 1e-3;
    ``converge``: at n = 101 ... 1601, extrapolated; ``figures``: Figures 3 to 6 in ``output``.
    ``progress``: True, or ``progress(label)`` giving each sweep's ``progress(done, total)``;
    ``echo`` receives each block of text once computed. A ``PaperResult`` (``failed``: the
    values out of tolerance)."""
    from .run import paper as job
    from .views import paper as tables

    workers = check_workers(workers) if workers is not None else cores()
    out = _path(output)
    robots = {case: load_robot(case) for case in job.CASES}
    show = (lambda label: _progress(progress, label)) if isinstance(progress, bool) else progress
    summaries, full = job.sweep_cases(
        robots, out, n, workers=workers, force=force, progress=show, note=note or _log_note
    )
    result = tables.PaperResult(n, out, summaries, full, tables.compare(summaries))
    blocks: list[str] = []

    def emit(text: str) -> None:
        if echo is not None:
            echo(f"\n{text}" if blocks else text)
        blocks.append(text)

    emit(tables.render_comparison(result.cells, n, check=check))
    emit(tables.render_models(summaries, full, n))
    emit(tables.NOTES)
    if converged:
        emit(tables.render_converged(summaries, job.converged(robots), n))
    if converge:
        emit(tables.render_convergence(job.convergence(robots, workers)))
    if figures:
        from .views.plot import paper_figures

        result.figures = paper_figures(out, out)
        emit("Figures: " + ", ".join(str(p) for p in result.figures))
    if check:  # with the tables: `make paper-check` saves both in results/paper-tables.txt
        emit(tables.verdict(result.cells))
    result.text = "\n\n".join(blocks)
    return result
