"""Shared pieces of the compiled kernels: thresholds, tiles, NaN-aware min, small eigen solvers.

Every compiled kernel works on *tiles*: TILE points at a time, each per-point quantity in its
own contiguous (TILE,) row of a reused work buffer (structure of arrays), so that LLVM can
vectorise the loops over the points of a tile. The grid-rows kernel and the points kernel of
a class call the same compiled tile function, so their results are bitwise identical.

Numerical rules (one place, so that a tolerance could be added here later; see issue 14):

- ZERO_COLUMN: a column of W shorter than this is zero (it spans nothing, and is on no side
  of any hyperplane); a (d-1)-subset of columns whose normal (wedge product) is shorter than
  this is linearly dependent and spans no facet.
- PARALLEL_RTOL (``closure``'s): W has lost rank when the sum over its d-subsets of columns
  of |det| is at most this times the sum of their Hadamard bounds (the products of their
  column lengths; in 2-D: every non-zero column parallel), or when no (d-1)-subset is
  independent.
- Workspace decisions are margin > tolerance (``closure``: DECISION_RTOL for the WCW margin,
  ``wfw_tolerance`` for the capacity margin); a pose within it is a boundary point.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._cache import install as _install_cache
from .closure import PARALLEL_RTOL, SAME_DIRECTION  # noqa: F401  (PARALLEL_RTOL: one definition, closure's)

_install_cache()  # before the first njit(cache=True): see _cache

jit = njit(cache=True, error_model="numpy")
jit_inline = njit(cache=True, error_model="numpy", inline="always")  # a stage of a tile: inlined in numba's IR

ZERO_COLUMN = 1e-12
ZERO_COLUMN2 = ZERO_COLUMN * ZERO_COLUMN
# K is singular (stiffness NaN) where its smallest pivot, relative to its largest diagonal
# entry, is at most this (see ``stiffness_tolerance`` in the class modules' docstrings).
SINGULAR_K_RTOL = 1e-12

SQRT3 = math.sqrt(3.0)
TILE = 128  # points per tile: the work buffers of 24 cables stay within L2

# ---------------------------------------------------------------- layouts of the general kernels

# Rows of prm, the float parameters of every general kernel.
P_RF, P_RM, P_ZERO_MARGIN, P_TOL, P_POINT, P_WFW_TOL = 0, 1, 2, 3, 4, 5
N_PRM = 6

# Members of ws, the workspace accumulators of a tile (a tuple of separate (T,) arrays: LLVM
# vectorises a loop that writes several of them only when they are distinct allocations,
# not rows of one 2-D array): the best facet so far (X, |n|^2), the running WCW margin (the
# least facet value so far, ``_close_wcw``), the sum of |det| over the d-subsets, the
# elementary symmetric sums e_1 .. e_d of the column lengths (e_d: the sum of the d-subsets'
# Hadamard bounds) and a scratch row.
W_XB, W_NB, W_WM, W_SDET, W_E = 0, 1, 2, 3, 4
W_SC = W_E + 6  # scratch: a facet's product of rinv (6-D)
N_WS = W_SC + 1
CHUNK = 3  # columns folded into a facet's accumulators per pass
# twins are rare: |u_a - u_b| >= sin of their angle = |J_a x J_b| / (|J_a| |J_b|), so the exact
# twin test (``drop_twins``) runs only in a tile where some pair's sine is within 2
# SAME_DIRECTION (rounding is far smaller), counted in the facets' close (``facets3``)
NEAR2 = 4.0 * SAME_DIRECTION * SAME_DIRECTION


@njit(cache=True, error_model="numpy", inline="always")
def fmin(a, b):
    """np.fmin: the smaller, ignoring a NaN (NaN only when both are); branch-free."""
    return b if (b <= a) | (a != a) else a


@njit(cache=True, error_model="numpy", inline="always")
def vmax(a, b):
    """max(a, b) for a loop that vectorises: b if b > a, else a (+ 0.0, so -0.0 becomes 0.0).

    Inlined at numba's IR level: the builtin max compiles to a call that keeps LLVM from
    vectorising the loop around it. The + 0.0 keeps ``acc[t] = vmax(acc[t], x)`` one plain
    store: with ``else a`` LLVM drops the store of the value just loaded and vectorises the
    rest as a masked store (vmaskmovpd), microcoded and many times slower on AMD cores."""
    return b if b > a else a + 0.0


@njit(cache=True, error_model="numpy", inline="always")
def vmin(a, b):
    """min(a, b) for a loop that vectorises: b if b < a, else a + 0.0 (see ``vmax``)."""
    return b if b < a else a + 0.0


@njit(cache=True, error_model="numpy", inline="always")
def pmax(a, b):
    """b if b > a else a: one maxpd (x86's own semantics), for a value that is not stored
    back to where ``a`` was loaded (there, ``vmax``). A NaN b is ignored, a NaN a kept."""
    return b if b > a else a


@njit(cache=True, error_model="numpy", inline="always")
def pmin(a, b):
    """b if b < a else a: one minpd (see ``pmax``)."""
    return b if b < a else a


@njit(cache=True, error_model="numpy", inline="always")
def eig_sym2(a, b, c):
    """Eigenvalues of [[a, b], [b, c]]: m -/+ sqrt(((a - c)/2)^2 + b^2), in the numpy kernel's order."""
    m = 0.5 * (a + c)
    h = 0.5 * (a - c)
    d = math.sqrt(h * h + b * b)
    return m - d, m + d


# c(s) = cos(2/3 acos(s)) on s in [0, 1] as a polynomial of x = 2 s - 1, lowest power first:
# its Chebyshev interpolant at 19 nodes in 80-bit arithmetic, in the monomial basis, rounded
# to doubles (c is analytic on [0, 1]: its nearest singularity is at s = -1). Horner's rule
# with these gives c within 1.8e-16 (1.5 ulp) over 400,001 points against 80-bit values;
# ``tests/test_eig3.py`` checks it against math.cos(math.acos(r) / 3).
TRISECT = (
    0.766044443118978,
    0.2474090663228534,
    -0.015509188436485962,
    0.0024663528150656896,
    -0.000504124691137688,
    0.00011642545331830437,
    -2.8919936307856712e-05,
    7.541075560751441e-06,
    -2.0358696620026026e-06,
    5.641643453339895e-07,
    -1.5954334970526505e-07,
    4.5826295604725184e-08,
    -1.3348670033365794e-08,
    3.982065627531515e-09,
    -1.1845448569393712e-09,
    3.093447486472649e-10,
    -9.314848307888879e-11,
    5.1150522414158524e-11,
    -1.5671440753282552e-11,
)


@njit(cache=True, error_model="numpy", inline="always")
def cos_third(r):
    """cos(acos(r) / 3) for r in [-1, 1] (in [1/2, 1]), with no libm call, so that a loop
    around it vectorises: cos(theta / 3) = c(cos(theta / 2)) with c = ``TRISECT`` and
    cos(theta / 2) = sqrt((1 + cos theta) / 2) for theta = acos(r) in [0, pi]."""
    x = 2.0 * math.sqrt(0.5 + 0.5 * r) - 1.0
    # Horner's rule written out: a loop over the tuple kept the loop around it scalar
    h = TRISECT[18]
    h = h * x + TRISECT[17]
    h = h * x + TRISECT[16]
    h = h * x + TRISECT[15]
    h = h * x + TRISECT[14]
    h = h * x + TRISECT[13]
    h = h * x + TRISECT[12]
    h = h * x + TRISECT[11]
    h = h * x + TRISECT[10]
    h = h * x + TRISECT[9]
    h = h * x + TRISECT[8]
    h = h * x + TRISECT[7]
    h = h * x + TRISECT[6]
    h = h * x + TRISECT[5]
    h = h * x + TRISECT[4]
    h = h * x + TRISECT[3]
    h = h * x + TRISECT[2]
    h = h * x + TRISECT[1]
    h = h * x + TRISECT[0]
    return h


@njit(cache=True, error_model="numpy", inline="always")
def eig_sym3(a00, a01, a02, a11, a12, a22):
    """Eigenvalues of a symmetric 3 x 3, ascending, closed form (trigonometric; Smith 1961),
    branch-free and with no libm call (``cos_third``), so that a loop over it vectorises.

    Absolute error about eps times the largest |eigenvalue| where the eigenvalues are apart;
    where two coincide r = +/-1 loses half the digits (about 1e-8 relative, measured); NaN
    in, NaN out.
    """
    p1 = a01 * a01 + a02 * a02 + a12 * a12
    q = (a00 + a11 + a22) / 3.0
    b00 = a00 - q
    b11 = a11 - q
    b22 = a22 - q
    p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * p1
    p = math.sqrt(p2 / 6.0)
    inv = 1.0 / p if p > 0.0 else 0.0  # p = 0: a multiple of I, every eigenvalue q
    c00 = b00 * inv
    c11 = b11 * inv
    c22 = b22 * inv
    c01 = a01 * inv
    c02 = a02 * inv
    c12 = a12 * inv
    det = c00 * (c11 * c22 - c12 * c12) - c01 * (c01 * c22 - c12 * c02) + c02 * (c01 * c12 - c11 * c02)
    r = pmin(pmax(0.5 * det, -1.0), 1.0)
    # phi = acos(r) / 3 in [0, pi / 3]; 2 p cos(phi + 2 pi / 3) = -p (cos phi + sqrt(3) sin phi)
    cs = cos_third(r)
    sn = math.sqrt((1.0 - cs) * (1.0 + cs))
    e2 = q + 2.0 * p * cs
    e0 = q - p * (cs + SQRT3 * sn)
    e1 = 3.0 * q - e0 - e2
    # order (rounding can swap the middle one with a neighbour)
    lo = pmin(pmin(e0, e1), e2)
    hi = pmax(pmax(e0, e1), e2)
    mid = pmin(pmax(3.0 * q - lo - hi, lo), hi)
    return lo, mid, hi


# ---------------------------------------------------------------- chunks of three columns


@njit(cache=True, error_model="numpy", inline="always")
def weight_rows(rinv, half, n, T, qs, hp):
    """The WCW weights as the chunks read them: qs (2 n + 1, T) rows i = rinv_i, n + i =
    -rinv_i, NaN for a column the WCW margin leaves out (rinv 0) and in the pads' row 2 n;
    hp (n + 1,) the half ranges, 0 for the pads."""
    for i in range(n):
        r = rinv[i]
        plus = qs[i]
        minus = qs[n + i]
        for t in range(T):
            q = r[t]
            q = q if q > 0.0 else np.nan
            plus[t] = q
            minus[t] = -q
        hp[i] = half[i]
    pad = qs[2 * n]
    for t in range(T):
        pad[t] = np.nan
    hp[n] = 0.0


@njit(cache=True, error_model="numpy", inline="always")
def unpack3(dd, rows, hp, qs):
    """A chunk of three columns: their rows of dd (determinants, or the planar crosses),
    half ranges and signed WCW weight rows (``weight_rows``); rows (3, >= 3): (dd row, qs
    row, hp index)."""
    x0 = dd[rows[0, 0]]
    x1 = dd[rows[1, 0]]
    x2 = dd[rows[2, 0]]
    h0 = hp[rows[0, 2]]
    h1 = hp[rows[1, 2]]
    h2 = hp[rows[2, 2]]
    q0 = qs[rows[0, 1]]
    q1 = qs[rows[1, 1]]
    q2 = qs[rows[2, 1]]
    return x0, x1, x2, h0, h1, h2, q0, q1, q2


def tile_for(n_cables: int, n_facets: int, cap: int = 2 * TILE) -> int:
    """Points per tile: smaller for many cables, so that the work buffers stay in cache; at
    most ``cap`` (the planar point mass, whose buffers are the smallest, takes more: a
    longer loop pays its alias checks over more points)."""
    rows = 8 * n_cables + n_facets
    return int(max(16, min(cap, 2 ** int(math.log2(max(1, 32768 // rows))))))


def as_f8(values) -> np.ndarray:
    return np.ascontiguousarray(values, dtype=np.float64)
