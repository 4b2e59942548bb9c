"""Former home of the planar point mass's numpy kinematics, kept so that old imports work:
``Geometry`` and its constructors are ``geometry``'s, ``jacobian_rows`` and ``singular`` the
planar point mass's numpy twin's (``planar_point_twin``). New code imports from those."""

from __future__ import annotations

from .geometry import SINGULAR_RTOL, Geometry, geometry_from_robot, make_geometry
from .planar_point_twin import jacobian_rows, singular

__all__ = ["SINGULAR_RTOL", "Geometry", "geometry_from_robot", "jacobian_rows", "make_geometry", "singular"]
