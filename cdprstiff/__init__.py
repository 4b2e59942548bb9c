"""cdprstiff: stiffness and workspace of cable-driven parallel robots (planar and spatial point
masses, planar and spatial rigid platforms) with pulley differentials (Birglen & Gouttefarde,
CableCon 2019), as a Python library and a command line.

    >>> import cdprstiff
    >>> robot = cdprstiff.load_robot("case1")
    >>> ds = cdprstiff.sweep(robot, n=201)             # xarray.Dataset, in memory
    >>> ds.attrs["wcw_coverage"], float(ds.lambda_min.where(ds.wcw == 1).mean())
    >>> stiffer = robot.replace(tension={"max": 2.0})  # a validated changed copy

The functions are loaded on first use (``import cdprstiff`` imports nothing heavy: no numpy,
numba, h5py, xarray, cvxpy or matplotlib). See ``cdprstiff.api`` (the one facade, which the
command line calls too) and the README's "Python API".
"""

from __future__ import annotations

from .version import __version__

TYPE_CHECKING = False  # not typing's: importing typing alone costs more than the rest of this module

# public name -> module that defines it
_LAZY = {
    "load_robot": "cdprstiff.api",
    "sweep": "cdprstiff.api",
    "sweep_file": "cdprstiff.api",
    "evaluate": "cdprstiff.api",
    "point": "cdprstiff.api",
    "PointResult": "cdprstiff.api",
    "open_result": "cdprstiff.api",
    "summary": "cdprstiff.api",
    "table": "cdprstiff.api",
    "load_study": "cdprstiff.api",
    "study": "cdprstiff.api",
    "study_file": "cdprstiff.api",
    "open_study": "cdprstiff.api",
    "wfw_lp_problem": "cdprstiff.api",
    "WfwProblem": "cdprstiff.api",
    "plot": "cdprstiff.api",
    "show": "cdprstiff.api",
    "integrate": "cdprstiff.api",
    "paper": "cdprstiff.api",
    "PaperResult": "cdprstiff.api",
    "Robot": "cdprstiff.robot.model",
    "Grid": "cdprstiff.robot.model",
    "Cable": "cdprstiff.robot.model",
    "SweepOptions": "cdprstiff.options",
    "Model": "cdprstiff.options",
    "WfwMethod": "cdprstiff.options",
    "Executor": "cdprstiff.options",
    "Compression": "cdprstiff.options",
    "TableFormat": "cdprstiff.options",
    "CdprError": "cdprstiff.errors",
    "RobotFileError": "cdprstiff.errors",
    "ResultFileError": "cdprstiff.errors",
    "SweepError": "cdprstiff.errors",
}

__all__ = [
    "Cable",
    "CdprError",
    "Compression",
    "Executor",
    "Grid",
    "Model",
    "PaperResult",
    "PointResult",
    "ResultFileError",
    "Robot",
    "RobotFileError",
    "SweepError",
    "SweepOptions",
    "TableFormat",
    "WfwMethod",
    "WfwProblem",
    "__version__",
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

if TYPE_CHECKING:
    from typing import Any

    from .api import (
        PaperResult,
        PointResult,
        WfwProblem,
        evaluate,
        integrate,
        load_robot,
        load_study,
        open_result,
        open_study,
        paper,
        plot,
        point,
        show,
        study,
        study_file,
        summary,
        sweep,
        sweep_file,
        table,
        wfw_lp_problem,
    )
    from .errors import CdprError, ResultFileError, RobotFileError, SweepError
    from .options import Compression, Executor, Model, SweepOptions, TableFormat, WfwMethod
    from .robot.model import Cable, Grid, Robot


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'cdprstiff' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once loaded, a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
