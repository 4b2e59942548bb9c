"""The frozen robot model of every class: ground points, platform, cables, required wrench set, grid.

Four classes, told apart by the dimension of the ground points and by a platform:

=================  =====  ==================  ======================  ====================  ===
class              dim    platform            pose q                  wrench w              dof
=================  =====  ==================  ======================  ====================  ===
``planar_point``   2      none (routes: P)    (x, y)                  force (2)             2
``spatial_point``  3      none (routes: P)    (x, y, z)               force (3)             3
``planar_rigid``   2      body points [x, y]  (x, y, phi)             force (2), moment (1) 3
``spatial_rigid``  3      body points         (x, y, z), orientation  force (3), moment (3) 6
=================  =====  ==================  ======================  ====================  ===

The robot's parts (``Cable``, ``Grid``, ``END_EFFECTOR``) are in ``parts`` and named here too.
Inside ``robot`` the imports point one way: ``limits`` and ``parts`` < the validation
(``lines``, ``validate``) < ``edit`` < ``model`` < ``schema``; ``Robot.replace`` validates
its changed copy through ``edit`` and ``validate``, which never import the model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..classes import DOF, ROBOT_CLASSES, class_for  # the one table of the classes
from .limits import grid_size_problem, grid_spacing_problem
from .parts import END_EFFECTOR, Cable, Grid

__all__ = ["DOF", "END_EFFECTOR", "ROBOT_CLASSES", "Cable", "Grid", "Robot", "rotation_rpy"]


@dataclass(frozen=True)
class Robot:
    """A validated robot of any class (see the module docstring).

    points : dict of name -> tuple of ``dim`` floats [m]
        Ground points.
    platform : dict of name -> tuple of ``dim`` floats [m]
        Platform points in the body frame; empty for a point mass, whose single platform point
        is ``P`` at the platform origin.
    force_center, force_radius : tuple (dim,), float [N]
        The ball (disk in the plane) of forces the cables must be able to apply.
    moment_center, moment_radius : tuple (1,) or (3,), float [N m]
        Rigid bodies: the ball of moments (planar: the interval centre +- radius); () and 0.0
        for point masses.
    orientation : tuple of float [rad]
        The fixed orientation of the sweep: () for point masses, (phi,) planar, (roll, pitch,
        yaw) spatial with R = Rz(yaw) Ry(pitch) Rx(roll).
    """

    name: str
    points: dict[str, tuple[float, ...]]
    cables: tuple[Cable, ...]
    force_center: tuple[float, ...]
    force_radius: float
    grid: Grid
    description: str = ""
    source: str = field(default="", repr=False)  # the YAML text it came from
    path: str = ""
    platform: dict[str, tuple[float, ...]] = field(default_factory=dict)
    moment_center: tuple[float, ...] = ()
    moment_radius: float = 0.0
    orientation: tuple[float, ...] = ()

    @property
    def n_cables(self) -> int:
        return len(self.cables)

    @property
    def dim(self) -> int:
        """Dimension of the space: 2 (planar) or 3 (spatial)."""
        return len(next(iter(self.points.values())))

    @property
    def rigid(self) -> bool:
        """True for a rigid platform (named body points), False for a point mass."""
        return bool(self.platform)

    @property
    def robot_class(self) -> str:
        """``planar_point``, ``spatial_point``, ``planar_rigid`` or ``spatial_rigid``."""
        return class_for(self.dim, self.rigid).name

    @property
    def dof(self) -> int:
        """Degrees of freedom of the pose, and dimension of the wrench: 2, 3, 3 or 6."""
        return DOF[self.robot_class]

    def platform_points(self) -> dict[str, tuple[float, ...]]:
        """Every platform point by name: ``{"P": origin}`` for a point mass."""
        return dict(self.platform) if self.rigid else {END_EFFECTOR: (0.0,) * self.dim}

    def rotation(self, phi: float | None = None) -> np.ndarray:
        """The rotation matrix R (dim x dim) of the sweep's fixed orientation (identity for point
        masses); ``phi`` [rad] replaces a planar body's orientation."""
        if self.dim == 2:
            angle = phi if phi is not None else (self.orientation[0] if self.orientation else 0.0)
            c, s = math.cos(angle), math.sin(angle)
            return np.array([[c, -s], [s, c]])
        return rotation_rpy(*(self.orientation or (0.0, 0.0, 0.0)))

    def with_grid(self, n: int | None = None, **counts: int) -> Robot:
        """The same robot on a grid with other point counts (same extent): ``n`` for every
        axis, or ``nx=``, ``ny=``, ``nz=``, ``nphi=``. Raises RobotFileError for a bad count."""
        from ..errors import CdprError, RobotFileError
        from ..options import integer

        try:
            n = None if n is None else integer(n, "--n")
            counts = {k: None if v is None else integer(v, f"--{k}") for k, v in counts.items()}
        except CdprError as exc:
            key, _, message = str(exc).partition(": ")
            raise RobotFileError(self.path, key, message) from None
        grid = self.grid.with_counts(n, **counts)
        label = "--n" if n is not None else "--" + next(iter(counts), "n")
        problem = grid_size_problem(grid.shape)
        if problem:
            raise RobotFileError(self.path, label, problem)
        spacing = grid_spacing_problem(grid)
        if spacing:
            raise RobotFileError(self.path, label, f"grid.{spacing[0]}: {spacing[1]}")
        return replace(self, grid=grid)

    def replace(self, **changes: Any) -> Robot:
        """A validated copy with ``changes``, checked as a robot file is (RobotFileError).

        Keywords (each optional; mappings are merged into what the robot has):

        - ``tension={"min": 0.2, "max": 2.0}`` or ``(0.2, 2.0)``: every cable's limits [N];
          ``{"max": 2.0}`` changes only the upper ones;
        - ``force={"radius": 0.2, "center": [0, -1]}`` or a radius [N]; ``moment=`` likewise
          for rigid bodies [N m];
        - ``grid={"n": 201}``, ``{"x": [-0.5, 0.5], "nx": 101}`` or a ``Grid``: ``n`` sets
          every count not given apart;
        - ``cable={"E": 2e11, "A": 1e-6}``: every cable's material [Pa, m^2];
          ``cables={0: {"E": 2e11}}`` changes cable 0 (its ``route``, ``E``, ``A``,
          ``tension``); a list replaces every cable (routes or mappings, as in a robot file);
        - ``points={"B1": [0.5, 0.9]}``, ``platform=...``: move or add points [m];
        - ``orientation=``, ``name=``, ``description=``.

        The copy's ``source`` is the robot file of the result (``to_yaml``), which is what a
        sweep records; its ``path`` stays the original's.
        """
        from .edit import changed_fields

        return Robot(**changed_fields(self, **changes))

    def to_yaml(self) -> str:
        """The robot as a complete robot file: every value explicit, numbers exact."""
        from .edit import dump, to_mapping

        return dump(to_mapping(self))


def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), shape (3, 3)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx
