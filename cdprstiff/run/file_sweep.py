"""A sweep of a grid into a result file (``sweep_grid``): the order of things that makes every
interruption resumable, the guard and the resume of a partial file, the loop that streams the
chunks into the file, and what an interruption or a failure leaves said."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import CdprError, SweepError
from . import interrupt
from .chunk_work import ChunkWork
from .chunks import DEFAULT_CHUNK, rows_per_chunk
from .executors import open_executor
from .files import partial_path
from .statistics import STAT_FIELDS, Statistics, region_areas


def _kept(tmp: Path, done: int, total: int) -> str:
    if not done:
        return f"no chunk was finished ({tmp} keeps the grid's layout)"
    return f"the {done} finished chunk{'s' if done != 1 else ''} of {total} are kept in {tmp}"


def sweep_grid(
    out: Path,
    axes: tuple[tuple[str, np.ndarray], ...],
    task: Callable,
    specs: dict,
    attrs: dict,
    *,
    counts: tuple[str, ...] = (),
    chunk_size: int = DEFAULT_CHUNK,
    workers: int = 1,
    executor: str = "local",
    scheduler: str | None = None,
    resume: bool = False,
    compress: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    note: Callable[[str], None] | None = None,
    stats: tuple[str, ...] = STAT_FIELDS,
    totals: bool = False,
    guard: Callable[[Path, bool, str | None], None] | None = None,
    check_space: bool = True,
) -> dict[str, float | int]:
    """Sweep a grid given as named ``axes`` (slowest to fastest) into the result file ``out``
    with ``task(r0, r1, out) -> Chunk`` on flat rows; returns the summary. ``attrs`` are the
    root attributes describing the run (``store.run_attrs``), ``counts`` the further per-row
    counts of the chunks (``count_keys``), ``stats`` the fields whose means over the WCW the
    chunks sum (``stat_fields``); ``totals``: the leading axis is an orientation phi, and the
    workspaces for every phi are added at the end (``store.SweepWriter.totals``).

    The order of things is what makes every interruption resumable: check the output; take
    its lock (a second writer is refused here, before it touches anything); with
    ``resume``, read and verify the partial file (read-only); start the executor (the
    workers fork before the result file is opened, so none holds it); create or reopen the
    partial file; stream the chunks into it (the local pool's workers write their own
    fields); finish (summary, rename); release the lock. ``note`` is told what the user
    should know (a stale lock taken over, damaged chunks computed again, the chunks a resumed
    file gives back). ``guard(out, resume, unresumable)``, called once the lock is held and
    before anything is written, may refuse the output by raising CdprError (an existing
    result of another robot, a partial file that a run without ``resume`` would discard);
    ``unresumable`` says why a partial file there could not be resumed (None: it could, or
    there is none, or this run resumes).
    ``check_space``: refuse an uncompressed result larger than the free space (``--force``
    goes on anyway; a compressed one's size is not known in advance: a full disk stops it
    with its partial file kept).

    Raises CdprError (exit code 2) for a bad output, a busy lock or a partial file that
    cannot be resumed; SweepError (exit code 1) naming the chunk when a chunk fails, a
    worker dies or the disk is full (the partial file is kept); ``interrupt.Interrupted``
    saying what is kept on Ctrl-C or SIGTERM. A signal that arrives once the final step has
    begun does not stop it: the sweep completes (``interrupt.received()`` tells that one
    came; ``interrupt.absorb``).
    """
    from . import files, store

    out = Path(out)
    if compress is not None and compress not in store.COMPRESSIONS:
        raise CdprError(f"--compress: unknown compression {compress!r}; choose one of {', '.join(store.COMPRESSIONS)}")
    files.check_output(out)
    nx = len(axes[-1][1])
    layout = store.Layout(
        tuple(axes), dict(specs), rows_per_chunk(nx, chunk_size), tuple(counts), compress, tuple(stats), totals
    )
    tmp = partial_path(out)
    writer: store.SweepWriter | None = None
    state = None
    finished = False
    try:
        with files.OutputLock(out, note) as lock:
            if guard is not None:
                unresumable = None if resume or not tmp.exists() else store.resume_problem(out, layout, attrs)
                guard(out, resume, unresumable)
            if resume:
                state = store.inspect_partial(out, layout, attrs)
                if state.compress != compress and note:
                    kept = f"compressed with {state.compress}" if state.compress else "uncompressed"
                    asked = f"--compress {compress}" if compress else "no --compress"
                    note(
                        f"{tmp}: the partial file is {kept} and the resumed sweep keeps it so ({asked} does not apply "
                        "to it); run with --force instead of --resume to start over with it"
                    )
                layout = replace(layout, rows_per_chunk=state.rows_per_chunk, compress=state.compress)
                if state.damaged and note:
                    ranges = ", ".join(f"{r0}:{r1}" for r0, r1 in state.damaged[:5])
                    more = f" and {len(state.damaged) - 5} more" if len(state.damaged) > 5 else ""
                    note(
                        f"{tmp}: {len(state.damaged)} finished chunk(s) failed their checksum (rows {ranges}{more}); "
                        "they are computed again"
                    )
                if note:
                    kept = len(state.done)
                    total = -(-layout.n_rows // state.rows_per_chunk)
                    note(f"{tmp}: resuming: {kept} of {total} chunk{'s' if total != 1 else ''} recovered")
            if check_space and not layout.compress:
                files.check_space(out, layout.data_bytes(), tmp if state else None)
            plan = layout.plan()
            done = state.done if state else set()
            todo = [rc for i, rc in enumerate(plan) if i not in done]
            workers = max(1, min(workers, len(todo)))  # no idle worker is forked
            statistics = Statistics(layout.n_rows, nx, layout.counts, layout.stats)
            if state:
                statistics.load_rows(state.rows)
            packer = store.Packer(layout) if store.packs_chunks(layout) else None
            work = ChunkWork(task, layout.rows_per_chunk, nx, layout.specs, packer=packer)
            slots = (layout.rows_per_chunk, nx, layout.specs) if layout.compress and packer is None else None
            with open_executor(executor, work, workers, scheduler, slots=slots, close_fds=(lock.fd,)) as ex:
                writer = store.SweepWriter(out, layout, attrs, state)
                with writer:
                    sink = writer.sink()
                    local = executor != "dask" and not scheduler
                    if sink is not None and local:
                        ex.configure(sink=sink)  # the workers write their chunks themselves
                    total = layout.n_rows * nx
                    count = sum(r1 - r0 for i, (r0, r1) in enumerate(plan) if i in done) * nx
                    if progress:
                        progress(count, total)
                    for chunk in ex.map(todo):
                        try:
                            if chunk.packed:
                                writer.write_packed(chunk.r0, chunk.packed)
                            elif chunk.fields:
                                writer.write_fields(chunk.r0, chunk.fields, sink)
                            statistics.add(chunk)
                            writer.add(chunk.r0 // layout.rows_per_chunk, chunk.crc, statistics.rows())
                        except OSError as exc:
                            raise _write_failed(tmp, chunk.r0, chunk.r1, exc) from None
                        count += (chunk.r1 - chunk.r0) * nx
                        if progress:
                            progress(count, total)
                    interrupt.absorb()  # the last step: a signal now does not stop it
                    try:
                        if layout.totals:
                            statistics.extra, statistics.n_phi = writer.totals(), layout.leading[0]
                        statistics.areas = region_areas(layout, writer.read_lines, attrs)
                    except OSError as exc:
                        raise _write_failed(tmp, None, None, exc) from None
                    summary = statistics.summary()
                    try:
                        writer.finish(summary)
                    except OSError as exc:
                        raise _write_failed(tmp, None, None, exc) from None
                    finished = True
                    if len(axes) == 3:
                        _sidecar(out, note)
    except KeyboardInterrupt as exc:
        if finished:  # it came while the workers stopped, after the result was in place
            return summary
        signum = getattr(exc, "signum", 2)
        if writer is not None and (writer.created or state is not None):
            kept = _kept(tmp, writer.n_done, layout.n_chunks)
            raise interrupt.Interrupted(signum, kept, resumable=True) from None
        if state is not None:
            raise interrupt.Interrupted(signum, f"{tmp} is unchanged", resumable=True) from None
        raise interrupt.Interrupted(signum, "nothing was written") from None
    except SweepError as exc:
        failure = getattr(exc, "failure", None)
        if failure is not None and failure.errno is not None and files.disk_full(OSError(failure.errno, "")):
            exc = _write_failed(tmp, *exc.where, OSError(failure.errno, failure.message))
        kept = _kept(tmp, writer.n_done if writer is not None else 0, layout.n_chunks)
        if getattr(exc, "disk_full", False):
            raise SweepError(f"{exc}; {kept}: free some space and run the same command with --resume") from None
        raise SweepError(f"{exc}; {kept} (--resume continues)") from None
    finally:
        interrupt.release()
    return summary


def _sidecar(out: Path, note: Callable[[str], None] | None) -> None:
    """The XDMF sidecar of a finished 3-D result (ParaView); a failure is a note, not an error:
    the result itself is complete."""
    from . import store

    try:
        store.write_xdmf(out)
    except (OSError, CdprError) as exc:
        if note:
            note(f"{store.xdmf_path(out)}: not written ({exc}); the result {out} is complete")


def _write_failed(tmp: Path, r0: int | None, r1: int | None, exc: OSError) -> SweepError:
    from .files import describe, disk_full

    where = f"writing the chunk of rows {r0}:{r1}" if r0 is not None else "in the final step"
    if disk_full(exc):
        err = SweepError(f"{tmp}: the disk is full ({where})")
        err.disk_full = True  # type: ignore[attr-defined]
        return err
    return SweepError(f"{tmp}: cannot write ({where}): {describe(exc)}")
