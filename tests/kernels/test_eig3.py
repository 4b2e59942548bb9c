"""The closed-form 3 x 3 eigenvalues of the compiled kernels against LAPACK, and the
polynomial trisection they use against libm.

``_common.eig_sym3`` replaces acos and cos by ``cos_third`` (a polynomial, so that the
kernels' loops vectorise); these tests hold it to the accuracy of the libm version: within
a few ulp of cos(acos(r) / 3), and the eigenvalues of random, definite, near-degenerate and
scalar matrices within the errors measured for the libm formula.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cdprstiff.kernels._common import cos_third
from cdprstiff.kernels._shared import eig3_rows


def test_cos_third_matches_libm():
    # dense in r, with both ends (s = 0 and s = 1) and points next to them
    ends = np.logspace(-16, -1, 200)
    r = np.concatenate([np.linspace(-1.0, 1.0, 200_001), -1.0 + ends, 1.0 - ends])
    got = np.array([cos_third(x) for x in r])
    want = np.array([math.cos(math.acos(x) / 3.0) for x in r])
    assert np.max(np.abs(got - want)) <= 4.5e-16  # libm's own values are within 0.5 ulp
    assert cos_third(1.0) == pytest.approx(1.0, abs=2.3e-16)
    assert cos_third(-1.0) == pytest.approx(0.5, abs=2.3e-16)


def _eig(mats: np.ndarray) -> np.ndarray:
    """eig3_rows of (N, 3, 3) symmetric matrices: (N, 3) ascending."""
    n = mats.shape[0]
    rows = [np.ascontiguousarray(mats[:, i, j]) for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))]
    out = [np.empty(n) for _ in range(3)]
    eig3_rows(*rows, *out, n)
    return np.column_stack(out)


def _rotated(rng, d: np.ndarray) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(d.shape[0], 3, 3)))
    return np.einsum("nij,nj,nkj->nik", q, d, q)


@pytest.mark.parametrize("kind", ["symmetric", "definite", "double_low", "double_high", "rank_one"])
def test_eig3_rows_against_lapack(kind):
    rng = np.random.default_rng(7)
    n = 20_000
    if kind == "symmetric":
        a = rng.normal(size=(n, 3, 3))
        mats, tol = a + a.transpose(0, 2, 1), 1e-13
    elif kind == "definite":
        b = rng.normal(size=(n, 3, 8))
        mats, tol = b @ b.transpose(0, 2, 1), 1e-13
    elif kind == "rank_one":
        v = rng.normal(size=(n, 3))
        mats, tol = np.einsum("ni,nj->nij", v, v), 1e-7  # a double eigenvalue 0: see eig_sym3
    else:
        gap = 10.0 ** rng.uniform(-16, -2, n)
        d = np.column_stack([np.ones(n), 1.0 + gap, np.full(n, 3.0)])
        if kind == "double_high":
            d = np.column_stack([np.ones(n), np.full(n, 3.0), 3.0 + gap])
        mats, tol = _rotated(rng, d), 1e-7  # r = +-1: half the digits, as with acos
    got = _eig(mats)
    want = np.linalg.eigvalsh(mats)
    scale = np.max(np.abs(want), axis=1)
    assert np.all(np.diff(got, axis=1) >= 0.0)
    assert np.max(np.abs(got - want) / scale[:, None]) <= tol


def test_eig3_rows_scalar_and_nan():
    mats = np.stack([2.5 * np.eye(3), np.zeros((3, 3)), np.full((3, 3), np.nan)])
    got = _eig(mats)
    assert np.array_equal(got[0], [2.5, 2.5, 2.5])  # p = 0: no division by it
    assert np.array_equal(got[1], [0.0, 0.0, 0.0])
    assert np.all(np.isnan(got[2]))
