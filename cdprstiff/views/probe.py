"""One robot and one pose looked at closely, as text and JSON: ``show`` and ``point`` (the
numbers at a pose are ``run.probe``'s)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np

    from ..robot.schema import Robot


# ---------------------------------------------------------------- the robot


def describe_robot(robot: Robot) -> dict[str, Any]:
    """A validated robot of any class as plain data: points, routes split into segments, cable and grid data.

    Returns
    -------
    dict with ``name``, ``description``, ``path``, ``robot_class``, ``dof``, ``points`` {name:
    [x, y(, z)]} [m], ``platform`` {name: body-frame [x, y(, z)]} [m] (empty for a point mass),
    ``cables`` (one dict per cable: ``route``, ``winch``, ``active`` segments (ground to
    platform), ``passive`` segments (ground to ground, and platform to platform: constant
    lengths [m]), ``E`` [Pa], ``A`` [m^2], ``EA`` [N], ``tmin``, ``tmax`` [N]), ``coincident``
    (groups of ground point names at the same place), ``force``, ``moment`` and
    ``orientation`` (rigid bodies) and ``grid`` (every axis with its range and count).
    """
    plat = robot.platform_points()
    cables = []
    for cable in robot.cables:
        active, passive = [], []
        for a, b in cable.segments():
            if (a in plat) != (b in plat):
                active.append([a, b])
            else:
                where = plat if a in plat else robot.points
                passive.append({"segment": [a, b], "length": math.dist(where[a], where[b]), "on_platform": a in plat})
        grounds = [p for p in cable.route if p not in plat]
        cables.append(
            {
                "route": list(cable.route),
                # the route runs from the winch; written from the platform, the winch is its far end
                "winch": cable.route[0] if cable.route[0] not in plat else grounds[-1],
                "active": active,
                "passive": passive,
                "passive_length": math.fsum(s["length"] for s in passive),
                "E": cable.E,
                "A": cable.A,
                "EA": cable.E * cable.A,
                "tmin": cable.tmin,
                "tmax": cable.tmax,
            }
        )
    g = robot.grid
    grid: dict[str, Any] = {}
    for name, values in g.axes:
        grid[name] = [float(values[0]), float(values[-1])]
        grid[f"n{name}"] = int(values.size)
    grid["n_points"] = g.n_points
    out = {
        "name": robot.name,
        "description": robot.description,
        "path": robot.path,
        "robot_class": robot.robot_class,
        "dof": robot.dof,
        "points": {name: list(xy) for name, xy in robot.points.items()},
        "platform": {name: list(xy) for name, xy in robot.platform.items()},
        "coincident": coincident_points(robot),
        "cables": cables,
        "force": {"center": list(robot.force_center), "radius": robot.force_radius},
        "grid": grid,
    }
    if robot.rigid:
        out["moment"] = {"center": list(robot.moment_center), "radius": robot.moment_radius}
        out["orientation"] = list(robot.orientation)
    return out


def coincident_points(robot: Robot, tol: float = 1e-9) -> list[list[str]]:
    """Groups of ground point names that lie within ``tol`` [m] of each other (e.g. E1 and B2)."""
    groups: list[list[str]] = []
    where: list[tuple[float, ...]] = []
    for name, xy in robot.points.items():
        for group, at in zip(groups, where, strict=True):
            if math.dist(xy, at) <= tol:
                group.append(name)
                break
        else:
            groups.append([name])
            where.append(xy)
    return [g for g in groups if len(g) > 1]


def _g(value: float) -> str:
    return f"{value:.6g}"


def _tuple(values) -> str:
    return "(" + ", ".join(_g(v) for v in values) + ")"


def format_robot(info: dict[str, Any]) -> str:
    """``describe_robot``'s data as text for the terminal."""
    from ..classes import class_of
    from ..robot.schema import END_EFFECTOR

    out = [f"{info['name']}" + (f": {info['description']}" if info["description"] else "")]
    if info["path"]:
        out.append(f"file: {info['path']}")
    out.append(f"class: {class_of(info).description}")
    width = max(len(n) for n in [*info["points"], *info["platform"]])

    def rows(points: dict) -> list[str]:
        return [f"  {name:<{width}}  " + "  ".join(f"{v:>9.6f}" for v in xy) for name, xy in points.items()]

    out.append(f"ground points [m] ({len(info['points'])}):")
    out += rows(info["points"])
    for group in info["coincident"]:
        out.append(f"  note: {' = '.join(group)} coincide")
    if info["platform"]:
        out.append(f"platform points, body frame [m] ({len(info['platform'])}):")
        out += rows(info["platform"])
        joins = "the platform"
    else:
        joins = END_EFFECTOR
    out.append(f"cables ({len(info['cables'])}), each route from its winch; active segments join {joins}:")
    for i, c in enumerate(info["cables"], 1):
        out.append(f"  {i}  {' - '.join(c['route'])}   (winch {c['winch']})")
        out.append(f"       active:  {', '.join('-'.join(s) for s in c['active'])}  ({len(c['active'])})")
        if c["passive"]:
            parts = ", ".join(
                f"{'-'.join(s['segment'])} {s['length']:.6g} m" + (" (on the platform)" if s["on_platform"] else "")
                for s in c["passive"]
            )
            out.append(f"       passive: {parts}  (total {c['passive_length']:.6g} m)")
        else:
            out.append("       passive: none")
        out.append(
            f"       E {_g(c['E'])} Pa, A {_g(c['A'])} m^2, EA {_g(c['EA'])} N, "
            f"tension {_g(c['tmin'])} .. {_g(c['tmax'])} N"
        )
    f = info["force"]
    shape = "disk" if len(f["center"]) == 2 else "ball"
    out.append(f"force {shape}: radius {_g(f['radius'])} N around {_tuple(f['center'])} N")
    if "moment" in info:
        m = info["moment"]
        if len(m["center"]) == 1:
            out.append(f"moment interval: {_g(m['center'][0])} +- {_g(m['radius'])} N m")
        else:
            out.append(f"moment ball: radius {_g(m['radius'])} N m around {_tuple(m['center'])} N m")
        o = info["orientation"]
        if len(o) == 1:
            out.append(f"orientation: phi {_g(math.degrees(o[0]))} deg")
        else:
            out.append(
                "orientation: roll {}, pitch {}, yaw {} deg (R = Rz(yaw) Ry(pitch) Rx(roll))".format(
                    *(_g(math.degrees(v)) for v in o)
                )
            )
    g = info["grid"]
    names = [k for k in ("x", "y", "z", "phi") if k in g]
    axes = ", ".join(f"{k} [{_g(g[k][0])}, {_g(g[k][1])}] " + ("rad" if k == "phi" else "m") for k in names)
    counts = " x ".join(str(g[f"n{k}"]) for k in names)
    out.append(f"grid: {axes}, {counts} = {g['n_points']} points")
    return "\n".join(out)


