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
    """The text of an input file; RobotFileError (naming the file) when it cannot be read: a
    result file (HDF5) or any other file that is not UTF-8 text is named as such."""
    shown = str(path)
    try:
        with open(path, "rb") as f:
            # bytes, then decoded: the text is kept exactly as in the file (CRLF included)
            data = f.read(READ_LIMIT + 1)
        if _is_hdf5(data):  # before the size: a large result file is a result file, not a large input
            raise RobotFileError(shown, None, _hdf5_kind(path, what))
        if len(data) > READ_LIMIT:
            raise RobotFileError(shown, None, f"larger than {READ_LIMIT // 2**20} MB: not a {what}")
        return data.decode("utf-8")
    except IsADirectoryError:
        raise RobotFileError(shown, None, f"is a directory, not a {what}") from None
    except OSError as exc:
        raise RobotFileError(shown, None, why_missing(path) or f"cannot read: {exc}") from None
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        why = f"is not a text (UTF-8) {what}: byte 0x{data[exc.start]:02x} on line {line} is not UTF-8"
        raise RobotFileError(shown, None, why) from None


# HDF5's signature, at the start of the file or after a user block of 512, 1024, 2048, ... bytes
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
# the ``format`` attribute of cdprstiff's result files (``run.sweep_format.FORMAT``,
# ``run.study_store.STUDY_FORMAT``), named here so that robot/ imports nothing of run/
SWEEP_FORMAT, STUDY_FORMAT = "cdprstiff.sweep", "cdprstiff.study"


def _is_hdf5(data: bytes) -> bool:
    if data.startswith(HDF5_SIGNATURE):
        return True
    at = 512
    while at + len(HDF5_SIGNATURE) <= len(data):
        if data.startswith(HDF5_SIGNATURE, at):
            return True
        at *= 2
    return False


def _hdf5_kind(path: str | Path, what: str) -> str:
    """What an HDF5 file given as an input file is, and which commands read it."""
    found = None
    try:
        import h5py

        with h5py.File(path, "r") as f:
            found = f.attrs.get("format")
        if isinstance(found, bytes):
            found = found.decode(errors="replace")
        if not isinstance(found, str):  # an array, a number: not one of cdprstiff's
            found = None
    except Exception:  # damaged or crafted: an HDF5 file all the same
        found = None
    if found == SWEEP_FORMAT:
        read = "read it with `cdprstiff table` or `cdprstiff plot`"
        return f"is an HDF5 result file of `cdprstiff sweep`, not a {what}; {read}"
    if found == STUDY_FORMAT:
        read = "read it with `cdprstiff study --report`"
        return f"is an HDF5 study result of `cdprstiff study`, not a {what}; {read}"
    return f"is an HDF5 file, not a {what} (a {what} is YAML text)"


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
