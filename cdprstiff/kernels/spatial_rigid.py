"""Compiled kernel of the spatial 6-DOF rigid body: every field at once, per tile of poses.

Pose q = (x, y, z) [m] at the fixed orientation R = Rz(yaw) Ry(pitch) Rx(roll) (the points
kernel also takes an orientation per pose), rotations being small rotations about the world
axes at R; wrench w = (force (3) [N], moment (3) [N m]). An active segment from ground point
G to platform point b adds (u, (R b) x u) to its cable's row of J. K = J^T D J (6 x 6); the
translational stiffness under a pure force is the Schur complement K_tt - K_tr K_rr^-1 K_rt:
``lambda_min`` <= ``lambda_mid`` <= ``lambda_max`` [N/m], ``ratio``; the rotational one
under a pure moment, K_rr - K_rt K_tt^-1 K_tr: ``rot_min``, ``rot_max`` [N m/rad]. NaN where
K is singular. The workspace part is the 6-D one of ``_shared``: facets of 5 columns, normals
their cofactor vectors, built as incremental wedge products. The contract:
``registry.KernelModule``.
"""

from __future__ import annotations

import math

import numpy as np

from . import _shared as sh
from ._common import as_f8, tile_for

DOF, DIM = 6, 3
STIFFNESS_SCRATCH = 44


@sh.jit
def rotation(roll, pitch, yaw):
    """R = Rz(yaw) Ry(pitch) Rx(roll), shape (3, 3) (the one the kernels use)."""
    cr = math.cos(roll)
    sr = math.sin(roll)
    cp = math.cos(pitch)
    sp = math.sin(pitch)
    cy = math.cos(yaw)
    sy = math.sin(yaw)
    r = np.empty((3, 3))
    r[0, 0] = cy * cp
    r[0, 1] = cy * sp * sr - sy * cr
    r[0, 2] = cy * sp * cr + sy * sr
    r[1, 0] = sy * cp
    r[1, 1] = sy * sp * sr + cy * cr
    r[1, 2] = sy * sp * cr - cy * sr
    r[2, 0] = -sp
    r[2, 1] = cp * sr
    r[2, 2] = cp * cr
    return r


@sh.jit
def stiffness_fields(bk, sing, T, scratch, o_f, o0, definite):
    """The stiffness fields from K (packed rows bk (21, T)) into o_f = (lambda_min,
    lambda_mid, lambda_max, ratio, rot_min, rot_max) at o0 + t; NaN where ``sing`` or K is
    singular (``_shared.schur_soa``; ``definite``: the elastic K, else the full model's).
    scratch (STIFFNESS_SCRATCH, T). Shared by the tile and the full model (``fields``)."""
    work = scratch[:42]
    inv = scratch[42]
    bad = scratch[43]
    sh.schur_soa(bk, DOF, DIM, T, work, inv, bad, definite)
    st = work[:21]
    sr = work[21:]
    # views from 0, | not or, loads outside the selects: see _common.vmax
    lmin, lmid, lmax, ratio, rmin, rmax = o_f[0][o0:], o_f[1][o0:], o_f[2][o0:], o_f[3][o0:], o_f[4][o0:], o_f[5][o0:]
    sh.eig3_rows(st[0], st[1], st[2], st[6], st[7], st[11], lmin, lmid, lmax, T)
    sh.eig3_rows(sr[15], sr[16], sr[17], sr[18], sr[19], sr[20], rmin, inv, rmax, T)
    for t in range(T):
        no = (sing[t] != 0) | (bad[t] != 0.0)
        lo, mi, hi, r0, r1 = lmin[t], lmid[t], lmax[t], rmin[t], rmax[t]
        lo = np.nan if no else lo
        hi = np.nan if no else hi
        lmin[t] = lo
        lmid[t] = np.nan if no else mi
        lmax[t] = hi
        ratio[t] = lo / hi
        rmin[t] = np.nan if no else r0
        rmax[t] = np.nan if no else r1


