"""Writing a sweep's result file: ``SweepWriter`` (the file laid out whole, the chunks'
fields, their records, the finish), the workers' own writes of uncompressed fields
(``RawSink``) and their compression of whole HDF5 chunks (``Packer``).

How a result is written (``SweepWriter``), so that every interruption is resumable: the
whole file is laid out when it is created (every dataset allocated, the summary's
attributes present with placeholder values), so that no later step changes HDF5 metadata
except by overwriting values in place. Field data is written at fixed offsets (by the
workers themselves, ``RawSink``, when the fields are stored uncompressed); a chunk's done
mark, its checksums and statistics are written after its data, in batches, each between
two flushes. The finish overwrites the summary, closes the file and renames it.
"""

from __future__ import annotations

import os
import time
from contextlib import suppress
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import h5py
import h5py._hl.dims  # now, not lazily after the pool has forked (see interrupt.py)
import numpy as np

from ..errors import ResultFileError
from . import interrupt
from .checksums import axes_crc, summary_crc
from .files import NEW_SUFFIX, partial_path
from .sweep_format import (
    CHUNKS,
    FORMAT,
    FORMAT_VERSION,
    GZIP_LEVEL,
    TOTALS,
    Layout,
    axis_units,
    box_shape,
    row_boxes,
    text_array,
)
from .sweep_reader import reason
from .sweep_resume import ResumeState

COMMIT_EVERY = 0.5  # s between two records of finished chunks (the most a kill -9 loses)


def _filters(layout: Layout) -> dict[str, Any]:
    """The HDF5 filters of compressed fields: byte shuffle, then lzf or gzip."""
    opts = {"compression_opts": GZIP_LEVEL} if layout.compress == "gzip" else {}
    return {"compression": layout.compress, "shuffle": True, **opts}


def packs_chunks(layout: Layout) -> bool:
    """Whether the workers can compress whole HDF5 chunks themselves (``Packer``): the
    fields are compressed and an HDF5 chunk is a sweep chunk (a planar grid)."""
    return bool(layout.compress) and len(layout.leading) == 1


@dataclass(frozen=True)
class Packer:
    """Compresses a chunk's fields into the bytes of the result file's HDF5 chunk, with
    HDF5's own filters (an in-memory HDF5 file per process, in ``state``), so that the
    workers compress in parallel and the main process only stores the bytes
    (``SweepWriter.write_packed``). Picklable (dask tasks use it too)."""

    layout: Layout

    def pack(self, state: dict, fields: dict[str, np.ndarray]) -> dict[str, tuple[int, bytes]]:
        lay = self.layout
        rows = min(lay.rows_per_chunk, lay.n_rows)  # the file's HDF5 chunk: a sweep chunk
        key = ("packer", rows, lay.nx, lay.compress, tuple((n, s.dtype, s.extra) for n, s in lay.specs.items()))
        f = state.get(key)
        if f is None:
            # no chunk cache: a written chunk goes through the filters at once
            f = state[key] = h5py.File(
                f"packer-{os.getpid()}.h5", "w", driver="core", backing_store=False, rdcc_nbytes=0
            )
            for name, spec in lay.specs.items():
                shape = (rows, lay.nx, *spec.extra)
                fill = np.nan if np.issubdtype(spec.dtype, np.floating) else 0
                f.create_dataset(name, shape=shape, dtype=spec.dtype, chunks=shape, fillvalue=fill, **_filters(lay))
        out = {}
        for name, block in fields.items():
            d = f[name]
            d[: block.shape[0]] = block
            if block.shape[0] < rows:  # the last chunk: the rest of the HDF5 chunk is padding
                d[block.shape[0] :] = d.fillvalue
            out[name] = d.id.read_direct_chunk((0,) * d.ndim)
        return out


