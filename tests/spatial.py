"""A spatial point mass with classic cables, evaluated from first principles, for 3-D tests of
the analysis (the kernels of spatial robots are written elsewhere): its WCW is the
tetrahedron of its four anchors."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cdprstiff.analysis import wcw_margin, wfw_margin

# four anchors around the origin, inside the box [-1, 1]^3
TETRAHEDRON = np.array([[0.9, 0.1, -0.5], [-0.6, 0.8, -0.5], [-0.4, -0.8, -0.45], [0.05, 0.0, 0.95]])


def tetrahedron_volume(A: np.ndarray) -> float:
    return abs(np.linalg.det(A[1:] - A[0])) / 6


@dataclass(frozen=True)
class Spatial:
    """Classic cables from ``anchors`` (n, 3) to P; K = sum EA/l u u^T; the ``integrate``
    callback (points (m, 3) -> fields) and the WCW margin alone (``wcw``)."""

    anchors: np.ndarray
    ea: float = 1e-3
    tmin: float = 0.1
    tmax: float = 1.0
    radius: float = 0.05

    def wrench(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = self.anchors[None, :, :] - np.asarray(points, float)[:, None, :]  # P -> anchor
        length = np.linalg.norm(d, axis=2)
        with np.errstate(invalid="ignore", divide="ignore"):
            u = d / length[:, :, None]
        return np.transpose(u, (0, 2, 1)), length  # W (m, 3, n): unit tension pulls P to the anchor

    def wcw(self, points: np.ndarray) -> np.ndarray:
        return wcw_margin(self.wrench(points)[0])

    def __call__(self, points: np.ndarray) -> dict[str, np.ndarray]:
        W, length = self.wrench(points)
        n = self.anchors.shape[0]
        with np.errstate(invalid="ignore", divide="ignore"):
            K = np.einsum("pn,pin,pjn->pij", self.ea / length, W, W)
        bad = ~np.isfinite(K).all(axis=(1, 2))
        ev = np.linalg.eigvalsh(np.where(bad[:, None, None], 0.0, K))
        out = {
            "wcw_margin": wcw_margin(W),
            "wfw_margin": wfw_margin(W, np.full(n, self.tmin), np.full(n, self.tmax), np.zeros(3), self.radius),
            "lambda_min": ev[:, 0],
            "lambda_max": ev[:, -1],
        }
        with np.errstate(invalid="ignore", divide="ignore"):
            out["ratio"] = ev[:, 0] / ev[:, -1]
        return {k: np.where(bad, np.nan, v) for k, v in out.items()}
