"""Changed copies of a robot without writing YAML by hand: ``Robot.replace`` and ``Robot.to_yaml``.

A robot is written back as a complete robot file (``to_mapping``: every value explicit, the
numbers exactly, so that parsing it gives the same robot), the changes are applied to that
mapping, and the result is validated by ``validate.robot_fields``, the same checks and
messages as a robot file. The changed robot keeps the generated text as its ``source``, which
is what a result file records (``robot_yaml``) and what ``--resume`` compares.

This module sits below the robot model (``model.Robot``'s methods call it): it takes a robot
by its attributes and gives back the fields of the changed one, which ``Robot.replace`` makes
into a Robot.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import yaml

from ..errors import RobotFileError
from .limits import MAX_DEPTH, digits
from .parts import Cable, Grid
from .validate import robot_fields

CHANGES = (
    "name",
    "description",
    "points",
    "platform",
    "cables",
    "cable",
    "tension",
    "force",
    "moment",
    "orientation",
    "grid",
)
# the order of a robot file's top-level keys
TOP_ORDER = (
    "name",
    "description",
    "points",
    "platform",
    "cables",
    "cable",
    "tension",
    "force",
    "moment",
    "orientation",
    "grid",
)


def _numbers(values) -> list[float]:
    return [float(v) for v in values]


def grid_mapping(grid: Grid) -> dict[str, Any]:
    """A grid as the ``grid:`` mapping of a robot file (ranges and every count explicit)."""
    out: dict[str, Any] = {"x": _numbers(grid.x), "y": _numbers(grid.y)}
    if grid.z is not None:
        out["z"] = _numbers(grid.z)
    if grid.phi is not None:
        out["phi"] = _numbers(grid.phi)
    out["nx"], out["ny"] = grid.nx, grid.ny
    if grid.z is not None:
        out["nz"] = grid.nz
    if grid.phi is not None:
        out["nphi"] = grid.nphi
    return out


def to_mapping(robot: Any) -> dict[str, Any]:
    """The robot (a ``model.Robot``) as the mapping of a robot file: every value explicit,
    numbers as floats.

    Material and tension data shared by every cable are written once (``cable:``,
    ``tension:``), the rest per cable. ``parse_robot(yaml.safe_dump(to_mapping(r)))`` is ``r``
    (except ``source`` and ``path``).
    """
    out: dict[str, Any] = {"name": robot.name}
    if robot.description:
        out["description"] = robot.description
    out["points"] = {name: _numbers(xy) for name, xy in robot.points.items()}
    if robot.rigid:
        out["platform"] = {name: _numbers(xy) for name, xy in robot.platform.items()}
    same_material = len({(c.E, c.A) for c in robot.cables}) == 1
    same_tension = len({(c.tmin, c.tmax) for c in robot.cables}) == 1
    cables: list[Any] = []
    for c in robot.cables:
        item: dict[str, Any] = {"route": list(c.route)}
        if not same_material:
            item.update(E=float(c.E), A=float(c.A))
        if not same_tension:
            item["tension"] = {"min": float(c.tmin), "max": float(c.tmax)}
        cables.append(item if len(item) > 1 else item["route"])
    out["cables"] = cables
    first = robot.cables[0]
    if same_material:
        out["cable"] = {"E": float(first.E), "A": float(first.A)}
    if same_tension:
        out["tension"] = {"min": float(first.tmin), "max": float(first.tmax)}
    out["force"] = {"radius": float(robot.force_radius), "center": _numbers(robot.force_center)}
    if robot.rigid:
        out["moment"] = {"radius": float(robot.moment_radius), "center": _numbers(robot.moment_center)}
        if robot.grid.phi is None:
            out["orientation"] = _numbers(robot.orientation)
    out["grid"] = grid_mapping(robot.grid)
    return out


def cable_mapping(cable: Cable) -> dict[str, Any]:
    """One cable as the mapping of a robot file's ``cables:`` entry, every value explicit."""
    return {
        "route": list(cable.route),
        "E": float(cable.E),
        "A": float(cable.A),
        "tension": {"min": float(cable.tmin), "max": float(cable.tmax)},
    }


