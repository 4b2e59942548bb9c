"""The output's place in the file system: checks before anything is written (the name, the
free space) and the lock that keeps a second writer out. The plain-words reasons for OS
errors (``describe``, ``disk_full``, ``why_missing``) are in ``errors``, and named here too.

Deciding is kept apart from doing: ``check_output`` only looks (``stat``), ``OutputLock``
is the first thing a sweep creates, next to the output, and it touches nothing else.
"""

from __future__ import annotations

import errno
import os
import socket
import stat
import sys
import time
from collections.abc import Callable
from contextlib import suppress
from pathlib import Path

from ..errors import CdprError, describe
from ..errors import disk_full as disk_full  # the OS errors in words live in errors.py, below every layer
from ..errors import why_missing as why_missing

PARTIAL_SUFFIX = ".partial"
NEW_SUFFIX = ".new"  # OUT.partial.new: a partial file while it is laid out
LOCK_SUFFIX = ".lock"


def partial_path(out: Path) -> Path:
    """Where a result is written until it is complete."""
    out = Path(out)
    return out.with_name(out.name + PARTIAL_SUFFIX)


def lock_path(out: Path) -> Path:
    """The lock of the sweep writing ``out`` (it names the process)."""
    out = Path(out)
    return out.with_name(out.name + LOCK_SUFFIX)


