"""Polytopes that contain a robot's required wrench set, for the LP wrench feasibility.

The required set is the force ball (a disk in the plane) times the moment ball (planar: the
interval centre +- radius; point masses: none). Each factor is replaced by a polytope that
contains it, and the set by their product, whose vertices are all pairs of the factors'
vertices:

- disk of radius r: the regular m-gon circumscribed about it (vertex k at angle 2 pi k / m,
  distance r / cos(pi / m)), m vertices;
- 3-D ball of radius r: the convex hull of m points of a Fibonacci lattice on the unit
  sphere, scaled so that its smallest facet distance (inradius) is r, m vertices;
- interval: its two ends; a factor of radius 0: its centre alone.

Vertex counts with ``--polygon m``: planar point m, spatial point m, planar rigid 2 m,
spatial rigid m^2 (both balls; m when the moment radius is 0). The LP of a point has
n_cables x vertices tension variables; its cost grows about linearly with that (measured
in the README), and ``MAX_VARIABLES`` caps it.
"""

from __future__ import annotations

import math

import numpy as np

from ..classes import class_of
from ..errors import CdprError

MAX_VARIABLES = 20000  # tension variables of one point's LP (n_cables x vertices)


def disk_directions(m: int) -> np.ndarray:
    """Unit vectors at angles 2 pi k / m, (m, 2)."""
    theta = 2.0 * np.pi * np.arange(m) / m
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)


def fibonacci_sphere(m: int) -> np.ndarray:
    """m points of the Fibonacci lattice on the unit sphere, (m, 3)."""
    k = np.arange(m) + 0.5
    z = 1.0 - 2.0 * k / m
    rho = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = np.pi * (3.0 - math.sqrt(5.0)) * np.arange(m)
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=-1)


def ball_vertices(dim: int, radius: float, m: int) -> np.ndarray:
    """Vertices about the origin of a polytope that contains the ball (disk) of ``radius``:
    (m, dim); a single zero vertex for radius 0."""
    if radius <= 0.0:
        return np.zeros((1, dim))
    if dim == 1:
        return np.array([[-radius], [radius]])
    if dim == 2:
        return radius / math.cos(math.pi / m) * disk_directions(m)
    from scipy.spatial import ConvexHull

    pts = fibonacci_sphere(m)
    hull = ConvexHull(pts)
    inradius = float(np.min(-hull.equations[:, -1]))  # unit normals: offset = -distance
    return radius / inradius * pts


def min_vertices(robot_class: str) -> int:
    """The fewest vertices of ``--polygon``: 3 for a disk (planar classes), 4 for a ball."""
    return 3 if class_of(robot_class).dim == 2 else 4


def required_vertices(geom, m: int) -> np.ndarray:
    """Vertices (V, dof) of a polytope containing the required wrench set of ``geom``
    (force ball x moment ball about their centres), for ``--polygon m``."""
    check_polygon(geom, m)
    df = geom.dim
    dm = geom.dof - geom.dim
    force = np.asarray(geom.force_center, float) + ball_vertices(df, float(geom.force_radius), m)
    if dm == 0:
        return force
    moment = np.asarray(geom.moment_center, float) + ball_vertices(dm, float(geom.moment_radius), m)
    return np.concatenate([np.repeat(force, moment.shape[0], axis=0), np.tile(moment, (force.shape[0], 1))], axis=1)


def vertex_count(geom, m: int) -> int:
    """How many vertices ``required_vertices`` has (without building them)."""
    count = m if geom.force_radius > 0 else 1
    if geom.dof > geom.dim and geom.moment_radius > 0:
        count *= 2 if geom.dim == 2 else m
    return count


def check_polygon(geom, m: int) -> None:
    """Raise CdprError for too few vertices, a required set of size 0 or an LP too large."""
    need = min_vertices(geom.robot_class)
    if m < need:
        shape = "polygon" if need == 3 else "sphere's polytope"
        raise CdprError(f"--polygon: a {shape} needs at least {need} vertices, got {m}")
    if geom.force_radius <= 0.0 and (geom.dof == geom.dim or geom.moment_radius <= 0.0):
        what = "force disk" if geom.dof == 2 else "required wrench set"
        raise CdprError(f"--wfw-method lp: the {what} has radius 0, so the polygon has no size")
    count = vertex_count(geom, m)
    if count * geom.n_cables > MAX_VARIABLES:
        raise CdprError(
            f"--polygon {m}: the LP of a point would have {count} vertices x {geom.n_cables} cables "
            f"= {count * geom.n_cables} tension variables (at most {MAX_VARIABLES}); choose a smaller --polygon"
        )
