"""Batched twins of ``pose`` (numpy, every robot class): lengths, J, K and the tension term
of N poses at once, for the solver-backed fields of ``options`` (not the hot path).

``poses`` is a dict of (N,) arrays as for ``compiled.evaluate_points``: "x", "y" (and "z")
[m]; "phi" (N,) [rad] for a planar rigid body and "orientation" (N, 3) or (3,) (roll,
pitch, yaw) [rad] for a spatial one, both optional (default: the robot's orientation).
Batched results carry the pose axis first: J (N, n, dof), K (N, dof, dof). Each function
equals a loop of its ``pose`` twin over the poses (tests/test_options.py).
"""

from __future__ import annotations

import numpy as np

from ..classes import class_of
from .geometry import Geometry


def positions(geom: Geometry, poses: dict) -> np.ndarray:
    """(N, dim) [m]."""
    keys = ("x", "y", "z")[: geom.dim]
    cols = np.broadcast_arrays(*(np.asarray(poses[k], dtype=float).reshape(-1) for k in keys))
    return np.stack(cols, axis=-1)


def rotations(geom: Geometry, poses: dict, count: int) -> np.ndarray:
    """R of every pose, (N, dim, dim) (a broadcast view where the orientation is fixed)."""
    rc = class_of(geom)
    given = rc.orientation_key is not None and poses.get(rc.orientation_key) is not None
    if given and rc.orientation_size == 1:
        phi = np.broadcast_to(np.asarray(poses[rc.orientation_key], dtype=float).reshape(-1), (count,))
        c, s = np.cos(phi), np.sin(phi)
        return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    if given:
        ang = np.broadcast_to(np.asarray(poses[rc.orientation_key], dtype=float).reshape(-1, 3), (count, 3))
        cr, cp, cy = np.cos(ang).T
        sr, sp, sy = np.sin(ang).T
        # Rz(yaw) Ry(pitch) Rx(roll), as geometry.rotation_matrix writes it out
        rows = [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
        return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)
    return np.broadcast_to(np.asarray(geom.rotation, dtype=float), (count, geom.dim, geom.dim))


def segments(geom: Geometry, poses: dict):
    """Per pose and distinct active segment: r = R b (N, s, dim), d = p + r - G (N, s, dim)
    and the lengths |d| (N, s)."""
    p = positions(geom, poses)
    rot = rotations(geom, poses, p.shape[0])
    r = np.einsum("nij,sj->nsi", rot, geom.body)
    d = p[:, None, :] + r - geom.ground[None, :, :]
    return r, d, np.sqrt(np.sum(d * d, axis=-1))


def singular(geom: Geometry, lengths: np.ndarray) -> np.ndarray:
    """(N,) bool: an attachment point within singular_tol of its segment's ground point."""
    return np.any(lengths < geom.singular_tol, axis=-1)


