"""Every field at arbitrary poses, and the wrench-feasibility LP at one pose as a cvxpy model,
with the sweep's own kernels (``api.evaluate``, ``api.wfw_lp_problem``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..errors import CdprError
from ..options import Compute, SweepOptions

if TYPE_CHECKING:
    import numpy as np
    import xarray as xr

    from ..robot.model import Robot


def check_pose_args(robot, z, phi, orientation) -> None:
    """CdprError for pose arguments the robot's class does not take (z, phi, orientation)."""
    from ..classes import class_of

    cls = robot.robot_class
    if z is None and robot.dim == 3:
        raise CdprError(f"a {cls.replace('_', ' ')} robot needs z")
    if z is not None and robot.dim == 2:
        raise CdprError(f"z given, but {robot.name} is planar")
    if phi is not None and not class_of(cls).takes("phi"):
        raise CdprError(f"phi is for planar rigid bodies; {robot.name} is a {cls.replace('_', ' ')}")
    if orientation is not None and not class_of(cls).takes("orientation"):
        raise CdprError(f"orientation is for spatial rigid bodies; {robot.name} is a {cls.replace('_', ' ')}")


def _orientation_parts(orientation) -> list:
    """(roll, pitch, yaw) of an orientation given as three array-likes or an array (..., 3)."""
    import numpy as np

    if isinstance(orientation, tuple | list) and len(orientation) == 3:
        return list(orientation)
    a = np.asarray(orientation, dtype=float)
    if a.shape[-1:] != (3,):
        raise CdprError(f"orientation: expected (roll, pitch, yaw) or an array of shape (..., 3), got {a.shape}")
    return [a[..., 0], a[..., 1], a[..., 2]]


def evaluate_poses(robot: Robot, x, y, z, phi, orientation, options: SweepOptions) -> xr.Dataset:
    """Every field of ``robot``'s class at the poses (see ``api.evaluate``), as a Dataset."""
    import numpy as np
    import xarray as xr

    from ..kernels.kinematics import geometry_from_robot
    from ..robot.schema import LIMITS

    check_pose_args(robot, z, phi, orientation)
    inputs: dict[str, Any] = {"x": x, "y": y}
    if z is not None:
        inputs["z"] = z
    if phi is not None:
        inputs["phi"] = phi
    if orientation is not None:
        inputs.update(zip(("roll", "pitch", "yaw"), _orientation_parts(orientation), strict=True))
    if any(isinstance(v, xr.DataArray) for v in inputs.values()):
        arrays = xr.broadcast(*(v if isinstance(v, xr.DataArray) else xr.DataArray(v) for v in inputs.values()))
        dims, shape = arrays[0].dims, arrays[0].shape
        coords = {k: v for a in arrays for k, v in a.coords.items()}
        values = dict(zip(inputs, (np.asarray(a.values, dtype=float) for a in arrays), strict=True))
    else:
        try:
            arrays = [np.asarray(v, dtype=float) for v in inputs.values()]
        except (TypeError, ValueError) as exc:
            raise CdprError(f"evaluate: the poses must be numbers or arrays of numbers ({exc})") from None
        try:
            broadcast = np.broadcast_arrays(*arrays)
        except ValueError as exc:
            raise CdprError(f"evaluate: the poses do not broadcast together ({exc})") from None
        shape = broadcast[0].shape
        dims = ("pose",) if len(shape) == 1 else tuple(f"pose_{i}" for i in range(len(shape)))
        coords = {}
        values = dict(zip(inputs, broadcast, strict=True))
    flat = {k: np.ascontiguousarray(v, dtype=float).reshape(-1) for k, v in values.items()}
    for k, v in flat.items():
        limit = LIMITS["angle"] if k in ("phi", "roll", "pitch", "yaw") else LIMITS["coordinate"]
        if not np.all(np.isfinite(v)) or (v.size and np.max(np.abs(v)) > limit):
            unit = "rad" if limit == LIMITS["angle"] else "m"
            raise CdprError(f"evaluate: {k} must be finite and within {limit:g} {unit}")
    geom = geometry_from_robot(robot)
    fields, specs = _evaluate_flat(robot, geom, flat, options)
    data = {}
    for name in specs:
        spec = specs[name]
        d = (*dims, "cable") if spec.extra else dims
        values_ = fields[name].reshape((*shape, *spec.extra))
        data[name] = xr.Variable(d, values_, {"long_name": spec.long_name, "units": spec.units})
    for k, v in values.items():
        if k not in coords:
            unit = "rad" if k in ("phi", "roll", "pitch", "yaw") else "m"
            coords[k] = xr.Variable(dims, v, {"units": unit})
    if any(s.extra for s in specs.values()):
        coords["cable"] = np.arange(1, robot.n_cables + 1, dtype=np.int64)
    attrs = {"name": robot.name, "robot_class": robot.robot_class, "model": str(options.model)}
    if not options.plain:
        attrs["wfw_method"] = str(options.wfw_method)
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _evaluate_flat(robot, geom, flat: dict, options: SweepOptions) -> tuple[dict, dict]:
    """The fields (N,) (or (N, n)) at the poses ``flat`` and their specs."""
    import numpy as np

    from ..kernels.compiled import evaluate_points
    from ..kernels.specs import field_specs

    poses: dict[str, Any] = {k: flat[k] for k in ("x", "y", "z", "phi") if k in flat}
    if "roll" in flat:
        poses["orientation"] = np.stack([flat["roll"], flat["pitch"], flat["yaw"]], axis=-1)
    if options.plain:
        return evaluate_points(geom, poses), field_specs(robot.robot_class)
    from ..kernels.fields import check_compute, evaluate_options_points, option_specs, solver_set

    compute = options.compute
    check_compute(compute, geom)
    specs = option_specs(compute, geom.n_cables, geom.robot_class)
    n = flat["x"].size
    out = {name: np.empty((n, *s.extra), dtype=s.dtype) for name, s in specs.items()}
    evaluate_options_points(geom, poses, compute, solver_set(compute, geom), out)
    return out, specs


