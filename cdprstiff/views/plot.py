"""Figures of results and robots (matplotlib; imported only by the commands that draw)."""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib import colors as mcolors
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Rectangle

from ..errors import CdprError, ResultFileError
from ..kernels.fields import UNITS, evaluate
from ..kernels.kinematics import geometry_from_robot
from ..robot.schema import END_EFFECTOR, Robot, parse_robot
from .probe import coincident_points

FORMATS = ("png", "pdf", "svg")
DPI = 150  # PNG pixels per inch; PDF and SVG sizes are in points (72 per inch)
SIZE = (6.4, 6.0)  # one panel [in]: 960 x 900 px
PAIR_SIZE = (12.0, 5.6)  # two panels side by side [in]: 1800 x 840 px
WORKSPACE_FIELDS = ("wcw", "wfw")  # 0/1 regions
MARGIN_FIELD = "wfw_margin"
LABELS = {
    "lambda_min": r"minimum stiffness $\lambda_{\min}$",
    "lambda_max": r"maximum stiffness $\lambda_{\max}$",
    "ratio": r"stiffness ratio $\lambda_{\min} / \lambda_{\max}$",
    "wcw": "wrench-closure workspace (WCW)",
    "wfw": "wrench-feasible workspace (WFW)",
    "wfw_margin": "capacity margin of the force disk",
}
PAPER_FIGURES = {
    "figure3": ("case1", ("wfw",)),
    "figure4": ("case4", ("wfw",)),
    "figure5": ("case1", ("lambda_min", "lambda_max")),
    "figure6": ("case1", ("ratio",)),
}
_WCW_FILL = "#cfe0f1"
_WFW_FILL = "#6fa3d6"
_WCW_LINE = "#1f3f66"
_WFW_LINE = "#b2182b"
# one colour per cable; blue is left to the workspace regions
_CABLE_COLOURS = ("#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf", "#7f7f7f")


@dataclass
class _Result:
    """What a figure needs of a result file: the robot, the grid axes and some fields."""

    path: Path
    robot: Robot
    x: np.ndarray
    y: np.ndarray
    fields: dict[str, np.ndarray]


# ---------------------------------------------------------------- public


def output_format(out: Path) -> str:
    """The image format named by ``out``'s suffix: png, pdf or svg."""
    fmt = Path(out).suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise CdprError(f"{out}: unknown image format {Path(out).suffix or '(no suffix)'!r}; use .png, .pdf or .svg")
    return fmt


def default_output(result: Path, field: str) -> Path:
    """``results/case1.h5`` and ``lambda_min`` -> ``results/case1_lambda_min.png``."""
    result = Path(result)
    return result.with_name(f"{result.stem}_{field}.png")


