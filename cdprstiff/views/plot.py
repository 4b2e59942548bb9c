"""Figures of results and robots (matplotlib; imported only by the commands that draw).

A result of any class is drawn as 2-D views in the xy plane: a planar grid as one, a spatial
grid (nz, ny, nx) as a panel of z-slices, an orientation sweep (nphi, ny, nx) as a panel over
phi; ``where="z=0.5"`` (or ``"phi=deg(10)"``) picks the one slice nearest that value. Each
view has the robot drawn on top (a spatial robot projected onto the xy plane) at a pose said
in the figure. Units and descriptions come from the kernels' field specs.

This module lays the figures out; the parts are ``results`` (a result file's fields, their
specs and how each is drawn), ``slices`` (the 2-D views of a field), ``scales`` (colour
scales), ``panels`` (a field's views drawn on their axes), ``output`` (the image files) and
``drawing`` (the robot).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

from matplotlib.figure import Figure

from ..classes import class_of
from ..errors import CdprError, ResultFileError
from ..robot.schema import Robot
from .drawing import Pose, check_pose, default_orientation, draw_robot_2d, draw_robot_3d, robot_pose, set_limits
from .output import DPI, FORMATS, default_output, output_format, save_figure
from .panels import draw_field
from .results import TOTALS, field_kind, field_spec, load_result, result_fields
from .slices import MAX_PANELS, field_views, parse_slice

__all__ = [
    "DPI",
    "FORMATS",
    "MAX_PANELS",
    "TOTALS",
    "Pose",
    "default_output",
    "output_format",
    "paper_figures",
    "parse_pose",
    "parse_slice",
    "plot_result",
    "plot_robot",
    "result_fields",
    "result_figure",
    "robot_figure",
    "robot_pose",
    "robot_pose_at",
    "save_figure",
]

SIZE = (6.4, 6.0)  # one panel [in]: 960 x 900 px
PAIR_SIZE = (12.0, 5.6)  # two panels side by side [in]: 1800 x 840 px
PANEL_WIDTH = 3.6  # one panel of several [in]; its height follows the robot's aspect
COLUMNS = 3  # panels a row
PAPER_FIGURES = {
    "figure3": ("case1", ("wfw",)),
    "figure4": ("case4", ("wfw",)),
    "figure5": ("case1", ("lambda_min", "lambda_max")),
    "figure6": ("case1", ("ratio",)),
}


# ---------------------------------------------------------------- public


def parse_pose(text: str) -> tuple[float, ...]:
    """``"0.1,-0.2"`` or ``"0.1 -0.2 0.5"`` -> (0.1, -0.2(, 0.5)); expressions work (``cos(pi/4)``)."""
    from ..robot.expr import ExpressionError, evaluate

    parts = [p for p in (text.split(",") if "," in text else text.split()) if p.strip()]
    if len(parts) not in (2, 3):
        raise CdprError(f"--pose: give X,Y or X,Y,Z [m], such as --pose 0.1,-0.2; got {text!r}")
    try:
        return tuple(evaluate(p) for p in parts)
    except ExpressionError as exc:
        raise CdprError(f"--pose: {exc}") from None


def plot_result(
    result: Path,
    field: str = "lambda_min",
    out: Path | None = None,
    *,
    robot: bool = True,
    where: str | None = None,
    cable: int | None = None,
    vmin: float | None = None,
    vmax: float | None = None,
    log: bool = False,
    dpi: float = DPI,
    pose: tuple[float, ...] | None = None,
) -> Path:
    """Draw one field of a result file of any class into ``out`` (default: ``default_output``)
    and return the file written; the figure is ``result_figure``'s."""
    fmt = output_format(Path(out)) if out is not None else "png"
    fig = result_figure(
        result, field, robot=robot, where=where, cable=cable, vmin=vmin, vmax=vmax, log=log, dpi=dpi, pose=pose
    )
    out = Path(out) if out is not None else default_output(result, field, cable, where)
    return save_figure(fig, out, fmt, dpi=dpi)


