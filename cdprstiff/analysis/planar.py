"""The planar point mass for the analysis: margins and fields at any points, and its singular points."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels.fields import evaluate
from ..kernels.geometry import Geometry
from ..kernels.planar_point_twin import jacobian_rows, singular
from .adaptive import Singularity
from .margins import wcw_margin, wcw_tolerance, wfw_tolerance


def wrench_matrices(geom: Geometry, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """W = -J^T at points: shape S + (2, n), S the broadcast shape of px and py [-]."""
    with np.errstate(divide="ignore", invalid="ignore"):
        jx, jy, _ = jacobian_rows(geom, np.asarray(px, float), np.asarray(py, float))
    shape = np.broadcast_shapes(np.shape(px), np.shape(py))
    jx = np.stack([np.broadcast_to(v, shape) for v in jx], axis=-1)
    jy = np.stack([np.broadcast_to(v, shape) for v in jy], axis=-1)
    return -np.stack([jx, jy], axis=-2)


def planar_margins(geom: Geometry, px: np.ndarray, py: np.ndarray) -> dict[str, np.ndarray]:
    """Both margins and their decision tolerances at points, arrays of the broadcast shape S.

    Returns ``wcw_margin`` [-] (``margins.wcw_margin`` of W), ``wcw_tol``, ``wfw_margin``
    [N] (the kernels' capacity margin) and ``wfw_tol`` (``wfw_tolerance``); NaN margins at
    singular poses (P on an anchor), as the sweep's stiffness.
    """
    px = np.asarray(px, dtype=float)
    py = np.asarray(py, dtype=float)
    W = wrench_matrices(geom, px, py)
    fields = evaluate(geom, px, py)
    margin = wcw_margin(W)
    sing = singular(geom, px, py)
    if sing is not None:
        margin = np.where(np.broadcast_to(sing, margin.shape), np.nan, margin)
    return {
        "wcw_margin": margin,
        "wcw_tol": wcw_tolerance(W),
        "wfw_margin": fields["wfw_margin"],
        "wfw_tol": wfw_tolerance(W, geom.tmax, geom.center, geom.radius),
    }


@dataclass(frozen=True)
class PlanarEvaluator:
    """The ``integrate`` callback of a planar point mass (picklable: a Geometry inside).

    ``evaluator(points)`` with points (P, 2) [m] returns ``wcw_margin``, ``wfw_margin`` [N],
    ``lambda_min``, ``lambda_max`` [N/m] and ``ratio``, each (P,), from the sweep's own
    kernel (``kernels.fields.evaluate``, elastic K = J^T D J) and ``wcw_margin``; NaN at
    singular poses.
    """

    geom: Geometry

    def __call__(self, points: np.ndarray) -> dict[str, np.ndarray]:
        points = np.asarray(points, dtype=float)
        px, py = points[:, 0], points[:, 1]
        out = dict(evaluate(self.geom, px, py))
        margin = wcw_margin(wrench_matrices(self.geom, px, py))
        sing = singular(self.geom, px, py)
        if sing is not None:
            margin[sing] = np.nan
        out["wcw_margin"] = margin
        return out


def singularities(geom: Geometry) -> tuple[Singularity, ...]:
    """Every anchor as a singular point, with the strength of lambda_max where cables end
    there with no other length; and every isolated point where a cable's column vanishes.

    A cable whose active segments all join one anchor B (m of them) and which has no
    passive length has l = m r and J row m u (r = |P - B|), so K gains EA m / r u u^T and
    lambda_max = sum of those EA m / r + a bounded rest as r -> 0 (classic [B, P]: EA / r;
    superposed [B, P, B, B, P]: 3 EA / r). Cables with passive segments or other anchors
    keep a finite length: their anchors make the fields discontinuous, not infinite.
    """
    out = []
    for k, position in enumerate(geom.anchors):
        c = 0.0
        for i in range(geom.n_cables):
            row = geom.mult[i]
            if row[k] and np.count_nonzero(row) == 1 and geom.passive[i] == 0.0:
                c += float(geom.ea[i] * row[k])
        strengths = {"lambda_max": c} if c else {}
        out.append(Singularity(tuple(float(v) for v in position), strengths))
    out.extend(Singularity(tuple(float(v) for v in p)) for p in zero_column_points(geom))
    return tuple(out)


def zero_column_points(geom: Geometry) -> list[np.ndarray]:
    """Isolated points where a cable's column sum_k m_k u_k vanishes (u_k the unit vector
    from anchor k to P, m_k its multiplicity), e.g. the Fermat point of a [B, P, E, M, P]
    cable's anchors.

    There the column's direction turns through every angle around the point, so both
    margins are discontinuous and a workspace can have a corner with its apex there, like
    at an anchor. The column is the gradient of sum_k m_k |P - A_k|, so the point is that
    function's minimiser, the weighted geometric median (Weiszfeld's iteration), where it is
    not an anchor. Two anchors of equal weight have a segment of zeros instead (a [B, P, E]
    cable on BE), whose ends are anchors: none is returned for it.
    """
    out = []
    for row in geom.mult:
        k = np.flatnonzero(row)
        if k.size < 2:
            continue
        A, m = geom.anchors[k], row[k].astype(float)
        if k.size == 2 and m[0] == m[1]:
            continue
        p = (m[:, None] * A).sum(axis=0) / m.sum()
        scale = float(np.abs(A).max()) + 1.0
        for _ in range(500):
            dist = np.sqrt(((A - p) ** 2).sum(axis=1))
            if dist.min() < 1e-12 * scale:
                break  # at an anchor: that anchor is singular already
            w = m / dist
            new = (w[:, None] * A).sum(axis=0) / w.sum()
            done = np.abs(new - p).max() < 1e-15 * scale
            p = new
            if done:
                break
        dist = np.sqrt(((A - p) ** 2).sum(axis=1))
        if dist.min() < 1e-9 * scale:
            continue
        residual = np.abs((m[:, None] * (p - A) / dist[:, None]).sum(axis=0)).max()
        if residual < 1e-9 * m.sum():
            out.append(p)
    return out
