"""The robot classes: one record per class, and the contract its kernel module keeps.

Every table of the classes lives here (their names, dimension, degrees of freedom, rigid or
point, pose keys, stored fields with dtypes, units and descriptions, the option fields' words,
the statistics a sweep keeps); the rest of the package asks a ``RobotClass`` record
(``robot_class(name)``, ``class_of(robot or geometry)``) instead of testing a class's name.
This module imports numpy only (no numba), and sits below every layer (the robot model reads
its names and degrees of freedom, the kernels its fields and modules), so that anything may
use it; ``kernels.registry`` names it too.

A class is one kernel module ``cdprstiff/kernels/<module>.py`` that satisfies
``KernelModule``, plus its ``RobotClass`` record in ``REGISTRY`` below (and its tests):
docs/adding-a-robot-class.md walks through it.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Protocol

import numpy as np

__all__ = [
    "DOF",
    "END_EFFECTOR",
    "KERNEL_TAIL",
    "REGISTRY",
    "ROBOT_CLASSES",
    "SPECS_BY_CLASS",
    "STAT_FIELDS",
    "STIFFNESS_FIELDS",
    "WORKSPACE_FIELDS",
    "FieldSpec",
    "KernelModule",
    "RobotClass",
    "class_for",
    "class_of",
    "field_specs",
    "robot_class",
]


@dataclass(frozen=True)
class FieldSpec:
    """How a per-point field is stored: dtype, units, description and trailing shape."""

    dtype: type
    units: str
    long_name: str
    extra: tuple[int, ...] = ()


# ---------------------------------------------------------------- the contract of a kernel module


class KernelModule(Protocol):
    """What ``cdprstiff/kernels/<module>.py`` of a robot class provides (``compiled`` drives it).

    Every per-point array is float64 or uint8 as the class's ``fields`` say; the outputs are
    passed in ``RobotClass.kernel_order`` (the stiffness fields, then ``KERNEL_TAIL``), as
    C-contiguous arrays the driver owns. ``args`` is ``kernel_args(geom)``, made once per
    robot and reused for every call.

    kernel_args(geom) -> tuple
        The compiled kernel's arrays and parameters of a Geometry (``geometry.Geometry``),
        the tile size T last.
    row_inputs(geom, xs, coords) -> tuple
        The leading arguments of ``_rows`` for grid rows: ``xs`` (nx,) [m] across every row
        and the rows' coordinates ``coords`` (``RobotClass.row_axes``: (rows,) arrays).
    point_inputs(geom, poses) -> tuple
        The leading arguments of ``_points`` for N poses (``RobotClass.pose_keys``: (N,)
        arrays; the orientation optional, default the robot's).
    _rows(*row_inputs, args, outs) ; _points(*point_inputs, args, outs)
        Compiled: every field of every row (outs (rows, nx)) or pose (outs (N,)), tile by
        tile through the same compiled ``_tile``, so that a pose's fields are bitwise the
        same through either.
    _tile(...)
        Compiled: the fields of T poses at once (structure of arrays, loops LLVM vectorises;
        ``_common``), in named stages (``inline="always"`` helpers).
    stiffness_fields(bk, sing, T, scratch, o_f, o0, definite)
        Compiled: the stiffness fields (``RobotClass.stiffness``, in o_f) of K given as its
        packed upper-triangle rows bk (dof (dof + 1) / 2, T); NaN where ``sing`` or K is
        singular (``definite``: the elastic K; else the full model's, maybe indefinite).
        ``scratch`` (``STIFFNESS_SCRATCH`` rows, T). The tile and the full model share it.
    STIFFNESS_SCRATCH : int
        Rows of ``stiffness_fields``'s scratch.

    The class's single-pose and batched numpy twins (``RobotClass.twin``): ``pose`` and
    ``batch`` serve every class (J, K, the tension term, from the Geometry's dim and rigid
    flag); a class whose numbers were fixed before them keeps its own (``twin`` names it).
    """

    STIFFNESS_SCRATCH: int

    def kernel_args(self, geom: Any) -> tuple: ...

    def row_inputs(self, geom: Any, xs: np.ndarray, coords: Mapping[str, np.ndarray]) -> tuple: ...

    def point_inputs(self, geom: Any, poses: Mapping[str, Any]) -> tuple: ...


# ---------------------------------------------------------------- fields

END_EFFECTOR = "P"  # the single platform point of a point mass, at the platform origin (robot files' routes)
_F8, _U1 = np.float64, np.uint8
WORKSPACE_FIELDS = ("wcw", "wfw", "wfw_margin", "wcw_margin")
# the kernels' outputs after the stiffness fields, in this order
KERNEL_TAIL = ("wfw_margin", "wcw_margin", "wcw", "wfw")
STAT_FIELDS = ("lambda_min", "lambda_max", "ratio")  # the paper's Table 3: every class has them

_WS = {
    "wcw": FieldSpec(_U1, "1", "1 inside the wrench-closure workspace (wcw_margin > 1e-12)"),
    "wfw": FieldSpec(_U1, "1", "1 inside the wrench-feasible workspace (wfw_margin > its tolerance)"),
}
# the WCW margin of unit columns: > 0 exactly inside, 0 on the boundary (analysis.margins)
_WCM = {"wcw_margin": FieldSpec(_F8, "1", "wrench-closure margin of the unit columns, > 1e-12 inside the WCW")}
_T = "translational stiffness under a pure force (Schur complement of K's rotational block)"
_R = "rotational stiffness under a pure moment (Schur complement of K's translational block)"
_M = "capacity margin of the force x moment set (N and N m mixed), > its tolerance inside the WFW"


def _eig(which: str, of: str = "eigenvalue of the stiffness matrix K") -> FieldSpec:
    return FieldSpec(_F8, "N/m", f"{which} {of}")


_RATIO = FieldSpec(_F8, "1", "lambda_min / lambda_max")

# the option fields in the words of a rigid body's wrench (force, moment) or a spatial point's
# force ball (``fields.OPTION_SPECS`` has the planar point mass's)
_RIGID_OPTION_TEXT = {
    "wfw_alpha": "largest scale of the polytope about the required wrench set the cables can apply (LP); "
    "wfw = alpha >= 1; -inf: the LP is infeasible (the centre wrench is not available); nan: not solved or singular",
    "tension": "minimum 2-norm tensions t with W t = (force centre, moment centre), tmin <= t <= tmax; nan where none",
}
_SPATIAL_POINT_TEXT = {
    "wfw_alpha": "largest scale of the polytope about the force ball the cables can apply (LP); wfw = alpha >= 1; "
    "-inf: the LP is infeasible (the centre force is not available); nan: not solved or singular",
}


# ---------------------------------------------------------------- the record


@dataclass(frozen=True)
class RobotClass:
    """One robot class: what the package needs to know of it, in one place.

    name : the class's name in robot files, result files and messages (``planar_point``)
    dim : dimension of the points (2 or 3); dof : of the pose q and the wrench w
    rigid : a rigid platform (body points, moments) rather than a point mass
    orientation_key : the key of a pose's orientation in ``poses`` / ``coords`` ("phi",
        "orientation") or None; orientation_names : its angles' names as robot files give
        them (("phi",), ("roll", "pitch", "yaw"), or ())
    row_axes : the leading coordinates of grid rows (``compiled.evaluate_rows``'s ``coords``;
        the orientation key optional)
    fields : every stored field of the plain sweep, in storage order: name -> FieldSpec
    module : the kernel module under cdprstiff/kernels/ (``KernelModule``)
    twin : the module of the class's own numpy twin (single pose and batches: LP, full
        model, point report), None for the common ``pose`` / ``batch``
    description : one line for ``show``
    option_text : the option fields' descriptions in the class's words (``fields.Options.specs``)
    """

    name: str
    dim: int
    dof: int
    rigid: bool
    orientation_key: str | None
    orientation_names: tuple[str, ...]
    row_axes: tuple[str, ...]
    fields: Mapping[str, FieldSpec]
    module: str
    description: str
    twin: str | None = None
    option_text: Mapping[str, str] = field(default_factory=dict)

    @property
    def label(self) -> str:
        """The name in prose: ``planar point``."""
        return self.name.replace("_", " ")

    @property
    def point(self) -> bool:
        return not self.rigid

    @property
    def orientation_size(self) -> int:
        """The orientation's angles: 0 (a point mass), 1 (phi) or 3 (roll, pitch, yaw)."""
        return len(self.orientation_names)

    @property
    def position_keys(self) -> tuple[str, ...]:
        """("x", "y") or ("x", "y", "z")."""
        return ("x", "y", "z")[: self.dim]

    @property
    def pose_keys(self) -> tuple[str, ...]:
        """The keys of a pose: the position's, then the orientation's (optional)."""
        return self.position_keys + ((self.orientation_key,) if self.orientation_key else ())

    def takes(self, key: str) -> bool:
        """Whether a pose of this class has the coordinate ``key`` ("z", "phi", "orientation")."""
        return key in self.pose_keys

    @property
    def default_orientation(self) -> tuple[float, ...]:
        """The orientation of a robot that gives none: zeros (() for a point mass)."""
        return (0.0,) * self.orientation_size

    @property
    def stiffness(self) -> tuple[str, ...]:
        """The stiffness fields (every field but the workspaces'), in storage order."""
        return tuple(name for name in self.fields if name not in WORKSPACE_FIELDS)

    @property
    def stats(self) -> tuple[str, ...]:
        """The fields whose means over the WCW a sweep reports: Table 3's, then the class's further ones."""
        return (*STAT_FIELDS, *(name for name in self.stiffness if name not in STAT_FIELDS))

    @property
    def kernel_order(self) -> tuple[str, ...]:
        """The order of the compiled kernel's outputs: the stiffness fields, then ``KERNEL_TAIL``."""
        return (*self.stiffness, *KERNEL_TAIL)

    def kernel(self) -> KernelModule:
        """The compiled kernel module (imported on first use: it imports numba)."""
        return importlib.import_module(f"{__package__}.kernels.{self.module}")

    def twin_module(self):
        """The numpy twin's module: the class's own (``twin``), or None for the common pose/batch."""
        return None if self.twin is None else importlib.import_module(f"{__package__}.kernels.{self.twin}")


