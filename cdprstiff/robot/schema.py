"""Robot files: YAML in, a validated, frozen Robot of any class out (the only place inputs are checked).

Every problem raises RobotFileError naming the file, the key and, where YAML knows it, the line.
Numbers must lie in physically sensible ranges (``LIMITS``), so that no field can overflow to an
infinity or a NaN: coordinates within 1e6 m, E and A within [1e-15, 1e15], tensions, forces and
moments within 1e12.

The work is done below: ``lines`` reads the YAML with line numbers, ``validate`` checks every
value (``robot_fields``), ``limits`` holds the sizes and ranges; this module reads the file and
makes the ``Robot``. Their names a caller may want (the defaults, the limits, the model's
classes) are named here too.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import RobotFileError, why_missing

# the limits and defaults, named here too (``schema.LIMITS``, ``schema.MAX_ROUTE``, ...)
from .limits import LIMITS as LIMITS
from .limits import MAX_AXIS as MAX_AXIS
from .limits import MAX_DEPTH as MAX_DEPTH
from .limits import MAX_POINTS as MAX_POINTS
from .limits import MIN_RELATIVE_SPACING as MIN_RELATIVE_SPACING
from .limits import MIN_SPACING as MIN_SPACING
from .limits import grid_size_problem as grid_size_problem
from .limits import grid_spacing_problem as grid_spacing_problem
from .model import END_EFFECTOR, Cable, Grid, Robot
from .validate import DEFAULT_CABLE as DEFAULT_CABLE
from .validate import DEFAULT_EXTENT as DEFAULT_EXTENT
from .validate import DEFAULT_FORCE as DEFAULT_FORCE
from .validate import DEFAULT_GRID_N as DEFAULT_GRID_N
from .validate import DEFAULT_GRID_N_3D as DEFAULT_GRID_N_3D
from .validate import DEFAULT_MOMENT as DEFAULT_MOMENT
from .validate import DEFAULT_TENSION as DEFAULT_TENSION
from .validate import MAX_ROUTE as MAX_ROUTE
from .validate import robot_fields

__all__ = ["END_EFFECTOR", "Cable", "Grid", "Robot", "load_robot", "parse_robot", "read_input"]

READ_LIMIT = 16 * 2**20  # bytes: a robot file is a few kB; this bounds what the parser is given


def read_input(path: str | Path, what: str = "robot file") -> str:
    """The text of an input file; RobotFileError (naming the file) when it cannot be read."""
    shown = str(path)
    try:
        with open(path, "rb") as f:
            # bytes, then decoded: the text is kept exactly as in the file (CRLF included)
            data = f.read(READ_LIMIT + 1)
        if len(data) > READ_LIMIT:
            raise RobotFileError(shown, None, f"larger than {READ_LIMIT // 2**20} MB: not a {what}")
        return data.decode("utf-8")
    except IsADirectoryError:
        raise RobotFileError(shown, None, f"is a directory, not a {what}") from None
    except OSError as exc:
        raise RobotFileError(shown, None, why_missing(path) or f"cannot read: {exc}") from None
    except UnicodeDecodeError as exc:
        raise RobotFileError(shown, None, f"cannot read: {exc}") from None


def load_robot(path: str | Path) -> Robot:
    """Read and validate a robot file.

    Raises
    ------
    RobotFileError
        With the file, the key and the line, for any problem.
    """
    return parse_robot(read_input(path), str(path))


def parse_robot(text: str, path: str = "<robot>") -> Robot:
    """Validate robot YAML text; ``path`` is only used in messages."""
    return Robot(**robot_fields(text, path))
