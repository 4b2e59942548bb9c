"""One pose looked at closely, for every robot class (numpy; not the hot path): lengths, J, W,
K (elastic, and with the tension term for given tensions), the tension term's Hessians and
the stiffness values with their directions, for the ``point`` report.

``pose`` is a dict: "x", "y" (and "z" for spatial classes) [m]; "phi" [rad] for a planar rigid
body, "orientation" (roll, pitch, yaw) [rad] for a spatial one (default: the robot's).
Rotations are small rotations about the world axes at the current orientation (the
exponential chart), in which the length Hessians are symmetric. The fields of the sweep at
the pose come from ``compiled.evaluate_points`` (the sweep's own kernel).
"""

from __future__ import annotations

import numpy as np

from ..classes import class_of
from .geometry import Geometry, rotation_matrix


def rotation_at(geom: Geometry, pose: dict) -> np.ndarray:
    """R at the pose (dim x dim)."""
    key = class_of(geom).orientation_key
    if key is not None and pose.get(key) is not None:
        angles = np.atleast_1d(np.asarray(pose[key], dtype=float))
        return rotation_matrix(geom.robot_class, tuple(float(v) for v in angles))
    return np.asarray(geom.rotation, dtype=float)


def position(geom: Geometry, pose: dict) -> np.ndarray:
    keys = ("x", "y", "z")[: geom.dim]
    return np.array([float(pose[k]) for k in keys])


def _cross2(a, b):
    return a[0] * b[1] - a[1] * b[0]


def _skew(r):
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def segments(geom: Geometry, pose: dict):
    """Per distinct active segment: r = R b (s, dim), d = p + r - G (s, dim), lengths l (s,)."""
    p = position(geom, pose)
    rot = rotation_at(geom, pose)
    r = geom.body @ rot.T
    d = p + r - geom.ground
    return r, d, np.sqrt(np.sum(d * d, axis=1))


def singular(geom: Geometry, pose: dict) -> bool:
    """An attachment point within singular_tol of the ground point of its active segment."""
    _, _, ln = segments(geom, pose)
    return bool(np.any(ln < geom.singular_tol))


def lengths(geom: Geometry, pose: dict) -> tuple[np.ndarray, np.ndarray]:
    """Active lengths (n,) and whole lengths (active + passive) (n,) [m]."""
    _, _, ln = segments(geom, pose)
    active = geom.mult @ ln
    return active, active + geom.passive


def segment_rows(geom: Geometry, pose: dict) -> np.ndarray:
    """The row each distinct segment adds to J, (s, dof): u, or (u, (R b) x u)."""
    r, d, ln = segments(geom, pose)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = d / ln[:, None]
    if not geom.rigid:
        return u
    if geom.dim == 2:
        return np.column_stack([u, r[:, 0] * u[:, 1] - r[:, 1] * u[:, 0]])
    return np.column_stack([u, np.cross(r, u)])


def jacobian(geom: Geometry, pose: dict) -> np.ndarray:
    """J = dl/dq, shape (n, dof) [-, m for rotations]."""
    return geom.mult @ segment_rows(geom, pose)


def wrench_matrix(geom: Geometry, pose: dict) -> np.ndarray:
    """W = -J^T, shape (dof, n): column i is the wrench of a unit tension in cable i."""
    return -jacobian(geom, pose).T + 0.0


def cable_stiffnesses(geom: Geometry, pose: dict) -> np.ndarray:
    """k_i = E_i A_i / whole length_i, shape (n,) [N/m]."""
    return geom.ea / lengths(geom, pose)[1]


def elastic_stiffness(geom: Geometry, pose: dict) -> np.ndarray:
    """K = J^T D J, shape (dof, dof)."""
    j = jacobian(geom, pose)
    return j.T @ (cable_stiffnesses(geom, pose)[:, None] * j)


def segment_hessians(geom: Geometry, pose: dict) -> np.ndarray:
    """Hessian of each distinct segment's length in the pose chart, shape (s, dof, dof).

    Point mass: (I - u u^T) / l. Rigid body, r = R b: the p-p block (I - u u^T)/l, the
    p-theta block (I - u u^T)(-[r]x)/l, the theta-theta block
    [r]x^T (I - u u^T) [r]x / l + (u r^T + r u^T)/2 - (u.r) I (planar: with perp(r) for
    -[r]x and -u.r for the last two terms).
    """
    r, d, ln = segments(geom, pose)
    out = np.zeros((ln.size, geom.dof, geom.dof))
    dim = geom.dim
    for k in range(ln.size):
        u = d[k] / ln[k]
        proj = (np.eye(dim) - np.outer(u, u)) / ln[k]
        out[k, :dim, :dim] = proj
        if not geom.rigid:
            continue
        if dim == 2:
            a = np.array([-r[k, 1], r[k, 0]])  # d(R b)/dphi
            out[k, :2, 2] = out[k, 2, :2] = proj @ a
            out[k, 2, 2] = a @ proj @ a - u @ r[k]
        else:
            a = -_skew(r[k])  # d(R b)/dtheta
            pt = proj @ a
            out[k, :3, 3:] = pt
            out[k, 3:, :3] = pt.T
            out[k, 3:, 3:] = a.T @ proj @ a + 0.5 * (np.outer(u, r[k]) + np.outer(r[k], u)) - (u @ r[k]) * np.eye(3)
    return out


