"""One pose looked at closely: everything ``cdprstiff point`` prints, computed with the sweep's
own kernels (``views.probe`` formats it)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..classes import class_of
from ..errors import CdprError
from ..kernels.fields import evaluate, option_specs, solver_set
from ..kernels.geometry import Geometry, geometry_from_robot
from ..kernels.planar_point_twin import (
    eigenvalues_sym2,
    elastic_stiffness,
    evaluate_options,
    jacobian_rows,
    singular,
    tension_stiffness,
)
from ..kernels.specs import field_specs
from ..options import Compute
from ..robot.schema import Robot

# Stiffness models `point` knows: "elastic" is K = J^T D J (the paper's Sect. 4), "full" adds
# the tension term at the tension distribution (Eq. 12).
DEFAULT_MODEL = "elastic"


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
    compute = Compute(model="full")
    specs = option_specs(compute, geom.n_cables)
    out = {name: np.empty((1, *spec.extra), dtype=spec.dtype) for name, spec in specs.items()}
    evaluate_options(geom, px, py, compute, solver_set(compute, geom), out)
    f = {name: v[0] for name, v in out.items()}
    t = f["tension"]
    exx, exy, eyy = (v[0] for v in elastic_stiffness(jx, jy, k))
    txx, txy, tyy = (float(np.asarray(v).reshape(-1)[0]) for v in tension_stiffness(geom.anchors, geom.mult, px, py, t))
    return f, np.array([[exx + txx, exy + txy], [exy + txy, eyy + tyy]]), t


_MODELS = {"elastic": _elastic, "full": _full}
MODELS = tuple(_MODELS)


def point_report(
    robot: Robot,
    x: float,
    y: float,
    model: str = DEFAULT_MODEL,
    *,
    z: float | None = None,
    phi: float | None = None,
    orientation: tuple[float, float, float] | None = None,
) -> dict[str, Any]:
    """Everything at one pose: P = (x, y) [m] for a planar point mass; (x, y, z) for a spatial
    one; the platform origin at (x, y) with orientation ``phi`` [rad] (default: the robot's)
    for a planar rigid body; at (x, y, z) with ``orientation`` (roll, pitch, yaw) [rad] for a
    spatial one.

    The scalar fields (``lambda_min``, ``lambda_max``, ``ratio``, ``wcw``, ``wfw``,
    ``wfw_margin``, and ``lambda_mid``, ``rot``, ``rot_min``, ``rot_max`` where the class has
    them) come from the sweep's own compiled kernel, so they equal a sweep's value at the same
    grid point.

    Returns
    -------
    dict with ``robot``, ``robot_class``, ``x``, ``y`` (``z``, ``phi`` or ``orientation``)
    [m, rad], ``model``, ``singular`` (an attachment point on the ground point of its active
    segment), ``lengths`` (active lengths l_i, shape (n,)) and ``total_lengths`` [m], ``J``
    (n x dof) [-, m], ``W`` = -J^T (dof x n), ``D`` (the diagonal k_i = E_i A_i / whole length
    l_i) [N/m], ``K`` (dof x dof), ``eigenvalues`` and ``eigenvectors`` (rows, unit vectors;
    of K for a point mass, of the translational stiffness for a rigid body, with
    ``rot_eigenvalues`` and ``rot_eigenvectors`` of the rotational stiffness), the scalar
    fields, ``wcw``, ``wfw`` (bool), ``wfw_margin`` [N], ``wcw_margin`` [-], ``wcw_status`` and
    ``wfw_status`` ("inside", "boundary" or "outside": a margin within the decision tolerance
    is a boundary point, neither inside nor decided by rounding) and ``tension`` [N] (None for
    the elastic model). Values without meaning at a singular point are nan.
    """
    x, y, z, phi, orientation = _check_pose(robot, x, y, z, phi, orientation)
    if class_of(robot).twin is None:  # the common twin (kernels.pose); else the planar point mass's
        report = _pose_report(robot, x, y, model, z=z, phi=phi, orientation=orientation)
    else:
        report = _planar_report(robot, x, y, model)
    return _with_status(report, robot)


def _with_status(report: dict[str, Any], robot: Robot) -> dict[str, Any]:
    """The report with ``wcw_status`` and ``wfw_status`` after its margins: "inside" (margin
    above the decision tolerance, the sweep's ``wcw`` / ``wfw``), "boundary" (|margin| within
    it: a tie, never decided by rounding) or "outside" (below, or a singular pose)."""
    from ..analysis.margins import BOUNDARY, INSIDE, OUTSIDE, classify
    from ..kernels.closure import tolerances

    names = {INSIDE: "inside", BOUNDARY: "boundary", OUTSIDE: "outside"}
    status = {
        f"{w}_status": names[int(classify(report.get(f"{w}_margin", math.nan), tol))]
        for w, tol in tolerances(geometry_from_robot(robot)).items()
    }
    out: dict[str, Any] = {}
    for key, value in report.items():
        if key == "tension":
            out.update(status)
        out[key] = value
    return out


def _planar_report(robot: Robot, x: float, y: float, model: str) -> dict[str, Any]:
    """``point_report`` of a planar point mass."""
    if model not in _MODELS:
        raise CdprError(f"--model: unknown model {model!r}; available: {', '.join(MODELS)}")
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
        "robot_class": robot.robot_class,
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
        "wcw_margin": float(f["wcw_margin"]),
        "tension": tension,
    }


def pose_numbers(x, y, z, phi, orientation, who: str = "point"):
    """The pose as floats (``orientation`` a tuple of three); CdprError naming the argument
    for one that is not a number (text, None, a list, a bool)."""
    from ..options import real

    x, y = real(x, f"{who}: X"), real(y, f"{who}: Y")
    z = None if z is None else real(z, f"{who}: Z")
    phi = None if phi is None else real(phi, f"{who}: --phi")
    if orientation is not None:
        if isinstance(orientation, str | bytes) or not hasattr(orientation, "__len__") or len(orientation) != 3:
            raise CdprError(f"{who}: --orientation: expected (roll, pitch, yaw), got {orientation!r:.60}")
        orientation = tuple(real(v, f"{who}: --orientation") for v in orientation)
    return x, y, z, phi, orientation


def _check_pose(robot: Robot, x, y, z, phi, orientation):
    """The pose as floats; CdprError for a pose the robot's class does not take, or numbers
    out of range."""
    from ..robot.schema import LIMITS

    cls = robot.robot_class
    if z is None and robot.dim == 3:
        raise CdprError(f"point: a {cls.replace('_', ' ')} robot needs Z: cdprstiff point ROBOT X Y Z")
    if z is not None and robot.dim == 2:
        raise CdprError(f"point: Z given, but {robot.name} is planar")
    if phi is not None and not class_of(cls).takes("phi"):
        raise CdprError(f"point: --phi is for planar rigid bodies; {robot.name} is a {cls.replace('_', ' ')}")
    if orientation is not None and not class_of(cls).takes("orientation"):
        raise CdprError(f"point: --orientation is for spatial rigid bodies; {robot.name} is a {cls.replace('_', ' ')}")
    x, y, z, phi, orientation = pose_numbers(x, y, z, phi, orientation)
    for name, value in (("X", x), ("Y", y), ("Z", z)):
        if value is not None and not (math.isfinite(value) and abs(value) <= LIMITS["coordinate"]):
            raise CdprError(f"point: {name} must be a finite number within {LIMITS['coordinate']:g} m, got {value!r}")
    for name, value in (("--phi", phi), *(("--orientation", v) for v in orientation or ())):
        if value is not None and not (math.isfinite(value) and abs(value) <= LIMITS["angle"]):
            raise CdprError(f"point: {name} must be a finite angle within {LIMITS['angle']:g} rad, got {value!r}")
    return x, y, z, phi, orientation


def _pose_report(robot: Robot, x, y, model, *, z, phi, orientation) -> dict[str, Any]:
    """``point_report`` for the classes other than the planar point mass (``kernels.pose``)."""
    from ..kernels.pose import pose_report

    if model not in _MODELS:
        raise CdprError(f"--model: unknown model {model!r}; available: {', '.join(MODELS)}")
    geom = geometry_from_robot(robot)
    pose: dict[str, Any] = {"x": float(x), "y": float(y)}
    if z is not None:
        pose["z"] = float(z)
    if phi is not None:
        pose["phi"] = float(phi)
    if orientation is not None:
        pose["orientation"] = tuple(float(v) for v in orientation)
    tensions = None
    full = None
    if model == "full":
        full = _full_fields(geom, pose)
        tensions = full.pop("tension")
    with np.errstate(divide="ignore", invalid="ignore"):
        r = pose_report(geom, pose, tensions)
    f = r["fields"] if full is None else full  # the full model's fields are the sweep's
    out: dict[str, Any] = {"robot": robot.name, "robot_class": robot.robot_class, **pose, "model": model}
    if robot.rigid and "phi" not in pose and "orientation" not in pose:
        key = "phi" if robot.dim == 2 else "orientation"
        out[key] = robot.orientation[0] if robot.dim == 2 else list(robot.orientation)
    out.update(
        singular=bool(r["singular"]),
        lengths=r["lengths"],
        total_lengths=r["total_lengths"],
        J=r["J"],
        W=r["W"] + 0.0,  # + 0.0: no -0
        D=np.full_like(r["D"], np.nan) if r["singular"] else r["D"],
        K=r["K"],
        eigenvalues=r["eigenvalues"],
        eigenvectors=r["eigenvectors"],
    )
    if robot.rigid:
        out.update(rot_eigenvalues=r["rot_eigenvalues"], rot_eigenvectors=r["rot_eigenvectors"])
    for name, value in f.items():
        out[name] = bool(value) if name in ("wcw", "wfw") else float(value)
    out["tension"] = tensions
    return out


def _full_fields(geom: Geometry, pose: dict) -> dict[str, Any]:
    """The fields of a ``--model full`` sweep at one pose (``fields.evaluate_options_points``,
    the sweep's own path): the stiffness values, workspaces, margin and the tensions (n,)."""
    from ..kernels.fields import evaluate_options_points

    compute = Compute(model="full")
    poses = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in pose.items()}
    if "orientation" in poses:
        poses["orientation"] = poses["orientation"].reshape(1, -1)
    out = evaluate_options_points(geom, poses, compute, solver_set(compute, geom))
    names = field_specs(geom.robot_class)
    fields = {name: out[name].reshape(-1)[0].item() for name in names}
    fields["tension"] = np.asarray(out["tension"], dtype=float).reshape(-1)
    return fields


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
