"""Plain per-pose reference for every robot class, written for the tests from the robot model
(issue 11, METHODS "Robots of every task space"), not from the package's kernels.

A robot is given as plain data (``Spec``): per cable its active segments (ground point G,
body point b) and passive length, EA, tension limits, the required wrench set and the
orientation. Everything is computed for one pose with numpy linear algebra and loops:
lengths, J by the formula, K, the stiffness fields through K^-1 (no Schur code), wrench
closure by an LP (scipy: W t = 0 with t >= 1 feasible, and rank d), and the capacity margin
by enumerating every (d-1)-subset of columns with normals from an SVD null space.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

ZERO = 1e-12  # a column (or facet normal) shorter than this spans nothing, as documented


@dataclass
class Spec:
    """cables: list of (segments [(G, b), ...], passive length); b in the body frame."""

    cls: str
    cables: list
    ea: np.ndarray
    tmin: np.ndarray
    tmax: np.ndarray
    fc: np.ndarray
    fr: float
    mc: np.ndarray = field(default_factory=lambda: np.zeros(0))
    mr: float = 0.0
    orientation: tuple = ()

    @property
    def dim(self):
        return 2 if self.cls.startswith("planar") else 3

    @property
    def dof(self):
        return {"planar_point": 2, "spatial_point": 3, "planar_rigid": 3, "spatial_rigid": 6}[self.cls]

    @property
    def rigid(self):
        return self.cls.endswith("rigid")


def rot2(phi):
    return np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])


def rot3(roll, pitch, yaw):
    def rx(a):
        return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])

    def ry(a):
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    def rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    return rz(yaw) @ ry(pitch) @ rx(roll)


def rotation(spec: Spec, orientation=None):
    o = spec.orientation if orientation is None else orientation
    if not spec.rigid:
        return np.eye(spec.dim)
    return rot2(o[0]) if spec.dim == 2 else rot3(*o)


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def perturbed(spec: Spec, p, R, dq):
    """Position and rotation after a step dq in the pose chart (small world-axis rotations)."""
    d = spec.dim
    p2 = np.asarray(p, float) + dq[:d]
    if not spec.rigid:
        return p2, R
    if d == 2:
        return p2, rot2(dq[2]) @ R
    th = np.asarray(dq[3:], float)
    a = np.linalg.norm(th)
    k = skew(th)
    expm = np.eye(3) + (math.sin(a) / a if a else 1.0) * k + ((1 - math.cos(a)) / a**2 if a else 0.5) * k @ k
    return p2, expm @ R


def lengths(spec: Spec, p, R):
    """Active lengths (n,) [m]: sums of |p + R b - G|."""
    return np.array([sum(np.linalg.norm(np.asarray(p) + R @ b - g) for g, b in segs) for segs, _ in spec.cables])


def jacobian(spec: Spec, p, R):
    """J (n, dof) by the formula: u, or (u, (R b) x u)."""
    rows = []
    for segs, _ in spec.cables:
        row = np.zeros(spec.dof)
        for g, b in segs:
            r = R @ b
            d = np.asarray(p) + r - g
            u = d / np.linalg.norm(d)
            row[: spec.dim] += u
            if spec.rigid:
                row[spec.dim :] += (r[0] * u[1] - r[1] * u[0]) if spec.dim == 2 else np.cross(r, u)
        rows.append(row)
    return np.array(rows)


def is_singular(spec: Spec, p, R, tol=1e-9):
    return any(np.linalg.norm(np.asarray(p) + R @ b - g) < tol for segs, _ in spec.cables for g, b in segs)


def stiffness_matrix(spec: Spec, p, R):
    j = jacobian(spec, p, R)
    total = lengths(spec, p, R) + np.array([pl for _, pl in spec.cables])
    return j.T @ np.diag(spec.ea / total) @ j


def stiffness_fields(spec: Spec, k):
    """The documented fields from K, through K^-1 for rigid bodies."""
    if not spec.rigid:
        ev = np.linalg.eigvalsh(k)
        names = ["lambda_min", "lambda_max"] if spec.dim == 2 else ["lambda_min", "lambda_mid", "lambda_max"]
        out = dict(zip(names, ev, strict=True))
        out["ratio"] = ev[0] / ev[-1]
        return out
    c = np.linalg.inv(k)
    d = spec.dim
    et = np.sort(1.0 / np.linalg.eigvalsh(c[:d, :d]))
    er = np.sort(1.0 / np.linalg.eigvalsh(c[d:, d:]))
    names = ["lambda_min", "lambda_max"] if d == 2 else ["lambda_min", "lambda_mid", "lambda_max"]
    out = dict(zip(names, et, strict=True))
    out["ratio"] = et[0] / et[-1]
    if d == 2:
        out["rot"] = er[0]
    else:
        out["rot_min"], out["rot_max"] = er[0], er[-1]
    return out


def wrench_closure_lp(w) -> bool:
    """W t = 0 with t >= 1 feasible, and rank W = d (Gouttefarde & Gosselin 2006)."""
    from scipy.optimize import linprog

    d, n = w.shape
    if np.linalg.matrix_rank(w, tol=1e-9) < d:
        return False
    res = linprog(np.zeros(n), A_eq=w, b_eq=np.zeros(d), bounds=[(1, None)] * n, method="highs")
    return res.status == 0


def feasible_lp(w, tmin, tmax, wrench) -> bool:
    """Some tmin <= t <= tmax with W t = wrench (a point of the required set in Z)."""
    from scipy.optimize import linprog

    _d, n = w.shape
    res = linprog(np.zeros(n), A_eq=w, b_eq=wrench, bounds=list(zip(tmin, tmax, strict=True)), method="highs")
    return res.status == 0


def normal_of(cols):
    """Unit normal of the hyperplane spanned by the d-1 columns (SVD null space), or None."""
    d = cols.shape[0]
    u, s, _ = np.linalg.svd(cols, full_matrices=True)
    if s.size < d - 1 or s[-1] <= ZERO * max(1.0, s[0]):
        return None
    return u[:, -1]


def margin_facets(spec: Spec, w):
    """min over facets (both signs) of (h_Z(n) - h_R(n)) / |n| with |n| = 1 (unit normals)."""
    d, n = w.shape
    nz = [i for i in range(n) if np.linalg.norm(w[:, i]) > ZERO]
    vals = []
    for sub in itertools.combinations(nz, d - 1):
        nv = normal_of(w[:, list(sub)])
        if nv is None:
            continue
        for sg in (1.0, -1.0):
            v = sg * nv
            s = v @ w
            hz = sum(max(s[i] * spec.tmin[i], s[i] * spec.tmax[i]) for i in range(n) if i not in sub)
            vals.append(hz - support_required(spec, v))
    return min(vals) if vals else None


def support_required(spec: Spec, v):
    d = spec.dim
    h = v[:d] @ spec.fc + spec.fr * np.linalg.norm(v[:d])
    if spec.rigid:
        h += v[d:] @ spec.mc + spec.mr * np.linalg.norm(v[d:])
    return h


def unit_facet_normals(w):
    """The unit normals (both signs) of the zonotope's facets: one per (d-1)-subset of the
    non-zero columns that spans a hyperplane (SVD null space), list of (d,) arrays."""
    d, n = w.shape
    nz = [i for i in range(n) if np.linalg.norm(w[:, i]) > ZERO]
    out = []
    for sub in itertools.combinations(nz, d - 1):
        nv = normal_of(w[:, list(sub)])
        if nv is not None:
            out += [nv, -nv]
    return out


def lp_alpha_facets(spec: Spec, w, vertices) -> float:
    """The polytope LP's optimum in closed form (METHODS, "Where the time goes"): the largest
    alpha with c0 + alpha (P - c0) inside Z is min over facet normals c of
    (h_Z(c) - c.c0) / h_(P - c0)(c); -inf where c0 is outside Z (a negative numerator).
    W must have full rank (Z's facets are then exactly these normals)."""
    c0 = np.concatenate([spec.fc, spec.mc]) if spec.rigid else np.asarray(spec.fc, float)
    dirs = np.asarray(vertices, float) - c0
    best = math.inf
    for c in unit_facet_normals(w):
        s = c @ w
        hz = sum(max(s[i] * spec.tmin[i], s[i] * spec.tmax[i]) for i in range(w.shape[1]))
        num = hz - c @ c0
        if num < 0:
            return -math.inf
        hp = float(np.max(dirs @ c))
        if hp > 0:
            best = min(best, num / hp)
    return best
