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
from .fields import DTYPES, FIELDS, UNITS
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
_DESCRIPTIONS = {
    "lambda_min": "smallest eigenvalue of the stiffness matrix K",
    "lambda_max": "largest eigenvalue of the stiffness matrix K",
    "ratio": "lambda_min / lambda_max",
    "wcw": "1 inside the wrench-closure workspace",
    "wfw": "1 inside the wrench-feasible workspace",
    "wfw_margin": "capacity margin of the force disk, >= 0 inside the WFW",
}


def partial_path(out: Path) -> Path:
    """Where a file is written until it is complete."""
    return out.with_name(out.name + ".partial")


class SweepWriter:
    """Writes a sweep into ``OUT.partial`` and renames it to ``OUT`` when finished.

    On any exception inside the ``with`` block the partial file is removed, so a file at
    ``out`` is always complete.
    """

    def __init__(self, out: Path, robot: Robot, xs: np.ndarray, ys: np.ndarray, model: str = "elastic"):
        self.out = Path(out)
        self.tmp = partial_path(self.out)
        self.robot, self.xs, self.ys, self.model = robot, xs, ys, model
        self.file: h5py.File | None = None
        self.datasets: dict[str, h5py.Dataset] = {}

    def __enter__(self) -> SweepWriter:
        self.out.parent.mkdir(parents=True, exist_ok=True)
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
        for name in FIELDS:
            dtype = DTYPES[name]
            fill = np.nan if np.issubdtype(dtype, np.floating) else 0
            # fill_time "never": HDF5 would otherwise write the whole field twice (fill, then
            # data); every row is written exactly once by the sweep.
            d = f.create_dataset(
                name, shape=(self.ys.size, self.xs.size), dtype=dtype, fillvalue=fill, fill_time="never"
            )
            d.dims[0].attach_scale(f["y"])
            d.dims[1].attach_scale(f["x"])
            d.attrs["units"] = UNITS[name]
            d.attrs["long_name"] = _DESCRIPTIONS[name]
            self.datasets[name] = d
        return self

    def write_rows(self, r0: int, fields: dict[str, np.ndarray]) -> None:
        """Write rows r0:r0+rows of every field."""
        for name, block in fields.items():
            self.datasets[name][r0 : r0 + block.shape[0], :] = block

    def finish(self, summary: dict[str, Any]) -> None:
        """Store the summary, close the file and move it into place."""
        assert self.file is not None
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
        if exc_type is not None:
            self.tmp.unlink(missing_ok=True)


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
