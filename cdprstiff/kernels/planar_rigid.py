"""Compiled kernel of the planar 3-DOF rigid body: every field at once, per tile of poses.

Pose q = (x, y, phi) [m, m, rad], wrench w = (fx, fy, m) [N, N, N m]. An active segment from
ground point G to the platform point b (body frame) has attachment p + R(phi) b and unit
vector u (from G to it); it adds (u, (R b) x u) to its cable's row of J (scalar cross
product). K = J^T D J; the translational stiffness under a pure force is the Schur
complement K_tt - K_tr K_rr^-1 K_rt (the inverse of the translational block of K^-1):
``lambda_min`` <= ``lambda_max`` [N/m] and ``ratio``; ``rot`` = K_rr - K_rt K_tt^-1 K_tr
[N m/rad] the rotational stiffness under a pure moment. NaN where K is singular (a pivot of
the elimination, phi first, at most SINGULAR_K_RTOL times its diagonal entry of K). The
workspace part is the 3-D one of ``_shared`` (pairs of columns) with the required set force
disk x moment interval. The contract: ``registry.KernelModule``.
"""

from __future__ import annotations

import math

import numpy as np

from . import _shared as sh
from ._common import SINGULAR_K_RTOL, as_f8, tile_for

DOF, DIM = 3, 2
STIFFNESS_SCRATCH = 0


@sh.jit
def stiffness_fields(bk, sing, T, scratch, o_f, o0, definite):
    """The stiffness fields from K (packed rows bk (6, T)) into o_f = (lambda_min, lambda_max,
    ratio, rot) at o0 + t, in closed form; NaN where ``sing`` or K is singular: a pivot of
    the elimination (phi first) at most SINGULAR_K_RTOL times its diagonal entry of K
    (``definite``: the elastic K), or for the full model's K, which may be indefinite,
    |pivot| at most SINGULAR_K_RTOL |K_kk| (of either elimination order). Shared by the tile
    and the full model (``fields``); ``scratch`` unused (the contract's signature)."""
    rtol = SINGULAR_K_RTOL
    l0, l1, l2, l3 = o_f[0][o0:], o_f[1][o0:], o_f[2][o0:], o_f[3][o0:]  # views from 0: see planar_point._tile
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
        dt = ka * kd - kb * kb
        if definite:
            ok = (kf > 0.0) & (s00 > rtol * ka) & (q2 > rtol * kd) & (sing[t] == 0)
        else:
            ok = (kf != 0.0) & (abs(s00) > rtol * abs(ka)) & (abs(q2) > rtol * abs(kd)) & (sing[t] == 0)
            ok = ok & (ka != 0.0) & (abs(dt) > rtol * abs(ka * kd))
        m = 0.5 * (s00 + s11)
        h = 0.5 * (s00 - s11)
        dd = math.sqrt(h * h + s01 * s01)
        lmin = m - dd
        lmax = m + dd
        rot = kf - (kc * kc * kd - 2.0 * kb * kc * ke + ke * ke * ka) / dt
        nan = np.nan
        l0[t] = lmin if ok else nan
        l1[t] = lmax if ok else nan
        l2[t] = lmin / lmax if ok else nan
        l3[t] = rot if ok else nan


@sh.jit_inline
def _units(px, py, cphi, sphi, t0, T, gx, gy, bx, by, tol, bu, sing, rb, fixed):
    """Per distinct segment: unit vector u, moment arm (R b) x u and length. R b from each
    pose's cos, sin of phi, or, where phi is ``fixed`` (grid rows of one orientation), the
    rows of ``rb`` (s, 2), computed once by the same expression."""
    px, py, cphi, sphi = px[t0:], py[t0:], cphi[t0:], sphi[t0:]  # views from 0: see planar_point._tile
    for t in range(T):
        sing[t] = 0
    for k in range(gx.size):
        ux = bu[0][k]
        uy = bu[1][k]
        um = bu[2][k]
        ln = bu[3][k]
        g0 = gx[k]
        g1 = gy[k]
        b0 = bx[k]
        b1 = by[k]
        f0 = rb[k, 0]
        f1 = rb[k, 1]
        if fixed:
            for t in range(T):
                _segment(px[t] + f0 - g0, py[t] + f1 - g1, f0, f1, ux, uy, um, ln, t)
        else:
            for t in range(T):
                co = cphi[t]
                si = sphi[t]
                rx = co * b0 - si * b1
                ry = si * b0 + co * b1
                _segment(px[t] + rx - g0, py[t] + ry - g1, rx, ry, ux, uy, um, ln, t)
        sh.mark_singular(ln, tol, sing, T)


@sh.jit_inline
def _segment(dx, dy, rx, ry, ux, uy, um, ln, t):
    """One pose's segment: d = p + R b - G and r = R b in, u, r x u and |d| out at t."""
    lng = np.sqrt(dx * dx + dy * dy)  # np: 1 / 0 is inf without the JIT too, as compiled
    inv = 1.0 / lng
    u0 = dx * inv
    u1 = dy * inv
    ux[t] = u0
    uy[t] = u1
    um[t] = rx * u1 - ry * u0
    ln[t] = lng


@sh.jit
def _offsets(co, si, bx, by):
    """R b of every segment, (s, 2): the expression ``_units`` evaluates per pose."""
    rb = np.empty((bx.size, 2))
    for k in range(bx.size):
        rb[k, 0] = co * bx[k] - si * by[k]
        rb[k, 1] = si * bx[k] + co * by[k]
    return rb


