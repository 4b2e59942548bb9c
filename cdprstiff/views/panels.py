"""A field's views drawn on their axes: 0/1 fields as filled regions, the others through one
colour scale with a colour bar, the WCW and WFW boundaries and the robot on top."""

from __future__ import annotations

import numpy as np
from matplotlib import colors as mcolors
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import FuncFormatter

from .drawing import draw_robot_2d, set_limits
from .results import ALPHA_FIELD, MARGIN_FIELD, Result, field_spec
from .scales import Scale, shown_values
from .slices import View

# Symbols for colour-bar labels (cosmetic; the units and descriptions are the specs')
SYMBOLS = {
    "lambda_min": r"$\lambda_{\min}$",
    "lambda_mid": r"$\lambda_{\mathrm{mid}}$",
    "lambda_max": r"$\lambda_{\max}$",
    "ratio": r"$\lambda_{\min} / \lambda_{\max}$",
    "wfw_margin": "capacity margin",
    "wfw_alpha": r"LP scale $\alpha$",
}
_WCW_FILL = "#cfe0f1"
_WFW_FILL = "#6fa3d6"
_WCW_LINE = "#1f3f66"
_WFW_LINE = "#b2182b"
_LP_LINE = "#1a9850"
_INFEASIBLE = "#bdbdbd"
_UNSOLVED = ("#4d4d4d", "#8c510a")  # bit 1 (the LP), bit 2 (the QP)


def draw_field(
    fig: Figure,
    axes: list,
    res: Result,
    views: list[View],
    field: str,
    kind: str,
    *,
    vmin: float | None = None,
    vmax: float | None = None,
    log: bool = False,
    robot: bool = True,
) -> list:
    """Every view of a field on its axes, one colour scale for all; returns the legend handles."""
    handles: list = []
    scale = None
    if kind in ("regions", "bits"):
        layers = _layers(field, kind)
        for ax, view in zip(axes, views, strict=True):
            _draw_regions(ax, view, layers)
        # shares of the whole grid, or of the one slice drawn
        whole = {**res.fields, "value": res.fields[field]} if len(views) > 1 else views[0].data
        of = "the slice" if len(views) == 1 and views[0].title else "the grid"
        for name, colour, label in layers:
            mask = _mask(whole, name)
            share = 100 * np.count_nonzero(mask) / max(mask.size, 1)
            handles.append(Patch(facecolor=colour, edgecolor="none", label=f"{label}: {share:.1f} % of {of}"))
    else:
        scale = Scale.of(res, views, field, kind, vmin, vmax, log)
        image = None
        for ax, view in zip(axes, views, strict=True):
            image = _draw_values(ax, view, scale) or image
        if image is not None:
            bar = fig.colorbar(image, ax=axes, shrink=0.8 if len(axes) == 1 else 0.6, extend=scale.extend)
            spec = field_spec(res, field)
            units = spec.units if spec else ""
            label = SYMBOLS.get(field, field) + ("" if units in ("", "1") else f" [{units}]")
            bar.set_label(label + scale.label_tail)
            if scale.ticks is not None:
                bar.set_ticks(scale.ticks)
            if scale.ticks is not None:  # a diverging scale's own ticks, short
                bar.ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.3g}"))
        if scale.infeasible:
            handles.append(Patch(facecolor=_INFEASIBLE, edgecolor="none", label="LP infeasible (alpha = -inf)"))
    seen: set[str] = set()
    for ax, view in zip(axes, views, strict=True):
        for h in _draw_boundaries(ax, view, res, field, kind):
            if h.get_label() not in seen:
                seen.add(h.get_label())
                handles.append(h)
    for i, (ax, view) in enumerate(zip(axes, views, strict=True)):
        mine: list = []
        if robot:
            draw_robot_2d(ax, res.robot, view.pose, mine, light=kind not in ("regions", "bits"))
            if len(views) > 1:  # each panel's own pose is in its title
                how = (
                    "the given pose" if view.pose.how == "given" else view.pose.how.replace("the slice", "each slice's")
                )
                mine[-1] = Line2D(
                    [],
                    [],
                    ls="none",
                    marker=mine[-1].get_marker(),
                    ms=6,
                    mew=1.5,
                    color="black",
                    label=f"robot at {how}",
                )
        if i == 0:
            handles += mine
        set_limits(ax, res.robot)
        for k, note in enumerate(view.notes):
            ax.text(
                0.5,
                0.97 - 0.08 * k,
                note,
                transform=ax.transAxes,
                ha="center",
                va="top",
                fontsize=8,
                zorder=20,
                bbox={"boxstyle": "round,pad=0.3", "fc": "white", "ec": "0.6", "alpha": 0.95},
            )
    return handles