def plain(value: Any) -> Any:
    """JSON-ready: arrays to nested lists, nan and inf to None."""
    import numpy as np

    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def to_json(report: dict[str, Any]) -> str:
    """One JSON object; nan and inf become null."""
    # a key a line, each value compact: readable, and still one object for jq and friends
    items = [f"  {json.dumps(k)}: {json.dumps(v, allow_nan=False)}" for k, v in plain(report).items()]
    return "{\n" + ",\n".join(items) + "\n}"


def _vec(values) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in values) + "]"


_STIFFNESS_TEXT = {
    "lambda_min": "N/m",
    "lambda_mid": "N/m",
    "lambda_max": "N/m",
    "rot": "N m/rad",
    "rot_min": "N m/rad",
    "rot_max": "N m/rad",
}


def _where(r: dict[str, Any]) -> str:
    """The pose as text: P = (x, y) m, or the platform at (x, y, z) m, phi 10 deg."""
    from ..classes import class_of

    pos = [r["x"], r["y"]] + ([r["z"]] if "z" in r else [])
    at = "(" + ", ".join(f"{v:.6g}" for v in pos) + ") m"
    if class_of(r).point:
        return f"P = {at}"
    if "phi" in r:
        return f"the platform at {at}, phi {math.degrees(r['phi']):.6g} deg"
    roll, pitch, yaw = (math.degrees(v) for v in r["orientation"])
    return f"the platform at {at}, roll {roll:.6g}, pitch {pitch:.6g}, yaw {yaw:.6g} deg"


def format_point(report: dict[str, Any]) -> str:
    """``point_report``'s data as text for the terminal."""
    from ..classes import class_of

    r = report
    yes = {True: "yes", False: "no"}
    rigid = class_of(r).rigid
    out = [f"{r['robot']} at {_where(r)}, {r['model']} model"]
    if r["singular"]:
        what = "an attachment point" if rigid else "P"
        out.append(f"  {what} is on the ground point of an active segment: singular, no stiffness")
    out.append("cable  active length [m]  total length [m]  k = EA/l [N/m]  J row [-" + (", m]" if rigid else "]"))
    for i, (la, lt, k, row) in enumerate(zip(r["lengths"], r["total_lengths"], r["D"], r["J"], strict=True), 1):
        out.append(f"{i:>5}  {la:>17.6g}  {lt:>16.6g}  {k:>14.6g}  {_vec(row)}")
    out.append("  (l = the cable's whole length: active and passive segments)")
    out.append("W = -J^T [-" + (", m]:" if rigid else "]:"))
    out += [f"  {_vec(row)}" for row in r["W"]]
    out.append("D = diag(k) [N/m]: " + _vec(r["D"]))
    out.append("K [N/m" + (", N, N m/rad]:" if rigid else "]:"))
    out += [f"  {_vec(row)}" for row in r["K"]]
    if rigid:
        out.append("translational stiffness under a pure force (Schur complement of K) [N/m]:")
    names = [n for n in ("lambda_min", "lambda_mid", "lambda_max") if n in r]
    for name, vec in zip(names, r["eigenvectors"], strict=False):
        out.append(f"{name} {r[name]:.6g} N/m along {_vec(vec)}")
    out.append(f"ratio {r['ratio']:.6g}")
    if rigid:
        out.append("rotational stiffness under a pure moment [N m/rad]:")
        rot = [n for n in ("rot", "rot_min", "rot_max") if n in r]
        vecs = r["rot_eigenvectors"]
        for name, vec in zip(rot, (vecs[0], vecs[-1]) if len(vecs) > 1 else vecs, strict=True):
            out.append(f"{name} {r[name]:.6g} N m/rad about {_vec(vec)}")
        if len(vecs) == 3:
            out.append(f"  (all three: {_vec(r['rot_eigenvalues'])} N m/rad)")
    if r["tension"] is not None:
        out.append("tension [N]: " + _vec(r["tension"]))
    unit = "N, N m" if rigid else "N"
    ws = {w: yes[r[w]] + (" (on the boundary)" if r.get(f"{w}_status") == "boundary" else "") for w in ("wcw", "wfw")}
    out.append(f"WCW: {ws['wcw']}   WFW: {ws['wfw']}   capacity margin {r['wfw_margin']:.6g} {unit}")
    out.append(f"WCW margin {r['wcw_margin']:.6g} (unit columns; > 1e-12 inside)")
    return "\n".join(out)