def _frozen(d: dict) -> Mapping:
    return MappingProxyType(dict(d))


PLANAR_POINT = RobotClass(
    name="planar_point",
    dim=2,
    dof=2,
    rigid=False,
    orientation_key=None,
    orientation_names=(),
    row_axes=("y",),
    fields=_frozen(
        {
            "lambda_min": _eig("smallest"),
            "lambda_max": _eig("largest"),
            "ratio": _RATIO,
            **_WS,
            "wfw_margin": FieldSpec(_F8, "N", "capacity margin of the force disk, > its tolerance inside the WFW"),
            **_WCM,
        }
    ),
    module="planar_point",
    twin="planar_point_twin",
    description="planar point mass (pose x, y; force 2)",
)
SPATIAL_POINT = RobotClass(
    name="spatial_point",
    dim=3,
    dof=3,
    rigid=False,
    orientation_key=None,
    orientation_names=(),
    row_axes=("z", "y"),
    fields=_frozen(
        {
            "lambda_min": _eig("smallest"),
            "lambda_mid": _eig("middle"),
            "lambda_max": _eig("largest"),
            "ratio": _RATIO,
            **_WS,
            "wfw_margin": FieldSpec(_F8, "N", "capacity margin of the force ball, > its tolerance inside the WFW"),
            **_WCM,
        }
    ),
    module="spatial_point",
    description="spatial point mass (pose x, y, z; force 3)",
    option_text=_frozen(_SPATIAL_POINT_TEXT),
)
PLANAR_RIGID = RobotClass(
    name="planar_rigid",
    dim=2,
    dof=3,
    rigid=True,
    orientation_key="phi",
    orientation_names=("phi",),
    row_axes=("phi", "y"),
    fields=_frozen(
        {
            "lambda_min": _eig("smallest", _T),
            "lambda_max": _eig("largest", _T),
            "ratio": _RATIO,
            "rot": FieldSpec(_F8, "N m/rad", _R),
            **_WS,
            "wfw_margin": FieldSpec(_F8, "N", _M),
            **_WCM,
        }
    ),
    module="planar_rigid",
    description="planar rigid body (pose x, y, phi; force 2, moment 1)",
    option_text=_frozen(_RIGID_OPTION_TEXT),
)
SPATIAL_RIGID = RobotClass(
    name="spatial_rigid",
    dim=3,
    dof=6,
    rigid=True,
    orientation_key="orientation",
    orientation_names=("roll", "pitch", "yaw"),
    row_axes=("z", "y"),
    fields=_frozen(
        {
            "lambda_min": _eig("smallest", _T),
            "lambda_mid": _eig("middle", _T),
            "lambda_max": _eig("largest", _T),
            "ratio": _RATIO,
            "rot_min": FieldSpec(_F8, "N m/rad", f"smallest {_R}"),
            "rot_max": FieldSpec(_F8, "N m/rad", f"largest {_R}"),
            **_WS,
            "wfw_margin": FieldSpec(_F8, "N", _M),
            **_WCM,
        }
    ),
    module="spatial_rigid",
    description="spatial rigid body (pose x, y, z and orientation; force 3, moment 3)",
    option_text=_frozen(_RIGID_OPTION_TEXT),
)

