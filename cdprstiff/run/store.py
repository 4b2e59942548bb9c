"""The only module that touches HDF5: writing sweep results and reading them back.

File layout (format "cdprstiff.sweep", version 2; version 1 files are still read):

- the grid is a tuple of named axes from the slowest to the fastest, ``(("y", ys), ("x",
  xs))`` for a planar grid, ``(("z", zs), ("y", ys), ("x", xs))`` or ``(("phi", phis), ("y",
  ys), ("x", xs))`` for the robot classes to come; each axis is a 1-D dataset and an HDF5
  dimension scale with ``units`` ("m"; "rad" for phi), and root attribute ``axes`` lists
  their names in that order;
- each field has the shape (*leading, nx, *extra) of the grid (``tension`` has the cables
  as a last axis, the dimension scale ``cable``) and its dimensions attached to the axes;
- root attributes describe the run; ``complete`` is 1 once the summary is in;
- group ``summary`` holds the statistics of the paper's Tables 3 and 4;
- group ``chunks`` is the record of the chunks the grid was computed in: ``rows_per_chunk``,
  ``done`` (n_chunks,), ``crc32`` (n_chunks, fields + 1: the CRC-32 of each field's bytes in
  the chunk, and of its per-row statistics) and the per-row statistics (n_rows,) the summary
  is computed from. A row is one value of every leading axis (nx points); chunks are ranges
  of flat rows.

A sweep with options (``--wfw-method lp``, ``--model full``) adds the fields of
``fields.OPTION_SPECS``, the root attributes OPTION_ATTRS and the summary keys
OPTION_SUMMARY_KEYS.

How a result is written (``SweepWriter``), so that every interruption is resumable: the
whole file is laid out when it is created (every dataset allocated, the summary's
attributes present with placeholder values), so that no later step changes HDF5 metadata
except by overwriting values in place. Field data is written at fixed offsets (by the
workers themselves, ``RawSink``, when the fields are stored uncompressed); a chunk's done
mark, its checksums and statistics are written after its data, in batches, each between
two flushes. The finish overwrites the summary, closes the file and renames it.
"""

from __future__ import annotations

import math
import os
import time
import zlib
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from dataclasses import dataclass, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import h5py
import h5py._hl.dims  # now, not lazily after the pool has forked (see interrupt.py)
import numpy as np

from .._version import __version__
from ..errors import ResultFileError
from ..kernels.fields import FIELDS
from . import interrupt
from .files import NEW_SUFFIX, describe, disk_full, partial_path, why_missing

__all__ = ["partial_path"]

FORMAT = "cdprstiff.sweep"
FORMAT_VERSION = 2
READS = (1, 2)  # format versions this cdprstiff reads
SUMMARY_KEYS = (
    "mean_lambda_min",
    "mean_lambda_max",
    "mean_ratio",
    "wcw_coverage",
    "wfw_coverage",
    "n_points",
    "n_wcw",
    "n_wfw",
)
# Summary keys of sweeps with options (LP wrench feasibility, the full model), when present.
OPTION_SUMMARY_KEYS = (
    "n_mean",  # points the means are over: the WCW, with the full model those with feasible tensions
    "n_lp_unsolved",
    "n_wfw_exact",
    "wfw_exact_coverage",
    "n_qp_unsolved",
    "n_tension_feasible",
)
OPTION_ATTRS = ("wfw_method", "polygon", "solver")  # root attributes of sweeps with options
CHUNKS = "chunks"  # group: the record of the chunks (format 2)
PROGRESS = "_progress"  # format 1: the record of a partial file, deleted when it was complete
BASE_STATS = ("lambda_min", "lambda_max", "ratio")  # the paper's Table 3; every class has them
ROW_KEYS = ("n_wcw", "n_wfw", *(f"sum_{s}" for s in BASE_STATS))  # per-row statistics (every class)
TOTALS = ("wcw_total", "wfw_total")  # (ny, nx) fields of an orientation sweep: inside for every phi
TOTAL_SUMMARY_KEYS = ("n_wcw_total", "n_wfw_total", "wcw_total_coverage", "wfw_total_coverage")
COMPRESSIONS = ("lzf", "gzip")
GZIP_LEVEL = 1
AXIS_UNITS = {"phi": "rad"}  # the others are in m
COMMIT_EVERY = 0.5  # s between two records of finished chunks (the most a kill -9 loses)


def axis_units(name: str) -> str:
    return AXIS_UNITS.get(name, "m")


def checksum(array: np.ndarray) -> int:
    """CRC-32 of an array's bytes (C order)."""
    return zlib.crc32(memoryview(np.ascontiguousarray(array)).cast("B"))


def chained_checksum(arrays: list[np.ndarray]) -> int:
    """One CRC-32 of several arrays' bytes, one after the other (C order)."""
    crc = 0
    for a in arrays:
        crc = zlib.crc32(memoryview(np.ascontiguousarray(a)).cast("B"), crc)
    return crc


