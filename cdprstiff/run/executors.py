"""Where chunks run: in-process, a local pool of forked worker processes, or dask.distributed.

Every executor runs one picklable function ``work(r0, r1, state, slot)`` for each range
(r0, r1) of a plan (grid rows for a sweep, designs for a study) and yields the results in
any order. ``state`` is a dict private to the process running the work: ``configure``
puts values into it in every worker (a sweep's file sink, once the file exists), and
``work`` may keep things in it (a reused output buffer). ``slot`` is the index of a
shared output buffer when the pool has ``slots`` (see ``Slots``), else None.

Executors are context managers; leaving the block stops every process they started,
whatever the reason (a failure, Ctrl-C, a generator dropped half way).

The local pool (``LocalPool``) forks its workers itself, so that it controls what they
inherit and how they end:

- SIGINT and SIGTERM are blocked in the parent while it forks, so a worker starts with them
  blocked and ignores them before it unblocks them: a Ctrl-C at any moment reaches the
  main process alone, which stops the workers itself;
- a worker asks the kernel for SIGKILL when its parent dies (``prctl(PR_SET_PDEATHSIG)``
  on Linux) and also checks its parent's pid twice a second (other systems): no worker
  outlives the main process by more than a second, not even after ``kill -9``;
- a worker closes the descriptors the parent names (the output lock) and the other
  workers' pipes; the result file does not exist yet when the workers fork (the sweep
  creates it afterwards), so no worker holds it open;
- a worker that dies is noticed at once (its pipe closes), and the chunks it was running
  are named, with the signal or exit code.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import mmap
import operator
import os
import signal
import sys
import threading
import time
import traceback
import warnings
from collections.abc import Callable, Iterator
from contextlib import suppress
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, Pipe, wait

import numpy as np

from ..errors import CdprError, SweepError
from ..options import EXECUTORS as EXECUTORS
from ..options import check_workers, cores
from . import interrupt

IN_FLIGHT = 2  # tasks sent to each worker ahead: one running, one waiting in its pipe
PARENT_CHECK = 0.5  # s between a worker's checks that its parent is alive (the fallback)
DASK_CONNECT_TIMEOUT = 5.0  # s


def available_memory() -> int | None:
    """Bytes of memory the machine can give without swapping (``MemAvailable``), or None
    where it is not known."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def check_memory(need: int, what: str, hint: str) -> None:
    """Refuse ``need`` bytes of ``what`` that the machine does not have available: CdprError
    with both figures and ``hint`` (what to do instead)."""
    from .files import size_text

    have = available_memory()
    if have is not None and need > have:
        raise CdprError(f"{what} needs about {size_text(need)} of memory and {size_text(have)} is available; {hint}")


def default_workers() -> int:
    """The cores this process may run on."""
    return cores()


@dataclass
class ChunkFailure:
    """What a worker reports when its work raised (exceptions need not pickle)."""

    kind: str
    message: str
    errno: int | None = None
    trace: str = ""


def _failure(exc: BaseException) -> ChunkFailure:
    return ChunkFailure(type(exc).__name__, str(exc), getattr(exc, "errno", None), traceback.format_exc())


def _chunk_failed(r0: int, r1: int, failure: ChunkFailure, what: str) -> SweepError:
    err = SweepError(f"chunk of {what} {r0}:{r1} failed: {failure.kind}: {failure.message}")
    err.failure = failure  # type: ignore[attr-defined]
    err.where = (r0, r1)  # type: ignore[attr-defined]
    return err


# ---------------------------------------------------------------- shared output buffers


class Slots:
    """Output buffers shared with forked workers (anonymous shared memory, made before the
    fork): a worker writes a chunk's fields into a slot and returns only its statistics,
    so no field data goes through a pipe. ``rows`` rows of ``nx`` points per slot."""

    def __init__(self, count: int, rows: int, nx: int, specs: dict):
        self.count, self.rows, self.nx, self.specs = count, rows, nx, specs
        self.size = sum(
            rows * nx * int(np.prod(s.extra, dtype=int)) * np.dtype(s.dtype).itemsize for s in specs.values()
        )
        self.buf = mmap.mmap(-1, max(1, count * self.size))  # MAP_SHARED | MAP_ANONYMOUS: no file, no /dev/shm

    def views(self, slot: int) -> dict[str, np.ndarray]:
        out, offset = {}, slot * self.size
        for name, spec in self.specs.items():
            shape = (self.rows, self.nx, *spec.extra)
            count = int(np.prod(shape))
            out[name] = np.frombuffer(self.buf, spec.dtype, count, offset).reshape(shape)
            offset += count * np.dtype(spec.dtype).itemsize
        return out


