"""Results as xarray Datasets: a sweep in memory, a Dataset's summary, a study file's designs."""

from __future__ import annotations

import os
from collections.abc import Mapping
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from ..errors import CdprError, ResultFileError

IN_MEMORY = "(in memory)"  # the ``file`` of a result that has none


def as_path(value: str | os.PathLike, error: type[CdprError] = CdprError) -> Path:
    """A path argument as a Path; an empty string (which Path reads as ".") is an error."""
    if isinstance(value, str) and not value.strip():
        raise error(f"{value!r}: no file name given (an empty path)")
    if not isinstance(value, str | os.PathLike):
        raise error(f"expected a file name (a str or a path), got {type(value).__name__} {value!r:.40}")
    return Path(value)


def _stored(value: Any) -> Any:
    """An attribute's value as it reads back from HDF5 (integers int64, floats float64)."""
    import numpy as np

    if isinstance(value, bool):
        return np.bool_(value)
    if isinstance(value, int):
        return np.int64(value)
    if isinstance(value, float):
        return np.float64(value)
    return value


def memory_dataset(result):
    """A ``run.sweep.MemorySweep`` as the Dataset ``api.open_result`` gives for its file."""
    import numpy as np
    import xarray as xr

    from . import store

    names = tuple(name for name, _ in result.axes)
    coords: dict[str, Any] = {
        name: xr.Variable((name,), np.asarray(values, dtype=np.float64), {"units": store.axis_units(name)})
        for name, values in result.axes
    }
    data = {}
    for name in sorted(result.fields):
        values, spec = result.fields[name], result.specs[name]
        dims = names[1:] if name in store.TOTALS else names
        if spec.extra:
            dims = (*dims, "cable")
            coords.setdefault("cable", xr.Variable(("cable",), np.arange(1, spec.extra[0] + 1, dtype=np.int64)))
        data[name] = xr.Variable(dims, values, {"long_name": spec.long_name, "units": spec.units})
    attrs = {
        "format": store.FORMAT,
        "format_version": _stored(store.FORMAT_VERSION),
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        **{key: _stored(value) for key, value in result.attrs.items()},
        "axes": list(names),
        "complete": np.uint8(1),
    }
    attrs = dict(sorted(attrs.items()))
    attrs.update(result.summary)
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    ds.encoding["cdprstiff_file"] = IN_MEMORY
    return ds


def open_dataset(path, *, verify: bool = True):
    """A result file as the Dataset ``api.open_result`` describes; ResultFileError for one
    that is missing, incomplete, damaged (``verify``: its CRC-32s) or not a result."""
    import xarray as xr

    from . import store

    row = store.read_summary(path)  # checks the format, the version and that it is complete
    if verify:
        store.verify_result(path)
    try:
        ds = xr.open_dataset(path, engine="h5netcdf")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ResultFileError(f"{path}: cannot open it with xarray: {exc}") from None
    for key in summary_keys(row):
        ds.attrs[key] = row[key]
    ds.encoding["cdprstiff_file"] = str(path)
    return ds


def is_dataset(value: Any) -> bool:
    """Whether ``value`` is an xarray Dataset (told without importing xarray)."""
    return hasattr(value, "data_vars") and hasattr(value, "attrs")


def summary_keys(row: Mapping[str, Any]) -> list[str]:
    """The keys of ``row`` that are summary statistics (not root attributes)."""
    from . import store

    return [k for k in row if store.is_summary_key(k)]


def plain(value: Any) -> Any:
    """An attribute's value as plain Python (``store.plain``), an array's as a list of them."""
    from . import store

    if hasattr(value, "tolist") and getattr(value, "ndim", 0):
        return [store.plain(v) for v in value.tolist()]
    return store.plain(value)


def dataset_summary(result) -> dict[str, Any]:
    """A Dataset's root attributes (without the robot file's text) and its summary, as
    ``store.read_summary`` gives them for a file."""
    attrs = dict(result.attrs)
    keys = set(summary_keys(attrs))
    out = {k: plain(attrs[k]) for k in sorted(attrs) if k not in keys and k != "robot_yaml"}
    names = [str(a) for a in attrs.get("axes", ("y", "x"))]
    out["axes"] = names
    out["grid"] = [int(result.sizes[a]) for a in names if a in result.sizes]
    out.setdefault("robot_class", "planar_point")
    out.update({k: plain(attrs[k]) for k in sorted(keys)})
    out["file"] = result.encoding.get("cdprstiff_file") or result.encoding.get("source") or IN_MEMORY
    return out


def summary_of(result) -> dict[str, Any]:
    """The summary of a result file, a Dataset or a summary already read (see ``api.summary``)."""
    from . import store

    if is_dataset(result):
        return dataset_summary(result)
    if isinstance(result, Mapping):
        return dict(result)
    if isinstance(result, str | os.PathLike):
        return store.read_summary(as_path(result, ResultFileError))
    raise TypeError(f"summary: expected a result file, a Dataset or a summary, got {type(result).__name__}")


def table_rows(results) -> list[dict[str, Any]]:
    """The summaries of one result or an iterable of them (files, Datasets, summaries), each
    file's fields checked against their CRC-32 (a damaged file is not tabulated)."""
    from . import store

    if isinstance(results, str | os.PathLike | Mapping) or is_dataset(results):
        results = [results]
    what = "a result file, a Dataset or a summary, or an iterable of them"
    try:
        results = list(results)
    except TypeError:
        raise CdprError(f"table: expected {what}, got {type(results).__name__}") from None
    if not results:
        raise CdprError("table: no results given (an empty list)")
    for r in results:
        if not (isinstance(r, str | os.PathLike | Mapping) or is_dataset(r)):
            raise CdprError(f"table: expected {what}, got {type(r).__name__} among them")
    rows = []
    for r in results:
        rows.append(summary_of(r))
        if isinstance(r, str | os.PathLike):
            store.verify_result(Path(r))
    return rows


def study_dataset(data: dict[str, Any], path) -> Any:
    """A study file read by ``store.read_study`` as the Dataset ``api.open_study`` describes."""
    import numpy as np
    import xarray as xr

    from . import store

    d = data["designs"]
    n_designs = len(d["shape"])
    variables: dict[str, Any] = {}
    for name, column in d.items():
        dims = ("design", "cable") if name == "routes" else ("design",)
        units, long_name = store.STUDY_UNITS.get(name, ("", ""))
        attrs = {"units": units, "long_name": long_name} if long_name else {}
        variables[name] = xr.Variable(dims, np.asarray(column), attrs)
    variables["front"] = xr.Variable(("rank",), np.asarray(data["front"], dtype=np.int64))
    cases = data["cases"]
    for name in ("design", "path", "note"):
        if name in cases:
            variables[f"reference_{name}"] = xr.Variable(("reference",), np.asarray(cases[name]))
    anchors = np.asarray(data["anchors"], dtype=float).reshape(len(data["anchor_names"]), -1)
    variables["anchors"] = xr.Variable(("anchor", "axis"), anchors, {"units": "m"})
    coords = {
        "design": np.arange(n_designs),
        "cable": np.arange(1, int(data["attrs"].get("n_cables", d["routes"].shape[-1])) + 1),
        "reference": [str(v) for v in cases.get("name", [])],
        "anchor": [str(v) for v in data["anchor_names"]],
        "axis": ["x", "y", "z"][: anchors.shape[1]],
    }
    attrs = dict(data["attrs"])
    attrs["file"] = str(path)
    return xr.Dataset(variables, coords=coords, attrs=attrs)
