"""Pure, batched stiffness: K = J^T D J and the closed-form eigenvalues of a symmetric 2x2."""

from __future__ import annotations

import numpy as np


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


# A W whose conditioning det(W W^T) / trace(W W^T)^2 (about lambda_min / lambda_max of
# W W^T) is below this is treated as rank-deficient by the closed form: its particular
# solution would carry a relative error of about eps / this.
RANK_RTOL = 1e-12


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
