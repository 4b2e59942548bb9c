"""The choices a sweep is run with, as one typed object validated once: ``SweepOptions``.

The CLI parses its options into a ``SweepOptions``, the Python API builds one from its
keyword arguments; both hand it to the layers below, which read plain values from it. Every
choice is an enum whose members are their own text (``Model("full") == "full"``), so a wrong
value fails here, once, with the message the CLI prints (``--model: unknown model 'rigid';
choose one of elastic, full``). Nothing heavy is imported here.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from enum import Enum
from typing import Any

from .errors import CdprError

__all__ = [
    "DEFAULT_POLYGON",
    "MAX_POLYGON",
    "MAX_WORKERS_PER_CORE",
    "Compression",
    "Executor",
    "Model",
    "StudyFormat",
    "SweepOptions",
    "TableFormat",
    "WfwMethod",
    "check_workers",
    "cores",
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


@dataclass(frozen=True)
class SweepOptions:
    """How a sweep is computed and run; validated when made.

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
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        put("model", Model.parse(self.model, "--model"))
        put("wfw_method", WfwMethod.parse(self.wfw_method, "--wfw-method"))
        put("executor", Executor.parse(self.executor, "--executor"))
        if self.compress is not None:
            put("compress", Compression.parse(self.compress, "--compress"))
        if self.workers is not None:
            put("workers", check_workers(self.workers))
        for name, least in (("polygon", None), ("chunk_size", 1)):
            value = getattr(self, name)
            if value is not None:
                put(name, integer(value, f"--{name.replace('_', '-')}", least))
        if self.wfw_method == WfwMethod.LP:
            if self.polygon < 3:
                raise CdprError(f"--polygon: a polygon needs at least 3 vertices, got {self.polygon}")
            if self.polygon > MAX_POLYGON:
                raise CdprError(
                    f"--polygon: at most {MAX_POLYGON} vertices, got {self.polygon} (with {MAX_POLYGON} the polygon "
                    "is already within 5e-6 of the force disk's radius)"
                )
        if self.scheduler is not None and not isinstance(self.scheduler, str):
            raise CdprError(f"--scheduler: expected an address such as tcp://host:8786, got {self.scheduler!r:.40}")
        if self.solver is not None:
            if not isinstance(self.solver, str) or not self.solver.strip():
                raise CdprError(f"--solver: expected the name of a cvxpy solver, got {self.solver!r}")
            if self.wfw_method != WfwMethod.LP:
                raise CdprError("--solver: names the solver of the LP; use it with --wfw-method lp")
            put("solver", self.solver.strip().upper())

    @property
    def plain(self) -> bool:
        """The default computation: exact WFW, elastic K (no solver)."""
        return self.model == Model.ELASTIC and self.wfw_method == WfwMethod.EXACT

    def as_dict(self) -> dict[str, Any]:
        """Every option as plain values (enums as their text)."""
        return {f.name: (v.value if isinstance(v := getattr(self, f.name), Enum) else v) for f in fields(self)}