@sh.jit_inline
def _units(px, py, pz, rot, t0, T, g, b, tol, bu, sing, rb, fixed):
    """Per distinct segment: unit vector u, moment arm (R b) x u and length. R b: from the
    rotations ``rot`` (9, N) of each pose, or, where the orientation is ``fixed`` (grid rows),
    the rows of ``rb`` (s, 3), computed once by the same expression."""
    px, py, pz = px[t0:], py[t0:], pz[t0:]  # views from 0: see planar_point._tile
    for t in range(T):
        sing[t] = 0
    for k in range(g.shape[0]):
        u0 = bu[0][k]
        u1 = bu[1][k]
        u2 = bu[2][k]
        m0 = bu[3][k]
        m1 = bu[4][k]
        m2 = bu[5][k]
        ln = bu[6][k]
        g0 = g[k, 0]
        g1 = g[k, 1]
        g2 = g[k, 2]
        b0 = b[k, 0]
        b1 = b[k, 1]
        b2 = b[k, 2]
        f0 = rb[k, 0]
        f1 = rb[k, 1]
        f2 = rb[k, 2]
        if fixed:
            for t in range(T):
                _segment(px[t] + f0 - g0, py[t] + f1 - g1, pz[t] + f2 - g2, f0, f1, f2, u0, u1, u2, m0, m1, m2, ln, t)
        else:
            for t in range(T):
                q = t0 + t  # rot's columns (only for arbitrary poses)
                rx = rot[0, q] * b0 + rot[1, q] * b1 + rot[2, q] * b2
                ry = rot[3, q] * b0 + rot[4, q] * b1 + rot[5, q] * b2
                rz = rot[6, q] * b0 + rot[7, q] * b1 + rot[8, q] * b2
                _segment(px[t] + rx - g0, py[t] + ry - g1, pz[t] + rz - g2, rx, ry, rz, u0, u1, u2, m0, m1, m2, ln, t)
        sh.mark_singular(ln, tol, sing, T)


@sh.jit_inline
def _segment(dx, dy, dz, rx, ry, rz, u0, u1, u2, m0, m1, m2, ln, t):
    """One pose's segment: d = p + R b - G and r = R b in, u, r x u and |d| out at t."""
    lng = np.sqrt(dx * dx + dy * dy + dz * dz)  # np: 1 / 0 is inf without the JIT too, as compiled
    inv = 1.0 / lng
    ux = dx * inv
    uy = dy * inv
    uz = dz * inv
    u0[t] = ux
    u1[t] = uy
    u2[t] = uz
    m0[t] = ry * uz - rz * uy
    m1[t] = rz * ux - rx * uz
    m2[t] = rx * uy - ry * ux
    ln[t] = lng


@sh.jit
def _offsets(r3, b):
    """R b of every segment, (s, 3): the expression ``_units`` evaluates per pose."""
    rb = np.empty((b.shape[0], 3))
    for k in range(b.shape[0]):
        b0 = b[k, 0]
        b1 = b[k, 1]
        b2 = b[k, 2]
        rb[k, 0] = r3[0, 0] * b0 + r3[0, 1] * b1 + r3[0, 2] * b2
        rb[k, 1] = r3[1, 0] * b0 + r3[1, 1] * b1 + r3[1, 2] * b2
        rb[k, 2] = r3[2, 0] * b0 + r3[2, 1] * b1 + r3[2, 2] * b2
    return rb


@sh.jit
def _tile(px, py, pz, rot, rb, fixed, t0, t1, args, bufs, o_f, o_b, o0):
    """Every field of the poses t0:t1 (px, py, pz and the rotations ``rot``, or ``rb`` where
    ``fixed``) into the outputs at o0 + 0 .. o0 + (t1 - t0)."""
    g, b, mult, ea, passive, tmid, half, c, prm, tabs, _ = args
    bu, bj, bla, bnorm, bnz, sing, bk, kj, ws, dd, acc, scratch, wb = bufs
    inc, wtabs, _ = tabs
    n = ea.size
    T = t1 - t0
    _units(px, py, pz, rot, t0, T, g, b, prm[sh.P_TOL], bu, sing, rb, fixed)
    sh.rows_of_j(bu, mult, n, DOF, T, bj, bla)
    sh.elastic_k(bj, bla, ea, passive, n, DOF, T, bk, kj)
    stiffness_fields(bk, sing, T, scratch, o_f, o0, True)
    sh.column_norms(bj, n, DOF, T, bnorm, bnz, ws)
    sh.wcw_weights(bj, n, DOF, T, bnorm, ws[sh.W_SC])  # bnorm: now the WCW margin's 1 / |J_i|
    sh.facets6(bj, n, T, tmid, half, c, prm, ws, dd, acc, inc, wtabs, wb, bnorm, ws[sh.W_SC])
    sh.finish(bj, bnz, sing, n, DOF, DIM, T, ws, tmid, half, c, prm, o_f[6], o_f[7], o_b[0], o_b[1], o0)


@sh.jit
def _buffers(s, n, nsix, T):
    # the arrays a loop writes together are separate allocations (see _shared.W_XB)
    return (
        (
            np.empty((s, T)),
            np.empty((s, T)),
            np.empty((s, T)),
            np.empty((s, T)),
            np.empty((s, T)),
            np.empty((s, T)),
            np.empty((s, T)),
        ),
        np.empty((6 * n, T)),
        np.empty((n, T)),
        np.empty((n, T)),
        np.empty((n, T)),
        np.empty(T, dtype=np.uint8),
        np.empty((21, T)),
        np.empty((7, T)),
        sh.ws_buffers(T),
        np.zeros((max(nsix, 1), T)),
        sh.acc9(T),
        np.empty((STIFFNESS_SCRATCH, T)),
        (np.empty((15, T)), np.empty((20, T)), np.empty((15, T)), np.empty((6, T))),
    )


