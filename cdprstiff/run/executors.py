"""Where chunks run: in-process, a local process pool, or a dask.distributed cluster.

Every executor takes the same task, a picklable function ``task(i0, i1, out)`` called for
each range (i0, i1) of a plan (grid rows for a sweep, designs for a study), and yields the
results in any order. With ``specs`` (the sweep's fields) the local pool gives each task a
shared output buffer ``out`` and returns a ``sweep.Chunk`` whose fields live in it until the
consumer asks for the next result; without, ``out`` is None and results come back pickled.
"""

from __future__ import annotations

import mmap
import multiprocessing
import os
import signal
import warnings
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

import numpy as np

from ..errors import CdprError, SweepError

EXECUTORS = ("local", "dask")


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _chunk_failed(r0: int, r1: int, exc: BaseException, what: str) -> SweepError:
    return SweepError(f"chunk of {what} {r0}:{r1} failed: {type(exc).__name__}: {exc}")


def _pool_broken(running: list[tuple[int, int]], what: str) -> SweepError:
    # The pool does not say which worker died: name the chunks that were running.
    ranges = ", ".join(f"{r0}:{r1}" for r0, r1 in sorted(running))
    return SweepError(f"a worker process died unexpectedly while running the chunk of {what} {ranges}")


class _Slots:
    """Output buffers shared with forked workers: a worker writes a chunk's fields into a
    slot and returns only its statistics, so no field data is pickled through a pipe."""

    def __init__(self, count: int, rows: int, nx: int, specs: dict):
        self.rows, self.nx, self.specs = rows, nx, specs
        self.size = sum(
            rows * nx * int(np.prod(s.extra, dtype=int)) * np.dtype(s.dtype).itemsize for s in specs.values()
        )
        self.buf = mmap.mmap(-1, count * self.size)  # anonymous and MAP_SHARED: inherited by fork

    def views(self, slot: int) -> dict[str, np.ndarray]:
        out, offset = {}, slot * self.size
        for name, spec in self.specs.items():
            shape = (self.rows, self.nx, *spec.extra)
            count = int(np.prod(shape))
            out[name] = np.frombuffer(self.buf, spec.dtype, count, offset).reshape(shape)
            offset += count * np.dtype(spec.dtype).itemsize
        return out


# Worker state, set once per process by the pool initializer.
_WORKER: dict = {}


def _init_worker(task: Callable, slots: _Slots | None) -> None:
    # Ctrl-C goes to the whole process group: the parent alone handles it, so that it can
    # shut the pool down in order and keep the finished chunks.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _WORKER.update(task=task, slots=slots)


def _run_in_worker(r0: int, r1: int, slot: int):
    slots = _WORKER["slots"]
    out = slots.views(slot) if slots is not None else None
    chunk = _WORKER["task"](r0, r1, out)
    if slots is not None:
        chunk.fields = {}  # the data is in the shared slot
    return chunk


def run_local(
    task: Callable,
    plan: list[tuple[int, int]],
    workers: int,
    specs: dict | None = None,
    nx: int = 0,
    what: str = "rows",
) -> Iterator:
    """Run the ranges of ``plan`` in-process (workers == 1) or in a local process pool.

    ``specs`` and ``nx`` size the shared output buffers of a sweep (rows of nx points);
    ``what`` names the ranges in error messages.
    """
    specs = specs or {}
    if not plan:
        return
    rows = max(r1 - r0 for r0, r1 in plan)
    workers = max(1, min(workers, len(plan)))
    if workers == 1:
        out = {name: np.empty((rows, nx, *s.extra), dtype=s.dtype) for name, s in specs.items()} or None
        for r0, r1 in plan:
            try:
                chunk = task(r0, r1, out)
            except Exception as exc:
                raise _chunk_failed(r0, r1, exc, what) from exc
            yield chunk
        return
    fork = "fork" in multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("fork" if fork else "spawn")
    nslots = 2 * workers
    slots = _Slots(nslots, rows, nx, specs) if fork and specs else None
    free = list(range(nslots))
    pool = ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker, initargs=(task, slots))
    pending: dict = {}
    todo = iter(plan)
    try:
        while True:
            while free:
                nxt = next(todo, None)
                if nxt is None:
                    break
                slot = free.pop()
                try:
                    fut = pool.submit(_run_in_worker, *nxt, slot)
                except BrokenProcessPool as exc:  # a worker died since the last wait
                    raise _pool_broken([rc for _, rc in pending.values()] or [nxt], what) from exc
                pending[fut] = (slot, nxt)
            if not pending:
                break
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                slot, (r0, r1) = pending.pop(fut)
                try:
                    chunk = fut.result()
                except BrokenProcessPool as exc:
                    raise _pool_broken([(r0, r1)] + [rc for _, rc in pending.values()], what) from exc
                except Exception as exc:
                    raise _chunk_failed(r0, r1, exc, what) from exc
                if slots is not None:
                    chunk.fields = {k: v[: r1 - r0] for k, v in slots.views(slot).items()}
                yield chunk
                free.append(slot)
    finally:
        # On Ctrl-C or a failure, let running chunks end and drop the queued ones.
        pool.shutdown(wait=True, cancel_futures=True)


def run_dask(
    task: Callable, plan: list[tuple[int, int]], workers: int, scheduler: str | None, what: str = "rows"
) -> Iterator:
    """Run the chunks on a dask.distributed cluster: the one at ``scheduler``
    (``tcp://host:port``), or a local one of ``workers`` single-threaded processes."""
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise CdprError("the dask executor needs dask.distributed: pip install 'cdprstiff[dask]'") from None
    if not plan:
        return
    import logging

    # distributed logs every cancelled task at shutdown; the sweep reports its own errors
    logging.getLogger("distributed").setLevel(logging.ERROR)
    cluster = None
    try:
        if scheduler:
            client = Client(scheduler, timeout="10s", set_as_default=False)
        else:
            with warnings.catch_warnings():  # e.g. "port 8787 is in use": not the user's concern
                warnings.simplefilter("ignore")
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0")
            client = Client(cluster, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        if cluster is not None:
            cluster.close()
        where = scheduler or "a local cluster"
        raise CdprError(f"--scheduler: cannot connect to {where}: {exc}") from None
    try:
        nworkers = max(1, len(client.scheduler_info().get("workers", {})) or workers)
        [remote] = client.scatter([task], broadcast=True)
        todo = iter(plan)
        pending = {}
        first = []
        for r0, r1 in todo:
            fut = client.submit(_call, remote, r0, r1, pure=False)
            pending[fut.key] = (r0, r1)
            first.append(fut)
            if len(first) >= 2 * nworkers:
                break
        queue = as_completed(first, loop=client.loop)
        for fut in queue:
            r0, r1 = pending.pop(fut.key)
            try:
                chunk = fut.result()
            except Exception as exc:
                raise _chunk_failed(r0, r1, exc, what) from exc
            fut.release()
            nxt = next(todo, None)
            if nxt is not None:
                new = client.submit(_call, remote, *nxt, pure=False)
                pending[new.key] = nxt
                queue.add(new)
            yield chunk
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _call(task: Callable, r0: int, r1: int):
    return task(r0, r1, None)
