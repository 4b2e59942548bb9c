"""Compiled kernel of the spatial 3-DOF point mass: every field at once, per tile of points.

Pose q = (x, y, z) [m], wrench w = force (3) [N]. J row i = sum of the unit vectors of cable
i's active segments (from the ground points to P); K = J^T D J; ``lambda_min`` <=
``lambda_mid`` <= ``lambda_max`` its eigenvalues (closed form, absolute error about eps
lambda_max) and ``ratio`` = min / max; WCW and the capacity margin over the facets of the
3-D zonotope (pairs of columns, normals their cross products), see ``_shared`` and ``_common``
for the rules of zero, parallel and rank-deficient columns.
"""

from __future__ import annotations

import math

import numpy as np

from . import _shared as sh
from ._common import as_f8, tile_for

FIELD_NAMES = ("lambda_min", "lambda_mid", "lambda_max", "ratio", "wcw", "wfw", "wfw_margin")
STIFF = ("lambda_min", "lambda_mid", "lambda_max", "ratio")
DOF, DIM = 3, 3


@sh.jit
def _tile(px, py, pz, t0, t1, gx, gy, gz, mult, ea, passive, tmid, half, c, prm, bufs, o_f, o_b, o0):
    bu, bj, bla, bnorm, bnz, sing, bk, ws, nrm, members, tmp = bufs
    s = gx.size
    n = ea.size
    T = t1 - t0
    tol2 = prm[sh.P_TOL2]
    for t in range(T):
        sing[t] = 0
    for k in range(s):
        ux = bu[4 * k]
        uy = bu[4 * k + 1]
        uz = bu[4 * k + 2]
        ln = bu[4 * k + 3]
        g0 = gx[k]
        g1 = gy[k]
        g2 = gz[k]
        for t in range(T):
            dx = px[t0 + t] - g0
            dy = py[t0 + t] - g1
            dz = pz[t0 + t] - g2
            d2 = dx * dx + dy * dy + dz * dz
            lng = math.sqrt(d2)
            inv = 1.0 / lng
            ux[t] = dx * inv
            uy[t] = dy * inv
            uz[t] = dz * inv
            ln[t] = lng
            if d2 < tol2:
                sing[t] = 1
    for i in range(n):
        jx = bj[3 * i]
        jy = bj[3 * i + 1]
        jz = bj[3 * i + 2]
        la = bla[i]
        for t in range(T):
            jx[t] = 0.0
            jy[t] = 0.0
            jz[t] = 0.0
            la[t] = 0.0
        for k in range(s):
            m = mult[i, k]
            if m == 0.0:
                continue
            ux = bu[4 * k]
            uy = bu[4 * k + 1]
            uz = bu[4 * k + 2]
            ln = bu[4 * k + 3]
            for t in range(T):
                jx[t] += m * ux[t]
                jy[t] += m * uy[t]
                jz[t] += m * uz[t]
                la[t] += m * ln[t]
    sh.elastic_k(bj, bla, ea, passive, n, DOF, T, bk)
    lmin, lmid, lmax, ratio = o_f[0], o_f[1], o_f[2], o_f[3]
    for t in range(T):
        lo, mi, hi = sh.eig_sym3(bk[0, t], bk[1, t], bk[2, t], bk[3, t], bk[4, t], bk[5, t])
        if sing[t] != 0:
            lo = np.nan
            mi = np.nan
            hi = np.nan
        lmin[o0 + t] = lo
        lmid[o0 + t] = mi
        lmax[o0 + t] = hi
        ratio[o0 + t] = lo / hi
    sh.column_norms(bj, n, DOF, T, bnorm, bnz)
    sh.init_ws(ws, T)
    sh.facets3(bj, bnorm, bnz, n, T, tmid, half, c, DIM, prm, ws, nrm, members, tmp)
    sh.finish(bj, bla, bnorm, bnz, sing, n, DOF, DIM, T, ws, tmid, half, c, prm, o_f[4], o_b[0], o_b[1], o0)


@sh.jit
def _buffers(s, n, T):
    return (
        np.empty((4 * s, T)),
        np.empty((3 * n, T)),
        np.empty((n, T)),
        np.empty((n, T)),
        np.empty((n, T)),
        np.empty(T, dtype=np.uint8),
        np.empty((6, T)),
        np.empty((11, T)),
        np.empty((3, T)),
        np.empty(3, dtype=np.int64),
        np.empty(T),
    )


@sh.jit
def _rows(xs, ys, zs, gx, gy, gz, mult, ea, passive, tmid, half, c, prm, T, lmin, lmid, lmax, ratio, margin, wcw, wfw):
    nx = xs.size
    bufs = _buffers(gx.size, ea.size, T)
    py = np.empty(nx)
    pz = np.empty(nx)
    for r in range(ys.size):
        py[:] = ys[r]
        pz[:] = zs[r]
        o_f = (lmin[r], lmid[r], lmax[r], ratio[r], margin[r])
        o_b = (wcw[r], wfw[r])
        for x0 in range(0, nx, T):
            x1 = min(x0 + T, nx)
            _tile(xs, py, pz, x0, x1, gx, gy, gz, mult, ea, passive, tmid, half, c, prm, bufs, o_f, o_b, x0)


@sh.jit
def _points(
    px, py, pz, gx, gy, gz, mult, ea, passive, tmid, half, c, prm, T, lmin, lmid, lmax, ratio, margin, wcw, wfw
):
    N = px.size
    bufs = _buffers(gx.size, ea.size, T)
    o_f = (lmin, lmid, lmax, ratio, margin)
    o_b = (wcw, wfw)
    for x0 in range(0, N, T):
        x1 = min(x0 + T, N)
        _tile(px, py, pz, x0, x1, gx, gy, gz, mult, ea, passive, tmid, half, c, prm, bufs, o_f, o_b, x0)


ORDER = (*STIFF, "wfw_margin", "wcw", "wfw")


def kernel_args(geom) -> tuple:
    g = as_f8(geom.ground)
    tmin, tmax = as_f8(geom.tmin), as_f8(geom.tmax)
    n = geom.n_cables
    return (
        as_f8(g[:, 0]),
        as_f8(g[:, 1]),
        as_f8(g[:, 2]),
        as_f8(geom.mult),
        as_f8(geom.ea),
        as_f8(geom.passive),
        0.5 * (tmin + tmax),
        0.5 * (tmax - tmin),
        as_f8(geom.wrench_center()),
        sh.params(geom),
        tile_for(n, sh.n_facets(n, DOF)),
    )


def rows(geom, xs, coords: dict, out: dict, args: tuple | None = None) -> None:
    """Grid rows: (y, z) = (coords["y"], coords["z"]) (rows,) [m] across xs (nx,) [m], into
    ``out`` (FIELD_NAMES -> C-contiguous (rows, nx) arrays)."""
    args = args or kernel_args(geom)
    ys = as_f8(coords["y"]).reshape(-1)
    zs = as_f8(coords["z"]).reshape(-1)
    _rows(as_f8(xs), ys, zs, *args, *(out[name] for name in ORDER))


def points(geom, poses: dict, out: dict, args: tuple | None = None) -> None:
    """Arbitrary poses: poses["x"], ["y"], ["z"] (N,) [m], into ``out`` ((N,) arrays)."""
    args = args or kernel_args(geom)
    px, py, pz = (as_f8(poses[k]).reshape(-1) for k in ("x", "y", "z"))
    _points(px, py, pz, *args, *(out[name] for name in ORDER))
