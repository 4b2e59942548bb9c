"""The choices a sweep is run with, as one typed object validated once: ``SweepOptions``.

A sweep's options are of two kinds, each a frozen object validated when made: ``Compute``,
what is computed (model, WFW method, polygon, solver: the numbers depend on them), and
``Execution``, how it is run (executor, scheduler, workers, chunk size, compression: the
numbers do not depend on them). ``SweepOptions`` is the flat public object made of the two
(``.compute``, ``.execution``). The CLI parses its options into a ``SweepOptions``, the
Python API builds one from its keyword arguments; both hand it to the layers below, which
read plain values from it; the kernels take a ``Compute``. Every choice is an enum whose
members are their own text (``Model("full") == "full"``), so a wrong value fails here, once,
with the message the CLI prints (``--model: unknown model 'rigid'; choose one of elastic,
full``). Every constant of the options (``DEFAULT_POLYGON``, ``MAX_POLYGON``, the choice
tuples ``MODELS`` ...) is defined here and imported elsewhere. Nothing heavy is imported here.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from enum import Enum
from typing import Any

from .errors import CdprError

__all__ = [
    "COMPRESSIONS",
    "DEFAULT_POLYGON",
    "EXECUTORS",
    "MAX_POLYGON",
    "MAX_WORKERS_PER_CORE",
    "MODELS",
    "WFW_METHODS",
    "Compression",
    "Compute",
    "Execution",
    "Executor",
    "Model",
    "StudyFormat",
    "SweepOptions",
    "TableFormat",
    "WfwMethod",
    "check_workers",
    "cores",
    "recorded_compute",
]

DEFAULT_POLYGON = 32
MAX_POLYGON = 1024  # vertices: beyond, the polygon is within 5e-6 of the force disk's radius
# worker processes per core this process may run on: more only share the cores (every worker
# holds its own buffers and compiled kernels), and an unbounded count forks the machine to death
MAX_WORKERS_PER_CORE = 4


def cores() -> int:
    """The cores this process may run on."""
    import os

    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def check_workers(value: Any, option: str = "--workers") -> int:
    """``value`` as a worker count, 1 to MAX_WORKERS_PER_CORE x ``cores()``; CdprError
    naming ``option`` otherwise."""
    value = integer(value, option, 1)
    most = MAX_WORKERS_PER_CORE * cores()
    if value > most:
        raise CdprError(
            f"{option}: at most {most} worker processes ({MAX_WORKERS_PER_CORE} per core of the {cores()} this "
            f"process may use), got {value}"
        )
    return value


class _Choice(str, Enum):
    """An option's choice: a str whose text is the value (``str(Model.FULL) == "full"``)."""

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)

    @classmethod
    def choices(cls) -> tuple[str, ...]:
        """The values, in order."""
        return tuple(m.value for m in cls)

    @classmethod
    def metavar(cls) -> str:
        """``[exact|lp]``: how ``--help`` shows the choices."""
        return "[" + "|".join(cls.choices()) + "]"

    @classmethod
    def parse(cls, value: Any, option: str):
        """The member for ``value`` (a member or its text); CdprError naming ``option`` otherwise."""
        if isinstance(value, cls):
            return value
        try:
            return cls(value)
        except ValueError:
            noun = _NOUNS.get(cls.__name__, "value")
            raise CdprError(f"{option}: unknown {noun} {value!r}; choose one of {', '.join(cls.choices())}") from None


class Model(_Choice):
    """The stiffness model: ``elastic`` (K = J^T D J, the paper's) or ``full`` (plus the
    tension term at the tension distribution, Eq. 12)."""

    ELASTIC = "elastic"
    FULL = "full"


class WfwMethod(_Choice):
    """How wrench feasibility is decided: ``exact`` (the capacity margin) or ``lp`` (one LP
    per point against a polygon circumscribed about the force disk)."""

    EXACT = "exact"
    LP = "lp"


class Executor(_Choice):
    """Where the chunks run: ``local`` (a pool of forked processes) or ``dask``."""

    LOCAL = "local"
    DASK = "dask"


