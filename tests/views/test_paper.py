"""The paper's bundled cases, the published values and the --check comparison logic.

Reference values: Birglen & Gouttefarde, CableCon 2019, Tables 1 to 4 (also in
cdprstiff/data/paper_tables.yaml with their source).
"""

from __future__ import annotations

import math

import pytest
from helpers import ok
from typer.testing import CliRunner

from cdprstiff.cli import app
from cdprstiff.robot import load_robot
from cdprstiff.robot.bundled import bundled_names, resolve
from cdprstiff.run.store import read_summary
from cdprstiff.views import paper


def test_six_cases_are_bundled_and_load():
    assert set(paper.CASES) <= set(bundled_names())
    for case in paper.CASES:
        robot = load_robot(resolve(case))
        assert robot.name == case
        assert robot.n_cables == 3
        c = robot.cables[0]
        assert (c.E, c.A, c.tmin, c.tmax) == (1.0, 0.001, 0.1, 1.0)  # the paper's Sect. 4
        assert robot.force_radius == 0.1
        assert (robot.grid.x, robot.grid.y) == ((-1.0, 1.0), (-1.0, 1.0))


def test_case_routes_follow_tables_1_and_2():
    c1, c2, c3, c4 = (load_robot(resolve(f"case{i}")) for i in (1, 2, 3, 4))
    assert c1.cables[0].route == ("B1", "P", "E1", "M1", "P")
    assert c2.cables[1].route == ("B2", "P", "B2", "B2", "P")
    assert c3.cables[2].route == ("B3", "P")
    # Table 1: B1 = (cos(pi/3), sin(pi/3)), M2 = (cos(-5 pi/6), sin(-5 pi/6))
    assert c1.points["B1"] == (math.cos(math.pi / 3), math.sin(math.pi / 3))
    assert c1.points["M2"] == (math.cos(-5 * math.pi / 6), math.sin(-5 * math.pi / 6))
    # Table 2: B1 = (1, 0), E1 = (cos(2 pi/3), sin(2 pi/3)), M3 = (cos(-pi/3), sin(-pi/3))
    assert c4.points["B1"] == (1.0, 0.0)
    assert c4.points["M3"] == (math.cos(-math.pi / 3), math.sin(-math.pi / 3))


def test_published_values_are_the_printed_ones():
    pub = paper.published()
    assert pub["case1"]["mean_lambda_min"].value == 0.0018
    assert pub["case3"]["mean_lambda_min"].half_unit == pytest.approx(5e-6)
    assert pub["case4"]["mean_ratio"].value == 0.79
    assert pub["case1"]["wcw_coverage"].value == 37.6
    assert pub["case4"]["wfw_coverage"].value == 22.6


def _summary_from_published(case: str) -> dict:
    pub = paper.published()[case]
    return {key: pub[key].value / factor for key, _, _, factor in paper.STATS}


def test_compare_passes_published_values_and_fails_perturbed_ones():
    exact = {case: _summary_from_published(case) for case in paper.CASES}
    cells = paper.compare(exact)
    assert len(cells) == 30
    assert all(c.ok for c in cells)

    # 8 % off a stiffness value, or 1.2 points off a coverage, must fail that one cell
    for key, bump in (("mean_lambda_max", lambda v: v * 1.08), ("wfw_coverage", lambda v: v + 0.012)):
        perturbed = {case: dict(s) for case, s in exact.items()}
        perturbed["case2"][key] = bump(perturbed["case2"][key])
        bad = [c for c in paper.compare(perturbed) if not c.ok]
        assert [(c.case, c.key) for c in bad] == [("case2", key)]

    # nan (an empty WCW) never passes
    perturbed = {case: dict(s) for case, s in exact.items()}
    perturbed["case5"]["mean_ratio"] = math.nan
    assert [c.key for c in paper.compare(perturbed) if not c.ok] == ["mean_ratio"]


def test_tolerance_edges():
    # 7 % beyond the printed rounding: 0.0086 allows |diff| <= 0.07 * 0.0086 + 0.00005
    s = _summary_from_published("case2")
    s["mean_lambda_max"] = 0.0086 + 0.07 * 0.0086 + 0.00005 - 1e-9
    cell = next(c for c in paper.compare({"case2": s}) if c.key == "mean_lambda_max")
    assert cell.ok
    s["mean_lambda_max"] += 2e-9
    cell = next(c for c in paper.compare({"case2": s}) if c.key == "mean_lambda_max")
    assert not cell.ok