def checksums(fields: list[np.ndarray], rows: list[np.ndarray]) -> np.ndarray:
    """A chunk's checksums: one per field, then one of its per-row statistics together."""
    return np.array([*(checksum(a) for a in fields), chained_checksum(rows)], dtype=np.uint32)


def summary_crc(attrs) -> int:
    """CRC-32 of a summary's keys and stored values (in key order)."""
    crc = 0
    for key in sorted(attrs):
        crc = zlib.crc32(str(key).encode(), crc)
        crc = zlib.crc32(np.asarray(attrs[key]).tobytes(), crc)
    return crc


def axes_crc(axes: list[np.ndarray]) -> int:
    """CRC-32 of the grid axes' values, slowest first."""
    return chained_checksum(axes)


def _damaged(path: Path, what: str) -> ResultFileError:
    return ResultFileError(f"{path}: damaged: {what} (its CRC-32 no longer matches); sweep it again")


def _record_problem(f: h5py.File, axes: list[str]) -> str | None:
    """What of a finished file's summary and grid axes no longer matches the CRC-32s its
    chunk record holds ("the summary", "the grid axes"), or None (files before these
    checksums have none)."""
    g = f.get(CHUNKS)
    if not isinstance(g, h5py.Group):
        return None
    if "summary_crc32" in g.attrs and int(g.attrs["summary_crc32"]) != summary_crc(f["summary"].attrs):
        return "the summary"
    if "axes_crc32" in g.attrs and int(g.attrs["axes_crc32"]) != axes_crc([f[a][...] for a in axes]):
        return "the grid axes"
    return None


def row_boxes(leading: tuple[int, ...], r0: int, r1: int) -> list[tuple[tuple[slice, ...], int, int]]:
    """Flat rows r0:r1 of a grid with leading axes of sizes ``leading`` as boxes of its index
    space: (a slice per leading axis, first and last flat row of the box). At most
    2 len(leading) - 1 boxes: a partial slab, whole slabs, a partial slab, recursively."""
    if r0 >= r1:
        return []
    if len(leading) == 1:
        return [((slice(r0, r1),), r0, r1)]
    inner = math.prod(leading[1:])
    (i0, o0), (i1, o1) = divmod(r0, inner), divmod(r1, inner)

    def within(i: int, a: int, b: int) -> list:  # rows a:b of slab i
        return [((slice(i, i + 1), *bx), i * inner + s0, i * inner + s1) for bx, s0, s1 in row_boxes(leading[1:], a, b)]

    if i0 == i1:
        return within(i0, o0, o1)
    out = []
    if o0:
        out += within(i0, o0, inner)
        i0 += 1
    if i1 > i0:
        out.append(((slice(i0, i1), *(slice(None),) * (len(leading) - 1)), i0 * inner, i1 * inner))
    if o1:
        out += within(i1, 0, o1)
    return out


# ---------------------------------------------------------------- what a sweep file holds


