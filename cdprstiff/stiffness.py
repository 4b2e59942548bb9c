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
