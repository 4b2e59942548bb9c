"""The one error family of cdprstiff: messages name the file and the key; and OS errors in
plain words (a full disk above all), which reading a robot file and writing a result both give."""

from __future__ import annotations

import errno
import os
from contextlib import suppress

_FULL = (errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC))


class CdprError(Exception):
    """A problem the user can fix; the CLI prints it on one line and exits with ``exit_code``."""

    exit_code = 2


class RobotFileError(CdprError):
    """A robot file that cannot be read or fails validation.

    Parameters
    ----------
    path : str
        The file, as the user named it.
    key : str or None
        Dotted path of the offending key (``points.B1``, ``cables[2].route``), None for the
        whole file.
    message : str
        What is wrong, in a few words.
    line : int or None
        1-based line in the file where YAML knows it.
    """

    def __init__(self, path: str, key: str | None, message: str, line: int | None = None):
        self.path, self.key, self.line, self.message = path, key, line, message
        where = f"{path}: {key}: " if key else f"{path}: "
        at = f" (line {line})" if line else ""
        super().__init__(f"{where}{message}{at}")


class ResultFileError(CdprError):
    """A result file that is missing or is not a cdprstiff sweep."""


class SweepError(CdprError):
    """A sweep that failed while running (a chunk raised, a worker died); finished chunks are
    kept in the partial file."""

    exit_code = 1


# ---------------------------------------------------------------- OS errors in words


def disk_full(exc: BaseException) -> bool:
    """Whether an OSError (or h5py's message of one) says the disk or the quota is full."""
    if getattr(exc, "errno", None) in _FULL:
        return True
    text = str(exc)
    return any(s in text for s in ("No space left on device", "Disk quota exceeded", "errno = 28", "errno = 122"))


def describe(exc: BaseException) -> str:
    """A short reason for an OS error: its strerror, else its message."""
    if disk_full(exc):
        return "the disk is full"
    text = str(exc)
    if "error message = '" in text:  # h5py's: the system's reason inside HDF5's own text
        return text.split("error message = '", 1)[1].split("'", 1)[0]
    return getattr(exc, "strerror", None) or text or type(exc).__name__


def why_missing(path: str | os.PathLike) -> str | None:
    """None if ``path`` exists (its symbolic links followed); else why not, in words: "no
    such file", a symbolic link loop, a link to a file that does not exist, ..."""
    try:
        os.stat(path)
    except FileNotFoundError:
        if os.path.islink(path):
            with suppress(OSError):
                return f"a symbolic link to {os.readlink(path)}, which does not exist"
        return "no such file"
    except NotADirectoryError:
        return "no such file (a parent of it is not a directory)"
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            return "a symbolic link loop (too many levels of symbolic links)"
        return f"cannot use it: {describe(exc)}"
    except ValueError:  # a NUL in the name
        return "not a valid file name"
    return None
