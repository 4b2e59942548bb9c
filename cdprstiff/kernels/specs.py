"""What each robot class stores per pose (field names, dtypes, units and descriptions): the
records of ``registry``, under the names the package has always imported."""

from __future__ import annotations

from ..classes import SPECS_BY_CLASS, STIFFNESS_FIELDS, FieldSpec, field_specs
from . import registry as _registry

__all__ = [
    "PLANAR_POINT",
    "PLANAR_RIGID",
    "SPATIAL_POINT",
    "SPATIAL_RIGID",
    "SPECS_BY_CLASS",
    "STIFFNESS_FIELDS",
    "FieldSpec",
    "field_specs",
]

PLANAR_POINT = dict(_registry.PLANAR_POINT.fields)
SPATIAL_POINT = dict(_registry.SPATIAL_POINT.fields)
PLANAR_RIGID = dict(_registry.PLANAR_RIGID.fields)
SPATIAL_RIGID = dict(_registry.SPATIAL_RIGID.fields)
