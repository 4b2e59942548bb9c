"""Reference values beyond Tables 3 and 4 (those are checked by views/test_paper.py through `paper --check`).

Sources: Birglen & Gouttefarde, CableCon 2019, Sect. 4 (stiffness ratios between the cases);
../shared/METHODS.md (exact area of the classic triangle); issue 2's measured Case 1 values.
"""

from __future__ import annotations

import math

import pytest
from helpers import CASES

from cdprstiff.run.sweep import run_sweep


@pytest.fixture(scope="module")
def summaries(cases, tmp_path_factory):
    # the paper's grid: 401 x 401 on [-1, 1]^2 (configs/*.yaml)
    d = tmp_path_factory.mktemp("paper")
    return {name: run_sweep(cases[name], d / f"{name}.h5", workers=2) for name in CASES}


def test_classic_triangle_area(summaries):
    # the exact wrench-closure area of the equilateral triangle inscribed in the unit circle is
    # 3 sqrt(3) / 4 = 1.299 m^2, 32.48 % of the 4 m^2 square (METHODS.md); a 401-point grid
    # is within a fraction of a grid cell per edge of it
    exact = 3 * math.sqrt(3) / 4 / 4
    for name in ("case2", "case3", "case5", "case6"):
        assert summaries[name]["wcw_coverage"] == pytest.approx(exact, abs=0.003), name


def test_brief_reference_values(summaries):
    # Case 1 at n = 401 as measured for issue 2: WCW 37.8 %, WFW 29.6 %, min 0.00175, ratio 0.432
    s = summaries["case1"]
    assert 100 * s["wcw_coverage"] == pytest.approx(37.8, abs=0.1)
    assert 100 * s["wfw_coverage"] == pytest.approx(29.6, abs=0.1)
    assert s["mean_lambda_min"] == pytest.approx(0.00175, rel=0.01)
    assert s["mean_ratio"] == pytest.approx(0.432, rel=0.01)


def test_differentials_stiffen(summaries):
    # Sect. 4: Case 1's mean min is 2.4 times Case 3's, mean max and ratio 1.4 times; Case 2's
    # min and max are 3 times Case 3's with the same ratio
    c1, c2, c3 = summaries["case1"], summaries["case2"], summaries["case3"]
    assert c1["mean_lambda_min"] / c3["mean_lambda_min"] == pytest.approx(2.4, rel=0.05)
    assert c1["mean_ratio"] / c3["mean_ratio"] == pytest.approx(1.4, rel=0.05)
    # pointwise exact (test_kernels); here a WCW boundary point could flip with the rounding of 3 u
    assert c2["mean_lambda_min"] / c3["mean_lambda_min"] == pytest.approx(3.0, rel=1e-4)
    assert c2["mean_lambda_max"] / c3["mean_lambda_max"] == pytest.approx(3.0, rel=1e-4)
    assert c2["mean_ratio"] == pytest.approx(c3["mean_ratio"], rel=1e-4)