def _cross2(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def segment_rows(geom: Geometry, r, d, lengths) -> np.ndarray:
    """The row each segment adds to J, (N, s, dof): u, or (u, (R b) x u)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        u = d / lengths[..., None]
    if not geom.rigid:
        return u
    if geom.dim == 2:
        return np.concatenate([u, _cross2(r, u)[..., None]], axis=-1)
    return np.concatenate([u, np.cross(r, u)], axis=-1)


def jacobians(geom: Geometry, poses: dict):
    """J (N, n, dof), the active lengths (N, n) [m] and the singular poses (N,) bool."""
    r, d, ln = segments(geom, poses)
    rows = segment_rows(geom, r, d, ln)
    mult = geom.mult.astype(float)
    # einsum, not a matmul: BLAS may sum in an order that depends on N, and a pose's numbers
    # must not depend on the poses evaluated with it
    return np.einsum("is,nsq->niq", mult, rows), np.einsum("is,ns->ni", mult, ln), singular(geom, ln)


def elastic_stiffness(geom: Geometry, jac: np.ndarray, active: np.ndarray) -> np.ndarray:
    """K = J^T D J, (N, dof, dof), D = diag(E_i A_i / whole length_i)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        k = geom.ea / (active + geom.passive)
    return np.einsum("niq,ni,nir->nqr", jac, k, jac)


def segment_hessians(geom: Geometry, r, d, lengths) -> np.ndarray:
    """Hessian of each segment's length in the pose chart, (N, s, dof, dof) (``pose``'s formulas)."""
    dim = geom.dim
    with np.errstate(divide="ignore", invalid="ignore"):
        u = d / lengths[..., None]
        proj = (np.eye(dim) - u[..., :, None] * u[..., None, :]) / lengths[..., None, None]
    if not geom.rigid:
        return proj
    n, s = lengths.shape
    out = np.zeros((n, s, geom.dof, geom.dof))
    out[..., :dim, :dim] = proj
    ur = np.sum(u * r, axis=-1)  # u . r
    if dim == 2:
        a = np.stack([-r[..., 1], r[..., 0]], axis=-1)  # d(R b)/dphi
        pa = np.einsum("nsij,nsj->nsi", proj, a)
        out[..., :2, 2] = pa
        out[..., 2, :2] = pa
        out[..., 2, 2] = np.sum(a * pa, axis=-1) - ur
        return out
    a = np.zeros((n, s, 3, 3))  # -[r]x = d(R b)/dtheta
    a[..., 0, 1], a[..., 0, 2] = r[..., 2], -r[..., 1]
    a[..., 1, 0], a[..., 1, 2] = -r[..., 2], r[..., 0]
    a[..., 2, 0], a[..., 2, 1] = r[..., 1], -r[..., 0]
    pt = np.einsum("nsij,nsjk->nsik", proj, a)  # einsum: no BLAS (see jacobians)
    out[..., :3, 3:] = pt
    out[..., 3:, :3] = np.swapaxes(pt, -1, -2)
    sym = 0.5 * (u[..., :, None] * r[..., None, :] + r[..., :, None] * u[..., None, :])
    out[..., 3:, 3:] = np.einsum("nsji,nsjk->nsik", a, pt) + sym - ur[..., None, None] * np.eye(3)
    return out


def tension_stiffness(geom: Geometry, poses: dict, tensions: np.ndarray) -> np.ndarray:
    """The tension term sum_i t_i Hess(l_i), (N, dof, dof), for tensions (N, n) [N]."""
    r, d, ln = segments(geom, poses)
    weights = np.einsum("ni,is->ns", np.asarray(tensions, dtype=float), geom.mult.astype(float))  # (N, s)
    return np.einsum("ns,nsij->nij", weights, segment_hessians(geom, r, d, ln))


def packed(k: np.ndarray) -> np.ndarray:
    """The upper triangle of (N, dof, dof) as the compiled kernels' rows, (dof (dof + 1) / 2, N)."""
    dof = k.shape[-1]
    rows, cols = np.triu_indices(dof)
    return np.ascontiguousarray(np.moveaxis(k[..., rows, cols], -1, 0))


# A W whose conditioning det(W W^T) / trace(W W^T)^d is below this is rank-deficient for the
# closed form (as ``stiffness.RANK_RTOL`` for the planar point mass): the QP decides there.
RANK_RTOL = 1e-12


def min_norm_tensions(w: np.ndarray, tmin, tmax, center):
    """Closed-form tension distribution of a robot with n = d + 1 cables: the minimum 2-norm
    t with W t = c0 and tmin <= t <= tmax, for W (N, d, n).

    For rank W = d the solutions of W t = c0 are the line t = t_p + s m, t_p = W^T (W W^T)^-1
    c0 the minimum-norm one (orthogonal to m) and m the null vector of W, m_i = (-1)^i
    det(W without column i), |m|^2 = det(W W^T) (Cauchy-Binet); since |t|^2 = |t_p|^2 +
    s^2 |m|^2, the answer is s = 0 clipped into the interval of s the bounds leave.

    Returns
    -------
    t : ndarray, shape (N, n) [N]
        nan where infeasible or undecided.
    feasible, decided : bool arrays, shape (N,)
        decided is False where W is (nearly) rank-deficient or not finite: use the QP there.
    """
    w = np.asarray(w, dtype=float)
    count, d, n = w.shape
    tmin = np.asarray(tmin, dtype=float)
    tmax = np.asarray(tmax, dtype=float)
    c0 = np.asarray(center, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        finite = np.isfinite(w).all(axis=(1, 2))
        ws = np.where(finite[:, None, None], w, 0.0)
        m = np.stack([(-1.0) ** i * np.linalg.det(np.delete(ws, i, axis=2)) for i in range(n)], axis=-1)
        gram = np.einsum("kai,kbi->kab", ws, ws)
        det = np.sum(m * m, axis=-1)
        trace = np.trace(gram, axis1=1, axis2=2)
        decided = finite & (det > RANK_RTOL * trace**d)
        safe = np.where(decided[:, None, None], gram, np.eye(d))
        y = np.linalg.solve(safe, np.broadcast_to(c0, (count, d))[..., None])[..., 0]
        tp = np.einsum("kdi,kd->ki", ws, y)
        pos, neg = m > 0, m < 0
        s1 = (tmin - tp) / m
        s2 = (tmax - tp) / m
        lo = np.max(np.where(pos, s1, np.where(neg, s2, -np.inf)), axis=-1)
        hi = np.min(np.where(pos, s2, np.where(neg, s1, np.inf)), axis=-1)
        inside = pos | neg | ((tmin <= tp) & (tp <= tmax))
        feasible = decided & inside.all(axis=-1) & (lo <= hi)
        s = np.minimum(np.maximum(lo, 0.0), hi)
        t = np.where(feasible[:, None], tp + s[:, None] * m, np.nan)
    return t, feasible, decided
