"""The statistics of a sweep: per-row sums and counts of each chunk (``make_chunk``), gathered
over the grid into the summary of the paper's Tables 3 and 4 (``Statistics``), and the
boundary-accurate measures of the workspaces (``region_areas``). A row's sums do not depend on
the chunking, so the summary (an exact fsum over rows) is bitwise the same for any chunk size.
"""

from __future__ import annotations

import math

import numpy as np

from ..classes import REGISTRY, STAT_FIELDS  # STAT_FIELDS: Table 3's, every class has them
from ..options import Compute
from .chunks import Chunk

# The further fields of each class whose means over the WCW a sweep keeps (the registry's records).
CLASS_STATS = {name: rc.stats[len(STAT_FIELDS) :] for name, rc in REGISTRY.items()}


def stat_fields(robot_class: str = "planar_point") -> tuple[str, ...]:
    """The fields whose means over the WCW a sweep of this class reports, Table 3's first."""
    return (*STAT_FIELDS, *CLASS_STATS[robot_class])


def make_chunk(
    r0: int,
    r1: int,
    fields: dict[str, np.ndarray],
    mask: np.ndarray,
    counts: dict | None = None,
    stats: tuple[str, ...] = STAT_FIELDS,
) -> Chunk:
    """A Chunk with its per-row statistics; the means of ``stats`` run over the points of ``mask``."""
    # Per-row sums: a row's sum does not depend on how rows are chunked, so the final
    # statistics (an exact fsum over rows) are bitwise the same for any chunk size.
    return Chunk(
        r0=r0,
        r1=r1,
        fields=fields,
        n_wcw=np.count_nonzero(fields["wcw"], axis=1),
        n_wfw=np.count_nonzero(fields["wfw"], axis=1),
        sums={name: np.where(mask, fields[name], 0.0).sum(axis=1) for name in stats},
        counts={k: v.astype(np.int64) for k, v in (counts or {}).items()},
    )


def region_areas(layout, read, attrs: dict) -> dict[str, float | int]:
    """The boundary-accurate measures of the workspaces of a sweep (``layout.areas``) from
    their margin fields, ``read(name, i0, i1)`` giving grid lines i0:i1 of a field along its
    slowest axis: ``<w>_area`` and its bracket ``<w>_area_inner``, ``<w>_area_outer``
    (fractions of the grid's box; ``analysis.fast_measure``), and ``n_<w>_boundary``, the
    grid points within the decision tolerance (``attrs["<w>_tolerance"]``) of the boundary.
    The same numbers from a file and from memory."""
    from ..analysis.fast_measure import area_summary, measure_in_slabs

    out: dict[str, float | int] = {}
    for w in layout.areas:
        name = f"{w}_margin"
        tol = float(attrs.get(f"{w}_tolerance", 0.0))
        seen = {"boundary": 0, "next": 0}  # the slabs overlap by a grid line: count each once

        def lines(i0, i1, name=name, tol=tol, seen=seen):
            block = read(name, i0, i1)
            seen["boundary"] += int(np.count_nonzero(np.abs(block[seen["next"] - i0 :]) <= tol))
            seen["next"] = i1
            return block

        out.update(area_summary(w, measure_in_slabs(lines, layout.axes, tol)))
        out[f"n_{w}_boundary"] = seen["boundary"]
    return out


def count_keys(options: Compute | None) -> tuple[str, ...]:
    """The per-row counts that chunks of a sweep with ``options`` carry (none by default)."""
    if options is None or options.plain:
        return ()
    keys = ["n_mean"]
    if options.wfw_method == "lp":
        keys += ["n_lp_unsolved", "n_wfw_exact"]
    if options.model == "full":
        keys += ["n_qp_unsolved", "n_tension_feasible"]
    return tuple(keys)


class Statistics:
    """Accumulates per-row statistics; the summary of the paper's Tables 3 and 4.

    ``counts`` names further per-row counts (``count_keys``); the summary then holds their
    totals, means are over the ``n_mean`` points, and ``n_wfw_exact`` gives
    ``wfw_exact_coverage``.
    """

    def __init__(self, n_rows: int, nx: int, counts: tuple[str, ...] = (), stats: tuple[str, ...] = STAT_FIELDS):
        self.nx = nx
        self.n_wcw = np.zeros(n_rows, dtype=np.int64)
        self.n_wfw = np.zeros(n_rows, dtype=np.int64)
        self.sums = {name: np.zeros(n_rows) for name in stats}
        self.counts = {name: np.zeros(n_rows, dtype=np.int64) for name in counts}
        self.extra: dict[str, int] = {}  # counts added at the end (the total-orientation workspaces)
        self.areas: dict[str, float] = {}  # the boundary-accurate measures, added at the end (``region_areas``)

    def add(self, chunk: Chunk) -> None:
        sl = slice(chunk.r0, chunk.r1)
        self.n_wcw[sl] = chunk.n_wcw
        self.n_wfw[sl] = chunk.n_wfw
        for name in self.sums:
            self.sums[name][sl] = chunk.sums[name]
        for name, values in self.counts.items():
            values[sl] = chunk.counts[name]

    def rows(self) -> dict[str, np.ndarray]:
        """The per-row arrays, by name (what a partial file keeps)."""
        return {
            "n_wcw": self.n_wcw,
            "n_wfw": self.n_wfw,
            **{f"sum_{k}": v for k, v in self.sums.items()},
            **self.counts,
        }

    def load_rows(self, rows: dict[str, np.ndarray]) -> None:
        """Restore the per-row arrays saved by ``rows`` (those of a resumed partial file)."""
        self.n_wcw[:] = rows["n_wcw"]
        self.n_wfw[:] = rows["n_wfw"]
        for name in self.sums:
            self.sums[name][:] = rows[f"sum_{name}"]
        for name, values in self.counts.items():
            values[:] = rows[name]

    def summary(self) -> dict[str, float | int]:
        """Means over the WCW points (nan when it is empty) and coverages of all points."""
        n_points = self.n_wcw.size * self.nx
        n_wcw = int(self.n_wcw.sum())
        n_wfw = int(self.n_wfw.sum())
        totals = {name: int(values.sum()) for name, values in self.counts.items()}
        n_mean = totals.get("n_mean", n_wcw)
        out: dict[str, float | int] = {}
        for name in self.sums:
            out[f"mean_{name}"] = math.fsum(self.sums[name].tolist()) / n_mean if n_mean else math.nan
        out.update(
            wcw_coverage=n_wcw / n_points,
            wfw_coverage=n_wfw / n_points,
            n_points=n_points,
            n_wcw=n_wcw,
            n_wfw=n_wfw,
        )
        out.update(totals)
        if "n_wfw_exact" in totals:
            out["wfw_exact_coverage"] = totals["n_wfw_exact"] / n_points
        out.update(self.areas)
        if self.extra:  # an orientation sweep: coverages of the (ny, nx) positions
            positions = n_points // self.n_phi
            out.update(self.extra)
            out["wcw_total_coverage"] = self.extra["n_wcw_total"] / positions
            out["wfw_total_coverage"] = self.extra["n_wfw_total"] / positions
        return out

    n_phi = 1  # set with ``extra``: the orientations an orientation sweep samples
