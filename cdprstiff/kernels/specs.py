"""What each robot class stores per pose: field names, dtypes, units and descriptions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FieldSpec:
    """How a per-point field is stored: dtype, units, description and trailing shape."""

    dtype: type
    units: str
    long_name: str
    extra: tuple[int, ...] = ()


_F8, _U1 = np.float64, np.uint8
_WS = {
    "wcw": FieldSpec(_U1, "1", "1 inside the wrench-closure workspace (wcw_margin > 1e-12)"),
    "wfw": FieldSpec(_U1, "1", "1 inside the wrench-feasible workspace (wfw_margin > its tolerance)"),
}
# the WCW margin of unit columns: > 0 exactly inside, 0 on the boundary (analysis.margins)
_WCM = {"wcw_margin": FieldSpec(_F8, "1", "wrench-closure margin of the unit columns, > 1e-12 inside the WCW")}

PLANAR_POINT = {
    "lambda_min": FieldSpec(_F8, "N/m", "smallest eigenvalue of the stiffness matrix K"),
    "lambda_max": FieldSpec(_F8, "N/m", "largest eigenvalue of the stiffness matrix K"),
    "ratio": FieldSpec(_F8, "1", "lambda_min / lambda_max"),
    **_WS,
    "wfw_margin": FieldSpec(_F8, "N", "capacity margin of the force disk, > its tolerance inside the WFW"),
    **_WCM,
}
SPATIAL_POINT = {
    "lambda_min": FieldSpec(_F8, "N/m", "smallest eigenvalue of the stiffness matrix K"),
    "lambda_mid": FieldSpec(_F8, "N/m", "middle eigenvalue of the stiffness matrix K"),
    "lambda_max": FieldSpec(_F8, "N/m", "largest eigenvalue of the stiffness matrix K"),
    "ratio": FieldSpec(_F8, "1", "lambda_min / lambda_max"),
    **_WS,
    "wfw_margin": FieldSpec(_F8, "N", "capacity margin of the force ball, > its tolerance inside the WFW"),
    **_WCM,
}
_T = "translational stiffness under a pure force (Schur complement of K's rotational block)"
_R = "rotational stiffness under a pure moment (Schur complement of K's translational block)"
_M = "capacity margin of the force x moment set (N and N m mixed), > its tolerance inside the WFW"
PLANAR_RIGID = {
    "lambda_min": FieldSpec(_F8, "N/m", f"smallest {_T}"),
    "lambda_max": FieldSpec(_F8, "N/m", f"largest {_T}"),
    "ratio": FieldSpec(_F8, "1", "lambda_min / lambda_max"),
    "rot": FieldSpec(_F8, "N m/rad", _R),
    **_WS,
    "wfw_margin": FieldSpec(_F8, "N", _M),
    **_WCM,
}
SPATIAL_RIGID = {
    "lambda_min": FieldSpec(_F8, "N/m", f"smallest {_T}"),
    "lambda_mid": FieldSpec(_F8, "N/m", f"middle {_T}"),
    "lambda_max": FieldSpec(_F8, "N/m", f"largest {_T}"),
    "ratio": FieldSpec(_F8, "1", "lambda_min / lambda_max"),
    "rot_min": FieldSpec(_F8, "N m/rad", f"smallest {_R}"),
    "rot_max": FieldSpec(_F8, "N m/rad", f"largest {_R}"),
    **_WS,
    "wfw_margin": FieldSpec(_F8, "N", _M),
    **_WCM,
}
SPECS_BY_CLASS = {
    "planar_point": PLANAR_POINT,
    "spatial_point": SPATIAL_POINT,
    "planar_rigid": PLANAR_RIGID,
    "spatial_rigid": SPATIAL_RIGID,
}
STIFFNESS_FIELDS = {
    cls: tuple(name for name in specs if name not in ("wcw", "wfw", "wfw_margin", "wcw_margin"))
    for cls, specs in SPECS_BY_CLASS.items()
}


def field_specs(robot_class: str) -> dict[str, FieldSpec]:
    """The fields of a class's kernel, in storage order: name -> FieldSpec (dtype, units, long_name)."""
    return dict(SPECS_BY_CLASS[robot_class])
