"""Figures of results and robots (matplotlib; imported only by the commands that draw).

A result of any class is drawn as 2-D views in the xy plane: a planar grid as one, a spatial
grid (nz, ny, nx) as a panel of z-slices, an orientation sweep (nphi, ny, nx) as a panel over
phi; ``where="z=0.5"`` (or ``"phi=deg(10)"``) picks the one slice nearest that value. Each
view has the robot drawn on top (a spatial robot projected onto the xy plane) at a pose said
in the figure. Units and descriptions come from the kernels' field specs.
"""

from __future__ import annotations

import math
import os
import textwrap
from contextlib import suppress
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib import colors as mcolors
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import FuncFormatter, MaxNLocator

from ..errors import CdprError, ResultFileError
from ..kernels.registry import class_of
from ..kernels.specs import STIFFNESS_FIELDS, FieldSpec, field_specs
from ..robot.schema import Robot, parse_robot
from .drawing import (
    Pose,
    check_pose,
    default_orientation,
    draw_robot_2d,
    draw_robot_3d,
    robot_pose,
    sample_position,
    set_limits,
)

__all__ = [
    "DPI",
    "FORMATS",
    "Pose",
    "default_output",
    "output_format",
    "paper_figures",
    "parse_pose",
    "parse_slice",
    "plot_result",
    "plot_robot",
    "result_figure",
    "robot_figure",
    "robot_pose",
    "robot_pose_at",
    "save_figure",
]

FORMATS = ("png", "pdf", "svg")
DPI = 150  # PNG pixels per inch; PDF and SVG sizes are in points (72 per inch)
SIZE = (6.4, 6.0)  # one panel [in]: 960 x 900 px
PAIR_SIZE = (12.0, 5.6)  # two panels side by side [in]: 1800 x 840 px
PANEL_WIDTH = 3.6  # one panel of several [in]; its height follows the robot's aspect
COLUMNS = 3  # panels a row
MAX_PANELS = 6  # slices drawn of a leading axis (z, phi) without --slice: evenly spaced, both ends
MARGIN_FIELD = "wfw_margin"
ALPHA_FIELD = "wfw_alpha"
TOTALS = ("wcw_total", "wfw_total")  # (ny, nx) fields of an orientation sweep
# The file's own description of the totals (``run.store`` writes these), the other fields' are
# the kernels' specs.
_TOTAL_SPECS = {
    "wcw_total": FieldSpec(np.uint8, "1", "1 where the pose is in the wrench-closure workspace for every sampled phi"),
    "wfw_total": FieldSpec(np.uint8, "1", "1 where the pose is in the wrench-feasible workspace for every sampled phi"),
}
# Symbols for colour-bar labels (cosmetic; the units and descriptions are the specs')
_SYMBOLS = {
    "lambda_min": r"$\lambda_{\min}$",
    "lambda_mid": r"$\lambda_{\mathrm{mid}}$",
    "lambda_max": r"$\lambda_{\max}$",
    "ratio": r"$\lambda_{\min} / \lambda_{\max}$",
    "wfw_margin": "capacity margin",
    "wfw_alpha": r"LP scale $\alpha$",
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
_LP_LINE = "#1a9850"
_INFEASIBLE = "#bdbdbd"
_UNSOLVED = ("#4d4d4d", "#8c510a")  # bit 1 (the LP), bit 2 (the QP)


@dataclass
class _Result:
    """What a figure needs of a result file: the robot, its axes (slowest first), some fields."""

    path: Path
    robot: Robot
    axes: dict[str, np.ndarray]
    fields: dict[str, np.ndarray]
    names: tuple[str, ...]  # every field of the file
    lp: bool  # the WFW of an LP sweep (wfw_alpha >= 1)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(v.size for v in self.axes.values())

    @property
    def lead(self) -> tuple[str, ...]:
        """The axes before y and x: () planar, ("z",) spatial, ("phi",) an orientation sweep."""
        return tuple(self.axes)[:-2]


@dataclass
class _View:
    """One panel: a 2-D slice of the fields in the xy plane, and where the robot is drawn."""

    x: np.ndarray
    y: np.ndarray
    data: dict[str, np.ndarray]  # "value" (what is drawn) and what the boundaries need, (ny, nx)
    pose: Pose
    title: str = ""  # "z = 0.85 m"; "" for the one view of a planar grid
    totals: bool = False  # a total-orientation field: its boundaries are the totals'
    notes: list[str] = field(default_factory=list)


# ---------------------------------------------------------------- public


def output_format(out: Path) -> str:
    """The image format named by ``out``'s suffix: png, pdf or svg."""
    fmt = Path(out).suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise CdprError(f"{out}: unknown image format {Path(out).suffix or '(no suffix)'!r}; use .png, .pdf or .svg")
    return fmt


def default_output(result: Path, field: str, cable: int | None = None, where: str | None = None) -> Path:
    """``results/case1.h5`` and ``lambda_min`` -> ``results/case1_lambda_min.png``; a cable
    and a slice add ``_cable2``, ``_z0.8``."""
    result = Path(result)
    parts = [result.stem, field]
    if cable is not None:
        parts.append(f"cable{cable}")
    if where:
        parts.append(where.replace("=", "").replace(" ", "").replace("/", "_").replace("*", ""))
    return result.with_name("_".join(parts) + ".png")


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


def parse_slice(text: str) -> tuple[str, float]:
    """``"z=0.8"`` -> ("z", 0.8); ``"phi=deg(10)"`` -> ("phi", 0.1745...)."""
    from ..robot.expr import ExpressionError, evaluate

    name, eq, value = text.partition("=")
    name = name.strip()
    if not eq or not name or not value.strip():
        raise CdprError(f"--slice: give AXIS=VALUE, such as z=0.5 or phi=deg(10); got {text!r}")
    try:
        return name, evaluate(value)
    except ExpressionError as exc:
        raise CdprError(f"--slice: {exc}") from None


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
        Cable 1 ... n of a per-cable field (``tension``); default: one panel per cable.
    vmin, vmax, log : colour scale limits and a logarithmic scale
    dpi : PNG pixels per inch
    pose : (x, y) or (x, y, z) [m], optional
        Where the robot is drawn (a spatial robot at the slice's z when only x, y are given);
        default: the WCW grid point nearest the centre of each view.
    """
    res = _load(result, field)
    if pose is not None:
        check_pose(res.robot, pose)
    kind = _kind(res, field)
    if kind in ("regions", "bits") and (vmin is not None or vmax is not None or log):
        option = "--log" if log else "--vmin/--vmax"
        raise CdprError(f"{option}: {field} is a 0/1 region field, drawn without a colour scale")
    if vmin is not None and vmax is not None and not vmin < vmax:
        raise CdprError(f"--vmin {vmin:g} must be below --vmax {vmax:g}")
    views = _views(res, field, where, cable, pose)
    n = len(views)
    ncols = min(n, COLUMNS)
    nrows = -(-n // ncols)
    size = SIZE if n == 1 else _panels_size(res.robot, ncols, nrows)
    fig = Figure(figsize=size, dpi=dpi, layout="constrained")
    axes = list(fig.subplots(nrows, ncols, squeeze=False).ravel())
    for ax in axes[n:]:
        ax.set_visible(False)
    handles = _draw_field(fig, axes[:n], res, views, field, kind, vmin=vmin, vmax=vmax, log=log, robot=robot)
    spec = _spec(res, field)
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
            res = _load(paths[case], name)
            handles = _draw_field(fig, [ax], res, _views(res, name, None, None, None), name, _kind(res, name))
            if len(fields) > 1:
                ax.set_title(_wrap(_spec(res, name).long_name, 60), fontsize=9)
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


def save_figure(fig: Figure, out: Path, fmt: str, dpi: float = DPI) -> Path:
    """Write the figure (``fmt`` png, pdf or svg) into a temporary file that is moved into
    place only when whole."""
    out = Path(out)
    if out.is_dir():
        raise CdprError(f"{out}: is a directory; give a file name")
    tmp = out.with_name(out.name + ".partial")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(tmp, format=fmt, dpi=dpi, metadata=_metadata(fmt))
        os.replace(tmp, out)
    except OSError as exc:
        raise CdprError(f"{out}: cannot write: {exc.strerror or exc}") from None
    finally:
        with suppress(OSError):  # a directory in its way, a read-only directory: said above
            tmp.unlink(missing_ok=True)
    return out


def _metadata(fmt: str) -> dict:
    # no creation date: the same result gives the same file
    return {"png": {"Software": "cdprstiff"}, "pdf": {"CreationDate": None}, "svg": {"Date": None}}[fmt]


# ---------------------------------------------------------------- loading


def _file_fields(path: Path, robot: Robot, axes: tuple[str, ...]) -> tuple[tuple[str, ...], bool]:
    """The fields a result file holds (from its class and sweep options) and whether its WFW
    is an LP's."""
    from ..kernels.fields import Options
    from ..run import store

    try:  # the options are root attributes; a file whose summary is damaged still draws
        attrs = store.read_summary(path)
    except ResultFileError:
        attrs = {}
    method, model = attrs.get("wfw_method", "exact"), attrs.get("model", "elastic")
    names = list(Options(wfw_method=method, model=model).specs(robot.n_cables, robot.robot_class))
    if "phi" in axes:
        names += TOTALS
    return tuple(names), method == "lp"


def _load(path: Path, field: str) -> _Result:
    from ..run import store

    path = Path(path)
    robot = parse_robot(store.read_robot_yaml(path), f"{path} (robot_yaml)")
    axes = store.read_fields(path, ())
    names, lp = _file_fields(path, robot, tuple(axes))
    if field in axes or field == "cable":
        raise ResultFileError(f"{path}: {field!r} is not a field on the grid (it is an axis)")
    if field not in names:
        hint = f" ({_WHO_HAS[field]})" if field in _WHO_HAS else ""
        raise ResultFileError(f"{path}: no field {field!r}{hint}; the fields of this file are {', '.join(names)}")
    if field in TOTALS:
        need = TOTALS
    else:
        need = (field, "wcw", MARGIN_FIELD, *((ALPHA_FIELD,) if lp and field in ("wfw", ALPHA_FIELD) else ()))
    data = store.read_fields(path, tuple(dict.fromkeys(need)))
    res = _Result(path, robot, {a: data[a] for a in axes}, {n: data[n] for n in need}, names, lp)
    grid = res.shape if field not in TOTALS else res.shape[-2:]
    got = res.fields[field].shape
    if got != grid and not (field == "tension" and got[:-1] == grid):
        raise ResultFileError(f"{path}: {field!r} is not a field on the grid (shape {got}, the grid's {grid})")
    return res


# Which results have a field, for the message when a file has not
_WHO_HAS = {
    "lambda_mid": "spatial robots have it",
    "rot": "planar rigid bodies have it",
    "rot_min": "spatial rigid bodies have it",
    "rot_max": "spatial rigid bodies have it",
    "wcw_total": "orientation sweeps (grid.phi) have it",
    "wfw_total": "orientation sweeps (grid.phi) have it",
    "tension": "sweeps with --model full have it",
    "tension_feasible": "sweeps with --model full have it",
    "wfw_alpha": "sweeps with --wfw-method lp have it",
    "unsolved": "sweeps with --model full or --wfw-method lp have it",
}


def _spec(res: _Result, name: str) -> FieldSpec | None:
    from ..kernels.fields import OPTION_SPECS

    return {**field_specs(res.robot.robot_class), **OPTION_SPECS, **_TOTAL_SPECS}.get(name)


def _kind(res: _Result, field: str) -> str:
    """How a field is drawn: ``regions`` (0/1), ``bits`` (``unsolved``), ``margin``, ``alpha``,
    ``stiffness`` (over the WCW only) or ``values`` (where finite)."""
    if field == MARGIN_FIELD:
        return "margin"
    if field == ALPHA_FIELD:
        return "alpha"
    if field == "unsolved":
        return "bits"
    if np.issubdtype(res.fields[field].dtype, np.integer):
        return "regions"
    if field in STIFFNESS_FIELDS[res.robot.robot_class]:
        return "stiffness"
    return "values"


# ---------------------------------------------------------------- views: slices of a result


def _units(axis: str) -> str:
    return "rad" if axis == "phi" else "m"


def _axis_value(axis: str, value: float) -> str:
    if axis == "phi":
        return f"phi = {value:.4g} rad ({math.degrees(value):.3g} deg)"
    return f"{axis} = {value:.4g} m"


def _pick(res: _Result, where: str | None, field: str) -> tuple[str | None, list[int], str]:
    """The leading axis and the indices of the slices to draw, and a note on a picked slice."""
    lead = res.lead
    if where is None:
        if not lead:
            return None, [0], ""
        axis = lead[0]
        n = res.axes[axis].size
        count = min(n, MAX_PANELS)
        return axis, sorted({round(float(v)) for v in np.linspace(0, n - 1, count)}), ""
    name, value = parse_slice(where)
    if field in TOTALS:
        raise CdprError(f"--slice: {field} holds every phi at once; it has no slices")
    if not lead:
        axes = ", ".join(res.axes)
        raise CdprError(f"--slice: {res.path} is a planar grid (axes {axes}); there is nothing to slice")
    if name not in lead:
        raise CdprError(f"--slice: {res.path} has no axis {name!r} to slice; its slices are along {lead[0]}")
    values = res.axes[name]
    lo, hi = float(values.min()), float(values.max())
    tol = 1e-9 * max(hi - lo, 1.0)
    if not lo - tol <= value <= hi + tol:
        unit = _units(name)
        raise CdprError(
            f"--slice: {name} = {value:g} {unit} is outside the grid's {name} range [{lo:g}, {hi:g}] {unit}"
        )
    k = int(np.argmin(np.abs(values - value)))
    note = "" if abs(values[k] - value) <= tol else f" (the grid value nearest {value:.4g} {_units(name)})"
    return name, [k], note


def _views(
    res: _Result, field: str, where: str | None, cable: int | None, pose: tuple[float, ...] | None
) -> list[_View]:
    """The 2-D views of a field: one per slice of a leading axis, or per cable."""
    x, y = res.axes["x"], res.axes["y"]
    robot = res.robot
    if field in TOTALS:
        if cable is not None:
            raise CdprError(f"--cable: {field} has one value per pose, not one per cable")
        _pick(res, where, field)
        data = {"value": res.fields[field], **{t: res.fields[t] for t in TOTALS}}
        orientation = default_orientation(robot)
        return [
            _View(
                x,
                y,
                data,
                _view_pose(robot, x, y, data["wcw_total"], pose, None, orientation, "every phi"),
                totals=True,
            )
        ]
    values = res.fields[field]
    per_cable = values.ndim == len(res.shape) + 1
    n_cables = values.shape[-1] if per_cable else 0
    if cable is not None and not per_cable:
        raise CdprError(f"--cable: {field} has one value per pose; --cable is for per-cable fields (tension)")
    if cable is not None and not 1 <= cable <= n_cables:
        raise CdprError(f"--cable: {res.robot.name} has cables 1 ... {n_cables}, not {cable}")
    axis, indices, picked = _pick(res, where, field)
    if per_cable and cable is None and len(indices) > 1:
        raise CdprError(f"--cable: {field} has one value per cable; give --cable 1 ... {n_cables} (or --slice)")
    cables = [cable - 1] if cable is not None else list(range(n_cables)) if per_cable else [None]
    views = []
    for k in indices:
        take = (k,) if axis else ()
        data = {name: res.fields[name][take] for name in res.fields}
        at = float(res.axes[axis][k]) if axis else None
        z = at if axis == "z" else None
        orientation = (at,) if axis == "phi" else default_orientation(robot)
        view_pose = _view_pose(robot, x, y, data["wcw"], pose, z, orientation, "slice" if axis else "grid")
        title = _axis_value(axis, at) + picked if axis else ""
        for c in cables:
            value = values[take] if c is None else values[take][..., c]
            label = title
            if c is not None and cable is None:
                route = "-".join(robot.cables[c].route)
                label = f"cable {c + 1}: {route}" + (f", {title}" if title else "")
            views.append(_View(x, y, {**data, "value": value}, view_pose, label))
    return views


def _view_pose(robot: Robot, x, y, inside, given, z, orientation, what: str) -> Pose:
    """Where the robot is drawn in a view: as given (at the slice's z when only x, y are), else
    the WCW grid point nearest the view's centre."""
    if given is not None:
        position = tuple(given) if len(given) == robot.dim else (*given, z)
        return Pose(position, orientation)
    centre = ((x[0] + x[-1]) / 2, (y[0] + y[-1]) / 2)
    found = sample_position(x, y, inside, centre)
    tail = (z,) if robot.dim == 3 else ()
    where = "slice" if what == "slice" else "grid"
    if found is None:
        return Pose((*centre, *tail), orientation, f"the {where} centre (no grid point is in the WCW)")
    inside = "in the WCW for every phi" if what == "every phi" else "in the WCW"
    return Pose((*found, *tail), orientation, f"the grid point {inside} nearest the {where} centre")


# ---------------------------------------------------------------- drawing a field


def _draw_field(
    fig: Figure,
    axes: list,
    res: _Result,
    views: list[_View],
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
        scale = _Scale.of(res, views, field, kind, vmin, vmax, log)
        image = None
        for ax, view in zip(axes, views, strict=True):
            image = _draw_values(ax, view, scale) or image
        if image is not None:
            bar = fig.colorbar(image, ax=axes, shrink=0.8 if len(axes) == 1 else 0.6, extend=scale.extend)
            spec = _spec(res, field)
            units = spec.units if spec else ""
            label = _SYMBOLS.get(field, field) + ("" if units in ("", "1") else f" [{units}]")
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


def _draw_regions(ax, view: _View, layers) -> None:
    rgba = np.zeros((*view.data["value"].shape, 4))
    for name, colour, _label in layers:
        rgba[_mask(view.data, name)] = mcolors.to_rgba(colour)
    ax.imshow(rgba, origin="lower", extent=_extent(view.x, view.y), interpolation="nearest")


@dataclass
class _Scale:
    """One colour scale for every view of a field."""

    kind: str
    cmap: str
    norm: mcolors.Normalize
    extend: str = "neither"
    ticks: np.ndarray | None = None
    label_tail: str = ""
    infeasible: bool = False  # an LP's alpha = -inf somewhere

    @classmethod
    def of(cls, res: _Result, views: list[_View], field: str, kind: str, vmin, vmax, log: bool) -> _Scale:
        shown = [_shown(view, kind) for view in views]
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
            return cls(kind, "viridis", mcolors.LogNorm(*_span(a, b, log=True)), ext, infeasible=infeasible)
        if kind in ("margin", "alpha"):
            centre = 0.0 if kind == "margin" else 1.0
            norm = _diverging(a, b, centre)
            tail = ", >= 0 in the WFW" if kind == "margin" else ", >= 1 in the WFW"
            return cls(kind, "RdBu", norm, ext, _diverging_ticks(norm, centre), tail, infeasible)
        return cls(kind, "viridis", mcolors.Normalize(*_span(a, b)), ext)


def _shown(view: _View, kind: str) -> np.ndarray:
    """The values a view shows: a stiffness over the WCW only, the rest where finite."""
    values = view.data["value"].astype(float)
    if kind == "stiffness":
        values = np.where(view.data["wcw"].astype(bool), values, np.nan)
    return np.where(np.isfinite(values), values, np.nan)


def _span(lo: float, hi: float, log: bool = False) -> tuple[float, float]:
    """Colour limits: a constant field gets a small range about its value."""
    if hi > lo:
        return lo, hi
    if log:
        return lo / 1.1, hi * 1.1
    pad = 0.01 * abs(lo) or 1.0
    return lo - pad, hi + pad


def _diverging(lo: float, hi: float, centre: float) -> mcolors.Normalize:
    """White at ``centre``; each side stretched to its own end, so that both keep their contrast."""
    if lo < centre < hi:
        return mcolors.TwoSlopeNorm(centre, lo, hi)
    # one side only: still white at the centre, so that the colour tells the side
    half = max(abs(lo - centre), abs(hi - centre)) or 1.0
    return mcolors.Normalize(centre - half, centre + half)


def _diverging_ticks(norm: mcolors.Normalize, centre: float) -> np.ndarray:
    """Ticks on both sides of the centre of a diverging scale: a few nice values on each."""
    lo, hi = float(norm.vmin), float(norm.vmax)
    ticks = [centre]
    for a, b in ((lo, centre), (centre, hi)):
        if b > a:
            t = MaxNLocator(nbins=4, steps=[1, 2, 2.5, 5, 10]).tick_values(a, b)
            ticks += [v for v in t if a - 1e-12 * (b - a) <= v <= b + 1e-12 * (b - a)]
    return np.unique(np.round(ticks, 12))


def _draw_values(ax, view: _View, scale: _Scale):
    """A field on the grid, one pixel per grid point, NaN left blank; None when nothing shows."""
    shown = _shown(view, scale.kind)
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


def _draw_boundaries(ax, view: _View, res: _Result, field: str, kind: str) -> list:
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