def _empty(value: Any) -> bool:
    return isinstance(value, Sequence) and not isinstance(value, str) and len(value) == 0


def dump(mapping: Mapping[str, Any], path: str = "<mapping>") -> str:
    """A robot mapping as YAML text (keys in order, short lists inline); ``path`` names the
    mapping in a RobotFileError for a value YAML cannot hold (an object, a mapping inside itself)."""
    order = {key: i for i, key in enumerate(TOP_ORDER)}
    ordered = dict(sorted(mapping.items(), key=lambda kv: order.get(str(kv[0]), len(order))))
    plain = _plain(ordered, path, "", 0)
    return yaml.safe_dump(plain, sort_keys=False, default_flow_style=None, allow_unicode=True, width=100)


_SCALARS = (str, int, float, bool, type(None))


def _plain(value: Any, path: str, key: str, depth: int) -> Any:
    """Plain YAML-safe containers and scalars (tuples, other sequences and numpy values
    included); ``key`` is the dotted path of ``value`` for messages."""
    if depth > MAX_DEPTH:
        top = key.split(".")[0].split("[")[0]
        raise RobotFileError(path, top or None, f"nested more than {MAX_DEPTH} levels deep (a mapping inside itself?)")
    if hasattr(value, "tolist") and type(value) not in _SCALARS:  # a numpy array or scalar (np.float64 too)
        value = value.tolist()
    if isinstance(value, int) and not isinstance(value, bool) and abs(value).bit_length() > 1100:
        # beyond any float, and beyond what str() may convert
        raise RobotFileError(path, key or None, f"an integer of {digits(value)} digits is too large")
    if isinstance(value, Mapping):
        return {str(k): _plain(v, path, f"{key}.{k}" if key else str(k), depth + 1) for k, v in value.items()}
    if isinstance(value, _SCALARS):  # a subclass (an IntEnum, a str Enum) as its plain value
        return value if type(value) in _SCALARS else next(t(value) for t in _SCALARS if isinstance(value, t))
    if isinstance(value, Sequence) and not isinstance(value, bytes | bytearray):
        return [_plain(v, path, f"{key}[{i}]", depth + 1) for i, v in enumerate(value)]
    if hasattr(value, "item"):  # a scalar of another array library
        return _plain(value.item(), path, key, depth + 1)
    raise RobotFileError(
        path, key or None, f"expected a number, text, a list or a mapping, got {type(value).__name__} {value!r:.40}"
    )


def _merged(base: Any, change: Any) -> Any:
    """``change`` merged into the mapping ``base`` (one level), or ``change`` itself."""
    if isinstance(base, dict) and isinstance(change, Mapping):
        return {**base, **change}
    return change


def _pair(value: Any, lo: str, hi: str) -> Any:
    """(a, b) as {lo: a, hi: b}; a mapping as it is."""
    if isinstance(value, Sequence) and not isinstance(value, str | Mapping) and len(value) == 2:
        return {lo: value[0], hi: value[1]}
    return value


def _explicit_cables(data: dict[str, Any]) -> list[dict[str, Any]]:
    """Every cable as a mapping with its own E, A and tension (the shared ones folded in)."""
    shared_cable = data.pop("cable", {})
    shared_tension = data.pop("tension", {})
    out = []
    for item in data["cables"]:
        c = dict(item) if isinstance(item, dict) else {"route": item}
        c.setdefault("E", shared_cable.get("E"))
        c.setdefault("A", shared_cable.get("A"))
        c["tension"] = {**shared_tension, **c.get("tension", {})}
        out.append(c)
    return out


def _folded(cables: list[dict[str, Any]]) -> dict[str, Any]:
    """``cables:`` with the material and tension data every cable shares moved to ``cable:``
    and ``tension:`` (so that a message names ``tension``, not ``cables[0].tension``)."""
    out: dict[str, Any] = {}
    shared_cable = {k: cables[0].get(k) for k in ("E", "A")} if cables else {}
    if cables and all({k: c.get(k) for k in ("E", "A")} == shared_cable for c in cables):
        out["cable"] = shared_cable
        cables = [{k: v for k, v in c.items() if k not in ("E", "A")} for c in cables]
    if cables and all(c.get("tension") == cables[0].get("tension") for c in cables):
        out["tension"] = cables[0].get("tension")
        cables = [{k: v for k, v in c.items() if k != "tension"} for c in cables]
    out["cables"] = [c["route"] if set(c) == {"route"} else c for c in cables]
    return {"cables": out.pop("cables"), **out}