# ---------------------------------------------------------------- the worker side


_PR_SET_PDEATHSIG = 1


def _libc():
    try:
        return ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
    except OSError:
        return None


_LIBC = _libc() if sys.platform.startswith("linux") else None


def _die_with_parent(parent: int) -> None:
    """SIGKILL this process when the parent dies; a thread checks the parent's pid as well."""
    if _LIBC is not None:
        with suppress(AttributeError):
            _LIBC.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the prctl took effect
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(PARENT_CHECK)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _worker(conn: Connection, work: Callable, slots: Slots | None) -> None:
    state: dict = {"slots": slots}
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg[0] == "stop":
            return
        if msg[0] == "set":
            state.update(msg[1])
            continue
        _, key, r0, r1, slot = msg
        try:
            reply = (key, True, work(r0, r1, state, slot))
        except BaseException as exc:  # reported to the main process, which decides
            reply = (key, False, _failure(exc))
        try:
            conn.send(reply)
        except Exception as exc:  # a result that does not pickle
            conn.send((key, False, _failure(exc)))


# ---------------------------------------------------------------- the local pool


@dataclass
class _Proc:
    pid: int
    conn: Connection
    running: dict = field(default_factory=dict)  # key -> (r0, r1, slot)
    status: int | None = None


class LocalPool:
    """``workers`` forked processes running ``work`` (in-process when ``workers`` is 1).

    ``slots``: (rows, nx, specs) to give each task a shared output buffer (``Slots``),
    2 per worker; a yielded result's buffer is reused once the consumer asks for the
    next one. ``close_fds``: descriptors the workers must not keep (the output lock).
    """

    def __init__(
        self,
        work: Callable,
        workers: int,
        *,
        what: str = "rows",
        slots: tuple[int, int, dict] | None = None,
        close_fds: tuple[int, ...] = (),
    ):
        self.work, self.what = work, what
        self.workers = check_workers(max(1, operator.index(workers)))
        self.slot_spec = slots
        self.close_fds = close_fds
        self.procs: list[_Proc] = []
        self.slots: Slots | None = None
        self.state: dict = {}  # in-process
        self.fork = hasattr(os, "fork")

    # -- start and stop

    def __enter__(self) -> LocalPool:
        if self.workers == 1 or not self.fork:
            self.workers = 1
            if self.slot_spec:
                self.slots = Slots(1, *self.slot_spec)
            self.state["slots"] = self.slots
            return self
        if self.slot_spec:
            self.slots = Slots(IN_FLIGHT * self.workers, *self.slot_spec)
        with interrupt.shielded():
            mask = interrupt.blocked_signals()
            try:
                for _ in range(self.workers):
                    self._spawn(mask)
                    if interrupt.signal_waiting():  # SIGINT or SIGTERM came: fork no more
                        break
            except BaseException:
                self._kill()
                raise
            finally:
                interrupt.restore(mask)  # a signal that came is handled now: pending in the shield
            if interrupt.pending() is not None:
                self._kill()  # the shield's end raises it; no worker is left behind
        return self

    def _spawn(self, mask) -> None:
        parent_end, child_end = Pipe(duplex=True)
        parent = os.getpid()
        for stream in (sys.stdout, sys.stderr):  # nothing buffered is written twice
            with suppress(Exception):
                stream.flush()
        pid = os.fork()
        if pid == 0:  # the worker: SIGINT and SIGTERM are blocked until the next lines
            code = 0
            try:
                signal.signal(signal.SIGINT, signal.SIG_IGN)
                signal.signal(signal.SIGTERM, signal.SIG_IGN)
                with suppress(ValueError, OSError):
                    signal.set_wakeup_fd(-1)
                _die_with_parent(parent)
                for p in self.procs:
                    p.conn.close()
                parent_end.close()
                for fd in self.close_fds:
                    with suppress(OSError):
                        os.close(fd)
                signal.pthread_sigmask(signal.SIG_SETMASK, mask)
                _worker(child_end, self.work, self.slots)
            except BaseException:
                code = 1
            finally:
                os._exit(code)
        child_end.close()
        self.procs.append(_Proc(pid, parent_end))

    def __exit__(self, exc_type, exc, tb) -> None:
        with interrupt.shielded():
            if exc_type is None:
                self._stop()
            else:
                self._kill()

    def _stop(self) -> None:
        for p in self.procs:
            with suppress(OSError):
                p.conn.send(("stop",))
        deadline = time.monotonic() + 5.0
        for p in self.procs:
            while p.status is None and time.monotonic() < deadline:
                self._reap(p, block=False)
                if p.status is None:
                    time.sleep(0.002)
        self._kill()  # any that did not stop in time

    def _kill(self) -> None:
        for p in self.procs:
            if p.status is None:
                with suppress(ProcessLookupError):
                    os.kill(p.pid, signal.SIGKILL)
        for p in self.procs:
            self._reap(p, block=True)
            p.conn.close()

    @staticmethod
    def _reap(p: _Proc, block: bool) -> None:
        if p.status is not None:
            return
        try:
            pid, status = os.waitpid(p.pid, 0 if block else os.WNOHANG)
        except ChildProcessError:
            p.status = -1
            return
        if pid:
            p.status = status

    def _death(self, p: _Proc) -> str:
        deadline = time.monotonic() + 1.0
        while p.status is None and time.monotonic() < deadline:
            self._reap(p, block=False)
            if p.status is None:
                time.sleep(0.005)
        if p.status is None or p.status < 0:
            return f"pid {p.pid}"
        if os.WIFSIGNALED(p.status):
            sig = os.WTERMSIG(p.status)
            name = signal.Signals(sig).name if sig in signal.Signals._value2member_map_ else str(sig)
            return f"pid {p.pid}, killed by signal {sig} ({name})"
        return f"pid {p.pid}, exit code {os.WEXITSTATUS(p.status)}"

    # -- work

    def configure(self, **state) -> None:
        """Put ``state`` into the state of every worker (and of the in-process run)."""
        self.state.update(state)
        for p in self.procs:
            with suppress(OSError):  # a worker that died is named by map()
                p.conn.send(("set", state))

    def map(self, plan: list[tuple[int, int]]) -> Iterator:
        """Results of ``work`` for each range of ``plan``, as they finish."""
        if self.workers == 1:
            for r0, r1 in plan:
                interrupt.check()
                try:
                    result = self.work(r0, r1, self.state, 0 if self.slots else None)
                except Exception as exc:
                    raise _chunk_failed(r0, r1, _failure(exc), self.what) from exc
                if self.slots is not None:
                    self._attach(result, 0, r1 - r0)
                yield result
            return
        todo = iter(plan)
        free = list(range(self.slots.count)) if self.slots else None
        key = 0
        exhausted = False
        while True:
            while not exhausted:  # keep every worker busy, with one task waiting in its pipe
                p = min(self.procs, key=lambda q: len(q.running))
                if len(p.running) >= IN_FLIGHT or (free is not None and not free):
                    break
                nxt = next(todo, None)
                if nxt is None:
                    exhausted = True
                    break
                slot = free.pop() if free is not None else None
                with suppress(OSError):  # if it died, its pipe says so below
                    p.conn.send(("run", key, *nxt, slot))
                p.running[key] = (*nxt, slot)
                key += 1
            busy = [p for p in self.procs if p.running]
            if not busy:
                return
            for conn in wait([p.conn for p in busy]):
                p = next(q for q in busy if q.conn is conn)
                try:
                    k, ok, result = conn.recv()
                except Exception:  # closed, or cut short as it died
                    # the first task sent is the one it ran; the others waited in its pipe
                    (r0, r1, _), *queued = [p.running[k] for k in sorted(p.running)]
                    waiting = ", ".join(f"{a}:{b}" for a, b, _ in queued)
                    also = f" ({'chunk' if len(queued) == 1 else 'chunks'} {waiting} waited for it)" if queued else ""
                    raise SweepError(
                        f"a worker process died unexpectedly ({self._death(p)}) while running the chunk of "
                        f"{self.what} {r0}:{r1}{also}"
                    ) from None
                r0, r1, slot = p.running.pop(k)
                if not ok:
                    raise _chunk_failed(r0, r1, result, self.what)
                if slot is not None:
                    self._attach(result, slot, r1 - r0)
                yield result
                if slot is not None:
                    free.append(slot)

    def _attach(self, result, slot: int, rows: int) -> None:
        # a sweep chunk computed into a shared slot: its fields are views of the slot
        result.fields = {k: v[:rows] for k, v in self.slots.views(slot).items()}

    def pids(self) -> list[int]:
        return [p.pid for p in self.procs]