@sh.jit
def _rows(xs, ys, zs, angles, args, outs):
    """Grid rows (y, z) = (ys[r], zs[r]) across xs at the orientation ``angles``, tiled over
    the flattened grid, into the (rows, nx) outputs ``outs`` (``RobotClass.kernel_order``)."""
    g, b, _mult, ea, _passive, _tmid, _half, _c, _prm, tabs, T = args
    lmin, lmid, lmax, ratio, rmin, rmax, margin, wcm, wcw, wfw = outs
    nx = xs.size
    N = ys.size * nx
    bufs = _buffers(g.shape[0], ea.size, tabs[2], T)
    px = np.empty(T)
    py = np.empty(T)
    pz = np.empty(T)
    rot = np.empty((9, 1))  # unused: the orientation is fixed
    rb = _offsets(rotation(angles[0], angles[1], angles[2]), b)
    o_f = (
        lmin.reshape(N),
        lmid.reshape(N),
        lmax.reshape(N),
        ratio.reshape(N),
        rmin.reshape(N),
        rmax.reshape(N),
        margin.reshape(N),
        wcm.reshape(N),
    )
    o_b = (wcw.reshape(N), wfw.reshape(N))
    for f0 in range(0, N, T):
        m = min(T, N - f0)
        for t in range(m):
            r = (f0 + t) // nx
            px[t] = xs[f0 + t - r * nx]
            py[t] = ys[r]
            pz[t] = zs[r]
        _tile(px, py, pz, rot, rb, True, 0, m, args, bufs, o_f, o_b, f0)


@sh.jit
def _points(px, py, pz, angles, args, outs):
    """Arbitrary poses px, py, pz (N,) at the orientations ``angles`` (N, 3) into the (N,)
    outputs ``outs``."""
    g, b, _mult, ea, _passive, _tmid, _half, _c, _prm, tabs, T = args
    lmin, lmid, lmax, ratio, rmin, rmax, margin, wcm, wcw, wfw = outs
    N = px.size
    bufs = _buffers(g.shape[0], ea.size, tabs[2], T)
    rot = np.empty((9, N))
    for t in range(N):
        r3 = rotation(angles[t, 0], angles[t, 1], angles[t, 2])
        for q in range(9):
            rot[q, t] = r3[q // 3, q % 3]
    rb = np.zeros((b.shape[0], 3))  # unused: every pose has its own rotation
    o_f = (lmin, lmid, lmax, ratio, rmin, rmax, margin, wcm)
    o_b = (wcw, wfw)
    for x0 in range(0, N, T):
        x1 = min(x0 + T, N)
        _tile(px, py, pz, rot, rb, False, x0, x1, args, bufs, o_f, o_b, x0)


_WTABS = (*sh.WEDGE6[0], sh.WEDGE6[1])


def kernel_args(geom) -> tuple:
    tmin, tmax = as_f8(geom.tmin), as_f8(geom.tmax)
    n = geom.n_cables
    return (
        as_f8(geom.ground),
        as_f8(geom.body),
        as_f8(geom.mult),
        as_f8(geom.ea),
        as_f8(geom.passive),
        0.5 * (tmin + tmax),
        0.5 * (tmax - tmin),
        as_f8(geom.wrench_center()),
        sh.params(geom),
        (sh.tables6(n), _WTABS, math.comb(n, 6)),
        tile_for(n, sh.n_facets(n, DOF) // 4),
    )


def row_inputs(geom, xs, coords: dict) -> tuple:
    """Grid rows: (y, z) = (coords["y"], coords["z"]) (rows,) [m] across xs (nx,) [m] at the
    robot's orientation."""
    ys = as_f8(coords["y"]).reshape(-1)
    zs = as_f8(coords["z"]).reshape(-1)
    return as_f8(xs), ys, zs, as_f8(geom.orientation)


def point_inputs(geom, poses: dict) -> tuple:
    """Arbitrary poses: poses["x"], ["y"], ["z"] (N,) [m], optionally poses["orientation"]
    (N, 3) or (3,) (roll, pitch, yaw) [rad] (default: the robot's)."""
    px, py, pz = (as_f8(poses[k]).reshape(-1) for k in ("x", "y", "z"))
    ang = poses.get("orientation")
    ang = np.broadcast_to(as_f8(geom.orientation if ang is None else ang), (px.size, 3)).copy()
    return px, py, pz, ang
