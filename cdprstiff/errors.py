"""The one error family of cdprstiff: messages name the file and the key."""

from __future__ import annotations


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