def changed_fields(robot: Any, **changes: Any) -> dict[str, Any]:
    """The validated fields of a copy of ``robot`` (a ``model.Robot``) with ``changes`` (see
    ``Robot.replace``): the keyword arguments of the changed Robot, its ``path`` the original's."""
    unknown = sorted(set(changes) - set(CHANGES))
    if unknown:
        raise TypeError(f"replace() got unexpected keyword argument(s) {', '.join(unknown)}; allowed: {CHANGES}")
    data = to_mapping(robot)
    cables = _explicit_cables(data)
    for key in ("name", "description"):
        if changes.get(key) is not None:
            data[key] = changes[key]
    for key in ("points", "platform"):
        if changes.get(key) is not None:
            merged = {**data.get(key, {}), **dict(changes[key])}
            if merged or key in data:  # a point mass's empty platform (robot.platform) stays absent
                data[key] = merged
    if changes.get("cables") is not None:
        new = changes["cables"]
        if isinstance(new, Mapping):  # {index: changes of that cable}
            for index, change in new.items():
                if isinstance(index, bool) or not isinstance(index, int) or not -len(cables) <= index < len(cables):
                    raise RobotFileError(
                        f"{robot.name}.replace()", "cables", f"no cable {index!r}; cables are 0 ... {len(cables) - 1}"
                    )
                c = cables[index]
                if isinstance(change, Cable):
                    change = cable_mapping(change)
                elif not isinstance(change, Mapping):
                    change = {"route": change}
                for k, v in change.items():
                    c[k] = _merged(c["tension"], _pair(v, "min", "max")) if k == "tension" else v
        else:  # a whole new list of cables
            cables = [
                cable_mapping(c) if isinstance(c, Cable) else dict(c) if isinstance(c, Mapping) else {"route": c}
                for c in new
            ]
            for c in cables:
                c.setdefault("E", robot.cables[0].E)
                c.setdefault("A", robot.cables[0].A)
                c["tension"] = {"min": robot.cables[0].tmin, "max": robot.cables[0].tmax, **c.get("tension", {})}
    if changes.get("cable") is not None:  # material of every cable
        for c in cables:
            c.update(dict(changes["cable"]))
    if changes.get("tension") is not None:  # limits of every cable
        new = _pair(changes["tension"], "min", "max")
        for c in cables:
            c["tension"] = _merged(c["tension"], new)
    data.update(_folded(cables))
    for key in ("force", "moment"):
        if changes.get(key) is not None:
            new = changes[key]
            data[key] = _merged(data.get(key, {}), new if isinstance(new, Mapping) else {"radius": new})
    orientation = changes.get("orientation")
    if orientation is not None and (robot.rigid or not _empty(orientation)):  # a point mass's () stays absent
        data["orientation"] = orientation
    if changes.get("grid") is not None:
        new = changes["grid"]
        if isinstance(new, Grid):
            data["grid"] = grid_mapping(new)
        else:
            new = dict(new)
            grid = dict(data["grid"])
            if "n" in new:  # one count for every axis, unless given apart
                for k in ("nx", "ny", "nz", "nphi"):
                    grid.pop(k, None)
            if "phi" in new or "nphi" in new:
                data.pop("orientation", None)  # a phi sweep has no fixed orientation
            grid.update(new)
            data["grid"] = grid
    label = f"{robot.name}.replace()"
    try:
        text = f"# {robot.name}, changed by Robot.replace() from {robot.path or 'a robot'}\n" + dump(data, label)
        fields = robot_fields(text, label)
    except RobotFileError as exc:  # the generated text's line numbers mean nothing to the caller
        raise RobotFileError(label, exc.key, exc.message) from None
    return {**fields, "path": robot.path}
