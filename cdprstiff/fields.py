"""Pure, batched: every per-point field of a sweep at once (the hot path)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kinematics import Geometry, jacobian_rows, singular
from .stiffness import eigenvalues_sym2, elastic_stiffness
from .workspace import capacity_margin, column_crosses, column_norms, wrench_closure


@dataclass(frozen=True)
class FieldSpec:
    """How a per-point field is stored: dtype, units, description and trailing shape."""

    dtype: type
    units: str
    long_name: str
    extra: tuple[int, ...] = ()


SPECS = {
    "lambda_min": FieldSpec(np.float64, "N/m", "smallest eigenvalue of the stiffness matrix K"),
    "lambda_max": FieldSpec(np.float64, "N/m", "largest eigenvalue of the stiffness matrix K"),
    "ratio": FieldSpec(np.float64, "1", "lambda_min / lambda_max"),
    "wcw": FieldSpec(np.uint8, "1", "1 inside the wrench-closure workspace"),
    "wfw": FieldSpec(np.uint8, "1", "1 inside the wrench-feasible workspace"),
    "wfw_margin": FieldSpec(np.float64, "N", "capacity margin of the force disk, >= 0 inside the WFW"),
}
FIELDS = tuple(SPECS)
DTYPES = {name: spec.dtype for name, spec in SPECS.items()}
UNITS = {name: spec.units for name, spec in SPECS.items()}


def empty_fields(shape: tuple[int, ...]) -> dict[str, np.ndarray]:
    """Uninitialised output arrays for ``evaluate``."""
    return {name: np.empty(shape, dtype=DTYPES[name]) for name in FIELDS}


def evaluate(
    geom: Geometry, px: np.ndarray, py: np.ndarray, out: dict[str, np.ndarray] | None = None
) -> dict[str, np.ndarray]:
    """Stiffness eigenvalues, WCW and WFW membership and capacity margin at points.

    Parameters
    ----------
    geom : Geometry
    px, py : ndarray, broadcastable to shape S [m]
    out : dict of arrays of shape S, optional
        Where to write the results (as made by ``empty_fields``).

    Returns
    -------
    dict of arrays of shape S, keys FIELDS: ``lambda_min``, ``lambda_max`` [N/m] and
    ``ratio`` of K = J^T D J with D = diag(E_i A_i / total length_i) (paper, Eq. 12 without
    the tension term); ``wcw``, ``wfw`` (uint8 0/1); ``wfw_margin`` [N]. Singular points
    (P on the ground point of an active segment) are outside both workspaces with nan
    stiffness and margin.
    """
    px = np.asarray(px, dtype=float)
    py = np.asarray(py, dtype=float)
    shape = np.broadcast_shapes(px.shape, py.shape)
    if out is None:
        out = empty_fields(shape)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        jx, jy, active = jacobian_rows(geom, px, py)
        k = [ea / (la + lp) if lp else ea / la for ea, la, lp in zip(geom.ea, active, geom.passive, strict=True)]
        lmin, lmax = eigenvalues_sym2(*elastic_stiffness(jx, jy, k))
        np.copyto(out["lambda_min"], lmin)
        np.copyto(out["lambda_max"], lmax)
        np.divide(lmin, lmax, out=out["ratio"])
        a = column_crosses(jx, jy)
        norms, nonzero = column_norms(jx, jy)
        np.copyto(out["wcw"], wrench_closure(a, nonzero))
        margin = capacity_margin(jx, jy, a, norms, nonzero, geom.tmin, geom.tmax, geom.center, geom.radius)
        if np.isnan(margin).any():
            # every column zero: the available forces are the origin alone
            margin = np.where(np.isnan(margin), -(geom.radius + np.hypot(*geom.center)), margin)
        np.copyto(out["wfw_margin"], margin)
        np.greater_equal(margin, 0.0, out=out["wfw"], casting="unsafe")
    sing = singular(geom, px, py)
    if sing is not None:
        sing = np.broadcast_to(sing, shape)
        for name in ("lambda_min", "lambda_max", "ratio", "wfw_margin"):
            out[name][sing] = np.nan
        out["wcw"][sing] = 0
        out["wfw"][sing] = 0
    return out
