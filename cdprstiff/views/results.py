"""What a figure needs of a result file of any class: its robot, axes and the fields it holds,
described by the kernels' field specs (``option_specs`` of its class and sweep options), and
how each field is drawn."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ResultFileError
from ..kernels.specs import STIFFNESS_FIELDS, FieldSpec
from ..robot.schema import Robot, parse_robot

MARGIN_FIELD = "wfw_margin"
ALPHA_FIELD = "wfw_alpha"
TOTALS = ("wcw_total", "wfw_total")  # (ny, nx) fields of an orientation sweep
# The file's own description of the totals (``run.store`` writes these), the other fields' are
# the kernels' specs.
TOTAL_SPECS = {
    "wcw_total": FieldSpec(np.uint8, "1", "1 where the pose is in the wrench-closure workspace for every sampled phi"),
    "wfw_total": FieldSpec(np.uint8, "1", "1 where the pose is in the wrench-feasible workspace for every sampled phi"),
}


@dataclass
class Result:
    """What a figure needs of a result file: the robot, its axes (slowest first), some fields."""

    path: Path
    robot: Robot
    axes: dict[str, np.ndarray]
    fields: dict[str, np.ndarray]
    names: tuple[str, ...]  # every field of the file
    lp: bool  # the WFW of an LP sweep (wfw_alpha >= 1)
    specs: dict[str, FieldSpec] = field(default_factory=dict)  # units and description of every field of the file

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(v.size for v in self.axes.values())

    @property
    def lead(self) -> tuple[str, ...]:
        """The axes before y and x: () planar, ("z",) spatial, ("phi",) an orientation sweep."""
        return tuple(self.axes)[:-2]


def result_fields(result: Path) -> dict[str, FieldSpec]:
    """The fields of a result file of any class that ``plot_result`` draws, in storage order:
    name -> spec (units, description; ``extra`` is ``(n,)`` for ``tension``, one value per cable)."""
    from ..run import store

    result = Path(result)
    robot = parse_robot(store.read_robot_yaml(result), f"{result} (robot_yaml)")
    return file_specs(result, robot, tuple(store.read_fields(result, ())))[0]


def file_specs(path: Path, robot: Robot, axes: tuple[str, ...]) -> tuple[dict[str, FieldSpec], bool]:
    """The fields a result file holds, name -> spec (the kernels' ``option_specs`` of its class
    and sweep options, the same for every class; the orientation totals of a phi sweep), and
    whether its WFW is an LP's."""
    from ..kernels.fields import option_specs
    from ..options import recorded_compute
    from ..run import store

    try:  # the options are root attributes; a file whose summary is damaged still draws
        attrs = store.read_summary(path)
    except ResultFileError:
        attrs = {}
    method, model = attrs.get("wfw_method", "exact"), attrs.get("model", "elastic")
    # the file's options as it names them (text, not options given to check)
    compute = recorded_compute(model, method)
    specs = option_specs(compute, robot.n_cables, robot.robot_class)
    if "phi" in axes:
        specs.update(TOTAL_SPECS)
    return specs, method == "lp"


def load_result(path: Path, field: str) -> Result:
    """The robot, the axes and the fields a figure of ``field`` needs of a result file;
    ResultFileError for a field the file has not (naming the fields it has)."""
    from ..run import store

    path = Path(path)
    robot = parse_robot(store.read_robot_yaml(path), f"{path} (robot_yaml)")
    axes = store.read_fields(path, ())
    specs, lp = file_specs(path, robot, tuple(axes))
    names = tuple(specs)
    if field in axes or field == "cable":
        raise ResultFileError(f"{path}: {field!r} is not a field on the grid (it is an axis)")
    if field not in names:
        hint = f" ({WHO_HAS[field]})" if field in WHO_HAS else ""
        raise ResultFileError(f"{path}: no field {field!r}{hint}; the fields of this file are {', '.join(names)}")
    if field in TOTALS:
        need = TOTALS
    else:
        need = (field, "wcw", MARGIN_FIELD, *((ALPHA_FIELD,) if lp and field in ("wfw", ALPHA_FIELD) else ()))
    data = store.read_fields(path, tuple(dict.fromkeys(need)))
    res = Result(path, robot, {a: data[a] for a in axes}, {n: data[n] for n in need}, names, lp, specs)
    grid = res.shape if field not in TOTALS else res.shape[-2:]
    got = res.fields[field].shape
    if got != (*grid, *specs[field].extra):  # tension: (..., n cables)
        raise ResultFileError(f"{path}: {field!r} is not a field on the grid (shape {got}, the grid's {grid})")
    return res


# Which results have a field, for the message when a file has not
WHO_HAS = {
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


def field_spec(res: Result, name: str) -> FieldSpec | None:
    return res.specs.get(name)


def field_kind(res: Result, field: str) -> str:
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