# The registration: a new class is one more record here (and its kernel module).
REGISTRY: Mapping[str, RobotClass] = _frozen(
    {c.name: c for c in (PLANAR_POINT, SPATIAL_POINT, PLANAR_RIGID, SPATIAL_RIGID)}
)

ROBOT_CLASSES = tuple(REGISTRY)
DOF = _frozen({name: c.dof for name, c in REGISTRY.items()})
SPECS_BY_CLASS = _frozen({name: c.fields for name, c in REGISTRY.items()})
STIFFNESS_FIELDS = _frozen({name: c.stiffness for name, c in REGISTRY.items()})


def robot_class(name: str) -> RobotClass:
    """The record of the class ``name``; ValueError naming the classes for an unknown one."""
    try:
        return REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown robot class {name!r}; the classes are {', '.join(ROBOT_CLASSES)}") from None


def class_of(thing: Any) -> RobotClass:
    """The record of a robot, a Geometry, a report dict (anything with ``robot_class``) or a name."""
    if isinstance(thing, RobotClass):
        return thing
    if isinstance(thing, str):
        return robot_class(thing)
    if isinstance(thing, Mapping):
        return robot_class(thing.get("robot_class", PLANAR_POINT.name))  # reports before the four classes
    return robot_class(thing.robot_class)


def class_for(dim: int, rigid: bool) -> RobotClass:
    """The class of points of dimension ``dim`` with (``rigid``) or without a platform."""
    for c in REGISTRY.values():
        if c.dim == dim and c.rigid == bool(rigid):
            return c
    raise ValueError(f"no robot class of dimension {dim} ({'rigid body' if rigid else 'point mass'})")


def field_specs(name: str) -> dict[str, FieldSpec]:
    """The fields of a class's kernel, in storage order: name -> FieldSpec (dtype, units, long_name)."""
    return dict(robot_class(name).fields)