def result_figure(
    result: Path,
    field: str = "lambda_min",
    *,
    robot: bool = True,
    where: str | None = None,
    cable: int | None = None,
    vmin: float | None = None,
    vmax: float | None = None,
    log: bool = False,
    dpi: float = DPI,
    pose: tuple[float, ...] | None = None,
) -> Figure:
    """One field of a result file of any class, with the robot on top, as a Figure.

    A stiffness field is drawn over its WCW only, with a colour bar in its units; 0/1 fields
    (``wcw``, ``wfw``, ``wcw_total``, ...) as filled regions; ``wfw_margin`` (and an LP's
    ``wfw_alpha``) on a diverging map about the WFW boundary (0, and alpha = 1). The WCW
    boundary and the WFW boundary (the zero contour of the capacity margin; alpha = 1 of the
    LP) are drawn on every field.

    Parameters
    ----------
    where : "AXIS=VALUE", optional
        One slice of a spatial grid (``z=0.8``) or an orientation sweep (``phi=deg(10)``), the
        nearest grid value; default: up to MAX_PANELS slices side by side.
    cable : int, optional
        Cable 1 ... n of a per-cable field (``tension``), over the slices of a spatial grid;
        default: one panel per cable, of a planar grid or of the one slice ``where`` (a spatial
        grid needs one of the two).
    vmin, vmax, log : colour scale limits and a logarithmic scale
    dpi : PNG pixels per inch
    pose : (x, y) or (x, y, z) [m], optional
        Where the robot is drawn (a spatial robot at the slice's z when only x, y are given);
        default: the WCW grid point nearest the centre of each view.
    """
    res = load_result(result, field)
    if pose is not None:
        check_pose(res.robot, pose)
    kind = field_kind(res, field)
    if kind in ("regions", "bits") and (vmin is not None or vmax is not None or log):
        option = "--log" if log else "--vmin/--vmax"
        raise CdprError(f"{option}: {field} is a 0/1 region field, drawn without a colour scale")
    if vmin is not None and vmax is not None and not vmin < vmax:
        raise CdprError(f"--vmin {vmin:g} must be below --vmax {vmax:g}")
    views = field_views(res, field, where, cable, pose)
    n = len(views)
    ncols = min(n, COLUMNS)
    nrows = -(-n // ncols)
    size = SIZE if n == 1 else _panels_size(res.robot, ncols, nrows)
    fig = Figure(figsize=size, dpi=dpi, layout="constrained")
    axes = list(fig.subplots(nrows, ncols, squeeze=False).ravel())
    for ax in axes[n:]:
        ax.set_visible(False)
    handles = draw_field(fig, axes[:n], res, views, field, kind, vmin=vmin, vmax=vmax, log=log, robot=robot)
    spec = field_spec(res, field)
    what = field + (f", cable {cable}" if cable is not None else "")
    description = _wrap(spec.long_name if spec else "", 80 if n > 1 else 64)
    if n == 1:
        head = f"{res.robot.name}: {what}" + (f" at {views[0].title}" if views[0].title else "")
        # a figure title: constrained layout keeps room for it above an equal-aspect axes
        fig.suptitle(head + (f"\n{description}" if description else ""), fontsize=9.5)
    else:
        fig.suptitle(f"{res.robot.name}: {what}" + (f"\n{description}" if description else ""), fontsize=10.5)
        for ax, view in zip(axes, views, strict=False):
            sub = view.pose.text() if robot else ""
            ax.set_title(view.title + (f"\n{sub}" if sub else ""), fontsize=8.5)
    _legend(fig, handles)
    return fig


def plot_robot(robot: Robot, out: Path, pose: Pose | None = None, *, dpi: float = DPI) -> Path:
    """Draw a robot of any class into ``out`` (``robot_figure``); returns the file written."""
    out = Path(out)
    fmt = output_format(out)
    return save_figure(robot_figure(robot, pose, dpi=dpi), out, fmt, dpi=dpi)


def robot_figure(robot: Robot, pose: Pose | None = None, *, dpi: float = DPI) -> Figure:
    """A robot of any class: its frame, labelled ground points, the grid, the platform at
    ``pose`` and every cable's route; a spatial robot in 3-D.

    ``pose`` default: the WCW point nearest the grid centre (``robot_pose``), said in the figure.
    """
    if pose is None:
        pose = robot_pose(robot)
    fig = Figure(figsize=SIZE, dpi=dpi, layout="constrained")
    handles: list = []
    if robot.dim == 3:
        ax = fig.add_subplot(projection="3d")
        draw_robot_3d(ax, robot, pose, handles)
    else:
        ax = fig.add_subplot()
        draw_robot_2d(ax, robot, pose, handles, grid_box=True)
        set_limits(ax, robot)
    title = robot.name + (f": {robot.description}" if robot.description else "")
    fig.suptitle(_wrap(title, 70), fontsize=10)
    _legend(fig, handles)
    return fig


def robot_pose_at(
    robot: Robot,
    position: tuple[float, ...] | None = None,
    *,
    phi: float | None = None,
    orientation: tuple[float, float, float] | None = None,
) -> Pose:
    """The pose ``show --plot`` draws: ``position`` (x, y) or (x, y, z) [m], ``phi`` [rad] of a
    planar rigid body or ``orientation`` (roll, pitch, yaw) [rad] of a spatial one, as given;
    what is not given from ``robot_pose`` (the position) or the sweep (the orientation)."""
    cls = robot.robot_class.replace("_", " ")
    if phi is not None and not class_of(robot).takes("phi"):
        raise CdprError(f"--phi is for planar rigid bodies; {robot.name} is a {cls}")
    if orientation is not None and not class_of(robot).takes("orientation"):
        raise CdprError(f"--orientation is for spatial rigid bodies; {robot.name} is a {cls}")
    angles = (phi,) if phi is not None else tuple(orientation) if orientation is not None else None
    check_pose(robot, position, angles)
    if position is not None and robot.dim == 3 and len(position) != 3:
        raise CdprError(f"--pose: {robot.name} is spatial: give X,Y,Z")
    if position is None:
        found = robot_pose(robot, angles)
        if angles is None:
            return found
        return Pose(found.position, found.orientation, found.how + " at this orientation")
    return Pose(tuple(position), angles if angles is not None else default_orientation(robot))


def paper_figures(results_dir: Path, out_dir: Path, fmt: str = "png", *, dpi: float = DPI) -> list[Path]:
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
    missing = [p for p in paths.values() if not p.is_file()]
    if missing:
        from ..run.files import why_missing

        why = why_missing(missing[0]) or "not a file"
        raise ResultFileError(f"{missing[0]}: {why}; sweep the paper's cases first (cdprstiff paper)")
    written = []
    for stem, (case, fields) in PAPER_FIGURES.items():
        number = stem.removeprefix("figure")
        fig = Figure(figsize=PAIR_SIZE if len(fields) > 1 else SIZE, dpi=dpi, layout="constrained")
        axes = fig.subplots(1, len(fields), squeeze=False)[0]
        for ax, name in zip(axes, fields, strict=True):
            res = load_result(paths[case], name)
            handles = draw_field(fig, [ax], res, field_views(res, name, None, None, None), name, field_kind(res, name))
            if len(fields) > 1:
                ax.set_title(_wrap(field_spec(res, name).long_name, 60), fontsize=9)
        title = {
            "wfw": f"robot, WCW and WFW of {case}",
            "lambda_min": f"minimum and maximum stiffness over the WCW of {case}",
            "ratio": f"ratio of minimum to maximum stiffness over the WCW of {case}",
        }[fields[0]]
        fig.suptitle(f"Figure {number}: {title}", fontsize=11 if len(fields) > 1 else 10)
        _legend(fig, handles)
        out_dir.mkdir(parents=True, exist_ok=True)
        written.append(save_figure(fig, out_dir / f"{stem}.{fmt}", fmt, dpi=dpi))
    return written


# ---------------------------------------------------------------- figure layout


def _panels_size(robot: Robot, ncols: int, nrows: int) -> tuple[float, float]:
    """Figure size [in] of nrows x ncols equal-aspect panels of the robot's view, with room
    for titles, a colour bar and the legend."""
    g = robot.grid
    xs = [*g.x, *(p[0] for p in robot.points.values())]
    ys = [*g.y, *(p[1] for p in robot.points.values())]
    aspect = (max(ys) - min(ys)) / max(max(xs) - min(xs), 1e-12)
    # the axes of a panel are about 0.6 in narrower than it (y label and ticks)
    height = (PANEL_WIDTH - 0.6) * min(max(aspect, 0.4), 1.6)
    return PANEL_WIDTH * ncols + 1.6, (height + 0.95) * nrows + 1.9


def _wrap(text: str, width: int) -> str:
    return "\n".join(textwrap.wrap(text, width, break_on_hyphens=False)) if text else ""


LEGEND_WIDTH = 52  # characters a legend label is wrapped at (two columns fit a single panel)


def _legend(fig: Figure, handles: list) -> None:
    for h in handles:
        h.set_label(
            "\n".join(textwrap.wrap(h.get_label(), LEGEND_WIDTH, subsequent_indent="  ", break_on_hyphens=False))
        )
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=7, frameon=False)