class Compression(_Choice):
    """How the result file stores its fields: ``lzf`` or ``gzip`` (default: uncompressed)."""

    LZF = "lzf"
    GZIP = "gzip"


class TableFormat(_Choice):
    """Formats of ``table``."""

    TEXT = "text"
    MARKDOWN = "markdown"
    CSV = "csv"
    JSON = "json"
    LATEX = "latex"


class StudyFormat(_Choice):
    """Formats of ``study --report``."""

    TEXT = "text"
    MARKDOWN = "markdown"
    CSV = "csv"
    JSON = "json"


# the choices' values, in order
MODELS = Model.choices()
WFW_METHODS = WfwMethod.choices()
EXECUTORS = Executor.choices()
COMPRESSIONS = Compression.choices()

# what a wrong value is called in its message: "unknown <noun> 'x'"
_NOUNS = {
    "Model": "model",
    "WfwMethod": "method",
    "Executor": "executor",
    "Compression": "compression",
    "TableFormat": "format",
    "StudyFormat": "format",
}


def integer(value: Any, option: str, least: int | None = None) -> int:
    """``value`` as an int (a Python or numpy integer, not a bool, a float or text); CdprError
    naming ``option`` otherwise, or below ``least``."""
    import numbers

    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise CdprError(f"{option}: expected an integer, got {value!r}")
    if least is not None and value < least:
        raise CdprError(f"{option}: at least {least}, got {value}")
    return int(value)


def real(value: Any, option: str) -> float:
    """``value`` as a float (a Python or numpy real number, not a bool or text); CdprError
    naming ``option`` otherwise."""
    import numbers

    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise CdprError(f"{option}: expected a number, got {value!r}")
    try:
        return float(value)
    except OverflowError:
        raise CdprError(f"{option}: a number too large for a float") from None


# ---------------------------------------------------------------- the checks of the options


def _put(obj: Any, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)  # the objects are frozen


def _check_model(o: Any) -> None:
    _put(o, "model", Model.parse(o.model, "--model"))


def _check_wfw_method(o: Any) -> None:
    _put(o, "wfw_method", WfwMethod.parse(o.wfw_method, "--wfw-method"))


def _check_executor(o: Any) -> None:
    _put(o, "executor", Executor.parse(o.executor, "--executor"))


def _check_compress(o: Any) -> None:
    if o.compress is not None:
        _put(o, "compress", Compression.parse(o.compress, "--compress"))


def _check_workers(o: Any) -> None:
    if o.workers is not None:
        _put(o, "workers", check_workers(o.workers))


def _check_polygon(o: Any) -> None:
    if o.polygon is not None:
        _put(o, "polygon", integer(o.polygon, "--polygon"))


def _check_chunk_size(o: Any) -> None:
    if o.chunk_size is not None:
        _put(o, "chunk_size", integer(o.chunk_size, "--chunk-size", 1))


def _check_polygon_bounds(o: Any) -> None:
    if o.wfw_method == WfwMethod.LP:
        if o.polygon < 3:
            raise CdprError(f"--polygon: a polygon needs at least 3 vertices, got {o.polygon}")
        if o.polygon > MAX_POLYGON:
            raise CdprError(
                f"--polygon: at most {MAX_POLYGON} vertices, got {o.polygon} (with {MAX_POLYGON} the polygon "
                "is already within 5e-6 of the force disk's radius)"
            )


def _check_scheduler(o: Any) -> None:
    if o.scheduler is not None and not isinstance(o.scheduler, str):
        raise CdprError(f"--scheduler: expected an address such as tcp://host:8786, got {o.scheduler!r:.40}")


def _check_solver(o: Any) -> None:
    if o.solver is not None:
        if not isinstance(o.solver, str) or not o.solver.strip():
            raise CdprError(f"--solver: expected the name of a cvxpy solver, got {o.solver!r}")
        if o.wfw_method != WfwMethod.LP:
            raise CdprError("--solver: names the solver of the LP; use it with --wfw-method lp")
        _put(o, "solver", o.solver.strip().upper())


