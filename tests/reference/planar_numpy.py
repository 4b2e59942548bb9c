"""The planar point mass's J as one array, from its numpy twin's rows (only the tests use it;
formerly ``cdprstiff.kernels.kinematics.jacobian``)."""

from __future__ import annotations

import numpy as np

from cdprstiff.kernels.planar_point_twin import jacobian_rows


def jacobian(geom, px, py) -> np.ndarray:
    """J as an array, shape S + (n, 2), for single points or small batches (not the hot path)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        jx, jy, _ = jacobian_rows(geom, np.asarray(px, float), np.asarray(py, float))
    return np.stack([np.stack(np.broadcast_arrays(*jx), -1), np.stack(np.broadcast_arrays(*jy), -1)], -1)
