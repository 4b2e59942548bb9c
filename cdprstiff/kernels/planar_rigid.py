"""Compiled kernel of the planar 3-DOF rigid body: every field at once, per tile of poses.

Pose q = (x, y, phi) [m, m, rad], wrench w = (fx, fy, m) [N, N, N m]. An active segment from
ground point G to the platform point b (body frame) has attachment p + R(phi) b and unit
vector u (from G to it); it adds (u, (R b) x u) to its cable's row of J (scalar cross
product). K = J^T D J; the translational stiffness under a pure force is the Schur
complement K_tt - K_tr K_rr^-1 K_rt (the inverse of the translational block of K^-1):
``lambda_min`` <= ``lambda_max`` [N/m] and ``ratio``; ``rot`` = K_rr - K_rt K_tt^-1 K_tr
[N m/rad] the rotational stiffness under a pure moment. NaN where K is singular (a pivot of
the elimination, phi first, at most SINGULAR_K_RTOL times its diagonal entry of K). The workspace part is the
3-D one of ``_shared`` (pairs of columns) with the required set force disk x moment interval.
"""

from __future__ import annotations

import math

import numpy as np

from . import _shared as sh
from ._common import SINGULAR_K_RTOL, as_f8, tile_for

FIELD_NAMES = ("lambda_min", "lambda_max", "ratio", "rot", "wcw", "wfw", "wfw_margin")
STIFF = ("lambda_min", "lambda_max", "ratio", "rot")
DOF, DIM = 3, 2


@sh.jit
def _tile(px, py, cphi, sphi, t0, t1, gx, gy, bx, by, mult, ea, passive, tmid, half, c, prm, bufs, o_f, o_b, o0):
    bu, bj, bla, bnorm, bnz, sing, bk, ws, nrm, members, tmp, _kk = bufs
    s = gx.size
    n = ea.size
    T = t1 - t0
    tol2 = prm[sh.P_TOL2]
    for t in range(T):
        sing[t] = 0
    for k in range(s):
        ux = bu[4 * k]
        uy = bu[4 * k + 1]
        um = bu[4 * k + 2]
        ln = bu[4 * k + 3]
        g0 = gx[k]
        g1 = gy[k]
        b0 = bx[k]
        b1 = by[k]
        for t in range(T):
            co = cphi[t0 + t]
            si = sphi[t0 + t]
            rx = co * b0 - si * b1
            ry = si * b0 + co * b1
            dx = px[t0 + t] + rx - g0
            dy = py[t0 + t] + ry - g1
            d2 = dx * dx + dy * dy
            lng = math.sqrt(d2)
            inv = 1.0 / lng
            u0 = dx * inv
            u1 = dy * inv
            ux[t] = u0
            uy[t] = u1
            um[t] = rx * u1 - ry * u0
            ln[t] = lng
            if d2 < tol2:
                sing[t] = 1
    for i in range(n):
        j0 = bj[3 * i]
        j1 = bj[3 * i + 1]
        j2 = bj[3 * i + 2]
        la = bla[i]
        for t in range(T):
            j0[t] = 0.0
            j1[t] = 0.0
            j2[t] = 0.0
            la[t] = 0.0
        for k in range(s):
            m = mult[i, k]
            if m == 0.0:
                continue
            ux = bu[4 * k]
            uy = bu[4 * k + 1]
            um = bu[4 * k + 2]
            ln = bu[4 * k + 3]
            for t in range(T):
                j0[t] += m * ux[t]
                j1[t] += m * uy[t]
                j2[t] += m * um[t]
                la[t] += m * ln[t]
    sh.elastic_k(bj, bla, ea, passive, n, DOF, T, bk)
    rtol = SINGULAR_K_RTOL
    l0, l1, l2, l3 = o_f[0], o_f[1], o_f[2], o_f[3]
    for t in range(T):
        # K = [[ka, kb, kc], [kb, kd, ke], [kc, ke, kf]] in (x, y, phi); eliminate phi, then x, y
        ka = bk[0, t]
        kb = bk[1, t]
        kc = bk[2, t]
        kd = bk[3, t]
        ke = bk[4, t]
        kf = bk[5, t]
        s00 = ka - kc * kc / kf
        s01 = kb - kc * ke / kf
        s11 = kd - ke * ke / kf
        q2 = s11 - s01 * s01 / s00
        ok = (kf > 0.0) & (s00 > rtol * ka) & (q2 > rtol * kd) & (sing[t] == 0)
        m = 0.5 * (s00 + s11)
        h = 0.5 * (s00 - s11)
        dd = math.sqrt(h * h + s01 * s01)
        lmin = m - dd
        lmax = m + dd
        rot = kf - (kc * kc * kd - 2.0 * kb * kc * ke + ke * ke * ka) / (ka * kd - kb * kb)
        nan = np.nan
        l0[o0 + t] = lmin if ok else nan
        l1[o0 + t] = lmax if ok else nan
        l2[o0 + t] = lmin / lmax if ok else nan
        l3[o0 + t] = rot if ok else nan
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
        np.empty((3, 3)),
    )


