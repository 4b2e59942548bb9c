"""Compiled kernel of the spatial 3-DOF point mass: every field at once, per tile of points.

Pose q = (x, y, z) [m], wrench w = force (3) [N]. J row i = sum of the unit vectors of cable
i's active segments (from the ground points to P); K = J^T D J; ``lambda_min`` <=
``lambda_mid`` <= ``lambda_max`` its eigenvalues (closed form, ``_common.eig_sym3``) and
``ratio`` = min / max; WCW and the capacity margin over the facets of the
3-D zonotope (pairs of columns, normals their cross products), see ``_shared`` and ``_common``
for the rules of zero, parallel and rank-deficient columns. The contract: ``registry.KernelModule``.
"""

from __future__ import annotations

import numpy as np

from . import _shared as sh
from ._common import as_f8, tile_for

DOF, DIM = 3, 3
STIFFNESS_SCRATCH = 0


@sh.jit
def stiffness_fields(bk, sing, T, scratch, o_f, o0, definite):
    """The stiffness fields from K (packed rows bk (6, T)) into o_f = (lambda_min, lambda_mid,
    lambda_max, ratio) at o0 + t; NaN where ``sing``. Shared by the tile and the full model
    (``fields``); ``scratch`` and ``definite`` unused (the contract's signature)."""
    # views from 0 and loads outside the selects: see _common.vmax
    l0, l1, l2, rt = o_f[0][o0:], o_f[1][o0:], o_f[2][o0:], o_f[3][o0:]
    sh.eig3_rows(bk[0], bk[1], bk[2], bk[3], bk[4], bk[5], l0, l1, l2, T)
    for t in range(T):
        s = sing[t] != 0
        lo, mi, hi = l0[t], l1[t], l2[t]
        lo = np.nan if s else lo
        mi = np.nan if s else mi
        hi = np.nan if s else hi
        l0[t] = lo
        l1[t] = mi
        l2[t] = hi
        rt[t] = lo / hi


@sh.jit_inline
def _units(px, py, pz, t0, T, gx, gy, gz, tol, bu, sing):
    """Unit vectors (from the ground points to P) and lengths of the distinct segments."""
    px, py, pz = px[t0:], py[t0:], pz[t0:]  # views from 0: see planar_point._tile
    for t in range(T):
        sing[t] = 0
    for k in range(gx.size):
        ux = bu[0][k]
        uy = bu[1][k]
        uz = bu[2][k]
        ln = bu[3][k]
        g0 = gx[k]
        g1 = gy[k]
        g2 = gz[k]
        for t in range(T):
            dx = px[t] - g0
            dy = py[t] - g1
            dz = pz[t] - g2
            lng = np.sqrt(dx * dx + dy * dy + dz * dz)  # np: 1 / 0 is inf without the JIT too, as compiled
            inv = 1.0 / lng
            ux[t] = dx * inv
            uy[t] = dy * inv
            uz[t] = dz * inv
            ln[t] = lng
        sh.mark_singular(ln, tol, sing, T)


@sh.jit
def _tile(px, py, pz, t0, t1, args, bufs, o_f, o_b, o0):
    """Every field of the points t0:t1 of px, py, pz into the outputs at o0 + 0 .. o0 + (t1 - t0)."""
    gx, gy, gz, mult, ea, passive, tmid, half, c, prm, tabs, _ = args
    bu, bj, bla, bnorm, bnz, sing, bk, kj, ws, cr, dd, acc, scratch = bufs
    pairs, trips, inc = tabs
    n = ea.size
    T = t1 - t0
    _units(px, py, pz, t0, T, gx, gy, gz, prm[sh.P_TOL], bu, sing)
    sh.rows_of_j(bu, mult, n, DOF, T, bj, bla)
    sh.elastic_k(bj, bla, ea, passive, n, DOF, T, bk, kj)
    stiffness_fields(bk, sing, T, scratch, o_f[:4], o0, True)
    sh.column_norms(bj, n, DOF, T, bnorm, bnz, ws)
    sh.wcw_scale(n, T, bnorm, ws[sh.W_SC])  # bnorm: now 1 / |J_i|; twins: in facets3
    sh.facets3_point(bj, n, T, tmid, half, c, prm, ws, cr, dd, acc, pairs, trips, inc, bnorm)
    sh.finish(bj, bnz, sing, n, DOF, DIM, T, ws, tmid, half, c, prm, o_f[4], o_f[5], o_b[0], o_b[1], o0)


