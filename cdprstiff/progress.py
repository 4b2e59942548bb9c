"""Progress of a long computation on stderr: a bar on a terminal, a line every few seconds
otherwise, nothing when quiet. Used by the CLI and by the Python API (``progress=True``)."""

from __future__ import annotations

import sys
import time
from contextlib import suppress

from .run import interrupt

__all__ = ["Progress", "rate"]


def rate(per_second: float) -> str:
    """12.3 M points/s, or 9.3 k points/s for the solver paths."""
    if per_second >= 1e6:
        return f"{per_second / 1e6:.2f} M points/s"
    return f"{per_second / 1e3:.1f} k points/s"


def _on_terminal(stream) -> bool:
    """Whether ``stream`` is a terminal; False for None (no stderr: pythonw, a closed one)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, OSError, ValueError):
        return False


class Progress:
    """Progress of a sweep on stderr: a rich bar (points per second, ETA) on a terminal, one
    plain line every few seconds otherwise, nothing with ``quiet``. Called after every chunk,
    it is also where a Ctrl-C that Python dropped is raised. The bar (a thread) starts at
    the first call, once the workers have forked."""

    PLAIN_EVERY = 5.0  # s

    def __init__(self, label: str, quiet: bool = False) -> None:
        self.label = label
        self.quiet = quiet
        self.t0 = time.perf_counter()
        self.last = self.t0
        self.start_done: int | None = None
        self.bar = None
        if not quiet and _on_terminal(sys.stderr):
            from rich.console import Console
            from rich.progress import BarColumn, TaskProgressColumn, TextColumn, TimeRemainingColumn
            from rich.progress import Progress as Bar

            self.bar = Bar(
                TextColumn("{task.description}"),
                BarColumn(),
                TaskProgressColumn(),
                TextColumn("{task.fields[rate]}"),
                TimeRemainingColumn(),
                console=Console(stderr=True),
            )
            self.task = self.bar.add_task(label, total=None, rate="")
        self.started = False

    def __call__(self, done: int, total: int) -> None:
        interrupt.check()
        if self.quiet:
            return
        if self.bar is not None and not self.started:
            self.started = True
            self.bar.start()
        now = time.perf_counter()
        if self.start_done is None:  # points already done by a resumed run do not count
            # the clock starts here, not at creation: loading or compiling the kernels is no progress
            self.start_done, self.t0, self.last = done, now, now
        speed = (done - self.start_done) / max(now - self.t0, 1e-9)
        if self.bar is not None:
            self.bar.update(self.task, completed=done, total=total, rate=rate(speed))
            if done >= total:
                self.close()
        elif now - self.last >= self.PLAIN_EVERY and done < total:
            self.last = now
            eta = (total - done) / speed if speed > 0 else float("nan")
            share = f"{100 * done / total:.1f} % ({done} of {total} points)"
            line = f"{self.label}: {share}, {rate(speed)}, ETA {eta:.0f} s"
            with suppress(AttributeError, OSError, ValueError):  # no stderr, or one that fails: progress is lost
                sys.stderr.write(line + "\n")
                sys.stderr.flush()

    def close(self) -> None:
        if self.bar is not None:
            if self.started:
                self.bar.stop()
            self.bar = None