# Every check, by the field it reads first, in the one order all three objects make them (of
# a value with several faults, the message names the first): each check normalises its field
# (an enum for a choice's text, an int for a numpy integer, the solver's name in capitals).
_CHECKS = (
    ("model", _check_model),
    ("wfw_method", _check_wfw_method),
    ("executor", _check_executor),
    ("compress", _check_compress),
    ("workers", _check_workers),
    ("polygon", _check_polygon),
    ("chunk_size", _check_chunk_size),
    ("polygon", _check_polygon_bounds),
    ("scheduler", _check_scheduler),
    ("solver", _check_solver),
)


def _validate(obj: Any) -> None:
    """Every check of ``_CHECKS`` on the fields ``obj`` has, in order; CdprError at the first fault."""
    names = {f.name for f in fields(obj)}
    for name, check in _CHECKS:
        if name in names:
            check(obj)


def _unchecked(cls: type, values: dict[str, Any]) -> Any:
    """A ``cls`` holding ``values`` as they are, without its checks: for values already checked."""
    obj = object.__new__(cls)
    for name, value in values.items():
        _put(obj, name, value)
    return obj


def recorded_compute(model: str, wfw_method: str) -> Compute:
    """The ``Compute`` a result file records (its ``model`` and ``wfw_method`` attributes), as it
    names them, unchecked: a file written by another version still reads."""
    return _unchecked(Compute, {"model": model, "wfw_method": wfw_method, "polygon": DEFAULT_POLYGON, "solver": None})


def _plain_dict(obj: Any) -> dict[str, Any]:
    """Every field of the dataclass ``obj`` as a plain value (enums as their text)."""
    return {f.name: (v.value if isinstance(v := getattr(obj, f.name), Enum) else v) for f in fields(obj)}


# ---------------------------------------------------------------- what is computed, how it runs


@dataclass(frozen=True)
class Compute:
    """What a sweep computes (the numbers depend on it); validated when made.

    model : Model or str
        ``elastic`` (K = J^T D J) or ``full`` (plus the tension term sum_i t_i Hess(l_i), at
        the tension distribution).
    wfw_method : WfwMethod or str
        ``exact`` (the capacity margin) or ``lp`` (one LP per point against a polytope of the
        required wrench set built from ``polygon`` vertices per disk or ball, see
        ``kernels.polytope``).
    polygon : int
        Vertices of the polygon of the LP (``lp`` only), 3 ... MAX_POLYGON.
    solver : str or None
        A cvxpy solver for the LP (``lp`` only; e.g. ``"HIGHS"``); None: clarabel's native API
        (the kernels' ``solver_set`` is clarabel's; ``run.sweep`` wraps it for a cvxpy solver).

    The kernels take a ``Compute``; what needs them is in ``kernels.fields``: the stored
    fields of a class (``option_specs``), the solvers of a geometry (``solver_set``), the
    polytope a class can use (``check_compute``).
    """

    model: Model = Model.ELASTIC
    wfw_method: WfwMethod = WfwMethod.EXACT
    polygon: int = DEFAULT_POLYGON
    solver: str | None = None

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def plain(self) -> bool:
        """The default computation: exact WFW, elastic K (no solver), the solver-free hot path."""
        return self.model == Model.ELASTIC and self.wfw_method == WfwMethod.EXACT

    def solves_per_point(self, n_cables: int, dof: int = 2) -> bool:
        """Whether each grid point costs a solver call (an LP, or a QP unless n = dof + 1,
        where the tension distribution has a closed form)."""
        return self.wfw_method == WfwMethod.LP or (self.model == Model.FULL and n_cables != dof + 1)

    def as_dict(self) -> dict[str, Any]:
        """Every field as plain values (enums as their text)."""
        return _plain_dict(self)


