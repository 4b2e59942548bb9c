"""The robot classes' registry and kernel contract under the kernels' name: ``cdprstiff.classes``
(below every layer, so that the robot model reads it too)."""

from ..classes import *  # noqa: F403
from ..classes import PLANAR_POINT, PLANAR_RIGID, SPATIAL_POINT, SPATIAL_RIGID, __all__  # noqa: F401
