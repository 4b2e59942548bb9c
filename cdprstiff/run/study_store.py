"""Design study files (format "cdprstiff.study", version 1): ``write_study`` and
``read_study``, each checked by a CRC-32 of the whole file."""

from __future__ import annotations

import os
import zlib
from contextlib import suppress
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..errors import ResultFileError
from .files import partial_path
from .sweep_format import text_array
from .sweep_reader import open_file, plain, reading

STUDY_FORMAT = "cdprstiff.study"
STUDY_FORMAT_VERSION = 1
STUDY_UNITS = {
    "mean_lambda_min": ("N/m", "mean over the WCW of the smallest eigenvalue of K"),
    "mean_lambda_mid": ("N/m", "mean over the WCW of the middle eigenvalue of K (a spatial point mass)"),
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


def _stored(value: Any) -> Any:
    """A value as HDF5 takes it: text arrays become variable-length UTF-8 strings."""
    if isinstance(value, list | tuple) and value and all(isinstance(v, str) for v in value):
        return text_array(value)
    if isinstance(value, np.ndarray) and value.dtype == object:
        return text_array(value)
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
            d.attrs["names"] = text_array(anchor_names)
            g = f.create_group("designs")
            for name, column in designs.items():
                d = g.create_dataset(name, data=_stored(np.asarray(column)))
                if name in STUDY_UNITS:
                    d.attrs["units"], d.attrs["long_name"] = STUDY_UNITS[name]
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
        add(key, plain(f.attrs[key]) if not isinstance(f.attrs[key], np.ndarray) else f.attrs[key])
    names: list[str] = []
    f.visit(lambda name: names.append(name) if isinstance(f[name], h5py.Dataset) else None)
    for name in sorted(names):
        add(name, _read(f[name]))
    return crc


def read_study(path: Path) -> dict[str, Any]:
    """A study file in memory: ``attrs`` (plain values; text arrays as lists), ``anchors``,
    ``anchor_names``, ``designs`` and ``cases`` (dicts of columns), ``front``, ``file``."""
    path = Path(path)
    with open_file(path, STUDY_FORMAT, (STUDY_FORMAT_VERSION,)) as f, reading(path):
        try:
            attrs = {}
            for key, value in f.attrs.items():
                attrs[key] = [plain(v) for v in value.tolist()] if isinstance(value, np.ndarray) else plain(value)
            out = {
                "attrs": attrs,
                "anchors": f["anchors"][...],
                "anchor_names": [plain(v) for v in f["anchors"].attrs["names"]],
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
