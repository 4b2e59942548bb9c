"""The planar point mass's numpy twin: its compiled kernel's formulas in numpy, for the paths
that are not the hot path (the LP wrench feasibility, the full stiffness model, the point
report). The other classes share ``pose`` (one pose) and ``batch`` (many); this class keeps
the formulas its numbers were fixed with, bit for bit (``ux = dx * (1/l)``, the tension term
of the paper's Eq. 12 in closed form, the three-cable minimum-norm tensions by crosses, the
LP's m-gon about the force disk): ``registry.PLANAR_POINT.twin`` names this module.

Batch convention: positions come as two broadcastable arrays ``px``, ``py`` of any shape S
[m]; per-cable quantities come back as tuples of n arrays of shape S (a structure-of-arrays
layout, several times faster than (points, n, 2) arrays here). A grid is evaluated by
broadcasting ``px`` of shape (1, nx) against ``py`` of shape (rows, 1).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .batch import RANK_RTOL
from .geometry import Geometry

if TYPE_CHECKING:
    from ..options import Compute

__all__ = [
    "RANK_RTOL",
    "column_crosses",
    "eigenvalues_sym2",
    "elastic_stiffness",
    "evaluate_options",
    "jacobian_rows",
    "min_norm_tensions_3",
    "options_points",
    "options_rows",
    "singular",
    "tension_stiffness",
]


# ---------------------------------------------------------------- kinematics: J and the singular points


def singular(geom: Geometry, px: np.ndarray, py: np.ndarray) -> np.ndarray | None:
    """Where P is within ``singular_tol`` of an anchor: bool array of the broadcast shape of
    ``px`` and ``py``, or None when no point is (the usual case, found in O(nx + ny) for a
    grid because the coordinates are tested separately first)."""
    tol = geom.singular_tol
    mask = None
    for gx, gy in geom.anchors:
        dx = np.abs(px - gx)
        dy = np.abs(py - gy)
        if not ((dx < tol).any() and (dy < tol).any()):
            continue
        near = dx * dx + dy * dy < tol * tol
        mask = near if mask is None else mask | near
    return mask


def jacobian_rows(geom: Geometry, px: np.ndarray, py: np.ndarray):
    """Rows of J (Eq. 2 of the paper, generalised to any route) and the active lengths.

    Returns
    -------
    jx, jy : tuple of n arrays, broadcast shape S of px and py
        Row i of J is (jx[i], jy[i]): the sum of the unit vectors of cable i's active
        segments, from the ground points to P [-].
    active : tuple of n arrays, shape S
        Active length l_i of each cable [m].
    """
    # Cable by cable, accumulating in place, so that few arrays are live at a time and they
    # stay in cache (measured about 1.5 x faster than materialising every anchor first).
    shared = np.count_nonzero(geom.mult, axis=0) > 1
    cache: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    jxs, jys, lens = [], [], []
    for row in geom.mult:
        jx = jy = la = None
        for k in np.flatnonzero(row):
            if k in cache:
                ux, uy, lng = cache[k]
            else:
                gx, gy = geom.anchors[k]
                dx = px - gx
                dy = py - gy
                lng = np.sqrt(dx * dx + dy * dy)  # fresh, of the broadcast shape
                inv = 1.0 / lng
                ux = dx * inv
                # in place where it can be (not for a single point, where inv is a scalar)
                uy = np.multiply(dy, inv, out=inv) if isinstance(inv, np.ndarray) else dy * inv
                if shared[k]:
                    cache[k] = (ux, uy, lng)
            m = int(row[k])
            if jx is None:
                # the first term must be an array of our own: later terms are added in place
                copy = m != 1 or shared[k]
                jx, jy, la = (m * ux, m * uy, m * lng) if copy else (ux, uy, lng)
            elif m == 1:
                jx += ux
                jy += uy
                la += lng
            else:
                jx += m * ux
                jy += m * uy
                la += m * lng
        jxs.append(jx)
        jys.append(jy)
        lens.append(la)
    return tuple(jxs), tuple(jys), tuple(lens)


# ---------------------------------------------------------------- K = J^T D J, the tension term, the tensions


def elastic_stiffness(jx, jy, k):
    """Entries of K = J^T D J (paper, Eq. 12 without the tension term).

    Parameters
    ----------
    jx, jy : tuple of n arrays, shape S
        Rows of J [-].
    k : tuple of n arrays, shape S
        Cable stiffnesses k_i = E_i A_i / l0_i [N/m].

    Returns
    -------
    kxx, kxy, kyy : arrays, shape S [N/m]
    """
    kxx = kxy = kyy = 0.0
    for ax, ay, ki in zip(jx, jy, k, strict=True):
        kax = ki * ax
        kxx = kxx + kax * ax
        kxy = kxy + kax * ay
        kyy = kyy + ki * ay * ay
    return kxx, kxy, kyy


def eigenvalues_sym2(a, b, c):
    """Eigenvalues of [[a, b], [b, c]] in closed form: m -/+ sqrt(((a - c)/2)^2 + b^2).

    Returns
    -------
    lmin, lmax : arrays, broadcast shape of the inputs
    """
    m = 0.5 * (a + c)
    h = 0.5 * (a - c)
    d = np.sqrt(h * h + b * b)
    return m - d, m + d


# ---------------------------------------------------------------- the tension term (full model)


def tension_stiffness(anchors, mult, px, py, t):
    """Entries of the tension term of K, sum_i t_i sum_(active s of cable i) (I - u_s u_s^T) / l_s.

    This is dJ^T/dp t of Eq. 12 of the paper with the derivative of J worked out: the
    derivative of the unit vector u = d / l, d = P - ground point, is (I - u u^T) / l, and
    (I - u u^T) / l = [[dy^2, -dx dy], [-dx dy, dx^2]] / l^3 in the plane. Positive
    semi-definite for t >= 0.

    Parameters
    ----------
    anchors : ndarray, shape (g, 2) [m]
        The ground points that active segments join to P.
    mult : ndarray, shape (n, g), int
        How many active segments of cable i join anchor k.
    px, py : ndarray, broadcastable to shape S [m]
    t : sequence of n arrays, broadcastable to shape S
        Cable tensions [N].

    Returns
    -------
    kxx, kxy, kyy : arrays, shape S [N/m]
    """
    kxx = kxy = kyy = 0.0
    for k, (gx, gy) in enumerate(anchors):
        weight = None  # the tension pulling along this anchor's segments, all cables together
        for i in np.flatnonzero(mult[:, k]):
            term = t[i] if mult[i, k] == 1 else mult[i, k] * t[i]
            weight = term if weight is None else weight + term
        if weight is None:
            continue
        dx = px - gx
        dy = py - gy
        l2 = dx * dx + dy * dy
        c = weight / (l2 * np.sqrt(l2))
        kxx = kxx + c * dy * dy
        kxy = kxy - c * dx * dy
        kyy = kyy + c * dx * dx
    return kxx, kxy, kyy


def min_norm_tensions_3(jx, jy, a, tmin, tmax, center):
    """Closed-form tension distribution of a three-cable robot: the minimum 2-norm t with
    W t = c0 and tmin <= t <= tmax, W = -J^T.

    For rank W = 2 the solutions of W t = c0 form the line t = t_p + s n, with t_p =
    W^T (W W^T)^-1 c0 (the minimum-norm one, orthogonal to n) and n the null vector of W,
    n_i = J_j x J_k for (i, j, k) cyclic. Since |t|^2 = |t_p|^2 + s^2 |n|^2, the answer is
    s = 0 clipped into the interval of s that the bounds leave. det(W W^T) = |n|^2
    (Cauchy-Binet).

    Parameters
    ----------
    jx, jy : tuple of 3 arrays, shape S
        Rows of J [-].
    a : dict from ``workspace.column_crosses``
        a[(j, i)] = J_j x J_i.
    tmin, tmax : ndarray, shape (3,) [N]
    center : ndarray, shape (2,) [N]
        The force c0 the cables apply.

    Returns
    -------
    t : tuple of 3 arrays, shape S [N]
        nan where infeasible or undecided.
    feasible : bool array, shape S
    decided : bool array, shape S
        False where W is (nearly) rank-deficient or not finite: the closed form does not
        apply there (use the QP).
    """
    nvec = (a[(1, 2)], -a[(0, 2)], a[(0, 1)])
    det = nvec[0] * nvec[0] + nvec[1] * nvec[1] + nvec[2] * nvec[2]
    sxx = jx[0] * jx[0] + jx[1] * jx[1] + jx[2] * jx[2]
    syy = jy[0] * jy[0] + jy[1] * jy[1] + jy[2] * jy[2]
    trace = sxx + syy
    decided = det > RANK_RTOL * trace * trace  # False for nan too
    cx, cy = float(center[0]), float(center[1])
    lo = hi = None
    ok = decided
    with np.errstate(divide="ignore", invalid="ignore"):
        if cx or cy:
            sxy = jx[0] * jy[0] + jx[1] * jy[1] + jx[2] * jy[2]
            # y = (W W^T)^-1 c0 with W W^T = J^T J; then t_p,i = w_i . y = -(J_i . y)
            yx = (syy * cx - sxy * cy) / det
            yy = (sxx * cy - sxy * cx) / det
            tp = [-(jx[i] * yx + jy[i] * yy) for i in range(3)]
        else:
            tp = [0.0, 0.0, 0.0]  # exactly: no division by a small det
        for i in range(3):
            ni = nvec[i]
            pos = ni > 0
            neg = ni < 0
            # s from tmin_i <= tp_i + s n_i <= tmax_i; where n_i = 0, tp_i itself must be inside
            s1 = (tmin[i] - tp[i]) / ni
            s2 = (tmax[i] - tp[i]) / ni
            lo_i = np.where(pos, s1, np.where(neg, s2, -np.inf))
            hi_i = np.where(pos, s2, np.where(neg, s1, np.inf))
            ok = ok & (pos | neg | ((tmin[i] <= tp[i]) & (tp[i] <= tmax[i])))
            lo = lo_i if lo is None else np.maximum(lo, lo_i)
            hi = hi_i if hi is None else np.minimum(hi, hi_i)
        feasible = ok & (lo <= hi)
        s = np.minimum(np.maximum(lo, 0.0), hi)
        t = tuple(np.where(feasible, tp[i] + s * nvec[i], np.nan) for i in range(3))
    return t, feasible, decided


# ---------------------------------------------------------------- W's columns


def column_crosses(jx, jy) -> dict[tuple[int, int], np.ndarray]:
    """a[(j, i)] = J_j x J_i for j < i, arrays of shape S (and a_ij = -a_ji)."""
    n = len(jx)
    return {(j, i): jx[j] * jy[i] - jy[j] * jx[i] for j in range(n) for i in range(j + 1, n)}


# ---------------------------------------------------------------- the sweep options (LP, full model)


def evaluate_options(
    geom: Geometry, px: np.ndarray, py: np.ndarray, options: Compute, solvers, out: dict[str, np.ndarray]
) -> dict[str, np.ndarray]:
    """``evaluate`` plus what ``options`` ask for, into ``out`` (every field of ``option_specs``).

    With wfw_method "lp", ``wfw`` is the LP's decision (alpha >= 1) and ``wfw_alpha`` its
    optimum, while ``wfw_margin`` stays the exact capacity margin. With model "full",
    ``lambda_min``, ``lambda_max`` and ``ratio`` are those of K = J^T D J + (dJ^T/dp) t
    (Eq. 12), D as in ``evaluate`` (k_i = E_i A_i / whole cable length), t the tension
    distribution: the closed form for three cables, the QP otherwise and where W is
    rank-deficient; nan where no feasible t exists. Points whose LP or QP did not solve
    have their bit set in ``unsolved``, are outside the WFW (LP) or have no tensions (QP),
    and nan values. Singular points are skipped (nan, outside, bit clear).
    """
    from .fields import FIELDS, UNSOLVED_LP, UNSOLVED_QP, evaluate
    from .solvers import SOLVED, UNSOLVED

    if geom.dim != 2 or geom.rigid:  # the (x, y) of a point mass
        from ..errors import CdprError

        raise CdprError(
            f"fields.evaluate_options takes the (x, y) of planar point masses; use evaluate_options_rows or "
            f"evaluate_options_points for {geom.robot_class}"
        )

    px = np.asarray(px, dtype=float)
    py = np.asarray(py, dtype=float)
    shape = np.broadcast_shapes(px.shape, py.shape)
    evaluate(geom, px, py, out={name: out[name] for name in FIELDS})
    unsolved = np.zeros(shape, dtype=np.uint8)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        jx, jy, active = jacobian_rows(geom, px, py)
    jx = tuple(np.broadcast_to(v, shape) for v in jx)
    jy = tuple(np.broadcast_to(v, shape) for v in jy)
    sing = singular(geom, px, py)
    regular = np.ones(shape, bool) if sing is None else ~np.broadcast_to(sing, shape)
    flat_unsolved = unsolved.reshape(-1)

    if options.wfw_method == "lp":
        todo = np.flatnonzero(regular)
        alpha = np.full(shape, np.nan)
        a, status = solvers.lp.solve(jx, jy, todo)
        alpha.reshape(-1)[todo] = a
        flat_unsolved[todo[status == UNSOLVED]] |= UNSOLVED_LP
        np.copyto(out["wfw_alpha"], alpha)
        np.greater_equal(alpha, 1.0, out=out["wfw"], casting="unsafe")  # nan, -inf: outside

    if options.model == "full":
        n = geom.n_cables
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if n == 3:
                t3, feasible, decided = min_norm_tensions_3(
                    jx, jy, column_crosses(jx, jy), geom.tmin, geom.tmax, geom.center
                )
                tension = np.stack(t3, axis=-1)
                need = regular & ~decided
            else:
                tension = np.full((*shape, n), np.nan)
                feasible = np.zeros(shape, bool)
                need = regular
        feasible = feasible & regular
        todo = np.flatnonzero(need)
        if todo.size:
            tq, status = solvers.qp.solve(jx, jy, todo)
            tension.reshape(-1, n)[todo] = tq
            feasible.reshape(-1)[todo] = status == SOLVED
            flat_unsolved[todo[status == UNSOLVED]] |= UNSOLVED_QP
        tension[~feasible] = np.nan
        t = tuple(tension[..., i] for i in range(n))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            k = [ea / (la + lp) if lp else ea / la for ea, la, lp in zip(geom.ea, active, geom.passive, strict=True)]
            e = elastic_stiffness(jx, jy, k)
            s = tension_stiffness(geom.anchors, geom.mult, px, py, t)
            lmin, lmax = eigenvalues_sym2(e[0] + s[0], e[1] + s[1], e[2] + s[2])
            np.copyto(out["lambda_min"], np.where(feasible, lmin, np.nan))
            np.copyto(out["lambda_max"], np.where(feasible, lmax, np.nan))
            np.divide(out["lambda_min"], out["lambda_max"], out=out["ratio"])
        np.copyto(out["tension"], tension)
        np.copyto(out["tension_feasible"], feasible)
    np.copyto(out["unsolved"], unsolved)
    return out


def options_rows(geom: Geometry, xs: np.ndarray, coords: dict, options, solvers, out: dict) -> dict:
    """``fields.evaluate_options_rows`` of this class: the grid (xs across, coords["y"] down)."""
    xs = np.asarray(xs, dtype=float).reshape(-1)
    ys = np.asarray(coords["y"], dtype=float).reshape(-1)
    return evaluate_options(geom, xs[None, :], ys[:, None], options, solvers, out)


def options_points(geom: Geometry, poses: dict, options, solvers, flat: dict) -> None:
    """``fields.evaluate_options_points`` of this class, into the flat arrays ``flat``."""
    px = np.asarray(poses["x"], dtype=float).reshape(-1)
    py = np.asarray(poses["y"], dtype=float).reshape(-1)
    evaluate_options(geom, px, py, options, solvers, flat)