def run_local(task: Callable, plan: list[tuple[int, int]], workers: int, what: str = "rows") -> Iterator:
    """``task(r0, r1, None)`` for each range of ``plan`` on a LocalPool; results pickled back."""
    with LocalPool(_Plain(task), max(1, min(workers, len(plan))), what=what) as pool:
        yield from pool.map(plan)


@dataclass(frozen=True)
class _Plain:
    """work() for a task of the form task(r0, r1, out) that returns its result."""

    task: Callable

    def __call__(self, r0: int, r1: int, state: dict, slot=None):
        return self.task(r0, r1, None)


# ---------------------------------------------------------------- dask.distributed


_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")


def check_scheduler(address: str) -> tuple[str, str, int | None]:
    """Scheme, host and port of a scheduler address (``tcp://host:port``); CdprError if it is
    not one. No network access."""
    what = "expected tcp://host:port (or tls://, ws://, wss://, ucx://)"
    scheme, sep, loc = address.strip().rpartition("://")
    if not sep:
        scheme, loc = "tcp", address.strip()
    if scheme not in _SCHEMES:
        raise CdprError(f"--scheduler: {address!r}: unknown protocol {scheme!r}; {what}")
    if scheme == "inproc":
        return scheme, loc, None
    host, colon, port = loc.rpartition(":")
    host = host.strip("[]")
    if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise CdprError(f"--scheduler: {address!r} is not an address with a host and a port; {what}")
    return scheme, host, int(port)