@sh.jit
def _tile(px, py, cphi, sphi, rb, fixed, t0, t1, args, bufs, o_f, o_b, o0):
    """Every field of the poses t0:t1 (px, py, cos and sin of phi, or ``rb`` where ``fixed``)
    into the outputs at o0 + 0 .. o0 + (t1 - t0)."""
    gx, gy, bx, by, mult, ea, passive, tmid, half, c, prm, tabs, _ = args
    bu, bj, bla, bnorm, bnz, sing, bk, kj, ws, cr, dd, acc, scratch = bufs
    pairs, trips, inc = tabs
    n = ea.size
    T = t1 - t0
    _units(px, py, cphi, sphi, t0, T, gx, gy, bx, by, prm[sh.P_TOL], bu, sing, rb, fixed)
    sh.rows_of_j(bu, mult, n, DOF, T, bj, bla)
    sh.elastic_k(bj, bla, ea, passive, n, DOF, T, bk, kj)
    stiffness_fields(bk, sing, T, scratch, o_f[:4], o0, True)
    sh.column_norms(bj, n, DOF, T, bnorm, bnz, ws)
    sh.wcw_scale(n, T, bnorm, ws[sh.W_SC])  # bnorm: now 1 / |J_i|; twins: in facets3
    sh.facets3_rigid(bj, n, T, tmid, half, c, prm, ws, cr, dd, acc, pairs, trips, inc, bnorm)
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
def _rows(xs, ys, phis, args, outs):
    """Grid rows (y, phi) = (ys[r], phis[r]) across xs, tiled over the flattened grid, into
    the (rows, nx) outputs ``outs`` (``RobotClass.kernel_order``)."""
    gx, _gy, bx, by, _mult, ea, _passive, _tmid, _half, _c, _prm, tabs, T = args
    lmin, lmax, ratio, rot, margin, wcm, wcw, wfw = outs
    nx = xs.size
    N = ys.size * nx
    bufs = _buffers(gx.size, ea.size, tabs[0].shape[0], tabs[1].shape[0], T)
    px = np.empty(T)
    py = np.empty(T)
    cphi = np.empty(T)
    sphi = np.empty(T)
    cr = np.empty(ys.size)
    sr = np.empty(ys.size)
    fixed = True
    for r in range(ys.size):
        cr[r] = math.cos(phis[r])
        sr[r] = math.sin(phis[r])
        fixed = fixed and phis[r] == phis[0]
    rb = _offsets(cr[0], sr[0], bx, by) if ys.size else np.zeros((bx.size, 2))
    o_f = (lmin.reshape(N), lmax.reshape(N), ratio.reshape(N), rot.reshape(N), margin.reshape(N), wcm.reshape(N))
    o_b = (wcw.reshape(N), wfw.reshape(N))
    for f0 in range(0, N, T):
        m = min(T, N - f0)
        for t in range(m):
            r = (f0 + t) // nx
            px[t] = xs[f0 + t - r * nx]
            py[t] = ys[r]
            cphi[t] = cr[r]
            sphi[t] = sr[r]
        _tile(px, py, cphi, sphi, rb, fixed, 0, m, args, bufs, o_f, o_b, f0)


@sh.jit
def _points(px, py, phi, args, outs):
    """Arbitrary poses px, py, phi (N,) into the (N,) outputs ``outs``."""
    gx, _gy, bx, _by, _mult, ea, _passive, _tmid, _half, _c, _prm, tabs, T = args
    lmin, lmax, ratio, rot, margin, wcm, wcw, wfw = outs
    N = px.size
    bufs = _buffers(gx.size, ea.size, tabs[0].shape[0], tabs[1].shape[0], T)
    cphi = np.empty(N)
    sphi = np.empty(N)
    for t in range(N):
        cphi[t] = math.cos(phi[t])
        sphi[t] = math.sin(phi[t])
    rb = np.zeros((bx.size, 2))  # unused: every pose has its own phi
    o_f = (lmin, lmax, ratio, rot, margin, wcm)
    o_b = (wcw, wfw)
    for x0 in range(0, N, T):
        x1 = min(x0 + T, N)
        _tile(px, py, cphi, sphi, rb, False, x0, x1, args, bufs, o_f, o_b, x0)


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
        sh.tables3(n),
        tile_for(n, sh.n_facets(n, DOF)),
    )


def row_inputs(geom, xs, coords: dict) -> tuple:
    """Grid rows: y = coords["y"] (rows,) [m] and phi = coords.get("phi") (rows,) [rad]
    (default: the robot's orientation) across xs (nx,) [m]."""
    ys = as_f8(coords["y"]).reshape(-1)
    phis = coords.get("phi")
    phis = np.full(ys.size, geom.orientation[0]) if phis is None else as_f8(phis).reshape(-1)
    return as_f8(xs), ys, phis


def point_inputs(geom, poses: dict) -> tuple:
    """Arbitrary poses: poses["x"], ["y"] [m] and optionally ["phi"] [rad] (N,)."""
    px, py = (as_f8(poses[k]).reshape(-1) for k in ("x", "y"))
    phi = poses.get("phi")
    phi = np.full(px.size, geom.orientation[0]) if phi is None else np.broadcast_to(as_f8(phi), px.shape).copy()
    return px, py, phi.reshape(-1)
