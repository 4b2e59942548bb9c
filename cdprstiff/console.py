"""The console script ``cdprstiff``: signals are handled from the first moment, then the CLI.

The handlers of ``run.interrupt`` are installed (``api.install_signal_handlers``) before
typer, rich and the rest of the CLI are imported, so that a Ctrl-C or SIGTERM during
start-up too ends with exit code 130 or 143 and one line, not a traceback.

Then the standard streams are made safe to use. A descriptor 0, 1 or 2 that the
shell closed (``>&-``, ``2>&-``) is opened on /dev/null, so that no file the command opens
(a result file above all) gets its number and receives what is meant for the terminal. An
output that cannot be written (stdout closed, a full disk, ``> /dev/full``) ends the command
with one ``error:`` line on stderr and exit code 1 (``OUTPUT_FAILED``), not a traceback or a
silent exit 0; a broken pipe (``cdprstiff table | head -1``) ends it silently with exit code
1. Messages that cannot be written to stderr are dropped: they do not stop a sweep.
"""

from __future__ import annotations

import errno
import io
import os
import sys

OUTPUT_FAILED = 1  # the exit code of a command whose output could not be written


class _Stream(io.RawIOBase):
    """A standard descriptor under ``sys.stdout`` or ``sys.stderr``. The first write that
    fails is kept (``error``); stdout raises it once and then drops what follows (the command
    is ending), stderr (``silent``) drops it at once. A descriptor that was closed fails its
    first write as EBADF."""

    def __init__(self, fd: int, name: str, *, closed: bool = False, silent: bool = False):
        super().__init__()
        self.fd = fd
        self.name = name
        self.silent = silent
        self.error: OSError | None = None
        self.raised = False
        if closed:
            self.error = OSError(errno.EBADF, f"{name.strip('<>')} is closed")

    def writable(self) -> bool:
        return True

    def fileno(self) -> int:
        return self.fd

    def isatty(self) -> bool:
        return self.error is None and os.isatty(self.fd)

    def write(self, data) -> int:
        if self.error is None:
            try:
                return os.write(self.fd, data)
            except OSError as exc:
                self.error = exc
        if self.silent or self.raised:
            return len(data)
        self.raised = True
        raise self.error


def _is_open(fd: int) -> bool:
    try:
        os.fstat(fd)
    except OSError:
        return False
    return True


def _text(raw: _Stream, old) -> io.TextIOWrapper:
    return io.TextIOWrapper(
        io.BufferedWriter(raw),
        encoding=getattr(old, "encoding", None) or "utf-8",
        errors=getattr(old, "errors", None) or "backslashreplace",
        line_buffering=bool(getattr(old, "line_buffering", False)),
        write_through=bool(getattr(old, "write_through", False)),
    )


def guard_streams() -> _Stream:
    """Open closed standard descriptors on /dev/null and put ``sys.stdout`` and ``sys.stderr``
    over ``_Stream``s; returns stdout's."""
    closed = [fd for fd in (0, 1, 2) if not _is_open(fd)]
    for fd in closed:  # the lowest free number: each in turn lands on the one closed
        got = os.open(os.devnull, os.O_RDWR)
        if got != fd:
            os.dup2(got, fd)
            os.close(got)
    if 0 in closed:
        sys.stdin = open(0, closefd=False)  # noqa: SIM115 (the descriptor stays open)
    out = _Stream(1, "<stdout>", closed=1 in closed)
    sys.stdout = _text(out, sys.stdout)
    sys.stderr = _text(_Stream(2, "<stderr>", silent=True), sys.stderr)
    return out


def _lost(out: _Stream) -> int:
    """Say once that the output was lost (unless the pipe was closed by its reader)."""
    error = out.error
    if error is not None and error.errno != errno.EPIPE:
        reason = error.strerror or str(error)
        where = reason if "stdout is closed" in reason else f"standard output: {reason}"
        kept = getattr(error, "kept", "")  # the files the command wrote before (cli._written)
        also = f"; written all the same: {kept}" if kept else ""
        sys.stderr.write(f"error: cannot write the output ({where}){also}\n")
        sys.stderr.flush()
    return OUTPUT_FAILED


def _interrupted(exc: BaseException) -> None:
    sys.stderr.write("interrupted: nothing was written\n")
    sys.exit(getattr(exc, "exit_code", 130))


def main() -> None:
    try:
        from . import api

        api.install_signal_handlers()
    except KeyboardInterrupt as exc:  # a Ctrl-C before the handlers were there
        _interrupted(exc)
    out = guard_streams()
    try:
        from .cli import run
    except KeyboardInterrupt as exc:
        _interrupted(exc)
    try:
        run()
    except OSError:
        if out.error is None:
            raise
        sys.exit(_lost(out))
    except SystemExit:
        if out.error is not None and out.raised:  # a failed write that was caught on the way
            sys.exit(_lost(out))
        raise
    finally:
        if out.error is not None:
            out.raised = True  # the interpreter's last flush drops what is left
