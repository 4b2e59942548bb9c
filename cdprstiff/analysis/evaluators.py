"""What ``integrate`` runs over for every robot class: the pose space, the fields and the singular points.

The domain is the one ``cdprstiff sweep`` samples: the box of the robot's grid over the
positions (x, y; z for the spatial classes) and, for a planar rigid body whose grid sweeps
its orientation (``grid: {phi: [lo, hi], nphi: N}``), phi [rad] as a third axis; any other
rigid body is held at the robot file's orientation. The coverages are fractions of that box
(of the (x, y, phi) box for an orientation sweep, as the sweep's own), the means are over the
WCW in it. The fields are the sweep's own, from the compiled kernels
(``kernels.compiled.evaluate_points``): at a pose, bitwise what a sweep stores there.

The planar point mass keeps its own evaluator (``planar``); this module serves the others.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from ..classes import REGISTRY
from ..kernels.compiled import evaluate_points, kernel_module
from ..kernels.geometry import Geometry, rotation_matrix
from ..kernels.specs import STIFFNESS_FIELDS
from .adaptive import DEFAULT_BASE, Singularity
from .planar import singularities as point_singularities

# the paper's Table 3, which every class has, first: the order of the sweep's summary
TABLE3 = ("lambda_min", "lambda_max", "ratio")
# the names of a rigid body's orientation coordinates, as the robot file gives them
ORIENTATION_NAMES = {name: rc.orientation_names for name, rc in REGISTRY.items() if rc.orientation_names}
MIN_PHI_CELLS = 4  # base cells along phi at the least


def mean_fields(robot_class: str) -> tuple[str, ...]:
    """The stiffness fields whose means over the WCW ``integrate`` reports for a class, in the
    order of the sweep's summary: lambda_min, lambda_max, ratio, then lambda_mid (spatial), rot
    (planar rigid) or lambda_mid, rot_min, rot_max (spatial rigid)."""
    return (*TABLE3, *(f for f in STIFFNESS_FIELDS[robot_class] if f not in TABLE3))


def statistics_names(robot_class: str) -> tuple[str, ...]:
    """The names of the statistics ``integrate_robot`` reports for a class: the means, then
    the WCW and WFW coverages (``robots.STATS`` for the planar point mass)."""
    return (*(f"mean_{f}" for f in mean_fields(robot_class)), "wcw_coverage", "wfw_coverage")


@dataclass(frozen=True)
class KernelEvaluator:
    """The ``integrate`` callback of a robot of any class (picklable: a Geometry inside).

    ``evaluator(points)`` with points (P, d) whose columns are the pose coordinates ``axes``
    of ``kernels.compiled.evaluate_points`` ("x", "y", "z" [m]; "phi" [rad]) returns every
    field of the class's kernel there, each (P,): ``wcw_margin``, ``wfw_margin`` and the
    stiffness fields among them, NaN margins and stiffness at singular poses. A rigid body's
    orientation, where not among ``axes``, is the robot's.
    """

    geom: Geometry
    axes: tuple[str, ...]

    @cached_property
    def _args(self) -> tuple:
        # the kernel's per-robot tables, made once rather than at every call
        return kernel_module(self.geom.robot_class).kernel_args(self.geom)

    def __call__(self, points: np.ndarray) -> dict[str, np.ndarray]:
        points = np.asarray(points, dtype=float).reshape(-1, len(self.axes))
        poses = {name: np.ascontiguousarray(points[:, i]) for i, name in enumerate(self.axes)}
        return evaluate_points(self.geom, poses, args=self._args)


@dataclass(frozen=True)
class Domain:
    """What ``integrate`` needs for a robot: its callback, box, coordinates, singular points,
    mean fields and base grid, and the coordinates held fixed."""

    evaluate: object
    box: tuple[tuple[float, float], ...]
    axes: tuple[str, ...]
    singular: tuple[Singularity, ...]
    means: tuple[str, ...]
    base: int | tuple[int, ...]
    fixed: tuple[tuple[str, float], ...] = ()


def sweeps_phi(robot) -> bool:
    """Whether a robot's grid sweeps its orientation phi over a range (a planar rigid body)."""
    phi = getattr(robot.grid, "phi", None)
    return phi is not None and phi[1] > phi[0]