def _probe(address: str) -> None:
    """Fail in seconds, with one line, when nothing listens at a tcp-like address."""
    import socket

    _, host, port = check_scheduler(address)
    if port is None:
        return
    try:
        with socket.create_connection((host, port), timeout=DASK_CONNECT_TIMEOUT):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise CdprError(f"--scheduler: cannot connect to {address}: {reason}") from None


def _quiet_resource_tracker() -> None:
    """Start multiprocessing's resource tracker without its leak warning: after a kill -9
    of this process it still removes the semaphores distributed made, but silently."""
    from multiprocessing import resource_tracker

    flag = "ignore:resource_tracker:UserWarning"
    if flag not in sys.warnoptions:
        sys.warnoptions.append(flag)  # passed on to the tracker's command line
    with suppress(Exception):
        resource_tracker.ensure_running()


# read by dask in the worker processes of a local cluster: no warnings about the tasks a
# Ctrl-C cancels (the sweep reports its own errors)
_QUIET_ENV = {"DASK_LOGGING__DISTRIBUTED": "error"}


class DaskRunner:
    """The ranges of a plan on a dask.distributed cluster: the one at ``scheduler`` (no
    cluster is started then), or a local one of ``workers`` single-threaded processes."""

    def __init__(self, work: Callable, workers: int, scheduler: str | None, *, what: str = "rows"):
        self.work, self.scheduler, self.what = work, scheduler, what
        self.workers = check_workers(max(1, operator.index(workers)))
        self.client = None
        self.cluster = None

    def __enter__(self) -> DaskRunner:
        if self.scheduler:
            check_scheduler(self.scheduler)
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise CdprError("the dask executor needs dask.distributed: pip install 'cdprstiff[dask]'") from None
        import logging

        # distributed logs every cancelled task and closing comm at shutdown; the sweep reports its own errors
        for name in ("distributed", "tornado", "asyncio"):
            logging.getLogger(name).setLevel(logging.CRITICAL)
        from distributed import Client, LocalCluster

        with interrupt.shielded():
            if self.scheduler:
                _probe(self.scheduler)
                try:
                    self.client = Client(self.scheduler, timeout=f"{DASK_CONNECT_TIMEOUT}s", set_as_default=False)
                except (OSError, TimeoutError) as exc:
                    raise CdprError(f"--scheduler: cannot connect to {self.scheduler}: {exc}") from None
                return self
            _quiet_resource_tracker()
            # the cluster's processes inherit a blocked SIGINT (a Ctrl-C reaches this process
            # alone) and a logging level that keeps their shutdown quiet
            mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
            env = {k: os.environ.get(k) for k in _QUIET_ENV}
            os.environ.update(_QUIET_ENV)
            try:
                with warnings.catch_warnings():  # e.g. "port 8787 is in use": not the user's concern
                    warnings.simplefilter("ignore")
                    self.cluster = LocalCluster(
                        n_workers=self.workers, threads_per_worker=1, processes=True, dashboard_address=":0"
                    )
                self.client = Client(self.cluster, set_as_default=False)
            except (OSError, TimeoutError) as exc:
                self._close()
                raise CdprError(f"the dask executor cannot start a local cluster: {exc}") from None
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, mask)
                for k, v in env.items():
                    if v is None:
                        os.environ.pop(k, None)
                    else:
                        os.environ[k] = v
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        with interrupt.shielded():
            self._close()

    def _close(self) -> None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if self.client is not None:
                with suppress(Exception):
                    self.client.close(timeout=5)
                self.client = None
            if self.cluster is not None:
                with suppress(Exception):
                    self.cluster.close(timeout=5)
                self.cluster = None

    def configure(self, **state) -> None:
        """Nothing to share: dask tasks return their fields (the file is not theirs)."""

    def map(self, plan: list[tuple[int, int]]) -> Iterator:
        from distributed import as_completed

        if not plan:
            return
        client = self.client
        nworkers = max(1, len(client.scheduler_info().get("workers", {})) or self.workers)
        [remote] = client.scatter([self.work], broadcast=True)
        todo = iter(plan)
        pending = {}
        first = []
        for r0, r1 in todo:
            fut = client.submit(_dask_call, remote, r0, r1, pure=False)
            pending[fut.key] = (r0, r1)
            first.append(fut)
            if len(first) >= IN_FLIGHT * nworkers:
                break
        queue = as_completed(first, loop=client.loop)
        for fut in queue:
            r0, r1 = pending.pop(fut.key)
            try:
                chunk = fut.result()
            except Exception as exc:
                raise _chunk_failed(r0, r1, _failure(exc), self.what) from exc
            fut.release()
            nxt = next(todo, None)
            if nxt is not None:
                new = client.submit(_dask_call, remote, *nxt, pure=False)
                pending[new.key] = nxt
                queue.add(new)
            yield chunk


_DASK_STATE: dict = {}  # per dask worker process: what the work keeps between tasks (its buffers)


def _dask_call(work: Callable, r0: int, r1: int):
    return work(r0, r1, _DASK_STATE, None)


def run_dask(
    task: Callable, plan: list[tuple[int, int]], workers: int, scheduler: str | None, what: str = "rows"
) -> Iterator:
    """``task(r0, r1, None)`` for each range of ``plan`` on dask.distributed (``DaskRunner``)."""
    with DaskRunner(_Plain(task), workers, scheduler, what=what) as runner:
        yield from runner.map(plan)


def open_executor(
    kind: str,
    work: Callable,
    workers: int,
    scheduler: str | None = None,
    *,
    what: str = "rows",
    slots: tuple[int, int, dict] | None = None,
    close_fds: tuple[int, ...] = (),
):
    """The executor named ``kind`` ("local" or "dask"; a ``scheduler`` implies dask)."""
    if kind not in EXECUTORS:
        raise CdprError(f"--executor: unknown executor {kind!r}; choose one of {', '.join(EXECUTORS)}")
    if kind == "dask" or scheduler:
        return DaskRunner(work, workers, scheduler, what=what)
    return LocalPool(work, workers, what=what, slots=slots, close_fds=close_fds)
