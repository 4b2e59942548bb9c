"""Ctrl-C and SIGTERM: one exception, raised where stopping is safe, never inside a critical step.

The console script installs the handler (``install``) before anything else. A SIGINT or
SIGTERM then raises ``Interrupted`` (a KeyboardInterrupt) at once, except inside a
``shielded()`` block (forking or stopping the workers, creating or finishing a result
file, recording finished chunks): there it is remembered and raised when the outermost
shield ends. After the first interrupt, further signals are only noted (stopping is under
way), unless they come more than ``HARD_EXIT_AFTER`` seconds later: then the process ends
at once with the signal's exit code, as a way out of a stop that hangs (a partial file is
then as after ``kill -9``: resumable).

Once the final step of a sweep begins (``absorb``), signals are only noted until the sweep
returns (``release``): the sweep completes and the command exits normally with a note.

Without ``install`` (the library used from Python, the tests' CliRunner) Python's own
KeyboardInterrupt applies and ``shielded`` defers nothing.
"""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Iterator
from contextlib import contextmanager

SIGNALS = (signal.SIGINT, signal.SIGTERM)
HARD_EXIT_AFTER = 3.0  # s


class Interrupted(KeyboardInterrupt):
    """SIGINT (exit code 130) or SIGTERM (exit code 143) arrived; ``note`` says what is kept,
    ``resumable`` whether a partial file is there to resume."""

    def __init__(self, signum: int = signal.SIGINT, note: str = "", resumable: bool = False):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum
        self.note = note
        self.resumable = resumable

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


class _State:
    installed = False
    depth = 0  # nested shielded() blocks
    pending: int | None = None  # a signal that arrived inside a shield, not raised yet
    pending_at = 0.0
    raised_at: float | None = None  # when the first Interrupted was raised
    first: int | None = None  # the first signal received
    absorbing = False  # the work is done: signals are noted, not raised (see absorb)
    absorbed: int | None = None  # a signal noted while absorbing


_state = _State()


def _handler(signum: int, frame) -> None:
    if _state.first is None:
        _state.first = signum
    if _state.absorbing:
        _state.absorbed = _state.absorbed or signum
        return
    if _state.raised_at is not None or _state.pending is not None:
        # already stopping: only a signal long after the first one ends the process at once
        started = _state.raised_at if _state.raised_at is not None else _state.pending_at
        if time.monotonic() - started > HARD_EXIT_AFTER:
            os.write(2, b"interrupted again: stopping at once (a partial file is kept as after kill -9)\n")
            os._exit(128 + signum)
        return
    if _state.depth:
        _state.pending = signum
        _state.pending_at = time.monotonic()
        return
    _raise(signum)


def _raise(signum: int) -> None:
    _state.pending = None
    _state.raised_at = time.monotonic()
    raise Interrupted(signum)


def install() -> None:
    """Handle SIGINT and SIGTERM in this (main) thread from now on; idempotent. A signal
    ignored when the process started (``nohup``, a background job of a script) stays ignored."""
    for sig in SIGNALS:
        if signal.getsignal(sig) is not signal.SIG_IGN:
            signal.signal(sig, _handler)
    _state.installed = True


def reset() -> None:
    """Forget any signal received (a new command in the same process, tests)."""
    _state.depth = 0
    _state.pending = None
    _state.raised_at = None
    _state.first = None
    _state.absorbing = False
    _state.absorbed = None


def received() -> int | None:
    """The first signal received so far (raised or not), or None."""
    return _state.first


def signal_name() -> str:
    """The name of the first signal received ("SIGINT", "SIGTERM"), or ""."""
    return signal.Signals(_state.first).name if _state.first else ""


@contextmanager
def shielded() -> Iterator[None]:
    """A block that a signal does not break: the interrupt is raised when the block ends."""
    _state.depth += 1
    try:
        yield
    finally:
        _state.depth -= 1
        if not _state.depth and _state.pending is not None:
            _raise(_state.pending)


def absorb() -> None:
    """From now on a signal no longer stops anything: the final step of a sweep has begun,
    and what is left (renaming, stopping the workers) completes. ``received()`` tells that
    one came. Until ``release``."""
    _state.absorbing = True


def release() -> None:
    """Signals raise again; one that came while absorbing is not raised (it came too late)."""
    _state.absorbing = False
    _state.absorbed = None


def pending() -> int | None:
    """The signal held by a shield, to be raised when the outermost one ends, or None."""
    return _state.pending


def signal_waiting() -> bool:
    """Whether a SIGINT or SIGTERM is blocked and waiting (``blocked_signals``) in this thread."""
    return bool(set(signal.sigpending()) & set(SIGNALS))


def check() -> None:
    """Raise a pending interrupt now (outside any shield); a no-op otherwise."""
    if not _state.depth and _state.pending is not None:
        _raise(_state.pending)


def blocked_signals():
    """Block SIGINT and SIGTERM in this thread (for a fork: the child starts with them
    blocked); returns the previous mask for ``restore``."""
    return signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)


def restore(mask) -> None:
    signal.pthread_sigmask(signal.SIG_SETMASK, mask)