@dataclass(frozen=True)
class Layout:
    """The shape of a sweep's file.

    axes : tuple of (name, values (n,) ndarray), slowest to fastest; the last is the row axis
    specs : dict of FieldSpec, each field stored as (*leading, nx, *extra)
    rows_per_chunk : int, flat rows per chunk
    counts : tuple of str, further per-row int64 counts (``sweep.count_keys``)
    compress : None, "lzf" or "gzip"
    stats : tuple of str, the fields whose means over the WCW are kept (per-row sums
        ``sum_<name>``, summary ``mean_<name>``): BASE_STATS, then the class's others
    totals : bool, an orientation sweep (leading axis phi): the fields TOTALS of shape (ny, nx)
        and the summary keys TOTAL_SUMMARY_KEYS
    """

    axes: tuple[tuple[str, np.ndarray], ...]
    specs: dict
    rows_per_chunk: int
    counts: tuple[str, ...] = ()
    compress: str | None = None
    stats: tuple[str, ...] = BASE_STATS
    totals: bool = False

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.axes)

    @property
    def leading(self) -> tuple[int, ...]:
        return tuple(len(v) for _, v in self.axes[:-1])

    @property
    def nx(self) -> int:
        return len(self.axes[-1][1])

    @property
    def n_rows(self) -> int:
        return math.prod(self.leading)

    @property
    def shape(self) -> tuple[int, ...]:
        return (*self.leading, self.nx)

    @property
    def n_chunks(self) -> int:
        return -(-self.n_rows // self.rows_per_chunk)

    def plan(self) -> list[tuple[int, int]]:
        """The flat row range of every chunk, in order."""
        r = self.rows_per_chunk
        return [(r0, min(r0 + r, self.n_rows)) for r0 in range(0, self.n_rows, r)]

    def row_keys(self) -> tuple[str, ...]:
        return ("n_wcw", "n_wfw", *(f"sum_{s}" for s in self.stats), *self.counts)

    @property
    def areas(self) -> tuple[str, ...]:
        """The workspaces whose boundary-accurate measure and boundary count the summary
        holds: those with a margin field (``wcw_margin``, ``wfw_margin``)."""
        return tuple(w for w in ("wcw", "wfw") if f"{w}_margin" in self.specs)

    def data_bytes(self) -> int:
        """Bytes of the stored fields, uncompressed, with the per-row record of the chunks."""
        points = self.n_rows * self.nx
        fields = sum(points * np.dtype(s.dtype).itemsize * math.prod(s.extra) for s in self.specs.values())
        return fields + 8 * self.n_rows * len(self.row_keys()) + 4 * self.n_chunks * (len(self.specs) + 1)

    def summary_keys(self) -> tuple[str, ...]:
        extra = {"n_wfw_exact": ("n_wfw_exact", "wfw_exact_coverage")}
        keys = [*SUMMARY_KEYS, *(f"mean_{s}" for s in self.stats if s not in BASE_STATS)]
        for w in self.areas:
            keys += [f"{w}{suffix}" for suffix in AREA_SUFFIXES] + [f"n_{w}_boundary"]
        for key in OPTION_SUMMARY_KEYS:
            if key in self.counts:
                keys += extra.get(key, (key,))
        if self.totals:
            keys += TOTAL_SUMMARY_KEYS
        return tuple(keys)


AREA_SUFFIXES = ("_area", "_area_inner", "_area_outer")  # wcw_area, ...: boundary-accurate measures


def is_summary_key(key: str) -> bool:
    """Whether ``key`` is one of the statistics a sweep's summary group may hold."""
    known = {*SUMMARY_KEYS, *OPTION_SUMMARY_KEYS, *TOTAL_SUMMARY_KEYS}
    return key in known or key.startswith("mean_") or key.endswith((*AREA_SUFFIXES, "_boundary"))


def run_attrs(robot, model: str, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """The root attributes that describe a sweep of ``robot`` (and that a resumed partial
    file must share)."""
    return {
        "name": robot.name,
        "description": robot.description,
        "robot_yaml": robot.source,
        "robot_path": robot.path,
        "model": model,
        "cdprstiff_version": __version__,
        "n_cables": robot.n_cables,
        "robot_class": robot.robot_class,
        **tolerances(robot),
        **(extra or {}),
    }


def tolerances(robot) -> dict[str, float]:
    """The decision tolerances of the sweep's workspaces (root attributes): a point is inside
    where its margin is above, on the boundary where |margin| is at most ``wcw_tolerance``
    (unit columns: 1e-12) or ``wfw_tolerance`` [N] (``kernels.closure.wfw_tolerance``)."""
    from ..kernels.closure import tolerances as decision_tolerances
    from ..kernels.geometry import geometry_from_robot

    return {f"{w}_tolerance": tol for w, tol in decision_tolerances(geometry_from_robot(robot)).items()}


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


# ---------------------------------------------------------------- resuming


@dataclass
class ResumeState:
    """What a partial file holds: its chunking and compression, the chunks done (their
    checksums verified), the chunks whose data failed the check, the per-row statistics."""

    rows_per_chunk: int
    compress: str | None
    done: set[int]
    damaged: list[tuple[int, int]]
    rows: dict[str, np.ndarray]
    crc: np.ndarray


START_OVER = "run the same command with --force instead of --resume to start over"


def _problem(f: h5py.File, layout: Layout, attrs: dict[str, Any]) -> str | None:
    """Why a partial file cannot be continued by this sweep, or None."""
    if _plain(f.attrs.get("format")) != FORMAT:
        return "it is not a partial cdprstiff sweep"
    version = _plain(f.attrs.get("format_version"))
    if version != FORMAT_VERSION or CHUNKS not in f:
        return f"it is in file format {version!r} of an older cdprstiff (this one writes format {FORMAT_VERSION})"
    if _plain(f.attrs.get("robot_yaml")) != attrs.get("robot_yaml"):
        return "it was made from a different robot file"
    names = [_plain(n) for n in f.attrs.get("axes", ())]
    if names != list(layout.names) or not all(n in f and np.array_equal(f[n][...], v) for n, v in layout.axes):
        sizes = " x ".join(str(f[n].size) if n in f else "?" for n in reversed(names or layout.names))
        return f"it was made on a different grid ({sizes})"
    if _plain(f.attrs.get("model")) != attrs.get("model"):
        return f"it was made with a different model ({_plain(f.attrs.get('model'))})"
    # the options before the fields: an LP sweep's fields differ by its WFW method, not its model
    if differs := [k for k in OPTION_ATTRS if _plain(f.attrs.get(k)) != attrs.get(k)]:
        key = differs[0]
        default = {"wfw_method": "exact"}.get(key, "none")  # what a plain sweep leaves out

        def shown(value: Any) -> str:
            return default if value is None else str(value)

        return f"it was made with {key} {shown(_plain(f.attrs.get(key)))}, not {shown(attrs.get(key))}"
    if set(layout.specs) - set(f):
        return f"it lacks the fields {', '.join(sorted(set(layout.specs) - set(f)))} of this sweep"
    if set(layout.row_keys()) - set(f[CHUNKS]):
        return "it has no record of the solver counts"
    if _plain(f.attrs.get("cdprstiff_version")) != __version__:
        return f"it was made by cdprstiff {_plain(f.attrs.get('cdprstiff_version'))}"
    return None


def resume_problem(out: Path, layout: Layout, attrs: dict[str, Any]) -> str | None:
    """Why ``out.partial`` cannot be continued by this sweep (a different robot file, grid,
    model, options, version; a record that cannot be read), or None: a quick look at its
    attributes and axes, the chunks' checksums unchecked."""
    try:
        with h5py.File(partial_path(out), "r") as f:
            return _problem(f, layout, attrs)
    except (OSError, KeyError, ValueError, TypeError) as exc:
        return f"it cannot be read ({_reason(exc)})"


def _box_shape(box: tuple[slice, ...], leading: tuple[int, ...]) -> tuple[int, ...]:
    return tuple(len(range(*b.indices(n))) for b, n in zip(box, leading, strict=True))


def _read_rows(ds: h5py.Dataset, leading: tuple[int, ...], r0: int, r1: int) -> np.ndarray:
    """Flat rows r0:r1 of a field, shape (r1 - r0, nx, *extra)."""
    out = np.empty((r1 - r0, *ds.shape[len(leading) :]), dtype=ds.dtype)
    for box, s0, s1 in row_boxes(leading, r0, r1):
        out[s0 - r0 : s1 - r0] = ds[box].reshape(s1 - s0, *ds.shape[len(leading) :])
    return out


def inspect_partial(out: Path, layout: Layout, attrs: dict[str, Any]) -> ResumeState:
    """Open ``out.partial`` read-only, check that this sweep may continue it, and verify the
    checksum of every chunk it records as done. ResultFileError names what is wrong."""
    tmp = partial_path(out)
    if not tmp.exists():
        raise ResultFileError(f"{tmp}: nothing to resume (no partial file); run without --resume")
    try:
        f = h5py.File(tmp, "r")
    except OSError as exc:
        raise ResultFileError(
            f"{tmp}: cannot reopen the partial file to resume ({_reason(exc)}); {START_OVER}"
        ) from None
    with f:
        try:
            problem = _problem(f, layout, attrs)
            if problem:
                raise ResultFileError(f"{tmp}: cannot resume: {problem}; {START_OVER}")
            g = f[CHUNKS]
            rows_per_chunk = int(g.attrs["rows_per_chunk"])
            done_marks = g["done"][...]
            crc = g["crc32"][...]
            rows = {key: g[key][...] for key in layout.row_keys()}
            first = f[next(iter(layout.specs))]
            compress = first.compression if first.compression in COMPRESSIONS else None
            ok = rows_per_chunk >= 1 and done_marks.shape == (-(-layout.n_rows // rows_per_chunk),)
            ok = ok and crc.shape == (done_marks.size, len(layout.specs) + 1)
            ok = ok and all(v.shape == (layout.n_rows,) for v in rows.values())
            if not ok:
                raise ResultFileError(f"{tmp}: cannot resume: its record of chunks is damaged; {START_OVER}")
        except (OSError, KeyError, ValueError, TypeError) as exc:
            why = f"the partial file is damaged ({_reason(exc)})"
            raise ResultFileError(f"{tmp}: cannot resume: {why}; {START_OVER}") from None
        resumed = replace(layout, rows_per_chunk=rows_per_chunk, compress=compress)
        plan = resumed.plan()
        done, damaged = set(), []
        datasets = [f[name] for name in layout.specs]
        for i in np.flatnonzero(done_marks).tolist():
            r0, r1 = plan[i]
            try:
                got = checksums(
                    [_read_rows(d, resumed.leading, r0, r1) for d in datasets],
                    [rows[key][r0:r1] for key in resumed.row_keys()],
                )
            except (OSError, ValueError):
                got = None
            if got is not None and np.array_equal(got, crc[i]):
                done.add(i)
            else:
                damaged.append((r0, r1))
    return ResumeState(rows_per_chunk, compress, done, damaged, rows, crc)


def partial_record(out: Path) -> tuple[int, int] | None:
    """(chunks done, chunks) as recorded in ``out.partial`` (unchecked), or None when there
    is no partial file or its record cannot be read."""
    tmp = partial_path(out)
    if not tmp.is_file():
        return None
    try:
        with h5py.File(tmp, "r") as f:
            done = f[CHUNKS]["done"][...]
            return int(np.count_nonzero(done)), int(done.size)
    except Exception:  # any damage: there is a partial file, its record is unknown
        return None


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
                raise ResultFileError(f"{self.tmp}: cannot write the result file: {_reason(exc)}") from None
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
        f.attrs["axes"] = _strings(lay.names)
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
        c.attrs["columns"] = _strings([*lay.specs, "rows"])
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
                    d[box] = part.reshape(*_box_shape(box, lead), *part.shape[1:])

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


# ---------------------------------------------------------------- ParaView


def xdmf_path(out: Path) -> Path:
    """The XDMF sidecar of a 3-D result: ``OUT.xdmf`` next to ``OUT.h5``."""
    return Path(out).with_suffix(".xdmf")


_XDMF_TYPES = {"f": ("Float", 8), "u": ("UChar", 1), "i": ("Int", 4)}


def escape(text: str) -> str:
    """Text for XML content (no module import: this runs after the workers have forked)."""
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def quoteattr(text: str) -> str:
    return '"' + escape(text).replace('"', "&quot;") + '"'


def write_xdmf(path: Path) -> Path | None:
    """Write the XDMF 3 sidecar of a result with three grid axes (spatial, or an orientation
    sweep, whose phi is drawn as the third coordinate), so that ParaView (and VisIt) open the
    HDF5 file as a rectilinear grid with every scalar field as a point attribute. None for a
    planar grid. Written into a temporary file and moved into place; the HDF5 file is named
    relative to the sidecar, so the two can be moved together. Fields with a per-cable axis
    (``tension``) and lzf-compressed fields (an h5py filter other readers lack) are left out.
    """
    path = Path(path)
    with _open(path) as f, _reading(path):
        axes = _axis_names(f)
        if len(axes) != 3:
            return None
        sizes = [int(f[a].size) for a in axes]
        fields = []
        for name, d in f.items():
            if not isinstance(d, h5py.Dataset) or name in axes or d.shape != tuple(sizes):
                continue
            if d.compression == "lzf" or d.dtype.kind not in _XDMF_TYPES:
                continue
            fields.append((name, *_XDMF_TYPES[d.dtype.kind][:1], d.dtype.itemsize))
        title = _plain(f.attrs.get("name", path.stem))
    h5 = escape(path.name)
    dims = " ".join(map(str, sizes))
    lines = [
        '<?xml version="1.0" ?>',
        '<Xdmf Version="3.0">',
        "  <Domain>",
        f'    <Grid Name={quoteattr(str(title))} GridType="Uniform">',
        f'      <Topology TopologyType="3DRectMesh" Dimensions="{dims}"/>',
        '      <Geometry GeometryType="VXVYVZ">',
    ]
    for axis in reversed(axes):  # X, Y, Z: the fastest axis first
        n = sizes[axes.index(axis)]
        lines.append(
            f'        <DataItem Dimensions="{n}" NumberType="Float" Precision="8" Format="HDF">{h5}:/{axis}</DataItem>'
        )
    lines.append("      </Geometry>")
    for name, kind, size in fields:
        lines += [
            f'      <Attribute Name={quoteattr(name)} AttributeType="Scalar" Center="Node">',
            f'        <DataItem Dimensions="{dims}" NumberType="{kind}" Precision="{size}" Format="HDF">'
            f"{h5}:/{escape(name)}</DataItem>",
            "      </Attribute>",
        ]
    lines += ["    </Grid>", "  </Domain>", "</Xdmf>", ""]
    out = xdmf_path(path)
    tmp = out.with_name(out.name + ".partial")
    try:
        tmp.write_text("\n".join(lines), encoding="utf-8")
        os.replace(tmp, out)
    finally:
        with suppress(OSError):
            tmp.unlink()
    return out


# ---------------------------------------------------------------- reading


def _reason(exc: BaseException) -> str:
    if isinstance(exc, OSError) and disk_full(exc):
        return "the disk is full"
    text = describe(exc) if isinstance(exc, OSError) else f"{type(exc).__name__}: {exc}"
    return text.splitlines()[0][:200] if text else type(exc).__name__


@contextmanager
def _reading(path: Path) -> Iterator[None]:
    """Turn what a damaged or crafted file makes h5py raise into one ResultFileError."""
    try:
        yield
    except ResultFileError:
        raise
    except (OSError, KeyError, ValueError, TypeError, AttributeError, RuntimeError, IndexError) as exc:
        why = _reason(exc)
        raise ResultFileError(f"{path}: cannot read it: damaged, or not a cdprstiff result ({why})") from None


def _open(path: Path, fmt: str = FORMAT, versions: tuple[int, ...] = READS) -> h5py.File:
    """Open a cdprstiff file of format ``fmt`` for reading; ResultFileError if it is not one."""
    path = Path(path)
    missing = why_missing(path)
    if missing:
        raise ResultFileError(f"{path}: {missing}")
    if not path.is_file():
        raise ResultFileError(f"{path}: is not a file")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise ResultFileError(f"{path}: not an HDF5 file (or a damaged one)") from None
    try:
        with _reading(path):
            found = _plain(f.attrs.get("format"))
            if found != fmt:
                if fmt == FORMAT:
                    why = f"attribute 'format' is not {FORMAT!r}"
                    raise ResultFileError(f"{path}: not a cdprstiff sweep result ({why})")
                why = f"attribute 'format' is {found!r}"
                what = "a sweep result" if found == FORMAT else f"not a cdprstiff study ({why})"
                raise ResultFileError(f"{path}: {what}, not a study; make one with `cdprstiff study STUDY.yaml`")
            version = _plain(f.attrs.get("format_version", 0))
            if isinstance(version, bool) or not isinstance(version, int):
                raise ResultFileError(f"{path}: attribute 'format_version' is {version!r}, not an integer")
            if version > max(versions):
                raise ResultFileError(f"{path}: format_version {version} is newer than this cdprstiff reads")
            if version not in versions:
                raise ResultFileError(f"{path}: format_version {version} is not one this cdprstiff reads")
            if fmt == FORMAT and _plain(f.attrs.get("complete", 1)) != 1:
                raise ResultFileError(f"{path}: the sweep is not complete (a partial file?); finish it with --resume")
    except BaseException:
        f.close()
        raise
    return f


def _plain(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode(errors="replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if isinstance(value, np.generic):
        return _plain(value.item())
    return value


def _number(path: Path, where: str, key: str, value: Any, integer: bool = False) -> int | float:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and not math.isinf(value)
    if ok and integer:
        ok = isinstance(value, int) and value >= 0
    if not ok:
        kind = "a count" if integer else "a number"
        raise ResultFileError(f"{path}: {where}{key} is {value!r}, not {kind} (a damaged or crafted file)")
    return value


def read_summary(path: Path) -> dict[str, Any]:
    """Root attributes and summary statistics of a result file, as plain Python values,
    checked: ``name`` is text, the summary's keys are there and are numbers."""
    path = Path(path)
    with _open(path) as f, _reading(path):
        out = {k: _plain(v) for k, v in f.attrs.items() if k != "robot_yaml"}
        axes = _axis_names(f)
        out["axes"] = axes
        out["grid"] = [int(f[a].size) for a in axes if a in f and isinstance(f[a], h5py.Dataset)]
        if "summary" not in f:
            raise ResultFileError(f"{path}: has no summary group (incomplete file?)")
        summary = {k: _plain(v) for k, v in f["summary"].attrs.items()}
        damaged = _record_problem(f, axes)  # said after the checks that name a crafted value
    if not isinstance(out.get("name"), str) or not out["name"]:
        raise ResultFileError(f"{path}: attribute 'name' is {out.get('name')!r}, not a robot name")
    for key in ("model", "wfw_method"):
        if key in out and not isinstance(out[key], str):
            raise ResultFileError(f"{path}: attribute {key!r} is {out[key]!r}, not text")
    if "polygon" in out:
        _number(path, "attribute ", "polygon", out["polygon"], integer=True)
    missing = [k for k in SUMMARY_KEYS if k not in summary]
    if missing:
        raise ResultFileError(f"{path}: summary: no {missing[0]!r} (an incomplete or damaged file)")
    for key in summary:
        summary[key] = _number(path, "summary.", key, summary[key], integer=key.startswith("n_"))
    if damaged:
        raise _damaged(path, damaged)
    out.setdefault("robot_class", "planar_point")  # files before the four classes
    out.update(summary)
    out["file"] = str(path)
    return out


def _axis_names(f: h5py.File) -> list[str]:
    names = [_plain(n) for n in f.attrs.get("axes", ("y", "x"))]
    if not all(isinstance(n, str) for n in names):
        raise ValueError(f"attribute 'axes' is {names!r}")
    return names


def read_fields(path: Path, names: tuple[str, ...] = FIELDS) -> dict[str, np.ndarray]:
    """The grid axes (``x``, ``y``, ...) and the named fields of a result file, in memory."""
    path = Path(path)
    with _open(path) as f, _reading(path):
        missing = [n for n in names if n not in f or not isinstance(f[n], h5py.Dataset)]
        if missing:
            raise ResultFileError(f"{path}: has no field {missing[0]!r}")
        axes = _axis_names(f)
        out = {}
        for n in (*axes, *names):
            if n not in f or not isinstance(f[n], h5py.Dataset) or f[n].dtype.kind not in "biuf":
                raise ResultFileError(f"{path}: {n!r} is missing or not numeric")
            out[n] = f[n][...]
        damaged = _record_problem(f, axes)
        if damaged:
            raise _damaged(path, damaged)
        record = _crc_record(f)
        if record is not None:  # what is read is what the sweep wrote
            n_rows = math.prod(int(out[a].size) for a in axes[:-1])
            for n in (n for n in names if n in record[2]):  # not the orientation totals (ny, nx)
                flat = out[n].reshape(n_rows, *out[n].shape[len(axes) - 1 :])
                _check_chunks(path, n, lambda r0, r1, flat=flat: flat[r0:r1], n_rows, record)
        return out


def _crc_record(f: h5py.File) -> tuple[int, np.ndarray, list[str]] | None:
    """(rows per chunk, CRC-32s (n_chunks, n_fields + 1), their columns) of a finished
    file, or None for a file that has none (older formats)."""
    g = f.get(CHUNKS)
    if not isinstance(g, h5py.Group) or "crc32" not in g or "rows_per_chunk" not in g.attrs:
        return None
    crc = g["crc32"]
    columns = [_plain(c) for c in crc.attrs.get("columns", ())]
    return int(g.attrs["rows_per_chunk"]), crc[...], columns


def _check_chunks(path: Path, name: str, rows: Callable[[int, int], np.ndarray], n_rows: int, record) -> None:
    """Compare the CRC-32 of every chunk of field ``name`` (``rows(r0, r1)``: its flat rows
    r0:r1) with the file's record; ResultFileError naming the first chunk that differs."""
    rows_per_chunk, crc, columns = record
    if name not in columns:
        return
    col = columns.index(name)
    if rows_per_chunk < 1 or crc.shape[0] != -(-n_rows // rows_per_chunk):
        raise ResultFileError(f"{path}: its record of checksums is damaged")
    for i, r0 in enumerate(range(0, n_rows, rows_per_chunk)):
        r1 = min(r0 + rows_per_chunk, n_rows)
        if checksum(rows(r0, r1)) != int(crc[i, col]):
            raise ResultFileError(
                f"{path}: damaged: field {name!r} does not match its checksum in rows {r0}:{r1}; sweep it again"
            )


def verify_result(path: Path, names: tuple[str, ...] | None = None) -> None:
    """Check every chunk of the fields ``names`` (default: all) of a finished result file
    against the CRC-32s the sweep recorded, a chunk at a time; ResultFileError naming the
    field and rows of the first that differs. A file without a record (older formats) passes."""
    path = Path(path)
    with _open(path) as f, _reading(path):
        record = _crc_record(f)
        if record is None:
            return
        leading = tuple(int(f[a].size) for a in _axis_names(f)[:-1])
        n_rows = math.prod(leading)
        for name in names if names is not None else record[2]:
            if name != "rows" and name in f and isinstance(f[name], h5py.Dataset):
                ds = f[name]
                _check_chunks(path, name, lambda r0, r1, ds=ds: _read_rows(ds, leading, r0, r1), n_rows, record)


def read_robot_yaml(path: Path) -> str:
    """The robot file text a result was computed from (root attribute ``robot_yaml``)."""
    path = Path(path)
    with _open(path) as f, _reading(path):
        if "robot_yaml" not in f.attrs:
            raise ResultFileError(f"{path}: has no attribute 'robot_yaml' (the robot it was computed for)")
        text = _plain(f.attrs["robot_yaml"])
    if not isinstance(text, str):
        raise ResultFileError(f"{path}: attribute 'robot_yaml' is not text")
    return text


# ---------------------------------------------------------------- design studies

STUDY_FORMAT = "cdprstiff.study"
STUDY_FORMAT_VERSION = 1
_STUDY_UNITS = {
    "mean_lambda_min": ("N/m", "mean over the WCW of the smallest eigenvalue of K"),
    "mean_lambda_max": ("N/m", "mean over the WCW of the largest eigenvalue of K"),
    "mean_ratio": ("1", "mean over the WCW of lambda_min / lambda_max"),
    "wcw_coverage": ("1", "fraction of the grid points in the wrench-closure workspace"),
    "wfw_coverage": ("1", "fraction of the grid points in the wrench-feasible workspace"),
    "n_wcw": ("1", "grid points in the WCW"),
    "n_wfw": ("1", "grid points in the WFW"),
    "pareto": ("1", "1 on the Pareto front"),
    "dominated_by": ("1", "the nearest front design that dominates this one; -1 on the front"),
    "congruent": ("1", "the first design congruent to this one (a rotation or reflection of the anchors)"),
}


def _strings(values) -> np.ndarray:
    return np.array([str(v) for v in np.ravel(np.asarray(values, dtype=object))], dtype=h5py.string_dtype()).reshape(
        np.shape(values)
    )


def _stored(value: Any) -> Any:
    """A value as HDF5 takes it: text arrays become variable-length UTF-8 strings."""
    if isinstance(value, list | tuple) and value and all(isinstance(v, str) for v in value):
        return _strings(value)
    if isinstance(value, np.ndarray) and value.dtype == object:
        return _strings(value)
    return value


def write_study(
    out: Path,
    attrs: dict[str, Any],
    anchors: np.ndarray,
    anchor_names: list[str],
    designs: dict[str, np.ndarray],
    front: np.ndarray,
    cases: dict[str, np.ndarray],
) -> None:
    """Write a design study (format "cdprstiff.study", version 1) into ``OUT.partial`` and
    rename it to ``OUT`` when whole; on any error the partial file is removed.

    Layout: root attributes ``attrs`` (the study YAML text among them); dataset ``anchors``
    (K, 2) [m] with attribute ``names``; group ``designs``, one dataset per column, each of
    length N (``routes`` is (N, n) text, one route per cable); ``front`` (M,) the front's
    design numbers, stiffest first; group ``cases``, one dataset per column.
    """
    from .files import describe

    out = Path(out)
    tmp = partial_path(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        with h5py.File(tmp, "w") as f:
            f.attrs.update(
                format=STUDY_FORMAT,
                format_version=STUDY_FORMAT_VERSION,
                created=datetime.now(timezone.utc).isoformat(timespec="seconds"),
            )
            for key, value in attrs.items():
                f.attrs[key] = _stored(value)
            d = f.create_dataset("anchors", data=np.asarray(anchors, dtype=float).reshape(len(anchor_names), -1))
            d.attrs["units"] = "m"
            d.attrs["names"] = _strings(anchor_names)
            g = f.create_group("designs")
            for name, column in designs.items():
                d = g.create_dataset(name, data=_stored(np.asarray(column)))
                if name in _STUDY_UNITS:
                    d.attrs["units"], d.attrs["long_name"] = _STUDY_UNITS[name]
            f.create_dataset("front", data=np.asarray(front, dtype=np.int64))
            g = f.create_group("cases")
            for name, column in cases.items():
                g.create_dataset(name, data=_stored(np.asarray(column)))
            f.attrs["crc32"] = np.uint32(_study_crc(f))  # read back: what a reader will see
        os.replace(tmp, out)
    except OSError as exc:
        with suppress(OSError):  # a directory in its way, a read-only directory
            tmp.unlink(missing_ok=True)
        raise ResultFileError(f"{out}: cannot write: {describe(exc)}") from None
    except BaseException:
        with suppress(OSError):
            tmp.unlink(missing_ok=True)
        raise


def _read(ds: h5py.Dataset) -> np.ndarray:
    return ds.asstr()[...] if h5py.check_string_dtype(ds.dtype) else ds[...]


def _study_crc(f: h5py.File) -> int:
    """CRC-32 of a study file's root attributes (but ``crc32``) and datasets, by name."""
    crc = 0

    def add(name: str, value: Any) -> None:
        nonlocal crc
        crc = zlib.crc32(name.encode(), crc)
        a = np.asarray(value)
        if a.dtype.kind in "OUS":  # text: its characters, not the pointers of an object array
            crc = zlib.crc32("\0".join(map(str, a.ravel().tolist())).encode(), crc)
        else:
            crc = zlib.crc32(memoryview(np.ascontiguousarray(a)).cast("B"), crc)

    for key in sorted(k for k in f.attrs if k != "crc32"):
        add(key, _plain(f.attrs[key]) if not isinstance(f.attrs[key], np.ndarray) else f.attrs[key])
    names: list[str] = []
    f.visit(lambda name: names.append(name) if isinstance(f[name], h5py.Dataset) else None)
    for name in sorted(names):
        add(name, _read(f[name]))
    return crc


def read_study(path: Path) -> dict[str, Any]:
    """A study file in memory: ``attrs`` (plain values; text arrays as lists), ``anchors``,
    ``anchor_names``, ``designs`` and ``cases`` (dicts of columns), ``front``, ``file``."""
    path = Path(path)
    with _open(path, STUDY_FORMAT, (STUDY_FORMAT_VERSION,)) as f, _reading(path):
        try:
            attrs = {}
            for key, value in f.attrs.items():
                attrs[key] = [_plain(v) for v in value.tolist()] if isinstance(value, np.ndarray) else _plain(value)
            out = {
                "attrs": attrs,
                "anchors": f["anchors"][...],
                "anchor_names": [_plain(v) for v in f["anchors"].attrs["names"]],
                "designs": {name: _read(ds) for name, ds in f["designs"].items()},
                "front": f["front"][...],
                "cases": {name: _read(ds) for name, ds in f["cases"].items()},
            }
        except KeyError as exc:
            raise ResultFileError(f"{path}: incomplete study file ({exc})") from None
        if "crc32" in f.attrs and int(f.attrs["crc32"]) != _study_crc(f):  # files before it have none
            raise ResultFileError(f"{path}: damaged: its CRC-32 no longer matches; run the study again")
    n = next((len(c) for c in out["designs"].values()), 0)
    for where, column in (("front", out["front"]), ("cases/design", out["cases"].get("design", ()))):
        values = np.asarray(column)
        if values.size and (values.dtype.kind not in "iu" or values.min() < -1 or values.max() >= n):
            raise ResultFileError(f"{path}: damaged: {where} holds design numbers outside 0 ... {n - 1}")
    out["file"] = str(path)
    return out