class RawSink:
    """Writes flat row ranges of uncompressed fields straight into a result file at the
    fixed offsets HDF5 gave them (contiguous, allocated when the file was made, never
    moved): what a worker uses to write its own chunks, in parallel, with one ``pwrite``
    a field. The file is opened for each chunk and closed after it. Picklable."""

    def __init__(self, path: Path, targets: dict[str, tuple[int, int, str]]):
        self.path = str(path)
        self.targets = targets  # name -> (file offset, bytes per row, dtype)

    def write(self, r0: int, fields: dict[str, np.ndarray]) -> None:
        fd = os.open(self.path, os.O_WRONLY | getattr(os, "O_CLOEXEC", 0))
        try:
            for name, (offset, row_bytes, dtype) in self.targets.items():
                block = fields[name]
                if block.dtype != np.dtype(dtype):
                    raise TypeError(f"field {name!r} is {block.dtype}, the file holds {dtype}")
                data = memoryview(np.ascontiguousarray(block)).cast("B")
                at = offset + r0 * row_bytes
                while data:  # a write may be short
                    n = os.pwrite(fd, data, at)
                    data, at = data[n:], at + n
        finally:
            os.close(fd)


# ---------------------------------------------------------------- writing


class SweepWriter:
    """Writes a sweep into ``OUT.partial`` and renames it to ``OUT`` when finished, so a file
    at ``OUT`` is always complete.

    A new file is laid out whole when it is created (``Layout``; see the module docstring).
    Field data comes either from the workers, through ``sink()`` (uncompressed fields), or
    through ``write_fields``. ``add`` records a finished chunk; every ``COMMIT_EVERY``
    seconds the records are written, each batch after its data: flush, per-row statistics
    and checksums, flush, done marks, flush. A process killed at any moment leaves a partial
    file whose done chunks are whole (and checked when it is resumed). On an exception the
    chunks finished so far are recorded and the partial file is kept.

    ``resume``: the ``ResumeState`` of ``inspect_partial``, to continue ``OUT.partial``.
    """

    def __init__(self, out: Path, layout: Layout, attrs: dict[str, Any], resume: ResumeState | None = None):
        self.out = Path(out)
        self.tmp = partial_path(self.out)
        self.layout, self.attrs, self.resume = layout, dict(attrs), resume
        self.file: h5py.File | None = None
        self.datasets: dict[str, h5py.Dataset] = {}
        n = layout.n_chunks
        self.done = np.zeros(n, dtype=np.uint8)
        self.crc = np.zeros((n, len(layout.specs) + 1), dtype=np.uint32)
        if resume is not None:
            self.done[sorted(resume.done)] = 1
            self.crc[...] = resume.crc
        self.queue: list[int] = []
        self.rows: dict[str, np.ndarray] | None = None
        self.last_commit = time.monotonic()
        self.created = False

    @property
    def n_done(self) -> int:
        return int(self.done.sum())

    def __enter__(self) -> SweepWriter:
        with interrupt.shielded():
            try:
                if self.resume is not None:
                    self._reopen()
                else:
                    self._create()
            except OSError as exc:
                self._close()
                if self.resume is None:
                    with suppress(OSError):
                        self.new.unlink()
                raise ResultFileError(f"{self.tmp}: cannot write the result file: {reason(exc)}") from None
        return self

    @property
    def new(self) -> Path:
        """Where a new partial file is laid out; renamed to ``tmp`` once whole, so that a
        partial file always has its layout (a kill -9 while it is made leaves only this)."""
        return partial_path(self.out).with_name(partial_path(self.out).name + NEW_SUFFIX)

    def _create(self) -> None:
        lay = self.layout
        with suppress(FileNotFoundError):  # left by a sweep killed while it made its file
            self.new.unlink()
        f = self.file = h5py.File(self.new, "w")
        f.attrs.update(
            format=FORMAT,
            format_version=FORMAT_VERSION,
            created=datetime.now(timezone.utc).isoformat(timespec="seconds"),
        )
        for key, value in self.attrs.items():
            f.attrs[key] = value
        f.attrs["axes"] = text_array(lay.names)
        f.attrs["complete"] = np.uint8(0)
        for name, values in lay.axes:
            d = f.create_dataset(name, data=np.asarray(values, dtype=np.float64))
            d.make_scale(name)
            d.attrs["units"] = axis_units(name)
        for name, spec in lay.specs.items():
            shape = (*lay.shape, *spec.extra)
            fill = np.nan if np.issubdtype(spec.dtype, np.floating) else 0
            if lay.compress:
                rows = min(lay.rows_per_chunk, lay.leading[-1]) if lay.leading else 1
                chunks = (*(1,) * (len(lay.leading) - 1), rows, lay.nx, *spec.extra)
                d = f.create_dataset(
                    name, shape=shape, dtype=spec.dtype, chunks=chunks, fillvalue=fill, **_filters(lay)
                )
            else:
                # Allocated now (no metadata changes later) and never filled: every row is
                # written exactly once, and filling would write each field twice.
                dcpl = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
                dcpl.set_alloc_time(h5py.h5d.ALLOC_TIME_EARLY)
                d = f.create_dataset(name, shape=shape, dtype=spec.dtype, fillvalue=fill, fill_time="never", dcpl=dcpl)
            for i, axis in enumerate(lay.names):
                d.dims[i].attach_scale(f[axis])
            if spec.extra:  # per-cable fields (tension): a further axis, cable 1 ... n
                if "cable" not in f:
                    c = f.create_dataset("cable", data=np.arange(1, spec.extra[0] + 1, dtype=np.int64))
                    c.make_scale("cable")
                d.dims[len(lay.shape)].attach_scale(f["cable"])
            d.attrs["units"] = spec.units
            d.attrs["long_name"] = spec.long_name
            self.datasets[name] = d
        if lay.totals:  # inside for every phi: (ny, nx), written by totals() at the end
            for name in TOTALS:
                d = f.create_dataset(name, shape=lay.shape[1:], dtype=np.uint8, fillvalue=0)
                for i, axis in enumerate(lay.names[1:]):
                    d.dims[i].attach_scale(f[axis])
                d.attrs["units"] = "1"
                what = "wrench-closure" if name == "wcw_total" else "wrench-feasible"
                d.attrs["long_name"] = f"1 where the pose is in the {what} workspace for every sampled phi"
        s = f.create_group("summary")
        for key in lay.summary_keys():  # placeholders, overwritten in place by finish()
            s.attrs[key] = np.int64(0) if key.startswith("n_") else np.float64(np.nan)
        g = f.create_group(CHUNKS)
        g.attrs["rows_per_chunk"] = lay.rows_per_chunk
        g.attrs["n_chunks"] = lay.n_chunks
        g.create_dataset("done", data=self.done)
        c = g.create_dataset("crc32", data=self.crc)
        c.attrs["columns"] = text_array([*lay.specs, "rows"])
        for key in lay.row_keys():
            dtype = np.float64 if key.startswith("sum_") else np.int64
            g.create_dataset(key, data=np.zeros(lay.n_rows, dtype=dtype))
        f.flush()
        os.replace(self.new, self.tmp)  # the open file keeps its descriptor
        self.created = True

    def _reopen(self) -> None:
        f = self.file = h5py.File(self.tmp, "r+")
        self.datasets = {name: f[name] for name in self.layout.specs}
        if self.resume.damaged:  # their marks go: the chunks are computed again
            f[CHUNKS]["done"][...] = self.done
            f.flush()

    def sink(self) -> RawSink | None:
        """Where the workers may write their chunks' fields themselves; None when the fields
        are compressed (then ``write_fields`` writes them)."""
        if self.layout.compress:
            return None
        targets = {}
        for name, d in self.datasets.items():
            offset = d.id.get_offset()
            if offset is None or d.chunks is not None:
                return None
            row_bytes = self.layout.nx * int(np.prod(d.shape[len(self.layout.shape) :], dtype=int)) * d.dtype.itemsize
            targets[name] = (int(offset), row_bytes, d.dtype.str)
        return RawSink(self.tmp, targets)

    def write_fields(self, r0: int, fields: dict[str, np.ndarray], sink: RawSink | None = None) -> None:
        """Write a chunk's fields (shape (rows, nx, *extra)) at flat rows r0:... ."""
        if sink is not None:
            sink.write(r0, fields)
            return
        lead = self.layout.leading
        with interrupt.shielded():
            for name, block in fields.items():
                d = self.datasets[name]
                for box, s0, s1 in row_boxes(lead, r0, r0 + block.shape[0]):
                    part = block[s0 - r0 : s1 - r0]
                    d[box] = part.reshape(*box_shape(box, lead), *part.shape[1:])

    def write_packed(self, r0: int, packed: dict[str, tuple[int, bytes]]) -> None:
        """Store a chunk's fields compressed by a ``Packer``: one HDF5 chunk each, at row r0."""
        with interrupt.shielded():
            for name, (mask, data) in packed.items():
                d = self.datasets[name]
                d.id.write_direct_chunk((r0, *(0,) * (d.ndim - 1)), data, mask)

    def add(self, index: int, crc: np.ndarray, rows: dict[str, np.ndarray]) -> None:
        """Record chunk ``index`` (its data is written) with its checksums; ``rows`` are the
        sweep's per-row statistics (whole arrays). Written in the next commit."""
        self.crc[index] = crc
        self.queue.append(index)
        self.rows = rows
        if time.monotonic() - self.last_commit >= COMMIT_EVERY:
            self.commit()

    def commit(self) -> None:
        """Write the records of the queued chunks, after their data."""
        if not self.queue or self.file is None:
            return
        with interrupt.shielded():
            f, g = self.file, self.file[CHUNKS]
            f.flush()  # the queued chunks' data, if it went through HDF5, is out of its buffers
            if self.rows is not None:
                for key in self.layout.row_keys():
                    g[key][...] = self.rows[key]
            g["crc32"][...] = self.crc
            f.flush()
            self.done[self.queue] = 1
            g["done"][...] = self.done
            f.flush()
            self.queue.clear()
            self.last_commit = time.monotonic()

    def totals(self) -> dict[str, int]:
        """The total-orientation workspaces of an orientation sweep (leading axis phi): the
        AND of ``wcw`` and ``wfw`` over phi, written as TOTALS; returns their point counts
        (``n_wcw_total``, ``n_wfw_total``). Call once every chunk is in."""
        assert self.file is not None
        assert self.layout.totals
        self.commit()
        out = {}
        with interrupt.shielded():
            self.file.flush()
            for name, total in (("wcw", "wcw_total"), ("wfw", "wfw_total")):
                d = self.file[name]
                acc = np.ones(d.shape[1:], dtype=bool)
                for i in range(d.shape[0]):  # one phi at a time: (ny, nx) in memory
                    acc &= d[i].astype(bool)
                self.file[total][...] = acc
                out[f"n_{total}"] = int(np.count_nonzero(acc))
        return out

    def read_lines(self, name: str, i0: int, i1: int) -> np.ndarray:
        """Grid lines i0:i1 along the slowest axis of a field, read back (once every chunk is in)."""
        assert self.file is not None
        self.commit()
        with interrupt.shielded():
            self.file.flush()
            return self.file[name][i0:i1]

    def finish(self, summary: dict[str, Any]) -> None:
        """Record the last chunks, store the summary, close the file and move it into place."""
        assert self.file is not None
        self.commit()
        with interrupt.shielded():
            s = self.file["summary"]
            for key in self.layout.summary_keys():
                s.attrs.modify(key, summary[key])
            g = self.file[CHUNKS]  # what the chunks' CRC-32s do not cover: the summary and the axes
            g.attrs["summary_crc32"] = np.uint32(summary_crc(s.attrs))
            g.attrs["axes_crc32"] = np.uint32(axes_crc([self.file[name][...] for name in self.layout.names]))
            self.file.attrs.modify("complete", np.uint8(1))
            self.file.flush()
            self.file.close()
            self.file = None
            os.replace(self.tmp, self.out)

    def _close(self) -> None:
        if self.file is not None:
            with suppress(Exception):
                self.file.close()
            self.file = None

    def __exit__(self, exc_type, exc, tb) -> None:
        if self.file is None:
            return
        with interrupt.shielded():
            if exc_type is not None:
                with suppress(Exception):  # keep what finished (a full disk may refuse this too)
                    self.commit()
            self._close()