@sh.jit
def _buffers(s, n, npairs, ntrips, T):
    # the arrays a loop writes together are separate allocations (see _shared.W_XB)
    return (
        (np.empty((s, T)), np.empty((s, T)), np.empty((s, T)), np.empty((s, T))),
        np.empty((3 * n, T)),
        np.empty((n, T)),
        np.empty((n, T)),
        np.empty((n, T)),
        np.empty(T, dtype=np.uint8),
        np.empty((6, T)),
        np.empty((4, T)),
        sh.ws_buffers(T),
        (np.empty((npairs, T)), np.empty((npairs, T)), np.empty((npairs, T))),
        np.zeros((max(ntrips, 1), T)),
        sh.acc6(T),
        np.empty((STIFFNESS_SCRATCH, T)),
    )


@sh.jit
def _rows(xs, ys, zs, args, outs):
    """Grid rows (y, z) = (ys[r], zs[r]) across xs, tiled over the flattened grid (a tile
    may span rows), into the (rows, nx) outputs ``outs`` (``RobotClass.kernel_order``)."""
    gx, _gy, _gz, _mult, ea, _passive, _tmid, _half, _c, _prm, tabs, T = args
    lmin, lmid, lmax, ratio, margin, wcm, wcw, wfw = outs
    nx = xs.size
    N = ys.size * nx
    bufs = _buffers(gx.size, ea.size, tabs[0].shape[0], tabs[1].shape[0], T)
    px = np.empty(T)
    py = np.empty(T)
    pz = np.empty(T)
    o_f = (lmin.reshape(N), lmid.reshape(N), lmax.reshape(N), ratio.reshape(N), margin.reshape(N), wcm.reshape(N))
    o_b = (wcw.reshape(N), wfw.reshape(N))
    for f0 in range(0, N, T):
        m = min(T, N - f0)
        for t in range(m):
            r = (f0 + t) // nx
            px[t] = xs[f0 + t - r * nx]
            py[t] = ys[r]
            pz[t] = zs[r]
        _tile(px, py, pz, 0, m, args, bufs, o_f, o_b, f0)


@sh.jit
def _points(px, py, pz, args, outs):
    """Arbitrary points px, py, pz (N,) into the (N,) outputs ``outs``."""
    gx, _gy, _gz, _mult, ea, _passive, _tmid, _half, _c, _prm, tabs, T = args
    lmin, lmid, lmax, ratio, margin, wcm, wcw, wfw = outs
    N = px.size
    bufs = _buffers(gx.size, ea.size, tabs[0].shape[0], tabs[1].shape[0], T)
    o_f = (lmin, lmid, lmax, ratio, margin, wcm)
    o_b = (wcw, wfw)
    for x0 in range(0, N, T):
        x1 = min(x0 + T, N)
        _tile(px, py, pz, x0, x1, args, bufs, o_f, o_b, x0)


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
        sh.tables3(n),
        tile_for(n, sh.n_facets(n, DOF)),
    )


def row_inputs(geom, xs, coords: dict) -> tuple:
    """Grid rows: (y, z) = (coords["y"], coords["z"]) (rows,) [m] across xs (nx,) [m]."""
    return as_f8(xs), as_f8(coords["y"]).reshape(-1), as_f8(coords["z"]).reshape(-1)


def point_inputs(geom, poses: dict) -> tuple:
    """Arbitrary poses: poses["x"], ["y"], ["z"] (N,) [m]."""
    return tuple(as_f8(poses[k]).reshape(-1) for k in ("x", "y", "z"))
