"""Plain single-point reference, written from the paper and issue 2, not from the package's kernels.

Birglen & Gouttefarde, CableCon 2019: active length l_i and J (Eqs. 1-2), W = -J^T (Eq. 3),
K = J^T D J with k_i = E_i A_i / l0_i and l0_i the whole cable's length (Sect. 3-4). Wrench
closure by the largest angular gap between the columns of W (Gouttefarde & Gosselin 2006);
wrench feasibility by checking the force disk against every facet of the zonotope
{W t : tmin <= t <= tmax} in a plain loop, and independently against the convex hull of the
2^n corner forces (brute force, no scipy).

Only the validated ``Robot`` of ``cdprstiff.robot`` is used (the input layer); nothing here
imports the package's kinematics, stiffness, workspace or fields modules.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from cdprstiff.robot import Robot

P = "P"
# A column of W shorter than this has no direction: the unit vectors of a two-segment cable
# cancel when P lies between its anchors (the package uses the same threshold).
ZERO = 1e-12
# P closer than this to a ground point of an active segment is singular. The package's
# threshold is 1e-9 times the robot's size; tests keep their random points far from both.
SINGULAR = 1e-9


def split_route(robot: Robot, route) -> tuple[list[np.ndarray], float]:
    """Ground points of the active segments (one entry per segment) and the passive length."""
    active = []
    passive = 0.0
    for a, b in itertools.pairwise(route):
        if a == P or b == P:
            ground = b if a == P else a
            active.append(np.array(robot.points[ground], dtype=float))
        else:
            passive += math.dist(robot.points[a], robot.points[b])
    return active, passive


def active_lengths(robot: Robot, p) -> np.ndarray:
    """l_i = sum of the active segment lengths of cable i, shape (n,) [m]."""
    p = np.asarray(p, dtype=float)
    out = []
    for cable in robot.cables:
        grounds, _ = split_route(robot, cable.route)
        out.append(sum(math.hypot(*(p - g)) for g in grounds))
    return np.array(out)


def total_lengths(robot: Robot, p) -> np.ndarray:
    """l_ti = l_i + the passive lengths (Eq. 5), shape (n,) [m]."""
    passive = np.array([split_route(robot, c.route)[1] for c in robot.cables])
    return active_lengths(robot, p) + passive


def jacobian(robot: Robot, p) -> np.ndarray:
    """J, shape (n, 2): row i is the sum of the unit vectors from the ground points to P (Eq. 2)."""
    p = np.asarray(p, dtype=float)
    rows = []
    for cable in robot.cables:
        grounds, _ = split_route(robot, cable.route)
        row = np.zeros(2)
        for g in grounds:
            d = p - g
            row += d / math.hypot(*d)
        rows.append(row)
    return np.array(rows)


def cable_stiffnesses(robot: Robot, p) -> np.ndarray:
    """k_i = E_i A_i / l0_i with l0_i the cable's total length at p [N/m]."""
    ea = np.array([c.E * c.A for c in robot.cables])
    return ea / total_lengths(robot, p)


def stiffness(robot: Robot, p) -> np.ndarray:
    """Elastic K = J^T D J, shape (2, 2) [N/m]."""
    j = jacobian(robot, p)
    return j.T @ np.diag(cable_stiffnesses(robot, p)) @ j


def is_singular(robot: Robot, p) -> bool:
    p = np.asarray(p, dtype=float)
    for cable in robot.cables:
        grounds, _ = split_route(robot, cable.route)
        if any(math.hypot(*(p - g)) < SINGULAR for g in grounds):
            return True
    return False


def nonzero_columns(w: np.ndarray) -> list[int]:
    return [j for j in range(w.shape[1]) if math.hypot(*w[:, j]) > ZERO]


def largest_gap(w: np.ndarray) -> float:
    """Largest angle between consecutive directions of the non-zero columns of W [rad]."""
    angles = sorted(math.atan2(w[1, j], w[0, j]) for j in nonzero_columns(w))
    if not angles:
        return 2 * math.pi
    gaps = [b - a for a, b in itertools.pairwise(angles)]
    gaps.append(2 * math.pi - (angles[-1] - angles[0]))
    return max(gaps)


