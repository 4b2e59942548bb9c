"""Reading sweep results back, checked: the root attributes and the summary
(``read_summary``), the fields (``read_fields``, each chunk against its CRC-32), the robot
file a result was computed from; and the checks every reader of a cdprstiff file shares
(``open_file``: the format and its version; ``reading``: what a damaged or crafted file
makes h5py raise, as one ResultFileError; ``plain``: an attribute as a plain Python value).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..errors import ResultFileError, describe, disk_full, why_missing
from ..kernels.fields import FIELDS
from .checksums import axes_crc, checksum, summary_crc
from .sweep_format import CHUNKS, FORMAT, READS, SUMMARY_KEYS, read_rows


def reason(exc: BaseException) -> str:
    """A short reason (one line, at most 200 characters) for what reading or writing a file raised."""
    if isinstance(exc, OSError) and disk_full(exc):
        return "the disk is full"
    text = describe(exc) if isinstance(exc, OSError) else f"{type(exc).__name__}: {exc}"
    return text.splitlines()[0][:200] if text else type(exc).__name__


@contextmanager
def reading(path: Path) -> Iterator[None]:
    """Turn what a damaged or crafted file makes h5py raise into one ResultFileError."""
    try:
        yield
    except ResultFileError:
        raise
    except (OSError, KeyError, ValueError, TypeError, AttributeError, RuntimeError, IndexError) as exc:
        why = reason(exc)
        raise ResultFileError(f"{path}: cannot read it: damaged, or not a cdprstiff result ({why})") from None


def open_file(path: Path, fmt: str = FORMAT, versions: tuple[int, ...] = READS) -> h5py.File:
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
        with reading(path):
            found = plain(f.attrs.get("format"))
            if found != fmt:
                if fmt == FORMAT:
                    why = f"attribute 'format' is not {FORMAT!r}"
                    raise ResultFileError(f"{path}: not a cdprstiff sweep result ({why})")
                why = f"attribute 'format' is {found!r}"
                what = "a sweep result" if found == FORMAT else f"not a cdprstiff study ({why})"
                raise ResultFileError(f"{path}: {what}, not a study; make one with `cdprstiff study STUDY.yaml`")
            version = plain(f.attrs.get("format_version", 0))
            if isinstance(version, bool) or not isinstance(version, int):
                raise ResultFileError(f"{path}: attribute 'format_version' is {version!r}, not an integer")
            if version > max(versions):
                raise ResultFileError(f"{path}: format_version {version} is newer than this cdprstiff reads")
            if version not in versions:
                raise ResultFileError(f"{path}: format_version {version} is not one this cdprstiff reads")
            if fmt == FORMAT and plain(f.attrs.get("complete", 1)) != 1:
                raise ResultFileError(f"{path}: the sweep is not complete (a partial file?); finish it with --resume")
    except BaseException:
        f.close()
        raise
    return f


def plain(value: Any) -> Any:
    """An HDF5 attribute as a plain Python value: bytes decoded, numpy scalars as Python's."""
    if isinstance(value, bytes):
        return value.decode(errors="replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if isinstance(value, np.generic):
        return plain(value.item())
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
    with open_file(path) as f, reading(path):
        out = {k: plain(v) for k, v in f.attrs.items() if k != "robot_yaml"}
        axes = axis_names(f)
        out["axes"] = axes
        out["grid"] = [int(f[a].size) for a in axes if a in f and isinstance(f[a], h5py.Dataset)]
        if "summary" not in f:
            raise ResultFileError(f"{path}: has no summary group (incomplete file?)")
        summary = {k: plain(v) for k, v in f["summary"].attrs.items()}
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


def axis_names(f: h5py.File) -> list[str]:
    """The names of a result's grid axes, slowest first (root attribute ``axes``; ``y, x`` before it)."""
    names = [plain(n) for n in f.attrs.get("axes", ("y", "x"))]
    if not all(isinstance(n, str) for n in names):
        raise ValueError(f"attribute 'axes' is {names!r}")
    return names


def read_fields(path: Path, names: tuple[str, ...] = FIELDS) -> dict[str, np.ndarray]:
    """The grid axes (``x``, ``y``, ...) and the named fields of a result file, in memory."""
    path = Path(path)
    with open_file(path) as f, reading(path):
        missing = [n for n in names if n not in f or not isinstance(f[n], h5py.Dataset)]
        if missing:
            raise ResultFileError(f"{path}: has no field {missing[0]!r}")
        axes = axis_names(f)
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
    columns = [plain(c) for c in crc.attrs.get("columns", ())]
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
    with open_file(path) as f, reading(path):
        record = _crc_record(f)
        if record is None:
            return
        leading = tuple(int(f[a].size) for a in axis_names(f)[:-1])
        n_rows = math.prod(leading)
        for name in names if names is not None else record[2]:
            if name != "rows" and name in f and isinstance(f[name], h5py.Dataset):
                ds = f[name]
                _check_chunks(path, name, lambda r0, r1, ds=ds: read_rows(ds, leading, r0, r1), n_rows, record)


def read_robot_yaml(path: Path) -> str:
    """The robot file text a result was computed from (root attribute ``robot_yaml``)."""
    path = Path(path)
    with open_file(path) as f, reading(path):
        if "robot_yaml" not in f.attrs:
            raise ResultFileError(f"{path}: has no attribute 'robot_yaml' (the robot it was computed for)")
        text = plain(f.attrs["robot_yaml"])
    if not isinstance(text, str):
        raise ResultFileError(f"{path}: attribute 'robot_yaml' is not text")
    return text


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
