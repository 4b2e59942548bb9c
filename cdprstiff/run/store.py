"""The only module that touches HDF5: writing sweep results and reading them back.

File layout (format "cdprstiff.sweep", version 1): datasets ``x`` (nx,) and ``y`` (ny,) [m]
are dimension scales; each field (ny, nx) is attached to them; root attributes describe the
run; group ``summary`` holds the statistics of the paper's Tables 3 and 4. A sweep with
options (``--wfw-method lp``, ``--model full``) adds the fields of ``fields.OPTION_SPECS``
(``tension`` is (ny, nx, n)), the root attributes OPTION_ATTRS and the summary keys
OPTION_SUMMARY_KEYS.
"""

from __future__ import annotations

import os
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from .. import __version__
from ..errors import ResultFileError
from ..kernels.fields import FIELDS
from ..robot.schema import Robot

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
    attrs : dict, optional
        Further root attributes (``wfw_method``, ``polygon``, ``solver``); a resumed file
        must have the same.
    counts : tuple of str
        Further per-row int64 counts kept in a partial file (``sweep.count_keys``).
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
        attrs: dict[str, Any] | None = None,
        counts: tuple[str, ...] = (),
    ):
        self.attrs, self.counts = dict(attrs or {}), counts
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
        f.attrs.update(self.attrs)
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
            if spec.extra:  # per-cable fields (tension): a third axis, cable 1 ... n
                if "cable" not in f:
                    c = f.create_dataset("cable", data=np.arange(1, spec.extra[0] + 1, dtype=np.int64))
                    c.make_scale("cable")
                d.dims[2].attach_scale(f["cable"])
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
        for key in self.counts:
            g.create_dataset(key, shape=(self.ys.size,), dtype=np.int64, fillvalue=0)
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
        elif differs := [k for k in OPTION_ATTRS if _plain(f.attrs.get(k)) != self.attrs.get(k)]:
            problem = f"its {differs[0]} is {_plain(f.attrs.get(differs[0]))!r}, not {self.attrs.get(differs[0])!r}"
        elif set(self.counts) - set(f[PROGRESS]):
            problem = "it has no record of the solver counts"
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
        for key in OPTION_SUMMARY_KEYS:
            if key in summary:
                g.attrs[key] = summary[key]
        self.file.close()
        self.file = None
        os.replace(self.tmp, self.out)

    def __exit__(self, exc_type, exc, tb) -> None:
        if self.file is not None:
            self.file.close()
            self.file = None


def _open(path: Path, fmt: str = FORMAT, version: int = FORMAT_VERSION) -> h5py.File:
    """Open a cdprstiff file of format ``fmt`` for reading; ResultFileError if it is not one."""
    path = Path(path)
    if not path.exists():
        raise ResultFileError(f"{path}: no such file")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise ResultFileError(f"{path}: not an HDF5 file") from None
    found = _plain(f.attrs.get("format"))
    if found != fmt:
        f.close()
        if fmt == FORMAT:
            raise ResultFileError(f"{path}: not a cdprstiff sweep result (attribute 'format' is not {FORMAT!r})")
        what = "a sweep result" if found == FORMAT else f"not a cdprstiff study (attribute 'format' is {found!r})"
        raise ResultFileError(f"{path}: {what}, not a study; make one with `cdprstiff study STUDY.yaml`")
    found_version = int(f.attrs.get("format_version", 0))
    if found_version > version:
        f.close()
        raise ResultFileError(f"{path}: format_version {found_version} is newer than this cdprstiff reads")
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
    out = Path(out)
    tmp = partial_path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs.update(
                format=STUDY_FORMAT,
                format_version=STUDY_FORMAT_VERSION,
                created=datetime.now(timezone.utc).isoformat(timespec="seconds"),
            )
            for key, value in attrs.items():
                f.attrs[key] = _stored(value)
            d = f.create_dataset("anchors", data=np.asarray(anchors, dtype=float).reshape(-1, 2))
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
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _read(ds: h5py.Dataset) -> np.ndarray:
    return ds.asstr()[...] if h5py.check_string_dtype(ds.dtype) else ds[...]


def read_study(path: Path) -> dict[str, Any]:
    """A study file in memory: ``attrs`` (plain values; text arrays as lists), ``anchors``,
    ``anchor_names``, ``designs`` and ``cases`` (dicts of columns), ``front``, ``file``."""
    with _open(path, STUDY_FORMAT, STUDY_FORMAT_VERSION) as f:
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
    out["file"] = str(path)
    return out