def domain(robot, geom: Geometry | None = None) -> Domain:
    """The ``Domain`` of a robot of a class other than the planar point mass (``geom``: its
    Geometry, if made already)."""
    if geom is None:
        from ..kernels.geometry import geometry_from_robot

        geom = geometry_from_robot(robot)
    cls = robot.robot_class
    grid = robot.grid
    axes = ("x", "y")
    box = [tuple(map(float, grid.x)), tuple(map(float, grid.y))]
    if getattr(grid, "z", None) is not None:
        axes += ("z",)
        box.append(tuple(map(float, grid.z)))
    base: int | tuple[int, ...] = DEFAULT_BASE[len(box)]
    fixed: tuple[tuple[str, float], ...] = ()
    if sweeps_phi(robot):
        axes += ("phi",)
        box.append(tuple(map(float, grid.phi)))
        base = phi_base(box, geom)
    elif geom.rigid:
        if getattr(grid, "phi", None) is not None:  # a sweep of one orientation: that one
            phi = (float(grid.phi[0]),)
            geom = replace(geom, orientation=phi, rotation=rotation_matrix(cls, phi))
        fixed = tuple(zip(ORIENTATION_NAMES[cls], (float(v) for v in geom.orientation), strict=True))
    box_t = tuple(box)
    return Domain(
        evaluate=KernelEvaluator(geom, axes),
        box=box_t,
        axes=axes,
        singular=class_singularities(geom, box_t, "phi" in axes),
        means=mean_fields(cls),
        base=base,
        fixed=fixed,
    )


def phi_base(box, geom: Geometry) -> tuple[int, int, int]:
    """Base cells of an (x, y, phi) box: 16 along the longer of x and y, the other in
    proportion, and along phi as many as make a turn of a cell move the platform's farthest
    attachment point about a cell's width (at least MIN_PHI_CELLS)."""
    (x0, x1), (y0, y1), (p0, p1) = box
    n = DEFAULT_BASE[3]
    ext = max(x1 - x0, y1 - y0)
    h = ext / n
    radius = float(np.sqrt((np.asarray(geom.body, dtype=float) ** 2).sum(axis=1)).max(initial=0.0))
    nphi = max(MIN_PHI_CELLS, math.ceil((p1 - p0) * radius / h))
    return (max(1, round(n * (x1 - x0) / ext)), max(1, round(n * (y1 - y0) / ext)), nphi)


def class_singularities(geom: Geometry, box, sweeps_orientation: bool) -> tuple[Singularity, ...]:
    """The singular points of a robot in its pose space.

    A spatial point mass's are the planar point mass's (``planar.singularities``: anchors,
    with the strength of lambda_max where classic cables end there, and the points where a
    cable's column vanishes), the strengths kept for the points in the closed box only: 1/r
    of a point outside is smooth in the box, and subtracting it costs more than it gains. A
    rigid body at a fixed orientation has one at every position where an attachment point
    meets the ground point of its segment, p = G - R b, without strengths (its translational
    stiffness there is a Schur complement with one unbounded term, which refinement resolves);
    over an orientation sweep those are curves, not points: none.
    """
    if sweeps_orientation:
        return ()
    lo = np.array([b[0] for b in box])
    hi = np.array([b[1] for b in box])
    if not geom.rigid:
        out = []
        for s in point_singularities(geom):
            p = np.asarray(s.position)
            inside = bool(np.all((p >= lo) & (p <= hi)))
            out.append(s if inside or not s.strengths else Singularity(s.position))
        return tuple(out)
    seen: dict[tuple[float, ...], Singularity] = {}
    for g, b in zip(geom.ground, geom.body, strict=True):
        p = tuple(float(v) for v in np.asarray(g, dtype=float) - geom.rotation @ np.asarray(b, dtype=float))
        seen.setdefault(p, Singularity(p))
    return tuple(seen.values())
