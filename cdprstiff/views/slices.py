"""The 2-D views of a field in the xy plane: a planar grid as one, a spatial grid (nz, ny, nx)
as z-slices, an orientation sweep (nphi, ny, nx) as slices over phi, a per-cable field as one
view per cable; and the pose the robot is drawn at in each view."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import CdprError
from ..robot.schema import Robot
from .drawing import Pose, default_orientation, sample_position
from .results import TOTALS, Result

MAX_PANELS = 6  # slices drawn of a leading axis (z, phi) without --slice: evenly spaced, both ends


@dataclass
class View:
    """One panel: a 2-D slice of the fields in the xy plane, and where the robot is drawn."""

    x: np.ndarray
    y: np.ndarray
    data: dict[str, np.ndarray]  # "value" (what is drawn) and what the boundaries need, (ny, nx)
    pose: Pose
    title: str = ""  # "z = 0.85 m"; "" for the one view of a planar grid
    totals: bool = False  # a total-orientation field: its boundaries are the totals'
    notes: list[str] = field(default_factory=list)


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


def axis_units(axis: str) -> str:
    return "rad" if axis == "phi" else "m"


def axis_value(axis: str, value: float) -> str:
    if axis == "phi":
        return f"phi = {value:.4g} rad ({math.degrees(value):.3g} deg)"
    return f"{axis} = {value:.4g} m"


def pick_slices(res: Result, where: str | None, field: str) -> tuple[str | None, list[int], str]:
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
        unit = axis_units(name)
        raise CdprError(
            f"--slice: {name} = {value:g} {unit} is outside the grid's {name} range [{lo:g}, {hi:g}] {unit}"
        )
    k = int(np.argmin(np.abs(values - value)))
    note = "" if abs(values[k] - value) <= tol else f" (the grid value nearest {value:.4g} {axis_units(name)})"
    return name, [k], note


def field_views(
    res: Result, field: str, where: str | None, cable: int | None, pose: tuple[float, ...] | None
) -> list[View]:
    """The 2-D views of a field: one per slice of a leading axis, or per cable."""
    x, y = res.axes["x"], res.axes["y"]
    robot = res.robot
    if field in TOTALS:
        if cable is not None:
            raise CdprError(f"--cable: {field} has one value per pose, not one per cable")
        pick_slices(res, where, field)
        data = {"value": res.fields[field], **{t: res.fields[t] for t in TOTALS}}
        orientation = default_orientation(robot)
        return [
            View(
                x,
                y,
                data,
                panel_pose(robot, x, y, data["wcw_total"], pose, None, orientation, "every phi"),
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
    axis, indices, picked = pick_slices(res, where, field)
    if per_cable and cable is None and len(indices) > 1:
        raise CdprError(
            f"--cable: {field} has one value per cable; give --cable 1 ... {n_cables} (that cable's slices) "
            f"or --slice {axis}=VALUE (every cable at that slice)"
        )
    cables = [cable - 1] if cable is not None else list(range(n_cables)) if per_cable else [None]
    views = []
    for k in indices:
        take = (k,) if axis else ()
        data = {name: res.fields[name][take] for name in res.fields}
        at = float(res.axes[axis][k]) if axis else None
        z = at if axis == "z" else None
        orientation = (at,) if axis == "phi" else default_orientation(robot)
        view_pose = panel_pose(robot, x, y, data["wcw"], pose, z, orientation, "slice" if axis else "grid")
        title = axis_value(axis, at) + picked if axis else ""
        for c in cables:
            value = values[take] if c is None else values[take][..., c]
            label = title
            if c is not None and cable is None:
                route = "-".join(robot.cables[c].route)
                label = f"cable {c + 1}: {route}" + (f", {title}" if title else "")
            views.append(View(x, y, {**data, "value": value}, view_pose, label))
    return views


def panel_pose(robot: Robot, x, y, inside, given, z, orientation, what: str) -> Pose:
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