def tension_stiffness(geom: Geometry, pose: dict, tensions) -> np.ndarray:
    """The tension term sum_i t_i Hess(l_i), shape (dof, dof) [N/m, N, N m/rad]."""
    weights = np.asarray(tensions, dtype=float) @ geom.mult  # per distinct segment
    return np.einsum("s,sij->ij", weights, segment_hessians(geom, pose))


def stiffness(geom: Geometry, pose: dict, tensions=None) -> np.ndarray:
    """K: elastic, plus the tension term when ``tensions`` (n,) [N] are given."""
    k = elastic_stiffness(geom, pose)
    return k if tensions is None else k + tension_stiffness(geom, pose, tensions)


def stiffness_values(geom: Geometry, k: np.ndarray) -> dict:
    """The stiffness fields of K with their directions.

    Point masses: ``eigenvalues`` (ascending) and ``eigenvectors`` (rows, unit, first
    non-zero entry positive) of K. Rigid bodies: of the translational Schur complement
    (``eigenvalues``, ``eigenvectors``) and of the rotational one (``rot_eigenvalues``,
    ``rot_eigenvectors``). NaN where K is not finite or (rigid) singular.
    """
    dim = geom.dim
    if not np.isfinite(k).all():
        nan = np.full(dim, np.nan)
        out = {"eigenvalues": nan, "eigenvectors": np.full((dim, dim), np.nan)}
        if geom.rigid:
            nr = geom.dof - dim
            out.update(rot_eigenvalues=np.full(nr, np.nan), rot_eigenvectors=np.full((nr, nr), np.nan))
        return out
    if not geom.rigid:
        return dict(zip(("eigenvalues", "eigenvectors"), _eigh(k), strict=True))
    ktt, ktr, krr = k[:dim, :dim], k[:dim, dim:], k[dim:, dim:]
    try:
        st = ktt - ktr @ np.linalg.solve(krr, ktr.T)
        sr = krr - ktr.T @ np.linalg.solve(ktt, ktr)
    except np.linalg.LinAlgError:
        return stiffness_values(geom, np.full_like(k, np.nan))
    ev, vec = _eigh(st)
    rv, rvec = _eigh(sr)
    return {"eigenvalues": ev, "eigenvectors": vec, "rot_eigenvalues": rv, "rot_eigenvectors": rvec}


def _eigh(m):
    vals, vecs = np.linalg.eigh(0.5 * (m + m.T))
    out = vecs.T.copy()
    for v in out:
        nz = np.flatnonzero(np.abs(v) > 1e-15)
        if nz.size and v[nz[0]] < 0:
            v *= -1.0
    return vals, out


def pose_report(geom: Geometry, pose: dict, tensions=None) -> dict:
    """Everything at one pose: lengths, J, W, D, K (with the tension term for ``tensions``),
    the stiffness values and directions, and the sweep's fields there (the compiled kernel)."""
    from .compiled import evaluate_points

    poses = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in pose.items() if v is not None}
    if "orientation" in poses:
        poses["orientation"] = poses["orientation"].reshape(1, -1)
    fields = {name: v.reshape(-1)[0].item() for name, v in evaluate_points(geom, poses).items()}
    active, whole = lengths(geom, pose)
    k = stiffness(geom, pose, tensions)
    sing = singular(geom, pose)
    if sing:
        k = np.full_like(k, np.nan)
    return {
        "singular": sing,
        "lengths": active,
        "total_lengths": whole,
        "J": jacobian(geom, pose),
        "W": wrench_matrix(geom, pose),
        "D": geom.ea / whole,
        "K": k,
        **stiffness_values(geom, k),
        "fields": fields,
        "tension": None if tensions is None else np.asarray(tensions, dtype=float),
        "rotation": rotation_at(geom, pose),
        "pose_angle_units": "rad",
        "dof": geom.dof,
        "robot_class": geom.robot_class,
    }