@dataclass
class WfwProblem:
    """The wrench-feasibility LP at one pose, as a cvxpy problem to solve or to extend.

    maximise alpha  subject to  W t_k = c0 + alpha (v_k - c0),  tmin <= t_k <= tmax,
    k = 1 .. M: one tension vector per vertex v_k of the polygon (polytope) about the
    required wrench set; the pose is wrench-feasible for it iff alpha >= 1 (the sweep's
    ``--wfw-method lp`` decides ``wfw`` so, with ``wfw_alpha`` the optimum).

    problem : cvxpy.Problem
    alpha : cvxpy.Variable, scalar
    t : cvxpy.Variable, shape (n, M) [N]
        Column k: the cable tensions that apply vertex k (row i: cable i).
    W : cvxpy.Parameter, shape (d, n)
        The wrench matrix at the pose (set ``W.value`` for another pose: the problem is DPP).
    vertices : ndarray, shape (M, d) [N, N m]
    center : ndarray, shape (d,) [N, N m]
    """

    problem: Any
    alpha: Any
    t: Any
    W: Any
    vertices: np.ndarray
    center: np.ndarray

    def with_constraints(self, *constraints) -> WfwProblem:
        """The same LP with further cvxpy ``constraints`` on ``t`` and ``alpha`` (the same
        variables: solve the returned problem, read ``alpha.value`` and ``t.value``)."""
        import cvxpy as cp

        problem = cp.Problem(self.problem.objective, [*self.problem.constraints, *constraints])
        return WfwProblem(problem, self.alpha, self.t, self.W, self.vertices, self.center)

    def solve(self, solver: str | None = "CLARABEL", **kwargs: Any) -> float:
        """Solve it (any installed cvxpy solver); alpha, -inf if infeasible (not even the
        centre wrench), nan if not solved."""
        import cvxpy as cp

        self.problem.solve(solver=solver, **kwargs)
        if self.problem.status == cp.OPTIMAL:
            return float(self.alpha.value)
        return -math.inf if self.problem.status == cp.INFEASIBLE else math.nan


def wfw_problem(robot: Robot, x, y, z, phi, orientation, polygon: int) -> WfwProblem:
    """The LP of ``--wfw-method lp`` at one pose (see ``api.wfw_lp_problem``)."""
    import numpy as np

    from ..classes import class_of
    from ..kernels.geometry import geometry_from_robot
    from ..kernels.pose import wrench_matrix
    from ..kernels.solvers import polygon_vertices, wfw_lp_model
    from .probe import pose_numbers

    SweepOptions(wfw_method="lp", polygon=polygon)  # the polygon's bounds, with the CLI's messages
    x, y, z, phi, orientation = pose_numbers(x, y, z, phi, orientation, "wfw_lp_problem")
    check_pose_args(robot, z, phi, orientation)
    geom = geometry_from_robot(robot)
    pose: dict[str, Any] = {"x": float(x), "y": float(y)}
    if z is not None:
        pose["z"] = float(z)
    if phi is not None:
        pose["phi"] = float(phi)
    if orientation is not None:
        pose["orientation"] = tuple(float(v) for v in orientation)
    center = np.array([*robot.force_center, *robot.moment_center], dtype=float)
    if class_of(robot).twin is not None:  # its twin's LP: the m-gon about the force disk
        if not robot.force_radius > 0:
            raise CdprError("--wfw-method lp: the force disk has radius 0, so the polygon has no size")
        vertices = polygon_vertices(center, robot.force_radius, polygon)
    else:
        from ..kernels.fields import check_compute
        from ..kernels.polytope import required_vertices

        check_compute(Compute(wfw_method="lp", polygon=polygon), geom)  # a polytope the class can use
        vertices = required_vertices(geom, polygon)
    tmin = np.array([c.tmin for c in robot.cables])
    tmax = np.array([c.tmax for c in robot.cables])
    model = wfw_lp_model(wrench_matrix(geom, pose), tmin, tmax, center, vertices)
    return WfwProblem(model["problem"], model["alpha"], model["t"], model["W"], model["vertices"], center)
