"""Wrench-matrix helpers of the planar point mass in numpy (the LP and full-model paths) and the
workspace thresholds; the workspace tests themselves are compiled (``planar_point``,
``_shared``), the former numpy versions are the tests' reference (tests/reference_numpy.py).
"""

from __future__ import annotations

import numpy as np

from ._common import PARALLEL_RTOL, ZERO_COLUMN

__all__ = ["PARALLEL_RTOL", "ZERO_COLUMN", "column_crosses"]


def column_crosses(jx, jy) -> dict[tuple[int, int], np.ndarray]:
    """a[(j, i)] = J_j x J_i for j < i, arrays of shape S (and a_ij = -a_ji)."""
    n = len(jx)
    return {(j, i): jx[j] * jy[i] - jy[j] * jx[i] for j in range(n) for i in range(j + 1, n)}