def wrench_closure(w: np.ndarray) -> bool:
    """The columns positively span the plane iff no angular gap reaches pi."""
    return largest_gap(w) < math.pi


def support(w: np.ndarray, tmin, tmax, c: np.ndarray) -> float:
    """h(c) = max over tmin <= t <= tmax of c . W t, one cable at a time."""
    h = 0.0
    for i in range(w.shape[1]):
        s = float(c @ w[:, i])
        h += max(s * tmin[i], s * tmax[i])
    return h


def margin_facets(w: np.ndarray, tmin, tmax, center, radius) -> float:
    """Capacity margin: min over the facet normals +/- perp(w_j)/|w_j| of h(c) - c.c0, minus r.

    When all non-zero columns are parallel (to 1e-12 relative) Z is a segment, and the
    directions along it bound it too (its two ends).
    """
    center = np.asarray(center, dtype=float)
    values = []
    cols = nonzero_columns(w)
    for j in cols:
        perp = np.array([-w[1, j], w[0, j]]) / math.hypot(*w[:, j])
        for c in (perp, -perp):
            values.append(support(w, tmin, tmax, c) - float(c @ center))

    def parallel(i, j):
        return abs(w[0, i] * w[1, j] - w[1, i] * w[0, j]) <= 1e-12 * math.hypot(*w[:, i]) * math.hypot(*w[:, j])

    if cols and all(parallel(i, j) for i in cols for j in cols):
        along = w[:, cols[0]] / math.hypot(*w[:, cols[0]])
        for c in (along, -along):
            values.append(support(w, tmin, tmax, c) - float(c @ center))
    if not values:
        # Z is the origin alone: the disk fits only if it is the origin
        return -(radius + math.hypot(*center))
    return min(values) - radius


def _hull(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Convex hull, counter-clockwise, collinear points dropped (Andrew's monotone chain)."""
    pts = sorted(set(points))
    if len(pts) < 3:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for q in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(q)
    upper: list = []
    for q in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(q)
    return lower[:-1] + upper[:-1]


def margin_hull(w: np.ndarray, tmin, tmax, center, radius) -> float | None:
    """Same margin by brute force: the hull of the 2^n corner forces W t, t_i in {tmin_i, tmax_i}.

    Returns min over the hull's edges of the signed distance of the centre (positive inside)
    minus r, or None when the hull is degenerate (rank-1 W).
    """
    n = w.shape[1]
    corners = []
    for choice in itertools.product((0, 1), repeat=n):
        t = np.array([tmax[i] if choice[i] else tmin[i] for i in range(n)])
        f = w @ t
        corners.append((float(f[0]), float(f[1])))
    hull = _hull(corners)
    if len(hull) < 3:
        return None
    area = 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(hull, hull[1:] + hull[:1], strict=True))
    if area < 1e-12:
        return None
    cx, cy = float(center[0]), float(center[1])
    dists = []
    for a, b in zip(hull, hull[1:] + hull[:1], strict=True):
        ex, ey = b[0] - a[0], b[1] - a[1]
        # counter-clockwise hull: the inside is to the left of each edge
        dists.append((ex * (cy - a[1]) - ey * (cx - a[0])) / math.hypot(ex, ey))
    return min(dists) - radius


def point(robot: Robot, p) -> dict:
    """Every field of a sweep at one point, plus diagnostics (gap, hull margin)."""
    if is_singular(robot, p):
        nan = math.nan
        return {"lambda_min": nan, "lambda_max": nan, "ratio": nan, "wcw": False, "wfw": False, "wfw_margin": nan}
    lmin, lmax = np.linalg.eigvalsh(stiffness(robot, p))
    w = -jacobian(robot, p).T
    tmin = [c.tmin for c in robot.cables]
    tmax = [c.tmax for c in robot.cables]
    margin = margin_facets(w, tmin, tmax, robot.force_center, robot.force_radius)
    return {
        "lambda_min": float(lmin),
        "lambda_max": float(lmax),
        "ratio": float(lmin / lmax),
        "wcw": wrench_closure(w),
        "wfw": margin >= 0,
        "wfw_margin": margin,
        "gap": largest_gap(w),
        "hull_margin": margin_hull(w, tmin, tmax, robot.force_center, robot.force_radius),
    }
