"""`cdprstiff integrate`: value +- error for every statistic, JSON, one error line for bad input."""

from __future__ import annotations

import re

from helpers import assert_one_error_line, invoke, ok, strict_json

from cdprstiff.analysis import STATS


def test_text():
    out = ok("integrate", "case3", "--rtol", "1e-2").output
    assert "rtol 0.01" in out
    for label in ("WCW coverage", "WFW coverage", "mean lambda_min", "mean lambda_max", "mean ratio"):
        line = next(line for line in out.splitlines() if label in line)
        assert re.search(r"\d \+- \d", line), line
    assert re.search(r"work: \d+ points evaluated, \d+ levels below a 64 x 64 base grid", out)


def test_json():
    data = strict_json(ok("integrate", "case3", "--rtol", "1e-2", "--json").output)
    assert data["name"] == "case3"
    assert data["converged"] is True
    assert set(data["stats"]) == set(STATS)
    wcw = data["stats"]["wcw_coverage"]
    assert abs(wcw["value"] - 0.3247595) < wcw["error"] + 1e-12  # a fraction of the box
    assert data["work"]["points"] > 0
    assert data["work"]["seconds"] > 0


def test_bad_input(write_yaml):
    assert_one_error_line(invoke("integrate", "case3", "--rtol", "2"))
    assert_one_error_line(invoke("integrate", "no_such_robot"))


def test_every_class_is_integrated():
    # formerly refused ("integrate supports planar point masses ..."): now over its pose space
    out = ok("integrate", "spatial_point8", "--rtol", "0.3").output
    assert "over the box x [-1.8, 1.8] m, y [-1.3, 1.3] m, z [0.2, 2.8] m (rtol 0.3)" in out
    assert "mean lambda_mid over the WCW (N/m)" in out


def test_a_worker_count_beyond_the_bound_is_refused_before_any_process_starts():
    from cdprstiff.options import MAX_WORKERS_PER_CORE, cores

    result = invoke("integrate", "case3", "--workers", "1000000")
    assert_one_error_line(result)
    assert f"--workers: at most {MAX_WORKERS_PER_CORE * cores()} worker processes" in result.output