def plot_result(result: Path, field: str = "lambda_min", out: Path | None = None, *, robot: bool = True) -> Path:
    """Draw one field of a result file, with the robot on top; returns the file written.

    A stiffness field (any float field but the capacity margin) is drawn over its WCW only,
    with a colour bar in its units; ``wcw`` and ``wfw`` as filled regions; ``wfw_margin`` as
    a diverging map. The WCW boundary and the WFW boundary (the zero contour of the capacity
    margin) are drawn as contours on every field.
    """
    out = Path(out) if out is not None else default_output(result, field)
    fmt = output_format(out)
    res = _load(result, (field,))
    fig = Figure(figsize=SIZE, dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    handles = _panel(fig, ax, res, field, robot=robot)
    ax.set_title(f"{res.robot.name}: {LABELS.get(field, field)}")
    _legend(fig, handles)
    return save_figure(fig, out, fmt)


def plot_robot(robot: Robot, out: Path, pose: tuple[float, float] | None = None) -> Path:
    """Draw a robot: its frame, labelled ground points and every cable's route through P.

    ``pose`` is P [m]; by default the point of the WCW nearest the grid centre.
    """
    out = Path(out)
    fmt = output_format(out)
    if pose is None:
        pose = robot_pose(robot)
    fig = Figure(figsize=SIZE, dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    handles: list = []
    _draw_robot(ax, robot, pose, handles)
    _axes(ax, robot)
    ax.set_title(f"{robot.name}" + (f": {robot.description}" if robot.description else ""), fontsize=10)
    _legend(fig, handles)
    return save_figure(fig, out, fmt)


def paper_figures(results_dir: Path, out_dir: Path, fmt: str = "png") -> list[Path]:
    """The paper's Figures 3 to 6 from ``case1.h5`` and ``case4.h5`` in ``results_dir``.

    Figures 3 and 4: robot, WCW and WFW of Cases 1 and 4; Figure 5: minimum and maximum
    stiffness over the WCW of Case 1, side by side; Figure 6: their ratio over the WCW of
    Case 1. Written as ``figure3.png`` ... ``figure6.png`` in ``out_dir``; returns the paths.
    """
    results_dir, out_dir = Path(results_dir), Path(out_dir)
    if fmt not in FORMATS:
        raise CdprError(f"unknown image format {fmt!r}; use one of {', '.join(FORMATS)}")
    cases = sorted({case for case, _ in PAPER_FIGURES.values()})
    paths = {case: results_dir / f"{case}.h5" for case in cases}
    missing = [str(p) for p in paths.values() if not p.is_file()]
    if missing:
        raise ResultFileError(f"{missing[0]}: no such file; sweep the paper's cases first (cdprstiff paper)")
    wanted = {case: tuple(f for c, fs in PAPER_FIGURES.values() if c == case for f in fs) for case in cases}
    results = {case: _load(paths[case], wanted[case]) for case in cases}
    written = []
    for stem, (case, fields) in PAPER_FIGURES.items():
        res = results[case]
        number = stem.removeprefix("figure")
        fig = Figure(figsize=PAIR_SIZE if len(fields) > 1 else SIZE, dpi=DPI, layout="constrained")
        axes = fig.subplots(1, len(fields), squeeze=False)[0]
        for ax, field in zip(axes, fields, strict=True):
            handles = _panel(fig, ax, res, field, robot=True)
            if len(fields) > 1:
                ax.set_title(LABELS.get(field, field))
        title = {
            "wfw": f"robot, WCW and WFW of {case}",
            "lambda_min": f"minimum and maximum stiffness over the WCW of {case}",
            "ratio": f"ratio of minimum to maximum stiffness over the WCW of {case}",
        }[fields[0]]
        if len(fields) > 1:
            fig.suptitle(f"Figure {number}: {title}")
        else:
            axes[0].set_title(f"Figure {number}: {title}", fontsize=10)
        _legend(fig, handles)
        out_dir.mkdir(parents=True, exist_ok=True)
        written.append(save_figure(fig, out_dir / f"{stem}.{fmt}", fmt))
    return written


def robot_pose(robot: Robot, n: int = 41) -> tuple[float, float]:
    """A sample pose for drawing: the WCW point nearest the grid centre on an n x n grid."""
    g = robot.grid
    xs, ys = np.linspace(*g.x, n), np.linspace(*g.y, n)
    wcw = evaluate(geometry_from_robot(robot), xs[None, :], ys[:, None])["wcw"]
    return _sample_pose(xs, ys, wcw, ((g.x[0] + g.x[1]) / 2, (g.y[0] + g.y[1]) / 2))


# ---------------------------------------------------------------- loading and saving


def _load(path: Path, names: tuple[str, ...]) -> _Result:
    from ..run import store

    path = Path(path)
    need = tuple(dict.fromkeys((*names, "wcw", MARGIN_FIELD)))
    data = store.read_fields(path, need)
    robot = parse_robot(store.read_robot_yaml(path), f"{path} (robot_yaml)")
    shape = (data["y"].size, data["x"].size)
    for name in names:
        if data[name].shape != shape:
            raise ResultFileError(f"{path}: {name!r} is not a field on the grid (shape {data[name].shape})")
    return _Result(path, robot, data["x"], data["y"], {n: data[n] for n in need})


def save_figure(fig: Figure, out: Path, fmt: str, dpi: float = DPI) -> Path:
    """Write the figure (``fmt`` png, pdf or svg) into a temporary file that is moved into
    place only when whole."""
    out = Path(out)
    if out.is_dir():
        raise CdprError(f"{out}: is a directory; give a file name")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".partial")
    try:
        fig.savefig(tmp, format=fmt, dpi=dpi, metadata=_metadata(fmt))
        os.replace(tmp, out)
    except OSError as exc:
        raise CdprError(f"{out}: cannot write: {exc.strerror or exc}") from None
    finally:
        tmp.unlink(missing_ok=True)
    return out


def _metadata(fmt: str) -> dict:
    # no creation date: the same result gives the same file
    return {"png": {"Software": "cdprstiff"}, "pdf": {"CreationDate": None}, "svg": {"Date": None}}[fmt]


# ---------------------------------------------------------------- drawing


def _panel(fig: Figure, ax, res: _Result, field: str, *, robot: bool) -> list:
    """One field with the workspace boundaries, and the robot on top; returns legend handles."""
    handles: list = []
    integer = np.issubdtype(res.fields[field].dtype, np.integer)
    regions = field in WORKSPACE_FIELDS or (integer and field != MARGIN_FIELD)
    if regions:
        _draw_regions(ax, res, field, handles)
    elif field == MARGIN_FIELD:
        _draw_margin(fig, ax, res)
    else:
        _draw_stiffness(fig, ax, res, field)
    # on the red and blue of the margin map, the WFW boundary is drawn in black
    _draw_boundaries(ax, res, handles, wfw_colour="black" if field == MARGIN_FIELD else _WFW_LINE)
    if robot:
        pose = _sample_pose(res.x, res.y, res.fields["wcw"], _centre(res.robot))
        _draw_robot(ax, res.robot, pose, handles, light=not regions)
    _axes(ax, res.robot)
    return handles


def _extent(x: np.ndarray, y: np.ndarray) -> list[float]:
    dx = (x[-1] - x[0]) / max(x.size - 1, 1)
    dy = (y[-1] - y[0]) / max(y.size - 1, 1)
    return [x[0] - dx / 2, x[-1] + dx / 2, y[0] - dy / 2, y[-1] + dy / 2]


def _units(field: str) -> str:
    units = UNITS.get(field, "")
    return "" if units in ("", "1") else f" [{units}]"


def _span(lo: float, hi: float) -> tuple[float, float]:
    """Colour limits: a constant field gets a small range about its value."""
    if hi > lo:
        return lo, hi
    pad = 0.01 * abs(lo) or 1.0
    return lo - pad, hi + pad


def _draw_stiffness(fig: Figure, ax, res: _Result, field: str) -> None:
    """A float field over the WCW only (nan elsewhere), with a colour bar."""
    inside = res.fields["wcw"].astype(bool)
    values = np.where(inside, res.fields[field], np.nan)
    finite = values[np.isfinite(values)]
    if not finite.size:
        ax.text(0.5, 0.5, "no grid point is in the WCW", transform=ax.transAxes, ha="center", va="center")
        return
    lo, hi = float(finite.min()), float(finite.max())
    top = float(np.percentile(finite, 99.5))
    extend = "neither"
    # lambda_max of a classic cable grows without bound near its anchor: clip the few
    # extreme values so that the rest of the map keeps its contrast
    if hi - lo > 3 * (top - lo) > 0:
        hi, extend = top, "max"
    norm = mcolors.Normalize(*_span(lo, hi))
    image = _field_image(ax, res, values, "viridis", norm)
    bar = fig.colorbar(image, ax=ax, shrink=0.8, extend=extend)
    bar.set_label(f"{LABELS.get(field, field)}{_units(field)}")


def _field_image(ax, res: _Result, values: np.ndarray, cmap: str, norm):
    """A field on the grid, one pixel per grid point, NaN left blank."""
    return ax.imshow(
        np.ma.masked_invalid(values),
        origin="lower",
        extent=_extent(res.x, res.y),
        cmap=cmap,
        norm=norm,
        interpolation="nearest",
    )


def _draw_margin(fig: Figure, ax, res: _Result) -> None:
    """The capacity margin on the whole grid, diverging about its zero (the WFW boundary)."""
    values = res.fields[MARGIN_FIELD]
    finite = values[np.isfinite(values)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (-1.0, 1.0)
    if lo < 0 < hi:
        norm = mcolors.TwoSlopeNorm(0.0, lo, hi)
    else:  # one sign only: still white at zero, so that the colour tells the sign
        top = max(abs(lo), abs(hi)) or 1.0
        norm = mcolors.Normalize(-top, top)
    image = _field_image(ax, res, values, "RdBu", norm)
    bar = fig.colorbar(image, ax=ax, shrink=0.8)
    bar.set_label(f"{LABELS[MARGIN_FIELD]}{_units(MARGIN_FIELD)}, >= 0 in the WFW")


def _draw_regions(ax, res: _Result, field: str, handles: list) -> None:
    """WCW and (for ``wfw``) WFW as filled regions; another 0/1 field as its own region."""
    rgba = np.zeros((*res.fields["wcw"].shape, 4))
    n = res.fields["wcw"].size
    layers = [("wcw", _WCW_FILL, "WCW")]
    if field == "wfw":
        layers.append(("wfw", _WFW_FILL, "WFW"))
    elif field != "wcw":
        layers.append((field, _WFW_FILL, field))
    for name, colour, label in layers:
        mask = res.fields[name].astype(bool)
        rgba[mask] = mcolors.to_rgba(colour)
        share = 100 * np.count_nonzero(mask) / n
        handles.append(Patch(facecolor=colour, edgecolor="none", label=f"{label}: {share:.1f} % of the grid"))
    ax.imshow(rgba, origin="lower", extent=_extent(res.x, res.y), interpolation="nearest")


def _levels_cross(values: np.ndarray, level: float) -> bool:
    """Whether a contour at ``level`` exists (matplotlib warns when it does not)."""
    finite = values[np.isfinite(values)]
    return finite.size > 0 and finite.min() < level < finite.max()


def _draw_boundaries(ax, res: _Result, handles: list, wfw_colour: str = _WFW_LINE) -> None:
    """The WCW boundary (its 0/1 field at 1/2) and the WFW boundary (zero capacity margin)."""
    wcw = res.fields["wcw"].astype(float)
    if _levels_cross(wcw, 0.5):
        ax.contour(res.x, res.y, wcw, levels=[0.5], colors=_WCW_LINE, linewidths=1.2)
        handles.append(Line2D([], [], color=_WCW_LINE, lw=1.2, label="WCW boundary"))
    margin = res.fields[MARGIN_FIELD]
    if _levels_cross(margin, 0.0):
        ax.contour(
            res.x, res.y, np.ma.masked_invalid(margin), levels=[0.0], colors=wfw_colour, linewidths=1.2, linestyles="--"
        )
        handles.append(Line2D([], [], color=wfw_colour, lw=1.2, ls="--", label="WFW boundary (zero capacity margin)"))


def _centre(robot: Robot) -> tuple[float, float]:
    g = robot.grid
    return (g.x[0] + g.x[1]) / 2, (g.y[0] + g.y[1]) / 2


def _sample_pose(xs, ys, wcw, centre) -> tuple[float, float]:
    """The WCW grid point nearest ``centre``, or the centre itself when the WCW is empty."""
    iy, ix = np.nonzero(wcw)
    if iy.size == 0:
        return float(centre[0]), float(centre[1])
    d = (xs[ix] - centre[0]) ** 2 + (ys[iy] - centre[1]) ** 2
    k = int(np.argmin(d))
    return float(xs[ix[k]]), float(ys[iy[k]])


def _frame(robot: Robot):
    """The circle through every ground point about the grid centre, else the grid's frame."""
    cx, cy = _centre(robot)
    radii = [math.hypot(x - cx, y - cy) for x, y in robot.points.values()]
    r = max(radii)
    if r > 0 and max(radii) - min(radii) <= 1e-6 * r:
        return Circle((cx, cy), r, fill=False, color="0.25", lw=1.0, zorder=3)
    g = robot.grid
    return Rectangle((g.x[0], g.y[0]), g.x[1] - g.x[0], g.y[1] - g.y[0], fill=False, color="0.25", lw=1.0, zorder=3)


def _axes(ax, robot: Robot) -> None:
    g = robot.grid
    xs = [*g.x, *(p[0] for p in robot.points.values())]
    ys = [*g.y, *(p[1] for p in robot.points.values())]
    pad = 0.08 * max(max(xs) - min(xs), max(ys) - min(ys))
    ax.set_xlim(min(xs) - pad, max(xs) + pad)
    ax.set_ylim(min(ys) - pad, max(ys) + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def _draw_robot(ax, robot: Robot, pose: tuple[float, float], handles: list, *, light: bool = False) -> None:
    """Frame, ground points labelled, each cable's route through P in its own colour.

    Active segments are solid, passive ones (ground to ground) dashed; a square marks each
    cable's winch. ``light`` thins the cables so that a colour map stays readable under them.
    """
    ax.add_patch(_frame(robot))
    lw, alpha = (1.0, 0.85) if light else (1.6, 1.0)
    routes = [[pose if name == END_EFFECTOR else robot.points[name] for name in c.route] for c in robot.cables]
    sharing = _shared_segments(routes)
    for i, (cable, at) in enumerate(zip(robot.cables, routes, strict=True)):
        colour = _CABLE_COLOURS[i % len(_CABLE_COLOURS)]
        for (a, b), pa, pb in zip(cable.segments(), at[:-1], at[1:], strict=True):
            passive = END_EFFECTOR not in (a, b)
            # a segment that later cables share is drawn wider, so that it shows around theirs
            later = sum(j > i for j in sharing[_segment_key(pa, pb)])
            ax.plot(
                [pa[0], pb[0]],
                [pa[1], pb[1]],
                color=colour,
                lw=lw + 2.2 * later,
                alpha=alpha,
                ls=(0, (4, 2)) if passive else "-",
                zorder=4,
                solid_capstyle="round",
            )
        grounds = [n for n in cable.route if n != END_EFFECTOR]
        winch = cable.route[0] if cable.route[0] != END_EFFECTOR else grounds[-1]
        ax.plot(*robot.points[winch], marker="s", ms=7, color=colour, mec="black", mew=0.6, zorder=5)
        handles.append(
            Line2D([], [], color=colour, lw=1.6, marker="s", ms=5, label=f"cable {i + 1}: {'-'.join(cable.route)}")
        )
    _label_points(ax, robot)
    ax.plot(*pose, marker="o", ms=6, color="black", zorder=6)
    ax.annotate(END_EFFECTOR, pose, xytext=(5, 5), textcoords="offset points", fontsize=9, weight="bold", zorder=6)


def _segment_key(pa, pb) -> tuple:
    # rounded, so that coincident points named twice give one key
    ends = ((round(float(p[0]), 9), round(float(p[1]), 9)) for p in (pa, pb))
    return tuple(sorted(ends))


def _shared_segments(routes) -> dict[tuple, set[int]]:
    """Which cables run along each drawn segment (coincident ground points make cables overlap)."""
    out: dict[tuple, set[int]] = {}
    for i, at in enumerate(routes):
        for pa, pb in itertools.pairwise(at):
            out.setdefault(_segment_key(pa, pb), set()).add(i)
    return out


def _label_points(ax, robot: Robot) -> None:
    """A dot and a label outward from the centre for each place; coincident names share one."""
    together = {name: group for group in coincident_points(robot) for name in group}
    cx, cy = _centre(robot)
    done = set()
    for name, (x, y) in robot.points.items():
        if name in done:
            continue
        group = together.get(name, [name])
        done.update(group)
        ax.plot(x, y, marker="o", ms=4, color="black", zorder=5)
        dx, dy = x - cx, y - cy
        norm = math.hypot(dx, dy)
        ux, uy = (dx / norm, dy / norm) if norm > 0 else (0.0, 1.0)
        ha = "left" if ux > 0.35 else "right" if ux < -0.35 else "center"
        va = "bottom" if uy > 0.35 else "top" if uy < -0.35 else "center"
        ax.annotate(
            "=".join(group),
            (x, y),
            xytext=(9 * ux, 9 * uy),
            textcoords="offset points",
            ha=ha,
            va=va,
            fontsize=8,
            zorder=6,
            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.75},
        )


def _legend(fig: Figure, handles: list) -> None:
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=7, frameon=False)