def test_extrapolate_recovers_a_power_law():
    limit, p = paper.extrapolate([1 + 0.5**1, 1 + 0.5**2, 1 + 0.5**3])  # error h^1, h halving
    assert p == pytest.approx(1.0)
    assert limit == pytest.approx(1.0)
    limit, p = paper.extrapolate([2.0, 2.5, 2.1])  # not monotone: no order, last value
    assert p is None
    assert limit == 2.1


@pytest.mark.slow
def test_paper_check_passes_at_the_default_grid(tmp_path):
    result = CliRunner().invoke(app, ["paper", "--check", "-o", str(tmp_path), "--quiet"])
    assert result.exit_code == 0, result.output
    assert "check passed" in result.output
    for case in paper.CASES:
        assert (tmp_path / f"{case}.h5").is_file()
    # the printed table carries the published value beside the computed one
    assert "37.6" in result.output
    assert "0.00074" in result.output
    # and Table 3 of the full model, from its own result files, beside the elastic one
    assert "Table 3 for both models" in result.output
    rows = {}
    for case in paper.CASES:
        full = read_summary(tmp_path / f"{case}_full.h5")
        elastic = read_summary(tmp_path / f"{case}.h5")
        assert (full["model"], elastic["model"]) == ("full", "elastic")
        # in the paper's units the tension term dominates: t/l ~ 0.1 N/m against EA/l ~ 0.001
        assert full["mean_lambda_min"] > 50 * elastic["mean_lambda_min"]
        rows[case] = full
    # superposing the three segments triples both terms of K, so Case 2 = 3 x Case 3 again
    assert rows["case2"]["mean_lambda_min"] == pytest.approx(3 * rows["case3"]["mean_lambda_min"], rel=1e-12)
    table = CliRunner().invoke(app, ["table", str(tmp_path / "case1.h5"), str(tmp_path / "case1_full.h5")])
    assert table.exit_code == 0, table.output
    assert "case1 (full)" in table.output
    # the converged statistics with their error bars, and the published value's distance in bars
    assert "Converged statistics (cdprstiff integrate --rtol 0.001)" in result.output
    lines = result.output.split("Converged statistics")[1].splitlines()
    case3 = next(i for i, line in enumerate(lines) if line.startswith("case3"))
    wcw = next(line for line in lines[case3 : case3 + 5] if "WCW (%)" in line).split()
    value, error = float(wcw[3]), float(wcw[5])  # WCW (%) grid converged +- error paper bars ...
    assert abs(value - 100 * 3 * math.sqrt(3) / 16) <= error < 0.01  # the triangle's area
    paper_value, bars = float(wcw[6]), float(wcw[7])
    assert bars == pytest.approx((paper_value - value) / error, rel=0.03)  # the error printed to 2 digits


def test_paper_without_converged_statistics(tmp_path):
    result = CliRunner().invoke(app, ["paper", "--n", "21", "--no-converged", "-o", str(tmp_path), "--quiet"])
    assert result.exit_code == 0, result.output
    assert "Converged statistics" not in result.output


@pytest.mark.slow
def test_paper_check_fails_on_a_coarse_grid(tmp_path):
    # at n = 21 the coverage is several points off: --check must exit 1
    result = CliRunner().invoke(app, ["paper", "--check", "--n", "21", "-o", str(tmp_path), "--quiet"])
    assert result.exit_code == 1, result.output
    assert "check failed" in result.output


@pytest.mark.slow
def test_paper_writes_its_own_directory_and_prints_its_verdict_with_the_tables(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(app, ["paper", "--n", "11", "--check", "--quiet", "-w", "1"])
    assert result.exit_code == 1, result.output  # a coarse grid leaves the tolerances
    assert "check failed:" in result.stdout  # stdout: `make paper-check` tees it into results/paper-tables.txt
    assert "check failed" not in result.stderr
    made = sorted(p.name for p in (tmp_path / "results" / "paper").iterdir())
    assert made == sorted([f"case{i}.h5" for i in range(1, 7)] + [f"case{i}_full.h5" for i in range(1, 7)])
    assert not (tmp_path / "results" / "case1.h5").exists()  # `cdprstiff sweep case1` keeps its own file
    result = CliRunner().invoke(app, ["paper", "--n", "13", "--quiet", "-w", "1"])
    assert result.exit_code == 2
    assert "made on another grid" in result.output
    ok("paper", "--n", 13, "--quiet", "-w", 1, "--force")


@pytest.mark.slow
def test_paper_figures_are_written(tmp_path):
    result = CliRunner().invoke(app, ["paper", "--n", "41", "-o", str(tmp_path), "--figures", "--quiet"])
    assert result.exit_code == 0, result.output
    for k in (3, 4, 5, 6):
        png = tmp_path / f"figure{k}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert png.stat().st_size > 20_000  # a drawn figure, not an empty canvas
