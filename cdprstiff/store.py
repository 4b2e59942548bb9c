"""The only module that touches HDF5: writing sweep results and reading them back.

File layout (format "cdprstiff.sweep", version 1): datasets ``x`` (nx,) and ``y`` (ny,) [m]
are dimension scales; each field (ny, nx) is attached to them; root attributes describe the
run; group ``summary`` holds the statistics of the paper's Tables 3 and 4.
"""

from __future__ import annotations

import os
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from . import __version__
from .errors import ResultFileError
from .fields import FIELDS
from .robot import Robot

FORMAT = "cdprstiff.sweep"
FORMAT_VERSION = 1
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
PROGRESS = "_progress"  # group of a partial file: which chunks are done, per-row statistics


def partial_path(out: Path) -> Path:
    """Where a result is written until it is complete."""
    return out.with_name(out.name + ".partial")


class SweepWriter:
    """Writes a sweep into ``OUT.partial``, chunk by chunk, and renames it to ``OUT`` when
    finished, so a file at ``OUT`` is always complete.

    After each chunk the file is flushed and the chunk is marked done in the group
    ``_progress`` (with the per-row statistics), in that order: a process killed at any
    moment leaves a partial file whose done chunks are whole, and ``resume=True`` continues
    it. Every dataset is allocated when the file is created, so later writes change no HDF5
    metadata. On an exception the partial file is kept.

    Parameters
    ----------
    out : Path
    robot : Robot
    xs, ys : ndarray, shapes (nx,), (ny,) [m]
    specs : dict of FieldSpec
        The per-point fields, each stored with shape (ny, nx, *extra).
    rows_per_chunk : int
        Rows per chunk of a new file (a resumed one keeps its own).
    model : str
    resume : bool
        Continue ``OUT.partial`` instead of starting anew.
    """

    def __init__(
        self,
        out: Path,
        robot: Robot,
        xs: np.ndarray,
        ys: np.ndarray,
        specs: dict,
        rows_per_chunk: int,
        model: str = "elastic",
        resume: bool = False,
    ):
        self.out = Path(out)
        self.tmp = partial_path(self.out)
        self.robot, self.xs, self.ys, self.specs, self.model = robot, xs, ys, specs, model
        self.rows_per_chunk = rows_per_chunk
        self.resume = resume
        self.file: h5py.File | None = None
        self.datasets: dict[str, h5py.Dataset] = {}

    @property
    def n_chunks(self) -> int:
        return -(-self.ys.size // self.rows_per_chunk)

    def __enter__(self) -> SweepWriter:
        try:
            self.out.parent.mkdir(parents=True, exist_ok=True)
            if self.resume:
                self._reopen()
            else:
                self._create()
        except OSError as exc:
            if self.file is not None:
                self.file.close()
            raise ResultFileError(f"{self.out}: cannot write the result file ({exc})") from None
        return self

    def _create(self) -> None:
        f = self.file = h5py.File(self.tmp, "w")
        r = self.robot
        f.attrs.update(
            format=FORMAT,
            format_version=FORMAT_VERSION,
            name=r.name,
            description=r.description,
            robot_yaml=r.source,
            robot_path=r.path,
            model=self.model,
            cdprstiff_version=__version__,
            created=datetime.now(timezone.utc).isoformat(timespec="seconds"),
            n_cables=r.n_cables,
        )
        for axis, values in (("x", self.xs), ("y", self.ys)):
            d = f.create_dataset(axis, data=values)
            d.make_scale(axis)
            d.attrs["units"] = "m"
        for name, spec in self.specs.items():
            # Allocated now (no metadata changes later) and never filled: every row is
            # written exactly once, and filling would write each field twice.
            dcpl = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
            dcpl.set_alloc_time(h5py.h5d.ALLOC_TIME_EARLY)
            fill = np.nan if np.issubdtype(spec.dtype, np.floating) else 0
            shape = (self.ys.size, self.xs.size, *spec.extra)
            d = f.create_dataset(name, shape=shape, dtype=spec.dtype, fillvalue=fill, fill_time="never", dcpl=dcpl)
            d.dims[0].attach_scale(f["y"])
            d.dims[1].attach_scale(f["x"])
            d.attrs["units"] = spec.units
            d.attrs["long_name"] = spec.long_name
            self.datasets[name] = d
        g = f.create_group(PROGRESS)
        g.attrs["rows_per_chunk"] = self.rows_per_chunk
        g.create_dataset("chunk_done", shape=(self.n_chunks,), dtype=np.uint8, fillvalue=0)
        for key, dtype in (("n_wcw", np.int64), ("n_wfw", np.int64)):
            g.create_dataset(key, shape=(self.ys.size,), dtype=dtype, fillvalue=0)
        for key in ("sum_lambda_min", "sum_lambda_max", "sum_ratio"):
            g.create_dataset(key, shape=(self.ys.size,), dtype=np.float64, fillvalue=0.0)
        f.flush()

    def _reopen(self) -> None:
        shown = str(self.tmp)
        if not self.tmp.exists():
            raise ResultFileError(f"{shown}: nothing to resume (no partial file); run without --resume")
        try:
            f = h5py.File(self.tmp, "r+")
        except OSError as exc:
            raise ResultFileError(f"{shown}: cannot reopen the partial file to resume ({exc})") from None
        self.file = f
        problem = None
        if f.attrs.get("format") != FORMAT or PROGRESS not in f:
            problem = "it is not a partial cdprstiff sweep"
        elif _plain(f.attrs.get("robot_yaml")) != self.robot.source:
            problem = "it was made from a different robot file"
        elif not (np.array_equal(f["x"][...], self.xs) and np.array_equal(f["y"][...], self.ys)):
            problem = f"it was made on a different grid ({f['x'].size} x {f['y'].size})"
        elif _plain(f.attrs.get("model")) != self.model or set(self.specs) - set(f):
            problem = f"it was made with a different model ({_plain(f.attrs.get('model'))})"
        elif _plain(f.attrs.get("cdprstiff_version")) != __version__:
            problem = f"it was made by cdprstiff {_plain(f.attrs.get('cdprstiff_version'))}"
        if problem:
            f.close()
            self.file = None
            raise ResultFileError(f"{shown}: cannot resume: {problem}; run without --resume to start over")
        self.rows_per_chunk = int(f[PROGRESS].attrs["rows_per_chunk"])
        self.datasets = {name: f[name] for name in self.specs}

    def done_chunks(self) -> set[int]:
        """Indices of the chunks already in the file."""
        assert self.file is not None
        return set(np.flatnonzero(self.file[PROGRESS]["chunk_done"][...]).tolist())

    def saved_rows(self) -> dict[str, np.ndarray]:
        """The per-row statistics saved with the done chunks."""
        assert self.file is not None
        g = self.file[PROGRESS]
        return {key: g[key][...] for key in g if key != "chunk_done"}

    def write_chunk(self, index: int, r0: int, fields: dict[str, np.ndarray], rows: dict[str, np.ndarray]) -> None:
        """Write one chunk's fields at rows r0:..., then its per-row statistics (``rows``,
        the full-grid arrays) and its done mark."""
        assert self.file is not None
        n = 0
        for name, block in fields.items():
            n = block.shape[0]
            self.datasets[name][r0 : r0 + n] = block
        self.file.flush()
        g = self.file[PROGRESS]
        for key, values in rows.items():
            g[key][r0 : r0 + n] = values[r0 : r0 + n]
        g["chunk_done"][index] = 1
        self.file.flush()

    def finish(self, summary: dict[str, Any]) -> None:
        """Store the summary, close the file and move it into place."""
        assert self.file is not None
        del self.file[PROGRESS]
        g = self.file.create_group("summary")
        for key in SUMMARY_KEYS:
            g.attrs[key] = summary[key]
        self.file.close()
        self.file = None
        os.replace(self.tmp, self.out)

    def __exit__(self, exc_type, exc, tb) -> None:
        if self.file is not None:
            self.file.close()
            self.file = None


def _open(path: Path) -> h5py.File:
    path = Path(path)
    if not path.exists():
        raise ResultFileError(f"{path}: no such file")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise ResultFileError(f"{path}: not an HDF5 file") from None
    if f.attrs.get("format") != FORMAT:
        f.close()
        raise ResultFileError(f"{path}: not a cdprstiff sweep result (attribute 'format' is not {FORMAT!r})")
    version = int(f.attrs.get("format_version", 0))
    if version > FORMAT_VERSION:
        f.close()
        raise ResultFileError(f"{path}: format_version {version} is newer than this cdprstiff reads")
    return f


def _plain(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


def read_summary(path: Path) -> dict[str, Any]:
    """Root attributes and summary statistics of a result file, as plain Python values."""
    with _open(path) as f:
        out = {k: _plain(v) for k, v in f.attrs.items() if k != "robot_yaml"}
        if "summary" not in f:
            raise ResultFileError(f"{path}: has no summary group (incomplete file?)")
        out.update({k: _plain(v) for k, v in f["summary"].attrs.items()})
    out["file"] = str(path)
    return out


def read_fields(path: Path, names: tuple[str, ...] = FIELDS) -> dict[str, np.ndarray]:
    """The grid axes ``x``, ``y`` and the named fields of a result file, in memory."""
    with _open(path) as f:
        missing = [n for n in names if n not in f]
        if missing:
            raise ResultFileError(f"{path}: has no field {missing[0]!r}")
        return {"x": f["x"][...], "y": f["y"][...], **{n: f[n][...] for n in names}}


def read_robot_yaml(path: Path) -> str:
    """The robot file text a result was computed from (root attribute ``robot_yaml``)."""
    with _open(path) as f:
        if "robot_yaml" not in f.attrs:
            raise ResultFileError(f"{path}: has no attribute 'robot_yaml' (the robot it was computed for)")
        return _plain(f.attrs["robot_yaml"])
