"""Compiled kernel of the spatial 6-DOF rigid body: every field at once, per tile of poses.

Pose q = (x, y, z) [m] at the fixed orientation R = Rz(yaw) Ry(pitch) Rx(roll) (the points
kernel also takes an orientation per pose), rotations being small rotations about the world
axes at R; wrench w = (force (3) [N], moment (3) [N m]). An active segment from ground point
G to platform point b adds (u, (R b) x u) to its cable's row of J. K = J^T D J (6 x 6); the
translational stiffness under a pure force is the Schur complement K_tt - K_tr K_rr^-1 K_rt:
``lambda_min`` <= ``lambda_mid`` <= ``lambda_max`` [N/m], ``ratio``; the rotational one
under a pure moment, K_rr - K_rt K_tt^-1 K_tr: ``rot_min``, ``rot_max`` [N m/rad]. NaN where
K is singular. The workspace part is the 6-D one of ``_shared``: facets of 5 columns, normals
their cofactor vectors, built as incremental wedge products.
"""

from __future__ import annotations

import math

import numpy as np

from . import _shared as sh
from ._common import as_f8, tile_for

FIELD_NAMES = ("lambda_min", "lambda_mid", "lambda_max", "ratio", "rot_min", "rot_max", "wcw", "wfw", "wfw_margin")
STIFF = ("lambda_min", "lambda_mid", "lambda_max", "ratio", "rot_min", "rot_max")
DOF, DIM = 6, 3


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
def _tile(px, py, pz, rot, t0, t1, g, b, mult, ea, passive, tmid, half, c, prm, bufs, wt, o_f, o_b, o0):
    bu, bj, bla, bnorm, bnz, sing, bk, ws, nrm, members, tmp, kk = bufs
    t12, t23, t34, t45, tn, w2, w3, w4, w5 = wt
    s = g.shape[0]
    n = ea.size
    T = t1 - t0
    tol2 = prm[sh.P_TOL2]
    for t in range(T):
        sing[t] = 0
    for k in range(s):
        u0 = bu[7 * k]
        u1 = bu[7 * k + 1]
        u2 = bu[7 * k + 2]
        m0 = bu[7 * k + 3]
        m1 = bu[7 * k + 4]
        m2 = bu[7 * k + 5]
        ln = bu[7 * k + 6]
        g0 = g[k, 0]
        g1 = g[k, 1]
        g2 = g[k, 2]
        b0 = b[k, 0]
        b1 = b[k, 1]
        b2 = b[k, 2]
        for t in range(T):
            q = t0 + t
            rx = rot[0, q] * b0 + rot[1, q] * b1 + rot[2, q] * b2
            ry = rot[3, q] * b0 + rot[4, q] * b1 + rot[5, q] * b2
            rz = rot[6, q] * b0 + rot[7, q] * b1 + rot[8, q] * b2
            dx = px[q] + rx - g0
            dy = py[q] + ry - g1
            dz = pz[q] + rz - g2
            d2 = dx * dx + dy * dy + dz * dz
            lng = math.sqrt(d2)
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
            if d2 < tol2:
                sing[t] = 1
    for i in range(n):
        la = bla[i]
        for q in range(6):
            jq = bj[6 * i + q]
            for t in range(T):
                jq[t] = 0.0
        for t in range(T):
            la[t] = 0.0
        for k in range(s):
            m = mult[i, k]
            if m == 0.0:
                continue
            for q in range(6):
                jq = bj[6 * i + q]
                src = bu[7 * k + q]
                for t in range(T):
                    jq[t] += m * src[t]
            ln = bu[7 * k + 6]
            for t in range(T):
                la[t] += m * ln[t]
    sh.elastic_k(bj, bla, ea, passive, n, DOF, T, bk)
    for t in range(T):
        p = 0
        for c1 in range(DOF):
            for c2 in range(c1, DOF):
                kk[c1, c2] = bk[p, t]
                kk[c2, c1] = bk[p, t]
                p += 1
        v = sh.schur_fields(kk, DOF, DIM)
        o_f[0][o0 + t] = v[0]
        o_f[1][o0 + t] = v[1]
        o_f[2][o0 + t] = v[2]
        o_f[3][o0 + t] = v[3]
        o_f[4][o0 + t] = v[4]
        o_f[5][o0 + t] = v[5]
        if sing[t] != 0:
            for f in range(6):
                o_f[f][o0 + t] = np.nan
    sh.column_norms(bj, n, DOF, T, bnorm, bnz)
    sh.init_ws(ws, T)
    if n >= 5:
        sh.facets6(
            bj, bnorm, bnz, n, T, tmid, half, c, DIM, prm, ws, nrm, members, tmp, t12, t23, t34, t45, tn, w2, w3, w4, w5
        )
    sh.finish(bj, bla, bnorm, bnz, sing, n, DOF, DIM, T, ws, tmid, half, c, prm, o_f[6], o_b[0], o_b[1], o0)


