"""The Python API of cdprstiff: robots, sweeps, poses, results, tables and design studies.

Every function takes a robot as a ``Robot`` or as anything ``load_robot`` reads (a path, a
bundled name such as ``"case1"``, YAML text or a mapping). Errors are the CLI's: a
``CdprError`` (``RobotFileError``, ``ResultFileError``, ``SweepError``, ...) whose message is
the one line the CLI prints. Notes the CLI prints as ``note: ...`` (a stale lock taken over,
the chunks a resumed sweep recovered) go to the ``logging`` logger ``"cdprstiff"``.

Units: positions in m, angles in rad, forces and tensions in N, moments in N m, stiffness
in N/m (translational) and N m/rad (rotational). xarray (and pandas, which it uses) is
imported by the functions that return a Dataset, not before.
"""

from __future__ import annotations

import logging
import math
import os
import tempfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

from .errors import CdprError, ResultFileError
from .options import DEFAULT_POLYGON, Compute, Model, SweepOptions, TableFormat, WfwMethod

if TYPE_CHECKING:
    import numpy as np
    import xarray as xr

    from .robot.model import Robot
    from .run.study import Study

__all__ = [
    "PointResult",
    "WfwProblem",
    "evaluate",
    "load_robot",
    "load_study",
    "open_result",
    "open_study",
    "point",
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
IN_MEMORY = "(in memory)"  # the ``file`` of a result that has none

_log = logging.getLogger("cdprstiff")


def _log_note(message: str) -> None:
    _log.warning(message)


def _progress(progress: ProgressArg, label: str) -> Callable[[int, int], None] | None:
    if progress is None or progress is False:
        return None
    if progress is True:
        from .progress import Progress

        return Progress(label)
    if not callable(progress):
        raise CdprError(f"progress: expected True, False or a callable progress(done, total), got {progress!r:.40}")
    return progress


def _path(value: str | os.PathLike, error: type[CdprError] = CdprError) -> Path:
    """A path argument as a Path; an empty string (which Path reads as ".") is an error."""
    if isinstance(value, str) and not value.strip():
        raise error(f"{value!r}: no file name given (an empty path)")
    if not isinstance(value, str | os.PathLike):
        raise error(f"expected a file name (a str or a path), got {type(value).__name__} {value!r:.40}")
    return Path(value)


def _close(show) -> None:
    close = getattr(show, "close", None)
    if close is not None:
        close()


# ---------------------------------------------------------------- robots


def _is_text(source: str) -> bool:
    """YAML text rather than a path or a name: several lines, or a flow mapping."""
    return "\n" in source or source.lstrip().startswith("{")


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
    from .robot.model import Robot
    from .robot.schema import load_robot as load_file
    from .robot.schema import parse_robot

    if isinstance(source, Robot):
        return source
    if isinstance(source, Mapping):
        from .robot.edit import dump

        return parse_robot(dump(source), "<mapping>")
    if isinstance(source, str) and _is_text(source):
        return parse_robot(source, "<text>")
    if isinstance(source, str):
        from .robot.bundled import resolve

        return load_file(resolve(source))
    if isinstance(source, os.PathLike):
        return load_file(Path(source))
    raise TypeError(f"load_robot: expected a path, a bundled name, YAML text or a mapping, got {type(source).__name__}")


def _grid_robot(robot: RobotSource, n: int | None) -> Robot:
    out = load_robot(robot)
    return out.with_grid(n=n) if n is not None else out


# ---------------------------------------------------------------- sweeps


def _options(options: SweepOptions | None, **kwargs: Any) -> SweepOptions:
    if options is not None:
        return options
    return SweepOptions(**{k: v for k, v in kwargs.items() if v is not None})


def _grid_label(names, sizes) -> str:
    return " x ".join(str(s) for s in reversed(list(sizes))) + f" ({', '.join(reversed(list(names)))})"


def _differs(out: Path, robot: Robot, options: SweepOptions) -> str | None:
    """Why the existing result ``out`` is not a result of this sweep (another robot, grid,
    model or WFW method), or None: then replacing it loses nothing that this sweep does not
    make again."""
    import numpy as np

    from .run import store
    from .run.sweep import grid_axes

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


def _guard(robot: Robot, options: SweepOptions, force: bool, note: Callable[[str], None], hint: str | None = None):
    """The check ``run_sweep`` makes once it holds the output's lock (``sweep_grid``)."""

    def check(out: Path, resume: bool, unresumable: str | None = None) -> None:
        from .run import store
        from .run.files import partial_path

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
            problem = _differs(out, robot, options)
            if problem:
                advice = hint or "give another name with -o"
                raise CdprError(f"{out}: exists, {problem}; --force replaces it, or {advice}")

    return check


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
    larger than the free disk space (``force`` goes on anyway). ``note`` receives
    what the CLI prints as ``note:`` lines (default: the ``cdprstiff`` logger);
    ``output_hint`` what a message about an output that cannot be used advises instead of
    another name with ``-o`` (``cdprstiff paper``: another directory with ``--out``).

    Returns the summary: means over the WCW (``mean_lambda_min`` ... [N/m]), coverages
    (fractions of the grid points), counts.
    """
    from .run.files import check_output, partial_path
    from .run.sweep import choose_chunk_size, default_workers, run_sweep

    options = options or SweepOptions()
    note = note or _log_note
    model = _grid_robot(robot, n)
    out = _path(output)
    check_output(out, hint=output_hint)
    if resume and not partial_path(out).exists():
        note(f"no {partial_path(out)} to resume; starting from the beginning")
        resume = False
    workers = options.workers or default_workers()
    chunk = options.chunk_size or choose_chunk_size(model, workers, options.compute)
    show = _progress(progress, f"sweep {model.name}")
    try:
        return run_sweep(
            model,
            out,
            replace(options, workers=workers, chunk_size=chunk),
            resume=resume,
            progress=show,
            note=note,
            guard=_guard(model, options, force, note, output_hint),
            check_space=not force,
        )
    finally:
        if show is not progress:
            _close(show)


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
    return _memory_dataset(_sweep_memory(_grid_robot(robot, n), options, progress, force=force))


def _sweep_memory(robot: Robot, options: SweepOptions, progress: ProgressArg, force: bool = False):
    from .run.sweep import choose_chunk_size, default_workers, sweep_memory

    workers = options.workers or default_workers()
    chunk = options.chunk_size or choose_chunk_size(robot, workers, options.compute)
    show = _progress(progress, f"sweep {robot.name}")
    try:
        return sweep_memory(
            robot, replace(options, workers=workers, chunk_size=chunk), progress=show, check_memory=not force
        )
    finally:
        if show is not progress:
            _close(show)


def _stored(value: Any) -> Any:
    """An attribute's value as it reads back from HDF5 (integers int64, floats float64)."""
    import numpy as np

    if isinstance(value, bool):
        return np.bool_(value)
    if isinstance(value, int):
        return np.int64(value)
    if isinstance(value, float):
        return np.float64(value)
    return value


def _memory_dataset(result) -> xr.Dataset:
    """A ``run.sweep.MemorySweep`` as the Dataset ``open_result`` gives for its file."""
    import numpy as np
    import xarray as xr

    from .run import store

    names = tuple(name for name, _ in result.axes)
    coords: dict[str, Any] = {
        name: xr.Variable((name,), np.asarray(values, dtype=np.float64), {"units": store.axis_units(name)})
        for name, values in result.axes
    }
    data = {}
    for name in sorted(result.fields):
        values, spec = result.fields[name], result.specs[name]
        dims = names[1:] if name in store.TOTALS else names
        if spec.extra:
            dims = (*dims, "cable")
            coords.setdefault("cable", xr.Variable(("cable",), np.arange(1, spec.extra[0] + 1, dtype=np.int64)))
        data[name] = xr.Variable(dims, values, {"long_name": spec.long_name, "units": spec.units})
    attrs = {
        "format": store.FORMAT,
        "format_version": _stored(store.FORMAT_VERSION),
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        **{key: _stored(value) for key, value in result.attrs.items()},
        "axes": list(names),
        "complete": np.uint8(1),
    }
    attrs = dict(sorted(attrs.items()))
    attrs.update(result.summary)
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    ds.encoding["cdprstiff_file"] = IN_MEMORY
    return ds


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
    import xarray as xr

    from .run import store

    path = _path(path, ResultFileError)
    row = store.read_summary(path)  # checks the format, the version and that it is complete
    if verify:
        store.verify_result(path)
    try:
        ds = xr.open_dataset(path, engine="h5netcdf")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ResultFileError(f"{path}: cannot open it with xarray: {exc}") from None
    for key in _summary_keys(row):
        ds.attrs[key] = row[key]
    ds.encoding["cdprstiff_file"] = str(path)
    return ds


def _summary_keys(row: Mapping[str, Any]) -> list[str]:
    from .run import store

    return [k for k in row if store.is_summary_key(k)]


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
    from .run import store

    if _is_dataset(result):
        return _dataset_summary(result)
    if isinstance(result, Mapping):
        return dict(result)
    if isinstance(result, str | os.PathLike):
        return store.read_summary(_path(result, ResultFileError))
    raise TypeError(f"summary: expected a result file, a Dataset or a summary, got {type(result).__name__}")


def _is_dataset(value: Any) -> bool:
    return hasattr(value, "data_vars") and hasattr(value, "attrs")


def _dataset_summary(result) -> dict[str, Any]:
    attrs = dict(result.attrs)
    keys = set(_summary_keys(attrs))
    out = {k: _plain(attrs[k]) for k in sorted(attrs) if k not in keys and k != "robot_yaml"}
    names = [str(a) for a in attrs.get("axes", ("y", "x"))]
    out["axes"] = names
    out["grid"] = [int(result.sizes[a]) for a in names if a in result.sizes]
    out.setdefault("robot_class", "planar_point")
    out.update({k: _plain(attrs[k]) for k in sorted(keys)})
    out["file"] = result.encoding.get("cdprstiff_file") or result.encoding.get("source") or IN_MEMORY
    return out


def _plain(value: Any) -> Any:
    from .run.store import plain

    if hasattr(value, "tolist") and getattr(value, "ndim", 0):
        return [plain(v) for v in value.tolist()]
    return plain(value)


def table(results, fmt: TableFormat | str = "text") -> str:
    """The paper's Tables 3 and 4 for results, as ``cdprstiff table`` prints them.

    ``results``: one result or an iterable of them (file paths, Datasets, summaries);
    ``fmt``: ``text``, ``markdown``, ``csv``, ``json`` or ``latex``.
    """
    from .run import store
    from .views.report import render

    fmt = TableFormat.parse(fmt, "--format")
    if isinstance(results, str | os.PathLike | Mapping) or _is_dataset(results):
        results = [results]
    what = "a result file, a Dataset or a summary, or an iterable of them"
    try:
        results = list(results)
    except TypeError:
        raise CdprError(f"table: expected {what}, got {type(results).__name__}") from None
    if not results:
        raise CdprError("table: no results given (an empty list)")
    for r in results:
        if not (isinstance(r, str | os.PathLike | Mapping) or _is_dataset(r)):
            raise CdprError(f"table: expected {what}, got {type(r).__name__} among them")
    rows = []
    for r in results:
        rows.append(summary(r))
        if isinstance(r, str | os.PathLike):
            store.verify_result(Path(r))  # a damaged file is not tabulated
    return render(rows, str(fmt))


# ---------------------------------------------------------------- poses


def _check_pose_args(robot: Robot, z, phi, orientation) -> None:
    from .kernels.registry import class_of

    cls = robot.robot_class
    if z is None and robot.dim == 3:
        raise CdprError(f"a {cls.replace('_', ' ')} robot needs z")
    if z is not None and robot.dim == 2:
        raise CdprError(f"z given, but {robot.name} is planar")
    if phi is not None and not class_of(cls).takes("phi"):
        raise CdprError(f"phi is for planar rigid bodies; {robot.name} is a {cls.replace('_', ' ')}")
    if orientation is not None and not class_of(cls).takes("orientation"):
        raise CdprError(f"orientation is for spatial rigid bodies; {robot.name} is a {cls.replace('_', ' ')}")


def _orientation_parts(orientation) -> list:
    """(roll, pitch, yaw) of an orientation given as three array-likes or an array (..., 3)."""
    import numpy as np

    if isinstance(orientation, tuple | list) and len(orientation) == 3:
        return list(orientation)
    a = np.asarray(orientation, dtype=float)
    if a.shape[-1:] != (3,):
        raise CdprError(f"orientation: expected (roll, pitch, yaw) or an array of shape (..., 3), got {a.shape}")
    return [a[..., 0], a[..., 1], a[..., 2]]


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
    import numpy as np
    import xarray as xr

    from .kernels.geometry import geometry_from_robot
    from .robot.schema import LIMITS

    robot = load_robot(robot)
    options = SweepOptions(model=model, wfw_method=wfw_method, polygon=polygon)
    _check_pose_args(robot, z, phi, orientation)
    inputs: dict[str, Any] = {"x": x, "y": y}
    if z is not None:
        inputs["z"] = z
    if phi is not None:
        inputs["phi"] = phi
    if orientation is not None:
        inputs.update(zip(("roll", "pitch", "yaw"), _orientation_parts(orientation), strict=True))
    if any(isinstance(v, xr.DataArray) for v in inputs.values()):
        arrays = xr.broadcast(*(v if isinstance(v, xr.DataArray) else xr.DataArray(v) for v in inputs.values()))
        dims, shape = arrays[0].dims, arrays[0].shape
        coords = {k: v for a in arrays for k, v in a.coords.items()}
        values = dict(zip(inputs, (np.asarray(a.values, dtype=float) for a in arrays), strict=True))
    else:
        try:
            arrays = [np.asarray(v, dtype=float) for v in inputs.values()]
        except (TypeError, ValueError) as exc:
            raise CdprError(f"evaluate: the poses must be numbers or arrays of numbers ({exc})") from None
        try:
            broadcast = np.broadcast_arrays(*arrays)
        except ValueError as exc:
            raise CdprError(f"evaluate: the poses do not broadcast together ({exc})") from None
        shape = broadcast[0].shape
        dims = ("pose",) if len(shape) == 1 else tuple(f"pose_{i}" for i in range(len(shape)))
        coords = {}
        values = dict(zip(inputs, broadcast, strict=True))
    flat = {k: np.ascontiguousarray(v, dtype=float).reshape(-1) for k, v in values.items()}
    for k, v in flat.items():
        limit = LIMITS["angle"] if k in ("phi", "roll", "pitch", "yaw") else LIMITS["coordinate"]
        if not np.all(np.isfinite(v)) or (v.size and np.max(np.abs(v)) > limit):
            unit = "rad" if limit == LIMITS["angle"] else "m"
            raise CdprError(f"evaluate: {k} must be finite and within {limit:g} {unit}")
    geom = geometry_from_robot(robot)
    fields, specs = _evaluate_flat(robot, geom, flat, options)
    data = {}
    for name in specs:
        spec = specs[name]
        d = (*dims, "cable") if spec.extra else dims
        values_ = fields[name].reshape((*shape, *spec.extra))
        data[name] = xr.Variable(d, values_, {"long_name": spec.long_name, "units": spec.units})
    for k, v in values.items():
        if k not in coords:
            unit = "rad" if k in ("phi", "roll", "pitch", "yaw") else "m"
            coords[k] = xr.Variable(dims, v, {"units": unit})
    if any(s.extra for s in specs.values()):
        coords["cable"] = np.arange(1, robot.n_cables + 1, dtype=np.int64)
    attrs = {"name": robot.name, "robot_class": robot.robot_class, "model": str(options.model)}
    if not options.plain:
        attrs["wfw_method"] = str(options.wfw_method)
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _evaluate_flat(robot: Robot, geom, flat: dict, options: SweepOptions) -> tuple[dict, dict]:
    """The fields (N,) (or (N, n)) at the poses ``flat`` and their specs."""
    import numpy as np

    from .kernels.compiled import evaluate_points
    from .kernels.specs import field_specs

    poses: dict[str, Any] = {k: flat[k] for k in ("x", "y", "z", "phi") if k in flat}
    if "roll" in flat:
        poses["orientation"] = np.stack([flat["roll"], flat["pitch"], flat["yaw"]], axis=-1)
    if options.plain:
        return evaluate_points(geom, poses), field_specs(robot.robot_class)
    from .kernels.fields import check_compute, evaluate_options_points, option_specs, solver_set

    compute = options.compute
    check_compute(compute, geom)
    specs = option_specs(compute, geom.n_cables, geom.robot_class)
    n = flat["x"].size
    out = {name: np.empty((n, *s.extra), dtype=s.dtype) for name, s in specs.items()}
    evaluate_options_points(geom, poses, compute, solver_set(compute, geom), out)
    return out, specs


@dataclass(frozen=True)
class PointResult:
    """Everything at one pose, as ``cdprstiff point`` prints it.

    robot, robot_class, model : str
    pose : dict
        ``x``, ``y`` (``z``) [m]; ``phi`` or ``orientation`` [rad] for rigid bodies.
    singular : bool
        An attachment point on the ground point of its active segment (no stiffness).
    lengths, total_lengths : ndarray (n,) [m]
        Active lengths, and whole lengths (with the passive segments).
    J : ndarray (n, dof); W : ndarray (dof, n) = -J^T
    D : ndarray (n,) [N/m]
        k_i = E_i A_i / whole length_i.
    K : ndarray (dof, dof)
        Stiffness matrix [N/m; N and N m/rad for rigid bodies].
    eigenvalues, eigenvectors : ndarray (d,), (d, d)
        Of K (point masses) or of the translational stiffness (rigid bodies); the
        eigenvectors are the *rows*, unit vectors, smallest eigenvalue first.
    rot_eigenvalues, rot_eigenvectors : ndarray or None
        Of the rotational stiffness (rigid bodies), rows again.
    fields : dict
        The sweep's scalar fields at the pose (``lambda_min``, ``lambda_max``, ``ratio``,
        ``wcw``, ``wfw`` (bool), ``wfw_margin`` [N], ...), also as attributes
        (``result.lambda_min``).
    tension : ndarray (n,) [N] or None
        The tension distribution (the full model).
    """

    robot: str
    robot_class: str
    model: str
    pose: dict[str, Any]
    singular: bool
    lengths: np.ndarray
    total_lengths: np.ndarray
    J: np.ndarray
    W: np.ndarray
    D: np.ndarray
    K: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    fields: dict[str, Any]
    tension: np.ndarray | None = None
    rot_eigenvalues: np.ndarray | None = None
    rot_eigenvectors: np.ndarray | None = None
    report: dict[str, Any] = field(default_factory=dict, repr=False)

    def __getattr__(self, name: str) -> Any:
        fields = self.__dict__.get("fields", {})
        if name in fields:
            return fields[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def to_dict(self) -> dict[str, Any]:
        """Plain data, exactly the object ``cdprstiff point --json`` prints (NaN as None,
        arrays as nested lists; ``eigenvectors`` a list of rows)."""
        from .views.probe import _plain as plain

        return plain(self.report)

    def to_json(self) -> str:
        """The text ``cdprstiff point --json`` prints."""
        from .views.probe import to_json

        return to_json(self.report)

    def to_text(self) -> str:
        """The text ``cdprstiff point`` prints."""
        from .views.probe import format_point

        return format_point(self.report)

    def __str__(self) -> str:
        return self.to_text()


_POSE_KEYS = ("x", "y", "z", "phi", "orientation")
_ARRAY_KEYS = (
    "lengths",
    "total_lengths",
    "J",
    "W",
    "D",
    "K",
    "eigenvalues",
    "eigenvectors",
    "tension",
    "rot_eigenvalues",
    "rot_eigenvectors",
)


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
    import numpy as np

    from .views.probe import point_report

    model = Model.parse(model, "--model")
    report = point_report(load_robot(robot), x, y, str(model), z=z, phi=phi, orientation=orientation)
    skip = {"robot", "robot_class", "model", "singular", *_POSE_KEYS, *_ARRAY_KEYS}
    arrays = {k: (None if report.get(k) is None else np.asarray(report[k])) for k in _ARRAY_KEYS}
    return PointResult(
        robot=report["robot"],
        robot_class=report["robot_class"],
        model=report["model"],
        pose={k: report[k] for k in _POSE_KEYS if k in report},
        singular=bool(report["singular"]),
        fields={k: v for k, v in report.items() if k not in skip},
        report=report,
        **arrays,
    )


# ---------------------------------------------------------------- the wrench-feasibility LP, in cvxpy


@dataclass
class WfwProblem:
    """The wrench-feasibility LP at one pose, as a cvxpy problem to solve or to extend.

    maximise alpha  subject to  W t_k = c0 + alpha (v_k - c0),  tmin <= t_k <= tmax,
    k = 1 .. M: one tension vector per vertex v_k of the polygon (polytope) about the
    required wrench set; the pose is wrench-feasible for it iff alpha >= 1 (the sweep's
    ``--wfw-method lp`` decides ``wfw`` so, with ``wfw_alpha`` the optimum).

    problem : cvxpy.Problem
    alpha : cvxpy.Variable, scalar
    t : cvxpy.Variable, shape (n, M) [N]
        Column k: the cable tensions that apply vertex k (row i: cable i).
    W : cvxpy.Parameter, shape (d, n)
        The wrench matrix at the pose (set ``W.value`` for another pose: the problem is DPP).
    vertices : ndarray, shape (M, d) [N, N m]
    center : ndarray, shape (d,) [N, N m]
    """

    problem: Any
    alpha: Any
    t: Any
    W: Any
    vertices: np.ndarray
    center: np.ndarray

    def with_constraints(self, *constraints) -> WfwProblem:
        """The same LP with further cvxpy ``constraints`` on ``t`` and ``alpha`` (the same
        variables: solve the returned problem, read ``alpha.value`` and ``t.value``)."""
        import cvxpy as cp

        problem = cp.Problem(self.problem.objective, [*self.problem.constraints, *constraints])
        return WfwProblem(problem, self.alpha, self.t, self.W, self.vertices, self.center)

    def solve(self, solver: str | None = "CLARABEL", **kwargs: Any) -> float:
        """Solve it (any installed cvxpy solver); alpha, -inf if infeasible (not even the
        centre wrench), nan if not solved."""
        import cvxpy as cp

        self.problem.solve(solver=solver, **kwargs)
        if self.problem.status == cp.OPTIMAL:
            return float(self.alpha.value)
        return -math.inf if self.problem.status == cp.INFEASIBLE else math.nan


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
    import numpy as np

    from .kernels.geometry import geometry_from_robot
    from .kernels.pose import wrench_matrix
    from .kernels.registry import class_of
    from .kernels.solvers import polygon_vertices, wfw_lp_model
    from .views.probe import pose_numbers

    robot = load_robot(robot)
    compute = Compute(wfw_method="lp", polygon=polygon)  # the polygon's bounds, with the CLI's messages
    x, y, z, phi, orientation = pose_numbers(x, y, z, phi, orientation, "wfw_lp_problem")
    _check_pose_args(robot, z, phi, orientation)
    if z is None and robot.dim == 3:
        raise CdprError(f"a {robot.robot_class.replace('_', ' ')} robot needs z")
    geom = geometry_from_robot(robot)
    pose: dict[str, Any] = {"x": float(x), "y": float(y)}
    if z is not None:
        pose["z"] = float(z)
    if phi is not None:
        pose["phi"] = float(phi)
    if orientation is not None:
        pose["orientation"] = tuple(float(v) for v in orientation)
    center = np.array([*robot.force_center, *robot.moment_center], dtype=float)
    if class_of(robot).twin is not None:  # its twin's LP: the m-gon about the force disk
        if not robot.force_radius > 0:
            raise CdprError("--wfw-method lp: the force disk has radius 0, so the polygon has no size")
        vertices = polygon_vertices(center, robot.force_radius, polygon)
    else:
        from .kernels.fields import check_compute
        from .kernels.polytope import required_vertices

        check_compute(compute, geom)  # a polytope the class can use
        vertices = required_vertices(geom, polygon)
    tmin = np.array([c.tmin for c in robot.cables])
    tmax = np.array([c.tmax for c in robot.cables])
    model = wfw_lp_model(wrench_matrix(geom, pose), tmin, tmax, center, vertices)
    return WfwProblem(model["problem"], model["alpha"], model["t"], model["W"], model["vertices"], center)


# ---------------------------------------------------------------- design studies


def load_study(source: Study | str | os.PathLike | Mapping[str, Any]) -> Study:
    """A validated study file: a path, a bundled study (``"study_paper_family"``), YAML text
    or a mapping (as ``load_robot``). RobotFileError names the file, the key and the line."""
    from .run.study import Study, parse_study, resolve_study
    from .run.study import load_study as load_file

    if isinstance(source, Study):
        return source
    if isinstance(source, Mapping):
        from .robot.edit import dump

        return parse_study(dump(source), "<mapping>")
    if isinstance(source, str) and _is_text(source):
        return parse_study(source, "<text>")
    if isinstance(source, str):
        return load_file(resolve_study(source))
    if isinstance(source, os.PathLike):
        return load_file(Path(source))
    raise TypeError(f"load_study: expected a path, a bundled name, YAML text or a mapping, got {type(source).__name__}")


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
    from .options import check_workers
    from .run.study import run_study
    from .run.sweep import default_workers

    workers = check_workers(workers) if workers is not None else default_workers()
    spec = load_study(source)
    if n is not None:
        spec = spec.with_grid(n)
    out = _path(output)
    if out.is_dir():
        raise CdprError(f"{out}: is a directory; give a file name with -o")
    show = _progress(progress, f"study {spec.name}")
    try:
        result = run_study(spec, out, workers=workers, progress=show, scheduler=scheduler, converged=converged)
    finally:
        if show is not progress:
            _close(show)
    shape = tuple(int(v) for v in spec.grid.shape)
    return {"name": spec.name, "file": str(out), "nx": spec.grid.nx, "ny": spec.grid.ny, "shape": shape, **result}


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
    import numpy as np
    import xarray as xr

    from .run import store

    data = store.read_study(_path(path, ResultFileError))
    d = data["designs"]
    n_designs = len(d["shape"])
    variables: dict[str, Any] = {}
    for name, column in d.items():
        dims = ("design", "cable") if name == "routes" else ("design",)
        units, long_name = store.STUDY_UNITS.get(name, ("", ""))
        attrs = {"units": units, "long_name": long_name} if long_name else {}
        variables[name] = xr.Variable(dims, np.asarray(column), attrs)
    variables["front"] = xr.Variable(("rank",), np.asarray(data["front"], dtype=np.int64))
    cases = data["cases"]
    for name in ("design", "path", "note"):
        if name in cases:
            variables[f"reference_{name}"] = xr.Variable(("reference",), np.asarray(cases[name]))
    anchors = np.asarray(data["anchors"], dtype=float).reshape(len(data["anchor_names"]), -1)
    variables["anchors"] = xr.Variable(("anchor", "axis"), anchors, {"units": "m"})
    coords = {
        "design": np.arange(n_designs),
        "cable": np.arange(1, int(data["attrs"].get("n_cables", d["routes"].shape[-1])) + 1),
        "reference": [str(v) for v in cases.get("name", [])],
        "anchor": [str(v) for v in data["anchor_names"]],
        "axis": ["x", "y", "z"][: anchors.shape[1]],
    }
    attrs = dict(data["attrs"])
    attrs["file"] = str(path)
    return xr.Dataset(variables, coords=coords, attrs=attrs)