# ---------------------------------------------------------------- checks


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a named pipe"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISLNK, "a symbolic link"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _name_max(path: Path) -> int:
    """The longest file name the file system of ``path`` (or of its nearest existing parent) takes."""
    here = path.parent if str(path.parent) else Path(".")
    while not here.exists() and here != here.parent:
        here = here.parent
    try:
        return os.pathconf(here if here.exists() else ".", "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def check_output(out: Path, *, what: str = "-o", hint: str | None = None) -> None:
    """Refuse an output the sweep could not write, or must not replace: a name (with the
    ``.partial`` and ``.lock`` suffixes the sweep adds) longer than the file system takes, a
    parent that is not a directory, an existing output that is not a regular file (a
    directory, a device such as /dev/null, a pipe, a symbolic link), an existing partial
    file that is not a regular file. CdprError (exit code 2) naming the path; nothing is
    created. ``what`` is the option that names the output; ``hint``, if given, replaces
    every message's advice (``paper``: "give another directory with --out")."""
    out = Path(out)
    if out.name in ("", ".", ".."):  # "", ".", "/", "dir/..": a directory, not a file name
        raise CdprError(f"{out}: is a directory, not a file name; " + (hint or f"give a file name with {what}"))
    longest = max(len(os.fsencode(p.name)) for p in (out, partial_path(out), lock_path(out))) + len(NEW_SUFFIX)
    limit = _name_max(out)
    if longest > limit:
        raise CdprError(
            f"{out}: the file name is too long for this file system ({longest} bytes with the "
            f"'{PARTIAL_SUFFIX}{NEW_SUFFIX}' suffix the sweep adds, at most {limit}); "
            + (hint or f"give a shorter name with {what}")
        )
    for path, role in ((out, "the output"), (partial_path(out), "the partial file")):
        try:
            st = os.lstat(path)
        except FileNotFoundError:
            continue
        except NotADirectoryError:
            advice = hint or f"give another path with {what}"
            raise CdprError(f"{out}: a parent of it is not a directory; {advice}") from None
        except OSError as exc:
            raise CdprError(f"{path}: cannot use {role}: {describe(exc)}") from None
        if not stat.S_ISREG(st.st_mode):
            advice = "give a file name" if role == "the output" else "remove it or give another output name"
            advice = hint or f"{advice} with {what}"
            raise CdprError(f"{path}: {role} exists and is {_kind(st.st_mode)}, which a sweep would replace; {advice}")


# ---------------------------------------------------------------- sizes and space


def size_text(nbytes: float) -> str:
    """``nbytes`` in B, kB, MB, GB or TB (powers of 1000), three significant digits."""
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if abs(nbytes) < 999.5 or unit == "TB":
            return f"{nbytes:.3g} {unit}"
        nbytes /= 1000
    raise AssertionError  # unreachable


def check_space(out: Path, need: int, partial: Path | None = None) -> None:
    """Refuse a result of ``need`` bytes that the file system of ``out`` cannot hold: the
    free space (for this user) plus what ``partial`` (a partial file to continue) already
    holds on disk. CdprError (exit code 2) with both figures; nothing is created."""
    parent = out.parent if str(out.parent) else Path(".")
    try:
        st = os.statvfs(parent)
    except OSError:
        return  # no figure to go by: the write itself reports a full disk
    free = st.f_bavail * st.f_frsize
    held = 0
    if partial is not None:
        with suppress(OSError):
            held = partial.stat().st_blocks * 512
    if need - held > free:
        raise CdprError(
            f"{out}: the result needs about {size_text(need)} and {parent} has {size_text(free + held)} free; "
            "free some space or give another path with -o (--force goes on anyway)"
        )


# ---------------------------------------------------------------- the lock


def _flock(fd: int) -> str:
    """Take an exclusive, non-blocking lock: "locked", "busy" (another process holds it) or
    "unsupported" (no flock here: the lock file's pid is all there is)."""
    try:
        import fcntl
    except ImportError:
        return "unsupported"
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return "busy"
    except OSError as exc:
        if exc.errno in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
            return "unsupported"
        raise
    return "locked"


def _alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # a zombie is not alive
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def _holder(text: str) -> dict[str, str]:
    out = {}
    for line in text.splitlines():
        key, sep, value = line.partition(": ")
        if sep:
            out[key.strip()] = value.strip()
    return out


class OutputLock:
    """An exclusive lock on an output, held by one sweep from before it touches anything
    until its result is in place: the file ``OUT.lock`` (``lock_path``), holding an
    ``flock`` lock and the holder's pid, host, start time and command.

    A second sweep on the same output is refused with a CdprError naming the holder. A lock
    file left by a process that died (``kill -9``) is not locked any more: it is taken over,
    and ``note`` is told whose it was. The kernel drops an ``flock`` lock with its process, so
    a dead holder never keeps the lock; the workers do not inherit the descriptor (``fd`` is
    passed to the pool to close).
    """

    def __init__(self, out: Path, note: Callable[[str], None] | None = None):
        self.out = Path(out)
        self.path = lock_path(self.out)
        self.note = note
        self.fd: int | None = None

    def __enter__(self) -> OutputLock:
        try:
            self.out.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise CdprError(f"{self.out}: cannot create its directory: {describe(exc)}") from None
        for _ in range(10):  # until the locked file is the one at the path (not one just unlinked)
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
            except OSError as exc:
                raise CdprError(f"{self.path}: cannot create the lock file of the output: {describe(exc)}") from None
            try:
                how = _flock(fd)
                if how == "busy":
                    info = _holder(os.pread(fd, 4096, 0).decode(errors="replace"))
                    raise CdprError(self._busy(info))
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            except BaseException:
                os.close(fd)
                raise
            if same:
                break
            os.close(fd)
        else:
            raise CdprError(f"{self.path}: cannot take the lock of the output (it keeps changing)")
        self.fd = fd
        try:
            old = _holder(os.pread(fd, 4096, 0).decode(errors="replace"))
            pid = old.get("pid", "")
            if how == "unsupported" and pid.isdigit() and int(pid) != os.getpid() and _alive(int(pid)):
                raise CdprError(self._busy(old))
            mine = (
                f"pid: {os.getpid()}\nhost: {socket.gethostname()}\n"
                f"started: {time.strftime('%Y-%m-%dT%H:%M:%S%z')}\ncommand: {' '.join(sys.argv)}\n"
            ).encode()
            os.ftruncate(fd, 0)
            os.pwrite(fd, mine, 0)
        except BaseException as exc:
            self.__exit__(type(exc), exc, None)
            if isinstance(exc, OSError):
                raise CdprError(f"{self.path}: cannot write the lock file of the output: {describe(exc)}") from None
            raise
        if old.get("pid") and self.note:
            self.note(
                f"{self.path}: took over the lock of process {old['pid']}"
                f"{' on ' + old['host'] if old.get('host') else ''}, which is no longer running"
            )
        return self

    def _busy(self, info: dict[str, str]) -> str:
        who = f"process {info['pid']}" if info.get("pid") else "another process"
        if info.get("host") and info["host"] != socket.gethostname():
            who += f" on {info['host']}"
        since = f", started {info['started']}" if info.get("started") else ""
        return (
            f"{self.out}: another sweep is writing it ({who}{since}; lock {self.path}); "
            "wait for it to finish, or stop it (its finished chunks are kept for --resume)"
        )

    def __exit__(self, exc_type, exc, tb) -> None:
        if self.fd is None:
            return
        with suppress(OSError):
            os.unlink(self.path)  # while still locked: a waiting sweep then retries on a new file
        with suppress(OSError):
            os.close(self.fd)
        self.fd = None
