"""Colour scales of a field's views: one for every view, clipped or logarithmic on request,
diverging about the WFW boundary for the capacity margin (0) and the LP's alpha (1)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from matplotlib import colors as mcolors
from matplotlib.ticker import MaxNLocator

from ..errors import CdprError

if TYPE_CHECKING:
    from .results import Result
    from .slices import View


@dataclass
class Scale:
    """One colour scale for every view of a field."""

    kind: str
    cmap: str
    norm: mcolors.Normalize
    extend: str = "neither"
    ticks: np.ndarray | None = None
    label_tail: str = ""
    infeasible: bool = False  # an LP's alpha = -inf somewhere

    @classmethod
    def of(cls, res: Result, views: list[View], field: str, kind: str, vmin, vmax, log: bool) -> Scale:
        shown = [shown_values(view, kind) for view in views]
        finite = np.concatenate([v[np.isfinite(v)] for v in shown])
        infeasible = kind == "alpha" and any(np.isneginf(v.data["value"]).any() for v in views)
        if not finite.size:
            return cls(kind, "viridis", mcolors.Normalize(0, 1), infeasible=infeasible)
        lo, hi = float(finite.min()), float(finite.max())
        if log and lo <= 0 and (vmin is None or vmin <= 0):
            raise CdprError(
                f"--log: {field} has values <= 0 (down to {lo:.3g}); a log scale needs positive values "
                "(clip them with --vmin, a positive value)"
            )
        a = vmin if vmin is not None else lo
        b = vmax if vmax is not None else hi
        extend_min = vmin is not None and lo < vmin
        extend_max = vmax is not None and hi > vmax
        if kind == "stiffness" and vmax is None and not log:
            # lambda_max of a classic cable grows without bound near its anchor: clip the few
            # extreme values so that the rest of the map keeps its contrast
            top = float(np.percentile(finite, 99.5))
            if hi - a > 3 * (top - a) > 0:
                b, extend_max = top, True
        extend = {(False, False): "neither", (True, False): "min", (False, True): "max", (True, True): "both"}
        ext = extend[extend_min, extend_max]
        if log:
            a = a if a > 0 else float(finite[finite > 0].min())
            return cls(kind, "viridis", mcolors.LogNorm(*span(a, b, log=True)), ext, infeasible=infeasible)
        if kind in ("margin", "alpha"):
            centre = 0.0 if kind == "margin" else 1.0
            norm = diverging(a, b, centre)
            tail = ", >= 0 in the WFW" if kind == "margin" else ", >= 1 in the WFW"
            return cls(kind, "RdBu", norm, ext, diverging_ticks(norm, centre), tail, infeasible)
        return cls(kind, "viridis", mcolors.Normalize(*span(a, b)), ext)


def shown_values(view: View, kind: str) -> np.ndarray:
    """The values a view shows: a stiffness over the WCW only, the rest where finite."""
    values = view.data["value"].astype(float)
    if kind == "stiffness":
        values = np.where(view.data["wcw"].astype(bool), values, np.nan)
    return np.where(np.isfinite(values), values, np.nan)


def span(lo: float, hi: float, log: bool = False) -> tuple[float, float]:
    """Colour limits: a constant field gets a small range about its value."""
    if hi > lo:
        return lo, hi
    if log:
        return lo / 1.1, hi * 1.1
    pad = 0.01 * abs(lo) or 1.0
    return lo - pad, hi + pad


def diverging(lo: float, hi: float, centre: float) -> mcolors.Normalize:
    """White at ``centre``; each side stretched to its own end, so that both keep their contrast."""
    if lo < centre < hi:
        return mcolors.TwoSlopeNorm(centre, lo, hi)
    # one side only: still white at the centre, so that the colour tells the side
    half = max(abs(lo - centre), abs(hi - centre)) or 1.0
    return mcolors.Normalize(centre - half, centre + half)


def diverging_ticks(norm: mcolors.Normalize, centre: float) -> np.ndarray:
    """Ticks on both sides of the centre of a diverging scale: a few nice values on each."""
    lo, hi = float(norm.vmin), float(norm.vmax)
    ticks = [centre]
    for a, b in ((lo, centre), (centre, hi)):
        if b > a:
            t = MaxNLocator(nbins=4, steps=[1, 2, 2.5, 5, 10]).tick_values(a, b)
            ticks += [v for v in t if a - 1e-12 * (b - a) <= v <= b + 1e-12 * (b - a)]
    return np.unique(np.round(ticks, 12))
