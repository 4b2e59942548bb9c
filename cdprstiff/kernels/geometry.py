"""A robot compiled for the kernels: the frozen ``Geometry`` of every robot class.

One ``Geometry`` serves every class of the robot model (``registry.ROBOT_CLASSES``). Its unit is the *distinct active
segment*: a (ground point G, platform point b) pair that some cable runs between, with b in
the platform's body frame (zeros for a point mass, whose platform is the single point ``P``
at its origin). For a point mass the active segments are the ground points themselves, in
the order the routes first use them, so ``anchors`` and ``mult`` mean what they always have.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..classes import DOF, END_EFFECTOR, ROBOT_CLASSES, class_for, class_of

__all__ = ["DOF", "END_EFFECTOR", "ROBOT_CLASSES", "SINGULAR_RTOL", "Geometry", "geometry_from_robot", "make_geometry"]

# An attachment point within this distance of the ground point of its active segment is
# singular (relative to the robot's size): the segment has no direction there.
SINGULAR_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class Geometry:
    """A validated robot as arrays for the kernels.

    robot_class : str
        One of ROBOT_CLASSES.
    dim, dof : int
        Dimension of the points (2 or 3) and of the pose q and wrench w (2, 3, 3 or 6).
    ground : ndarray, shape (s, dim) [m]
        Ground point G of each distinct active segment.
    body : ndarray, shape (s, dim) [m]
        Platform point b of each distinct active segment, in the body frame (zeros for a
        point mass).
    mult : ndarray, shape (n, s), int64
        How many active segments of cable i run along distinct segment k.
    passive : ndarray, shape (n,) [m]
        Constant length of each cable: its ground-ground and platform-platform segments.
    ea : ndarray, shape (n,) [N]
        E_i A_i of each cable.
    tmin, tmax : ndarray, shape (n,) [N]
        Tension limits.
    force_center : ndarray, shape (dim,) [N]; force_radius : float [N]
        The ball (disk in the plane) of forces the cables must be able to apply.
    moment_center : ndarray, shape (dof - dim,) [N m]; moment_radius : float [N m]
        The ball of moments (planar: the interval centre +- radius); empty and 0 for point masses.
    orientation : tuple of float [rad]
        () point masses; (phi,) planar rigid; (roll, pitch, yaw) spatial rigid.
    rotation : ndarray, shape (dim, dim)
        R of ``orientation`` (identity for point masses), R = Rz(yaw) Ry(pitch) Rx(roll).
    singular_tol : float [m]
        Distance from an attachment point to the ground point of its segment under which the
        pose is singular.
    """

    robot_class: str
    dim: int
    dof: int
    ground: np.ndarray
    body: np.ndarray
    mult: np.ndarray
    passive: np.ndarray
    ea: np.ndarray
    tmin: np.ndarray
    tmax: np.ndarray
    force_center: np.ndarray
    force_radius: float
    moment_center: np.ndarray
    moment_radius: float
    orientation: tuple
    rotation: np.ndarray
    singular_tol: float

    @property
    def n_cables(self) -> int:
        return self.mult.shape[0]

    @property
    def n_segments(self) -> int:
        return self.mult.shape[1]

    @property
    def rigid(self) -> bool:
        return class_of(self.robot_class).rigid

    # the names the planar point-mass code has always used
    @property
    def anchors(self) -> np.ndarray:
        """``ground``: for a point mass, the distinct ground points of active segments."""
        return self.ground

    @property
    def center(self) -> np.ndarray:
        """``force_center`` [N]."""
        return self.force_center

    @property
    def radius(self) -> float:
        """``force_radius`` [N]."""
        return self.force_radius

    def wrench_center(self) -> np.ndarray:
        """(force centre, moment centre), shape (dof,): what the cables apply at the centre."""
        return np.concatenate([self.force_center, self.moment_center])


def rotation_matrix(robot_class: str, orientation) -> np.ndarray:
    """R for an orientation: planar (phi,) -> Rz(phi) 2 x 2; spatial (roll, pitch, yaw) ->
    Rz(yaw) Ry(pitch) Rx(roll) 3 x 3; identity for point masses."""
    rc = class_of(robot_class)
    if rc.orientation_size == 0:
        return np.eye(rc.dim)
    if rc.orientation_size == 1:
        (phi,) = orientation or (0.0,)
        c, s = math.cos(phi), math.sin(phi)
        return np.array([[c, -s], [s, c]])
    roll, pitch, yaw = orientation or (0.0, 0.0, 0.0)
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    # Rz(yaw) Ry(pitch) Rx(roll) written out, as spatial_rigid.rotation computes it
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _length(a, b) -> float:
    if len(a) == 2:
        # the planar point mass has always used hypot: keep its passive lengths bitwise
        return float(np.hypot(b[0] - a[0], b[1] - a[1]))
    return math.sqrt(sum((bi - ai) ** 2 for ai, bi in zip(a, b, strict=True)))


def geometry_from_robot(robot) -> Geometry:
    """Compile a validated robot (any class): distinct active segments, multiplicities,
    passive lengths, EA, tension limits, the required wrench set and the orientation.

    Reads the robot model's attributes with the planar point-mass defaults where a robot
    does not have them (``platform`` {}, ``dim`` = len of a point, ``orientation`` (),
    ``moment_center`` (), ``moment_radius`` 0).
    """
    points = robot.points
    platform = dict(getattr(robot, "platform", None) or {})
    dim = int(getattr(robot, "dim", None) or len(next(iter(points.values()))))
    rigid = bool(platform)
    robot_class = getattr(robot, "robot_class", None) or class_for(dim, rigid).name
    dof = DOF[robot_class]
    body_of = {END_EFFECTOR: (0.0,) * dim, **{k: tuple(map(float, v)) for k, v in platform.items()}}

    keys: list[tuple[str, str]] = []  # distinct active segments (ground name, platform name)
    rows = []
    passive = []
    for cable in robot.cables:
        counts: dict[tuple[str, str], int] = {}
        fixed = 0.0
        for a, b in cable.segments():
            a_body, b_body = a in body_of, b in body_of
            if a_body != b_body:
                key = (b, a) if a_body else (a, b)
                counts[key] = counts.get(key, 0) + 1
                if key not in keys:
                    keys.append(key)
            elif a_body:  # moves with the platform: constant length
                fixed += _length(body_of[a], body_of[b])
            else:
                fixed += _length(points[a], points[b])
        rows.append(counts)
        passive.append(fixed)
    mult = np.array([[r.get(k, 0) for k in keys] for r in rows], dtype=np.int64).reshape(len(rows), len(keys))
    ground = np.array([points[g] for g, _ in keys], dtype=float).reshape(-1, dim)
    body = np.array([body_of[b] for _, b in keys], dtype=float).reshape(-1, dim)

    g = robot.grid
    extents = [*g.x, *g.y, *(getattr(g, "z", None) or ())]
    coords = [v for xy in points.values() for v in xy] + [v for b in platform.values() for v in b]
    scale = max(1.0, *(abs(v) for v in coords), *map(abs, extents))

    orientation = tuple(float(v) for v in (getattr(robot, "orientation", None) or ()))
    if not orientation:
        orientation = class_of(robot_class).default_orientation
    moment_center = np.array(getattr(robot, "moment_center", None) or (), dtype=float)
    if moment_center.size == 0 and dof > dim:
        moment_center = np.zeros(dof - dim)
    return Geometry(
        robot_class=robot_class,
        dim=dim,
        dof=dof,
        ground=ground,
        body=body,
        mult=mult,
        passive=np.array(passive),
        ea=np.array([c.E * c.A for c in robot.cables]),
        tmin=np.array([c.tmin for c in robot.cables]),
        tmax=np.array([c.tmax for c in robot.cables]),
        force_center=np.array(robot.force_center, dtype=float),
        force_radius=float(robot.force_radius),
        moment_center=moment_center,
        moment_radius=float(getattr(robot, "moment_radius", 0.0) or 0.0),
        orientation=orientation,
        rotation=rotation_matrix(robot_class, orientation),
        singular_tol=SINGULAR_RTOL * scale,
    )


def make_geometry(
    ground,
    mult,
    *,
    body=None,
    passive=None,
    ea=None,
    tmin=None,
    tmax=None,
    force_center=None,
    force_radius: float = 0.0,
    moment_center=None,
    moment_radius: float = 0.0,
    orientation=(),
    rigid: bool | None = None,
    singular_tol: float = 1e-9,
) -> Geometry:
    """A Geometry straight from arrays (tests, studies, benchmarks): ``ground`` (s, dim),
    ``mult`` (n, s); the class follows from dim and whether ``body`` is given (or ``rigid``);
    defaults: zero passive lengths, EA 1, tensions [0.1, 1], zero wrench set."""
    ground = np.atleast_2d(np.asarray(ground, dtype=float))
    dim = ground.shape[1]
    mult = np.atleast_2d(np.asarray(mult, dtype=np.int64))
    n = mult.shape[0]
    rigid = body is not None if rigid is None else rigid
    rc = class_for(dim, rigid)
    robot_class, dof = rc.name, rc.dof
    body = np.zeros_like(ground) if body is None else np.asarray(body, dtype=float).reshape(ground.shape)
    if not orientation:
        orientation = rc.default_orientation

    def arr(v, default):
        return np.full(n, default, dtype=float) if v is None else np.asarray(v, dtype=float).reshape(n)

    fc = np.zeros(dim) if force_center is None else np.asarray(force_center, dtype=float).reshape(dim)
    mc = np.zeros(dof - dim) if moment_center is None else np.asarray(moment_center, dtype=float).reshape(dof - dim)
    return Geometry(
        robot_class=robot_class,
        dim=dim,
        dof=dof,
        ground=ground,
        body=body,
        mult=mult,
        passive=arr(passive, 0.0),
        ea=arr(ea, 1.0),
        tmin=arr(tmin, 0.1),
        tmax=arr(tmax, 1.0),
        force_center=fc,
        force_radius=float(force_radius),
        moment_center=mc,
        moment_radius=float(moment_radius),
        orientation=tuple(float(v) for v in orientation),
        rotation=rotation_matrix(robot_class, tuple(orientation)),
        singular_tol=float(singular_tol),
    )