def _layers(field: str, kind: str) -> list[tuple[str, str, str]]:
    """(mask name, colour, label) of the regions a 0/1 field is drawn as, bottom first."""
    if field == "wcw":
        return [("wcw", _WCW_FILL, "WCW")]
    if field == "wfw":
        return [("wcw", _WCW_FILL, "WCW"), ("wfw", _WFW_FILL, "WFW")]
    if field == "wcw_total":
        return [("wcw_total", _WCW_FILL, "WCW for every phi")]
    if field == "wfw_total":
        return [("wcw_total", _WCW_FILL, "WCW for every phi"), ("wfw_total", _WFW_FILL, "WFW for every phi")]
    if kind == "bits":
        return [
            ("wcw", _WCW_FILL, "WCW"),
            ("value&1", _UNSOLVED[0], "WFW LP not solved"),
            ("value&2", _UNSOLVED[1], "tension QP not solved"),
        ]
    label = {"tension_feasible": "a tension distribution exists"}.get(field, field)
    return [("wcw", _WCW_FILL, "WCW"), ("value", _WFW_FILL, label)]


def _mask(data: dict[str, np.ndarray], name: str) -> np.ndarray:
    base, _, bit = name.partition("&")
    values = data[base]
    return (values & int(bit)).astype(bool) if bit else values.astype(bool)


def _extent(x: np.ndarray, y: np.ndarray) -> list[float]:
    dx = (x[-1] - x[0]) / max(x.size - 1, 1)
    dy = (y[-1] - y[0]) / max(y.size - 1, 1)
    return [x[0] - dx / 2, x[-1] + dx / 2, y[0] - dy / 2, y[-1] + dy / 2]


def _draw_regions(ax, view: View, layers) -> None:
    rgba = np.zeros((*view.data["value"].shape, 4))
    for name, colour, _label in layers:
        rgba[_mask(view.data, name)] = mcolors.to_rgba(colour)
    ax.imshow(rgba, origin="lower", extent=_extent(view.x, view.y), interpolation="nearest")


def _draw_values(ax, view: View, scale: Scale):
    """A field on the grid, one pixel per grid point, NaN left blank; None when nothing shows."""
    shown = shown_values(view, scale.kind)
    if scale.infeasible and np.isneginf(view.data["value"]).any():
        grey = np.zeros((*shown.shape, 4))
        grey[np.isneginf(view.data["value"])] = mcolors.to_rgba(_INFEASIBLE)
        ax.imshow(grey, origin="lower", extent=_extent(view.x, view.y), interpolation="nearest")
    if not np.isfinite(shown).any():
        where = "of this slice " if view.title and scale.kind == "stiffness" else ""
        view.notes.append(f"no grid point {where}is in the WCW" if scale.kind == "stiffness" else "no finite value")
        return None
    if isinstance(scale.norm, mcolors.LogNorm) and scale.extend in ("min", "both"):
        shown = np.where(np.isfinite(shown), np.maximum(shown, scale.norm.vmin), np.nan)
    return ax.imshow(
        np.ma.masked_invalid(shown),
        origin="lower",
        extent=_extent(view.x, view.y),
        cmap=scale.cmap,
        norm=scale.norm,
        interpolation="nearest",
    )


def _crosses(values: np.ndarray, level: float) -> bool:
    """Whether a contour at ``level`` exists (matplotlib warns when it does not)."""
    finite = values[np.isfinite(values)]
    return finite.size > 0 and finite.min() < level < finite.max()


def _draw_boundaries(ax, view: View, res: Result, field: str, kind: str) -> list:
    """The WCW boundary (its 0/1 field at 1/2), the WFW boundary (zero capacity margin) and an
    LP's (alpha = 1); of a total-orientation field, the totals' boundaries."""
    out = []
    # on the red and blue of a diverging map, the WFW boundary is drawn in black
    wfw_colour = "black" if kind in ("margin", "alpha") else _WFW_LINE
    if view.totals:
        lines = [
            ("wcw_total", 0.5, _WCW_LINE, "-", "WCW boundary (every phi)"),
            ("wfw_total", 0.5, wfw_colour, "--", "WFW boundary (every phi)"),
        ]
    else:
        lines = [
            ("wcw", 0.5, _WCW_LINE, "-", "WCW boundary"),
            (MARGIN_FIELD, 0.0, wfw_colour, "--", "WFW boundary (zero capacity margin)"),
        ]
        if ALPHA_FIELD in view.data or field == ALPHA_FIELD:
            lines.append((ALPHA_FIELD, 1.0, _LP_LINE, ":", "WFW boundary of the LP (alpha = 1)"))
    for name, level, colour, ls, label in lines:
        values = view.data.get(name)
        if values is None:
            continue
        values = np.asarray(values, dtype=float)
        values = np.where(np.isfinite(values), values, np.nan)
        if _crosses(values, level):
            ax.contour(
                view.x,
                view.y,
                np.ma.masked_invalid(values),
                levels=[level],
                colors=colour,
                linewidths=1.2,
                linestyles=ls,
            )
            out.append(Line2D([], [], color=colour, lw=1.2, ls=ls, label=label))
    return out
