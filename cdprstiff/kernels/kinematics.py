"""Planar point-mass kinematics in numpy (single poses, the LP and full-model paths): active
lengths, the Jacobian J and the wrench matrix W = -J^T. The Geometry of every class is in
``geometry``; the compiled kernels compute the same J inside their tiles.

Batch convention (all kernels): positions come as two broadcastable arrays ``px``, ``py`` of
any shape S [m]; per-cable quantities come back as tuples of n arrays of shape S (a
structure-of-arrays layout, several times faster than (points, n, 2) arrays here). A grid is
evaluated by broadcasting ``px`` of shape (1, nx) against ``py`` of shape (rows, 1).
"""

from __future__ import annotations

import numpy as np

from .geometry import SINGULAR_RTOL, Geometry, geometry_from_robot, make_geometry

__all__ = ["SINGULAR_RTOL", "Geometry", "geometry_from_robot", "jacobian", "jacobian_rows", "make_geometry", "singular"]


def singular(geom: Geometry, px: np.ndarray, py: np.ndarray) -> np.ndarray | None:
    """Where P is within ``singular_tol`` of an anchor: bool array of the broadcast shape of
    ``px`` and ``py``, or None when no point is (the usual case, found in O(nx + ny) for a
    grid because the coordinates are tested separately first)."""
    tol = geom.singular_tol
    mask = None
    for gx, gy in geom.anchors:
        dx = np.abs(px - gx)
        dy = np.abs(py - gy)
        if not ((dx < tol).any() and (dy < tol).any()):
            continue
        near = dx * dx + dy * dy < tol * tol
        mask = near if mask is None else mask | near
    return mask


def jacobian_rows(geom: Geometry, px: np.ndarray, py: np.ndarray):
    """Rows of J (Eq. 2 of the paper, generalised to any route) and the active lengths.

    Returns
    -------
    jx, jy : tuple of n arrays, broadcast shape S of px and py
        Row i of J is (jx[i], jy[i]): the sum of the unit vectors of cable i's active
        segments, from the ground points to P [-].
    active : tuple of n arrays, shape S
        Active length l_i of each cable [m].
    """
    # Cable by cable, accumulating in place, so that few arrays are live at a time and they
    # stay in cache (measured about 1.5 x faster than materialising every anchor first).
    shared = np.count_nonzero(geom.mult, axis=0) > 1
    cache: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    jxs, jys, lens = [], [], []
    for row in geom.mult:
        jx = jy = la = None
        for k in np.flatnonzero(row):
            if k in cache:
                ux, uy, lng = cache[k]
            else:
                gx, gy = geom.anchors[k]
                dx = px - gx
                dy = py - gy
                lng = np.sqrt(dx * dx + dy * dy)  # fresh, of the broadcast shape
                inv = 1.0 / lng
                ux = dx * inv
                # in place where it can be (not for a single point, where inv is a scalar)
                uy = np.multiply(dy, inv, out=inv) if isinstance(inv, np.ndarray) else dy * inv
                if shared[k]:
                    cache[k] = (ux, uy, lng)
            m = int(row[k])
            if jx is None:
                # the first term must be an array of our own: later terms are added in place
                copy = m != 1 or shared[k]
                jx, jy, la = (m * ux, m * uy, m * lng) if copy else (ux, uy, lng)
            elif m == 1:
                jx += ux
                jy += uy
                la += lng
            else:
                jx += m * ux
                jy += m * uy
                la += m * lng
        jxs.append(jx)
        jys.append(jy)
        lens.append(la)
    return tuple(jxs), tuple(jys), tuple(lens)


def jacobian(geom: Geometry, px, py) -> np.ndarray:
    """J as an array, shape S + (n, 2), for single points or small batches (not the hot path)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        jx, jy, _ = jacobian_rows(geom, np.asarray(px, float), np.asarray(py, float))
    return np.stack([np.stack(np.broadcast_arrays(*jx), -1), np.stack(np.broadcast_arrays(*jy), -1)], -1)