@sh.jit
def _rows(
    xs, ys, phis, gx, gy, bx, by, mult, ea, passive, tmid, half, c, prm, T, lmin, lmax, ratio, rot, margin, wcw, wfw
):
    nx = xs.size
    bufs = _buffers(gx.size, ea.size, T)
    py = np.empty(nx)
    cphi = np.empty(nx)
    sphi = np.empty(nx)
    for r in range(ys.size):
        py[:] = ys[r]
        cphi[:] = math.cos(phis[r])
        sphi[:] = math.sin(phis[r])
        o_f = (lmin[r], lmax[r], ratio[r], rot[r], margin[r])
        o_b = (wcw[r], wfw[r])
        for x0 in range(0, nx, T):
            x1 = min(x0 + T, nx)
            _tile(xs, py, cphi, sphi, x0, x1, gx, gy, bx, by, mult, ea, passive, tmid, half, c, prm, bufs, o_f, o_b, x0)


@sh.jit
def _points(
    px, py, phi, gx, gy, bx, by, mult, ea, passive, tmid, half, c, prm, T, lmin, lmax, ratio, rot, margin, wcw, wfw
):
    N = px.size
    bufs = _buffers(gx.size, ea.size, T)
    cphi = np.empty(N)
    sphi = np.empty(N)
    for t in range(N):
        cphi[t] = math.cos(phi[t])
        sphi[t] = math.sin(phi[t])
    o_f = (lmin, lmax, ratio, rot, margin)
    o_b = (wcw, wfw)
    for x0 in range(0, N, T):
        x1 = min(x0 + T, N)
        _tile(px, py, cphi, sphi, x0, x1, gx, gy, bx, by, mult, ea, passive, tmid, half, c, prm, bufs, o_f, o_b, x0)


ORDER = (*STIFF, "wfw_margin", "wcw", "wfw")


def kernel_args(geom) -> tuple:
    g, b = as_f8(geom.ground), as_f8(geom.body)
    tmin, tmax = as_f8(geom.tmin), as_f8(geom.tmax)
    n = geom.n_cables
    return (
        as_f8(g[:, 0]),
        as_f8(g[:, 1]),
        as_f8(b[:, 0]),
        as_f8(b[:, 1]),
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
    """Grid rows: y = coords["y"] (rows,) [m] and phi = coords.get("phi") (rows,) [rad]
    (default: the robot's orientation) across xs (nx,) [m], into ``out`` ((rows, nx) arrays)."""
    args = args or kernel_args(geom)
    ys = as_f8(coords["y"]).reshape(-1)
    phis = coords.get("phi")
    phis = np.full(ys.size, geom.orientation[0]) if phis is None else as_f8(phis).reshape(-1)
    _rows(as_f8(xs), ys, phis, *args, *(out[name] for name in ORDER))


def points(geom, poses: dict, out: dict, args: tuple | None = None) -> None:
    """Arbitrary poses: poses["x"], ["y"] [m] and optionally ["phi"] [rad] (N,), into ``out``."""
    args = args or kernel_args(geom)
    px, py = (as_f8(poses[k]).reshape(-1) for k in ("x", "y"))
    phi = poses.get("phi")
    phi = np.full(px.size, geom.orientation[0]) if phi is None else np.broadcast_to(as_f8(phi), px.shape).copy()
    _points(px, py, phi.reshape(-1), *args, *(out[name] for name in ORDER))
