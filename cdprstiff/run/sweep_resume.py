"""Continuing a partial sweep file (``--resume``): whether this sweep may continue it
(``resume_problem``: the same robot file, grid, model, options and version), and what it
holds, every finished chunk's checksums verified (``inspect_partial``)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..errors import ResultFileError
from ..version import __version__
from .checksums import checksums
from .files import partial_path
from .sweep_format import CHUNKS, COMPRESSIONS, FORMAT, FORMAT_VERSION, OPTION_ATTRS, Layout, read_rows
from .sweep_reader import plain, reason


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
    if plain(f.attrs.get("format")) != FORMAT:
        return "it is not a partial cdprstiff sweep"
    version = plain(f.attrs.get("format_version"))
    if version != FORMAT_VERSION or CHUNKS not in f:
        return f"it is in file format {version!r} of an older cdprstiff (this one writes format {FORMAT_VERSION})"
    if plain(f.attrs.get("robot_yaml")) != attrs.get("robot_yaml"):
        return "it was made from a different robot file"
    names = [plain(n) for n in f.attrs.get("axes", ())]
    if names != list(layout.names) or not all(n in f and np.array_equal(f[n][...], v) for n, v in layout.axes):
        sizes = " x ".join(str(f[n].size) if n in f else "?" for n in reversed(names or layout.names))
        return f"it was made on a different grid ({sizes})"
    if plain(f.attrs.get("model")) != attrs.get("model"):
        return f"it was made with a different model ({plain(f.attrs.get('model'))})"
    # the options before the fields: an LP sweep's fields differ by its WFW method, not its model
    if differs := [k for k in OPTION_ATTRS if plain(f.attrs.get(k)) != attrs.get(k)]:
        key = differs[0]
        default = {"wfw_method": "exact"}.get(key, "none")  # what a plain sweep leaves out

        def shown(value: Any) -> str:
            return default if value is None else str(value)

        return f"it was made with {key} {shown(plain(f.attrs.get(key)))}, not {shown(attrs.get(key))}"
    if set(layout.specs) - set(f):
        return f"it lacks the fields {', '.join(sorted(set(layout.specs) - set(f)))} of this sweep"
    if set(layout.row_keys()) - set(f[CHUNKS]):
        return "it has no record of the solver counts"
    if plain(f.attrs.get("cdprstiff_version")) != __version__:
        return f"it was made by cdprstiff {plain(f.attrs.get('cdprstiff_version'))}"
    return None


def resume_problem(out: Path, layout: Layout, attrs: dict[str, Any]) -> str | None:
    """Why ``out.partial`` cannot be continued by this sweep (a different robot file, grid,
    model, options, version; a record that cannot be read), or None: a quick look at its
    attributes and axes, the chunks' checksums unchecked."""
    try:
        with h5py.File(partial_path(out), "r") as f:
            return _problem(f, layout, attrs)
    except (OSError, KeyError, ValueError, TypeError) as exc:
        return f"it cannot be read ({reason(exc)})"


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
            f"{tmp}: cannot reopen the partial file to resume ({reason(exc)}); {START_OVER}"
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
            why = f"the partial file is damaged ({reason(exc)})"
            raise ResultFileError(f"{tmp}: cannot resume: {why}; {START_OVER}") from None
        resumed = replace(layout, rows_per_chunk=rows_per_chunk, compress=compress)
        plan = resumed.plan()
        done, damaged = set(), []
        datasets = [f[name] for name in layout.specs]
        for i in np.flatnonzero(done_marks).tolist():
            r0, r1 = plan[i]
            try:
                got = checksums(
                    [read_rows(d, resumed.leading, r0, r1) for d in datasets],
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
