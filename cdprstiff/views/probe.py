"""One robot and one pose looked at closely: the data behind ``show`` and ``point`` (pure; the CLI prints)."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from ..errors import CdprError
from ..kernels.fields import Options, evaluate, evaluate_options
from ..kernels.kinematics import Geometry, geometry_from_robot, jacobian_rows, singular
from ..kernels.stiffness import eigenvalues_sym2, elastic_stiffness, tension_stiffness
from ..robot.schema import END_EFFECTOR, Robot

# Stiffness models `point` knows: "elastic" is K = J^T D J (the paper's Sect. 4), "full" adds
# the tension term at the tension distribution (Eq. 12).
DEFAULT_MODEL = "elastic"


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


_CLASS_TEXT = {
    "planar_point": "planar point mass (pose x, y; force 2)",
    "spatial_point": "spatial point mass (pose x, y, z; force 3)",
    "planar_rigid": "planar rigid body (pose x, y, phi; force 2, moment 1)",
    "spatial_rigid": "spatial rigid body (pose x, y, z and orientation; force 3, moment 3)",
}


def format_robot(info: dict[str, Any]) -> str:
    """``describe_robot``'s data as text for the terminal."""
    out = [f"{info['name']}" + (f": {info['description']}" if info["description"] else "")]
    if info["path"]:
        out.append(f"file: {info['path']}")
    out.append(f"class: {_CLASS_TEXT[info['robot_class']]}")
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


# ---------------------------------------------------------------- one pose


def _elastic(geom: Geometry, px, py, jx, jy, k) -> tuple[dict, np.ndarray, np.ndarray | None]:
    """K = J^T D J (paper, Eq. 12 without the tension term); no tensions are needed.

    Returns the sweep's fields at the point (``fields.evaluate``), K and the tensions (None).
    """
    f = {name: v[0] for name, v in evaluate(geom, px, py).items()}
    kxx, kxy, kyy = (v[0] for v in elastic_stiffness(jx, jy, k))
    return f, np.array([[kxx, kxy], [kxy, kyy]]), None


def _full(geom: Geometry, px, py, jx, jy, k) -> tuple[dict, np.ndarray, np.ndarray | None]:
    """K = J^T D J + sum_i t_i sum_s (I - u_s u_s^T) / l_s at the tension distribution t
    (the sweep's ``fields.evaluate_options``, so the fields equal a ``--model full`` sweep's)."""
    options = Options(model="full")
    specs = options.specs(geom.n_cables)
    out = {name: np.empty((1, *spec.extra), dtype=spec.dtype) for name, spec in specs.items()}
    evaluate_options(geom, px, py, options, options.solver_set(geom), out)
    f = {name: v[0] for name, v in out.items()}
    t = f["tension"]
    exx, exy, eyy = (v[0] for v in elastic_stiffness(jx, jy, k))
    txx, txy, tyy = (float(np.asarray(v).reshape(-1)[0]) for v in tension_stiffness(geom.anchors, geom.mult, px, py, t))
    return f, np.array([[exx + txx, exy + txy], [exy + txy, eyy + tyy]]), t


_MODELS = {"elastic": _elastic, "full": _full}
MODELS = tuple(_MODELS)


