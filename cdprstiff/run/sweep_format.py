"""The sweep file's format: its name and versions, what it holds (``Layout``), the root
attributes of a run, and how flat rows of the grid map onto the file's index space.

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

Writing is ``sweep_writer``, continuing a partial file ``sweep_resume``, reading back
``sweep_reader``; ``store`` names all of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import h5py
import numpy as np

from ..options import COMPRESSIONS as COMPRESSIONS
from ..version import __version__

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
GZIP_LEVEL = 1
AXIS_UNITS = {"phi": "rad"}  # the others are in m


def axis_units(name: str) -> str:
    """The units of a grid axis: "rad" for phi, else "m"."""
    return AXIS_UNITS.get(name, "m")


def text_array(values) -> np.ndarray:
    """Text values (any shape) as an array of HDF5 variable-length UTF-8 strings."""
    return np.array([str(v) for v in np.ravel(np.asarray(values, dtype=object))], dtype=h5py.string_dtype()).reshape(
        np.shape(values)
    )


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


def box_shape(box: tuple[slice, ...], leading: tuple[int, ...]) -> tuple[int, ...]:
    """The sizes of a box of ``row_boxes`` along the leading axes of sizes ``leading``."""
    return tuple(len(range(*b.indices(n))) for b, n in zip(box, leading, strict=True))


def read_rows(ds: h5py.Dataset, leading: tuple[int, ...], r0: int, r1: int) -> np.ndarray:
    """Flat rows r0:r1 of a field, shape (r1 - r0, nx, *extra)."""
    out = np.empty((r1 - r0, *ds.shape[len(leading) :]), dtype=ds.dtype)
    for box, s0, s1 in row_boxes(leading, r0, r1):
        out[s0 - r0 : s1 - r0] = ds[box].reshape(s1 - s0, *ds.shape[len(leading) :])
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
