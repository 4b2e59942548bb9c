"""Pure, batched: every per-point field of a sweep at once (the hot path)."""

from __future__ import annotations

import numpy as np

from .kinematics import Geometry, jacobian_rows, singular
from .stiffness import eigenvalues_sym2, elastic_stiffness
from .workspace import capacity_margin, column_crosses, wrench_closure

FIELDS = ("lambda_min", "lambda_max", "ratio", "wcw", "wfw", "wfw_margin")
DTYPES = {
    "lambda_min": np.float64,
    "lambda_max": np.float64,
    "ratio": np.float64,
    "wcw": np.uint8,
    "wfw": np.uint8,
    "wfw_margin": np.float64,
}
UNITS = {"lambda_min": "N/m", "lambda_max": "N/m", "ratio": "1", "wcw": "1", "wfw": "1", "wfw_margin": "N"}


def evaluate(geom: Geometry, px: np.ndarray, py: np.ndarray) -> dict[str, np.ndarray]:
    """Stiffness eigenvalues, WCW and WFW membership and capacity margin at points.

    Parameters
    ----------
    geom : Geometry
    px, py : ndarray, broadcastable to shape S [m]

    Returns
    -------
    dict of arrays of shape S, keys FIELDS: ``lambda_min``, ``lambda_max`` [N/m] and
    ``ratio`` of K = J^T D J with D = diag(E_i A_i / total length_i); ``wcw``, ``wfw``
    (uint8 0/1); ``wfw_margin`` [N]. Singular points (P on an anchor) are outside both
    workspaces with nan stiffness and margin.
    """
    shape = np.broadcast_shapes(np.shape(px), np.shape(py))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        jx, jy, active, lengths = jacobian_rows(geom, px, py)
        k = tuple(ea / (la + lp) for ea, la, lp in zip(geom.ea, active, geom.passive, strict=True))
        lmin, lmax = eigenvalues_sym2(*elastic_stiffness(jx, jy, k))
        ratio = lmin / lmax
        a = column_crosses(jx, jy)
        wcw = wrench_closure(jx, jy, a)
        margin = capacity_margin(jx, jy, a, geom.tmin, geom.tmax, geom.center, geom.radius)
        if geom.n_cables and np.isnan(margin).any():
            # every column zero: Z is the origin alone
            margin = np.where(np.isnan(margin), -(geom.radius + np.hypot(*geom.center)), margin)
        wfw = margin >= 0
    out = {
        "lambda_min": np.broadcast_to(lmin, shape),
        "lambda_max": np.broadcast_to(lmax, shape),
        "ratio": np.broadcast_to(ratio, shape),
        "wcw": np.broadcast_to(wcw, shape),
        "wfw": np.broadcast_to(wfw, shape),
        "wfw_margin": np.broadcast_to(margin, shape),
    }
    out = {name: np.array(v, dtype=DTYPES[name]) for name, v in out.items()}
    sing = np.broadcast_to(singular(geom, lengths), shape)
    if sing.any():
        for name in ("lambda_min", "lambda_max", "ratio", "wfw_margin"):
            out[name][sing] = np.nan
        out["wcw"][sing] = 0
        out["wfw"][sing] = 0
    return out