def point_report(robot: Robot, x: float, y: float, model: str = DEFAULT_MODEL) -> dict[str, Any]:
    """Everything at one pose P = (x, y) [m].

    The scalar fields (``lambda_min``, ``lambda_max``, ``ratio``, ``wcw``, ``wfw``,
    ``wfw_margin``) come from ``fields.evaluate``, the sweep's own kernel, so they equal a
    sweep's value at the same grid point.

    Returns
    -------
    dict with ``x``, ``y`` [m], ``model``, ``singular`` (P on the ground point of an active
    segment), ``lengths`` (active lengths l_i, shape (n,)) and ``total_lengths`` [m], ``J``
    (n x 2) [-], ``W`` = -J^T (2 x n), ``D`` (the diagonal k_i = E_i A_i / l0_i) [N/m], ``K``
    (2 x 2) [N/m], ``eigenvalues`` [lambda_min, lambda_max] and ``eigenvectors`` [v_min,
    v_max] (unit vectors), ``lambda_min``, ``lambda_max`` [N/m], ``ratio``, ``wcw``,
    ``wfw`` (bool), ``wfw_margin`` [N] and ``tension`` [N] (None for the elastic model).
    Values without meaning at a singular point are nan.
    """
    if model not in _MODELS:
        raise CdprError(f"--model: unknown model {model!r}; available: {', '.join(MODELS)}")
    if not (math.isfinite(x) and math.isfinite(y)):
        raise CdprError(f"point: X and Y must be finite numbers, got {x!r} and {y!r}")
    geom = geometry_from_robot(robot)
    # shape (1,) rather than scalars: the kernels write into their arrays in place
    px, py = np.array([float(x)]), np.array([float(y)])
    with np.errstate(divide="ignore", invalid="ignore"):
        jx, jy, active = jacobian_rows(geom, px, py)
        # the same expression as fields.evaluate, so K agrees with the sweep's eigenvalues
        k = [ea / (la + lp) if lp else ea / la for ea, la, lp in zip(geom.ea, active, geom.passive, strict=True)]
        f, stiff, tension = _MODELS[model](geom, px, py, jx, jy, k)
    is_singular = singular(geom, px, py) is not None
    J = np.array([[a[0], b[0]] for a, b in zip(jx, jy, strict=True)])
    lengths = np.array([v[0] for v in active])
    D = np.array([v[0] for v in k])
    if is_singular:
        stiff = np.full((2, 2), np.nan)
        D = np.full_like(D, np.nan)
    lmin, lmax = (float(v) for v in eigenvalues_sym2(stiff[0, 0], stiff[0, 1], stiff[1, 1]))
    return {
        "robot": robot.name,
        "x": float(x),
        "y": float(y),
        "model": model,
        "singular": is_singular,
        "lengths": lengths,
        "total_lengths": lengths + geom.passive,
        "J": J,
        "W": -J.T + 0.0,  # + 0.0: no -0
        "D": D,
        "K": stiff,
        "eigenvalues": np.array([lmin, lmax]),
        "eigenvectors": _eigenvectors(stiff),
        "lambda_min": float(f["lambda_min"]),
        "lambda_max": float(f["lambda_max"]),
        "ratio": float(f["ratio"]),
        "wcw": bool(f["wcw"]),
        "wfw": bool(f["wfw"]),
        "wfw_margin": float(f["wfw_margin"]),
        "tension": tension,
    }


def _eigenvectors(stiff: np.ndarray) -> np.ndarray:
    """Unit eigenvectors [v_min, v_max] of a symmetric 2 x 2, the first non-zero entry positive."""
    if not np.isfinite(stiff).all():
        return np.full((2, 2), np.nan)
    _, vecs = np.linalg.eigh(stiff)  # ascending eigenvalues, vectors in the columns
    out = vecs.T.copy()
    for v in out:
        if v[np.flatnonzero(np.abs(v) > 1e-15)[0]] < 0:
            v *= -1.0
    return out


def _plain(value: Any) -> Any:
    """JSON-ready: arrays to nested lists, nan and inf to None."""
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def to_json(report: dict[str, Any]) -> str:
    """One JSON object; nan and inf become null."""
    # a key a line, each value compact: readable, and still one object for jq and friends
    items = [f"  {json.dumps(k)}: {json.dumps(v, allow_nan=False)}" for k, v in _plain(report).items()]
    return "{\n" + ",\n".join(items) + "\n}"


def _vec(values) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in values) + "]"


def format_point(report: dict[str, Any]) -> str:
    """``point_report``'s data as text for the terminal."""
    r = report
    yes = {True: "yes", False: "no"}
    out = [f"{r['robot']} at P = ({r['x']:.6g}, {r['y']:.6g}) m, {r['model']} model"]
    if r["singular"]:
        out.append("  P is on the ground point of an active segment: singular, no stiffness")
    out.append("cable  active length [m]  total length [m]  k = EA/l0 [N/m]  J row [-]")
    for i, (la, lt, k, row) in enumerate(zip(r["lengths"], r["total_lengths"], r["D"], r["J"], strict=True), 1):
        out.append(f"{i:>5}  {la:>17.6g}  {lt:>16.6g}  {k:>15.6g}  {_vec(row)}")
    out.append("W = -J^T [-]:")
    out += [f"  {_vec(row)}" for row in r["W"]]
    out.append("D = diag(k) [N/m]: " + _vec(r["D"]))
    out.append("K [N/m]:")
    out += [f"  {_vec(row)}" for row in r["K"]]
    (vmin, vmax) = r["eigenvectors"]
    out.append(f"lambda_min {r['lambda_min']:.6g} N/m along {_vec(vmin)}")
    out.append(f"lambda_max {r['lambda_max']:.6g} N/m along {_vec(vmax)}")
    out.append(f"ratio {r['ratio']:.6g}")
    if r["tension"] is not None:
        out.append("tension [N]: " + _vec(r["tension"]))
    out.append(f"WCW: {yes[r['wcw']]}   WFW: {yes[r['wfw']]}   capacity margin {r['wfw_margin']:.6g} N")
    return "\n".join(out)