@sh.jit
def _buffers(s, n, T):
    return (
        np.empty((7 * s, T)),
        np.empty((6 * n, T)),
        np.empty((n, T)),
        np.empty((n, T)),
        np.empty((n, T)),
        np.empty(T, dtype=np.uint8),
        np.empty((21, T)),
        np.empty((11, T)),
        np.empty((6, T)),
        np.empty(6, dtype=np.int64),
        np.empty(T),
        np.empty((6, 6)),
    )


@sh.jit
def _wedge_buffers(T):
    return np.empty((15, T)), np.empty((20, T)), np.empty((15, T)), np.empty((6, T))


@sh.jit
def _rows(
    xs,
    ys,
    zs,
    angles,
    g,
    b,
    mult,
    ea,
    passive,
    tmid,
    half,
    c,
    prm,
    tabs,
    T,
    lmin,
    lmid,
    lmax,
    ratio,
    rmin,
    rmax,
    margin,
    wcw,
    wfw,
):
    nx = xs.size
    bufs = _buffers(g.shape[0], ea.size, T)
    w2, w3, w4, w5 = _wedge_buffers(T)
    wt = (tabs[0], tabs[1], tabs[2], tabs[3], tabs[4], w2, w3, w4, w5)
    py = np.empty(nx)
    pz = np.empty(nx)
    rot = np.empty((9, nx))
    r3 = rotation(angles[0], angles[1], angles[2])
    for q in range(9):
        rot[q, :] = r3[q // 3, q % 3]
    for r in range(ys.size):
        py[:] = ys[r]
        pz[:] = zs[r]
        o_f = (lmin[r], lmid[r], lmax[r], ratio[r], rmin[r], rmax[r], margin[r])
        o_b = (wcw[r], wfw[r])
        for x0 in range(0, nx, T):
            x1 = min(x0 + T, nx)
            _tile(xs, py, pz, rot, x0, x1, g, b, mult, ea, passive, tmid, half, c, prm, bufs, wt, o_f, o_b, x0)


@sh.jit
def _points(
    px,
    py,
    pz,
    angles,
    g,
    b,
    mult,
    ea,
    passive,
    tmid,
    half,
    c,
    prm,
    tabs,
    T,
    lmin,
    lmid,
    lmax,
    ratio,
    rmin,
    rmax,
    margin,
    wcw,
    wfw,
):
    N = px.size
    bufs = _buffers(g.shape[0], ea.size, T)
    w2, w3, w4, w5 = _wedge_buffers(T)
    wt = (tabs[0], tabs[1], tabs[2], tabs[3], tabs[4], w2, w3, w4, w5)
    rot = np.empty((9, N))
    for t in range(N):
        r3 = rotation(angles[t, 0], angles[t, 1], angles[t, 2])
        for q in range(9):
            rot[q, t] = r3[q // 3, q % 3]
    o_f = (lmin, lmid, lmax, ratio, rmin, rmax, margin)
    o_b = (wcw, wfw)
    for x0 in range(0, N, T):
        x1 = min(x0 + T, N)
        _tile(px, py, pz, rot, x0, x1, g, b, mult, ea, passive, tmid, half, c, prm, bufs, wt, o_f, o_b, x0)


ORDER = (*STIFF, "wfw_margin", "wcw", "wfw")
_TABS = (*sh.WEDGE6[0], sh.WEDGE6[1])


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
        _TABS,
        tile_for(n, sh.n_facets(n, DOF) // 4),
    )


def rows(geom, xs, coords: dict, out: dict, args: tuple | None = None) -> None:
    """Grid rows: (y, z) = (coords["y"], coords["z"]) (rows,) [m] across xs (nx,) [m] at the
    robot's orientation, into ``out`` (FIELD_NAMES -> C-contiguous (rows, nx) arrays)."""
    args = args or kernel_args(geom)
    ys = as_f8(coords["y"]).reshape(-1)
    zs = as_f8(coords["z"]).reshape(-1)
    _rows(as_f8(xs), ys, zs, as_f8(geom.orientation), *args, *(out[name] for name in ORDER))


def points(geom, poses: dict, out: dict, args: tuple | None = None) -> None:
    """Arbitrary poses: poses["x"], ["y"], ["z"] (N,) [m], optionally poses["orientation"]
    (N, 3) or (3,) (roll, pitch, yaw) [rad] (default: the robot's), into ``out``."""
    args = args or kernel_args(geom)
    px, py, pz = (as_f8(poses[k]).reshape(-1) for k in ("x", "y", "z"))
    ang = poses.get("orientation")
    ang = np.broadcast_to(as_f8(geom.orientation if ang is None else ang), (px.size, 3)).copy()
    _points(px, py, pz, ang, *args, *(out[name] for name in ORDER))