@dataclass(frozen=True)
class Execution:
    """How a sweep is run (the numbers do not depend on it); validated when made.

    executor : Executor or str
        ``local`` or ``dask`` (``scheduler`` implies dask).
    scheduler : str or None
        Address of a dask.distributed scheduler, ``tcp://host:port``.
    workers : int or None
        Processes, at most MAX_WORKERS_PER_CORE per core; None: the caller's default
        (the API: every core; ``run.sweep.run_sweep``: 1, in-process).
    chunk_size : int or None
        Grid points per task, rounded to whole rows; None: the caller's default (the API:
        ``run.sweep.choose_chunk_size``; ``run.sweep.run_sweep``: DEFAULT_CHUNK).
    compress : Compression, str or None
        ``lzf`` or ``gzip``; None stores the fields uncompressed.
    """

    executor: Executor = Executor.LOCAL
    scheduler: str | None = None
    workers: int | None = None
    chunk_size: int | None = None
    compress: Compression | None = None

    def __post_init__(self) -> None:
        _validate(self)

    def as_dict(self) -> dict[str, Any]:
        """Every field as plain values (enums as their text)."""
        return _plain_dict(self)


_COMPUTE = tuple(f.name for f in fields(Compute))
_EXECUTION = tuple(f.name for f in fields(Execution))


@dataclass(frozen=True)
class SweepOptions:
    """How a sweep is computed and run; validated when made: a ``Compute`` and an
    ``Execution`` (``.compute``, ``.execution``) as one flat object.

    model : Model or str
        ``elastic`` or ``full``.
    wfw_method : WfwMethod or str
        ``exact`` or ``lp``.
    polygon : int
        Vertices of the polygon of the LP (``lp`` only), 3 ... MAX_POLYGON.
    solver : str or None
        A cvxpy solver for the LP (``lp`` only; e.g. ``"HIGHS"``); None: clarabel's native
        API, the default and the fastest.
    executor : Executor or str
        ``local`` or ``dask`` (``scheduler`` implies dask).
    scheduler : str or None
        Address of a dask.distributed scheduler, ``tcp://host:port``.
    workers : int or None
        Processes (None: every core; 1 runs in-process), at most MAX_WORKERS_PER_CORE per
        core; a sweep starts no more than it has chunks to compute.
    chunk_size : int or None
        Grid points per task, rounded to whole rows (None: chosen from the work per point
        and the worker count, ``run.sweep.choose_chunk_size``).
    compress : Compression, str or None
        ``lzf`` or ``gzip``; None stores the fields uncompressed.

    Results do not depend on ``executor``, ``workers``, ``chunk_size`` or ``compress``.
    """

    model: Model = Model.ELASTIC
    wfw_method: WfwMethod = WfwMethod.EXACT
    polygon: int = DEFAULT_POLYGON
    solver: str | None = None
    executor: Executor = Executor.LOCAL
    scheduler: str | None = None
    workers: int | None = None
    chunk_size: int | None = None
    compress: Compression | None = None

    def __post_init__(self) -> None:
        _validate(self)

    @classmethod
    def of(cls, compute: Compute | None = None, execution: Execution | None = None) -> SweepOptions:
        """The options of ``compute`` and ``execution`` (each checked when it was made; None:
        the defaults)."""
        compute = compute if compute is not None else Compute()
        execution = execution if execution is not None else Execution()
        values = {name: getattr(compute, name) for name in _COMPUTE}
        values.update((name, getattr(execution, name)) for name in _EXECUTION)
        return _unchecked(cls, values)

    @property
    def compute(self) -> Compute:
        """What is computed: model, WFW method, polygon, solver."""
        return _unchecked(Compute, {name: getattr(self, name) for name in _COMPUTE})

    @property
    def execution(self) -> Execution:
        """How it is run: executor, scheduler, workers, chunk size, compression."""
        return _unchecked(Execution, {name: getattr(self, name) for name in _EXECUTION})

    @property
    def plain(self) -> bool:
        """The default computation: exact WFW, elastic K (no solver)."""
        return self.model == Model.ELASTIC and self.wfw_method == WfwMethod.EXACT

    def as_dict(self) -> dict[str, Any]:
        """Every option as plain values (enums as their text)."""
        return _plain_dict(self)