# ---------------------------------------------------------------- the result of the API's point


@dataclass(frozen=True)
class PointResult:
    """Everything at one pose, as ``cdprstiff point`` prints it.

    robot, robot_class, model : str
    pose : dict
        ``x``, ``y`` (``z``) [m]; ``phi`` or ``orientation`` [rad] for rigid bodies.
    singular : bool
        An attachment point on the ground point of its active segment (no stiffness).
    lengths, total_lengths : ndarray (n,) [m]
        Active lengths, and whole lengths (with the passive segments).
    J : ndarray (n, dof); W : ndarray (dof, n) = -J^T
    D : ndarray (n,) [N/m]
        k_i = E_i A_i / whole length_i.
    K : ndarray (dof, dof)
        Stiffness matrix [N/m; N and N m/rad for rigid bodies].
    eigenvalues, eigenvectors : ndarray (d,), (d, d)
        Of K (point masses) or of the translational stiffness (rigid bodies); the
        eigenvectors are the *rows*, unit vectors, smallest eigenvalue first.
    rot_eigenvalues, rot_eigenvectors : ndarray or None
        Of the rotational stiffness (rigid bodies), rows again.
    fields : dict
        The sweep's scalar fields at the pose (``lambda_min``, ``lambda_max``, ``ratio``,
        ``wcw``, ``wfw`` (bool), ``wfw_margin`` [N], ...), also as attributes
        (``result.lambda_min``).
    tension : ndarray (n,) [N] or None
        The tension distribution (the full model).
    """

    robot: str
    robot_class: str
    model: str
    pose: dict[str, Any]
    singular: bool
    lengths: np.ndarray
    total_lengths: np.ndarray
    J: np.ndarray
    W: np.ndarray
    D: np.ndarray
    K: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    fields: dict[str, Any]
    tension: np.ndarray | None = None
    rot_eigenvalues: np.ndarray | None = None
    rot_eigenvectors: np.ndarray | None = None
    report: dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def from_report(cls, report: dict[str, Any]) -> PointResult:
        """The result of ``run.probe.point_report``'s ``report``."""
        import numpy as np

        skip = {"robot", "robot_class", "model", "singular", *_POSE_KEYS, *_ARRAY_KEYS}
        arrays = {k: (None if report.get(k) is None else np.asarray(report[k])) for k in _ARRAY_KEYS}
        return cls(
            robot=report["robot"],
            robot_class=report["robot_class"],
            model=report["model"],
            pose={k: report[k] for k in _POSE_KEYS if k in report},
            singular=bool(report["singular"]),
            fields={k: v for k, v in report.items() if k not in skip},
            report=report,
            **arrays,
        )

    def __getattr__(self, name: str) -> Any:
        fields = self.__dict__.get("fields", {})
        if name in fields:
            return fields[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def to_dict(self) -> dict[str, Any]:
        """Plain data, exactly the object ``cdprstiff point --json`` prints (NaN as None,
        arrays as nested lists; ``eigenvectors`` a list of rows)."""
        return plain(self.report)

    def to_json(self) -> str:
        """The text ``cdprstiff point --json`` prints."""
        return to_json(self.report)

    def to_text(self) -> str:
        """The text ``cdprstiff point`` prints."""
        return format_point(self.report)

    def __str__(self) -> str:
        return self.to_text()


_POSE_KEYS = ("x", "y", "z", "phi", "orientation")
_ARRAY_KEYS = (
    "lengths",
    "total_lengths",
    "J",
    "W",
    "D",
    "K",
    "eigenvalues",
    "eigenvectors",
    "tension",
    "rot_eigenvalues",
    "rot_eigenvectors",
)
