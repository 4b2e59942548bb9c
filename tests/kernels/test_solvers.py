"""LPs and QPs: the polygon LP against the exact WFW, cvxpy against clarabel, the QP against
the closed form, every solver status accounted for, and clear errors.

Tolerances follow the solvers: clarabel stops at relative gaps and residuals of 1e-8 on data
scaled to order one, so solutions agree to about 1e-7 (alpha is about 10 here: the scaled
solution times tau cos(pi/M) / r).
"""

from __future__ import annotations

import functools
import math
import subprocess
import sys

import h5py
import numpy as np
import pytest
from helpers import CASES, CONFIGS, assert_same_results, case, read_file, robot_from
from typer.testing import CliRunner

from cdprstiff.cli import app
from cdprstiff.errors import CdprError
from cdprstiff.kernels import solvers
from cdprstiff.kernels.fields import evaluate
from cdprstiff.kernels.geometry import geometry_from_robot
from cdprstiff.kernels.planar_point_twin import column_crosses, jacobian_rows, min_norm_tensions_3
from cdprstiff.kernels.solvers import INFEASIBLE, SOLVED, UNSOLVED, SolverError, TensionQP, WfwLP
from cdprstiff.run.store import read_summary
from cdprstiff.run.sweep import run_sweep
from cdprstiff.views.report import render, solver_note

M = 32
N_GRID = 101


def grid_points(robot, n):
    g = geometry_from_robot(robot)
    px, py = np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n))
    return g, px.ravel(), py.ravel()


def w_at(jx, jy, p):
    """W = -J^T at flat index p, shape (2, n)."""
    return -np.array([[a[p] for a in jx], [a[p] for a in jy]])


@functools.cache
def case_lp(name):
    """(geometry, exact fields, alpha, status, solved indices) of a case on an N_GRID grid, M = 32."""
    g, px, py = grid_points(case(name), N_GRID)
    exact = evaluate(g, px, py)
    with np.errstate(divide="ignore", invalid="ignore"):  # the grid runs through anchors
        jx, jy, _ = jacobian_rows(g, px, py)
    todo = np.flatnonzero(~np.isnan(exact["lambda_min"]))  # not singular
    alpha, status = WfwLP(g.tmin, g.tmax, g.center, g.radius, M).solve(jx, jy, todo)
    return g, exact, alpha, status, todo


@pytest.mark.parametrize("name", CASES)
def test_lp_wfw_is_inside_the_exact_wfw_and_covers_nearly_as_much(name):
    _, exact, alpha, status, todo = case_lp(name)  # about 2 s: 10^4 LPs
    # on the paper's cases every LP is decided: solved or proved infeasible
    assert set(np.unique(status)) <= {SOLVED, INFEASIBLE}
    lp = (status == SOLVED) & (alpha >= 1)
    ex = exact["wfw"][todo].astype(bool)
    assert not (lp & ~ex).any(), "LP-feasible points outside the exact WFW"
    n_points = N_GRID * N_GRID
    assert 100 * (ex.sum() - lp.sum()) / n_points <= 0.3
    assert lp.sum() > 0.15 * n_points


@pytest.mark.parametrize("name", CASES)
def test_lp_alpha_is_sandwiched_by_the_capacity_margin(name):
    # The largest disk about c0 inside Z has radius rho = margin + r. The polygon scaled by
    # alpha lies between the disks of radii alpha r (inscribed) and alpha R (circumscribed),
    # R = r / cos(pi / M), so rho / R <= alpha <= rho / r wherever c0 is in Z.
    g, exact, alpha, status, todo = case_lp(name)
    r = g.radius
    big = r / math.cos(math.pi / M)
    rho = exact["wfw_margin"][todo] + r
    solved = status == SOLVED
    tol = 1e-6  # the LP's tolerance on alpha, about 10 x 1e-8, with room
    assert (alpha[solved] >= rho[solved] / big - tol).all()
    assert (alpha[solved] <= rho[solved] / r + tol).all()
    # proved infeasible exactly where c0 is outside Z (rho < 0), away from rounding
    infeasible = status == INFEASIBLE
    assert (rho[infeasible] < 1e-9).all()
    assert (rho[solved] > -1e-9).all()
    assert np.isneginf(alpha[infeasible]).all()


def sample_points(robot, rng, count):
    g = geometry_from_robot(robot)
    px, py = rng.uniform(-1, 1, (2, count))
    exact = evaluate(g, px, py)
    keep = ~np.isnan(exact["lambda_min"])
    return g, px[keep], py[keep], exact


@pytest.mark.parametrize("name", ["case1", "case3"])
def test_cvxpy_reference_equals_the_clarabel_path(name):
    robot = case(name)
    g, px, py, _ = sample_points(robot, np.random.default_rng(2), 24)
    jx, jy, _ = jacobian_rows(g, px, py)
    alpha, status = WfwLP(g.tmin, g.tmax, g.center, g.radius, M).solve(jx, jy, np.arange(px.size))
    assert {SOLVED, INFEASIBLE} <= set(status.tolist())  # both outcomes are compared
    for p in range(px.size):
        st, a = solvers.wfw_alpha_cvxpy(w_at(jx, jy, p), g.tmin, g.tmax, g.center, g.radius, M)
        assert st == status[p], p
        if st == SOLVED:
            assert alpha[p] == pytest.approx(a, abs=1e-6), p
        else:
            assert np.isneginf(a)


def test_cvxpy_reference_with_an_offset_force_and_other_polygons():
    robot = robot_from(
        {
            "name": "offset",
            "points": {"B1": [0.9, 0.7], "B2": [-1.0, -0.1], "B3": [0.7, -0.9], "B4": [-0.5, 1.0]},
            "cables": [["B1", "P"], ["B2", "P"], ["B3", "P"], ["B4", "P"]],
            "tension": {"min": 5, "max": 200},  # not of order one: the scaling must not matter
            "force": {"radius": 20, "center": [10, -30]},
        }
    )
    g, px, py, _ = sample_points(robot, np.random.default_rng(4), 16)
    jx, jy, _ = jacobian_rows(g, px, py)
    for m in (3, 4, 7):
        alpha, status = WfwLP(g.tmin, g.tmax, g.center, g.radius, m).solve(jx, jy, np.arange(px.size))
        for p in range(px.size):
            st, a = solvers.wfw_alpha_cvxpy(w_at(jx, jy, p), g.tmin, g.tmax, g.center, g.radius, m)
            assert st == status[p], (m, p)
            if st == SOLVED:
                assert alpha[p] == pytest.approx(a, rel=1e-6, abs=1e-6), (m, p)


@pytest.mark.parametrize("center", [(0.0, 0.0), (0.05, -0.2)])
@pytest.mark.parametrize("name", ["case1", "case2", "case3"])
def test_tension_qp_equals_the_closed_form_for_three_cables(name, center):
    robot = case(name)
    robot = robot_from_case(robot, center)
    g, px, py, _ = sample_points(robot, np.random.default_rng(8), 400)
    jx, jy, _ = jacobian_rows(g, px, py)
    t, feasible, decided = min_norm_tensions_3(jx, jy, column_crosses(jx, jy), g.tmin, g.tmax, g.center)
    assert decided.all()
    tq, status = TensionQP(g.tmin, g.tmax, g.center).solve(jx, jy, np.arange(px.size))
    assert set(np.unique(status)) <= {SOLVED, INFEASIBLE}
    np.testing.assert_array_equal(status == SOLVED, feasible)
    closed = np.stack(t, axis=-1)
    # tensions of order 1 N; the QP's tolerance 1e-8 on the scaled problem
    np.testing.assert_allclose(tq[feasible], closed[feasible], atol=1e-6)
    assert np.isnan(tq[~feasible]).all()
    for p in list(np.flatnonzero(feasible)[:4]) + list(np.flatnonzero(~feasible)[:2]):
        st, tc = solvers.tensions_cvxpy(w_at(jx, jy, p), g.tmin, g.tmax, g.center)
        assert st == (SOLVED if feasible[p] else INFEASIBLE)
        if feasible[p]:
            np.testing.assert_allclose(tc, closed[p], atol=1e-6)


def robot_from_case(robot, center):
    from dataclasses import replace

    return replace(robot, force_center=center)


def test_tension_qp_for_other_cable_counts_equals_cvxpy():
    points = {"B1": [0.9, 0.7], "B2": [-1.0, -0.1], "B3": [0.7, -0.9], "B4": [-0.5, 1.0], "B5": [0.0, -1.2]}
    for cables in ([["B1", "P"], ["B2", "P"]], [[f"B{i}", "P"] for i in range(1, 6)]):
        robot = robot_from({"name": "r", "points": points, "cables": cables, "force": {"center": [0.02, -0.05]}})
        g, px, py, _ = sample_points(robot, np.random.default_rng(9), 30)
        jx, jy, _ = jacobian_rows(g, px, py)
        tq, status = TensionQP(g.tmin, g.tmax, g.center).solve(jx, jy, np.arange(px.size))
        for p in range(px.size):
            st, tc = solvers.tensions_cvxpy(w_at(jx, jy, p), g.tmin, g.tmax, g.center)
            assert st == status[p], p
            if st == SOLVED:
                np.testing.assert_allclose(tq[p], tc, atol=1e-6)
                np.testing.assert_allclose(w_at(jx, jy, p) @ tq[p], g.center, atol=1e-7)


def test_results_do_not_depend_on_the_points_solved_before():
    g, px, py, _ = sample_points(case("case1"), np.random.default_rng(6), 60)
    jx, jy, _ = jacobian_rows(g, px, py)
    lp = WfwLP(g.tmin, g.tmax, g.center, g.radius, M)
    forward = lp.solve(jx, jy, np.arange(px.size))
    backward = lp.solve(jx, jy, np.arange(px.size)[::-1])
    fresh = WfwLP(g.tmin, g.tmax, g.center, g.radius, M).solve(jx, jy, np.arange(px.size)[7:8])
    assert np.array_equal(forward[0], backward[0][::-1])  # bitwise
    assert np.array_equal(forward[0][7:8], fresh[0])


def test_unsolved_points_are_reported_not_decided(monkeypatch):
    # two iterations cannot solve anything: every point must come back UNSOLVED with nan
    monkeypatch.setattr(solvers, "MAX_ITER", 2)
    g, px, py, _ = sample_points(case("case1"), np.random.default_rng(1), 20)
    jx, jy, _ = jacobian_rows(g, px, py)
    alpha, status = WfwLP(g.tmin, g.tmax, g.center, g.radius, M).solve(jx, jy, np.arange(px.size))
    assert (status == UNSOLVED).all()
    assert np.isnan(alpha).all()
    t, status = TensionQP(g.tmin, g.tmax, g.center).solve(jx, jy, np.arange(px.size))
    assert (status == UNSOLVED).all()
    assert np.isnan(t).all()


def test_bad_polygons_and_a_zero_disk_are_errors():
    g = geometry_from_robot(case("case1"))
    for m in (2, 0, -1):
        with pytest.raises(SolverError, match="at least 3 vertices"):
            WfwLP(g.tmin, g.tmax, g.center, g.radius, m)
    with pytest.raises(SolverError, match="radius 0"):
        WfwLP(g.tmin, g.tmax, g.center, 0.0, M)


def test_a_missing_clarabel_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "clarabel", None)  # import clarabel raises ImportError
    g = geometry_from_robot(case("case1"))
    with pytest.raises(SolverError, match="clarabel is not available"):
        WfwLP(g.tmin, g.tmax, g.center, g.radius, M)
    with pytest.raises(SolverError, match="clarabel is not available"):
        TensionQP(g.tmin, g.tmax, g.center)


# ---------------------------------------------------------------- the LP in a sweep


@pytest.fixture(scope="module")
def lp_reference(tmp_path_factory):
    # nx != ny and a grid through the anchors B2, E3 and M1: singular points
    robot = case("case1").with_grid(nx=41, ny=31)
    out = tmp_path_factory.mktemp("lp") / "ref.h5"
    summary = run_sweep(robot, out, workers=1, wfw_method="lp")
    return robot, out, summary


@pytest.mark.parametrize(("workers", "chunk_size"), [(1, 1), (1, 300), (2, 1), (2, 400), (2, 10**6)])
def test_lp_sweep_is_bitwise_identical_for_any_workers_and_chunks(lp_reference, tmp_path, workers, chunk_size):
    robot, ref_path, ref_summary = lp_reference
    summary = run_sweep(robot, tmp_path / "x.h5", workers=workers, chunk_size=chunk_size, wfw_method="lp")
    assert_same_results(tmp_path / "x.h5", ref_path)
    assert summary == ref_summary


def test_lp_sweep_file_and_summary(lp_reference):
    _, path, _ = lp_reference
    data, attrs, s = read_file(path)
    assert attrs["wfw_method"] == "lp"
    assert int(attrs["polygon"]) == M
    assert attrs["solver"].startswith("clarabel ")
    assert attrs["model"] == "elastic"
    assert data["wfw_alpha"].dtype == np.float64
    assert data["wfw_alpha"].shape == (31, 41)
    assert data["unsolved"].dtype == np.uint8
    with h5py.File(path, "r") as f:
        assert f["wfw_alpha"].dims[0][0] == f["y"]
        assert f["wfw_alpha"].dims[1][0] == f["x"]
    alpha = data["wfw_alpha"]
    # wfw is the LP's decision; the exact margin is kept beside it
    np.testing.assert_array_equal(data["wfw"], (alpha >= 1).astype(np.uint8))
    assert not (data["wfw"].astype(bool) & (data["wfw_margin"] < 0)).any()
    # singular points are skipped (nan, outside), the rest decided
    singular = np.isnan(data["lambda_min"])
    assert singular.sum() == 3  # B2 = (-1, 0), E3 = (1, 0), M1 = (0, 1)
    assert np.isnan(alpha[singular]).all()
    assert not np.isnan(alpha[~singular]).any()
    assert s["n_lp_unsolved"] == 0
    assert not data["unsolved"].any()
    assert s["n_wfw"] == data["wfw"].sum()
    assert s["n_wfw_exact"] == (data["wfw_margin"] >= 0).sum()
    assert s["wfw_exact_coverage"] == s["n_wfw_exact"] / s["n_points"]
    # the means stay those of the WCW (the elastic model)
    wcw = data["wcw"].astype(bool)
    assert s["n_mean"] == wcw.sum()
    assert s["mean_lambda_min"] == pytest.approx(data["lambda_min"][wcw].mean(), rel=1e-12)


def test_unsolved_lps_are_counted_in_the_file_and_reported(tmp_path, monkeypatch):
    monkeypatch.setattr(solvers, "MAX_ITER", 2)  # nothing converges in 2 iterations
    robot = case("case1").with_grid(n=9)
    out = tmp_path / "x.h5"
    summary = run_sweep(robot, out, workers=1, wfw_method="lp")
    data, _, s = read_file(out)
    regular = ~np.isnan(data["lambda_min"])
    assert summary["n_lp_unsolved"] == s["n_lp_unsolved"] == regular.sum() > 0
    assert (data["unsolved"][regular] == 1).all()
    assert np.isnan(data["wfw_alpha"]).all()
    assert not data["wfw"].any()  # not decided: outside, and counted
    assert f"WFW LP not solved at {regular.sum()} points" in solver_note(read_summary(out))
    table = render([read_summary(out)])
    assert f"case1 (lp 32-gon): WFW LP not solved at {regular.sum()} points" in table


def test_the_plain_sweep_is_untouched(tmp_path):
    robot = case("case1").with_grid(n=21)
    run_sweep(robot, tmp_path / "plain.h5", workers=1)
    data, attrs, s = read_file(tmp_path / "plain.h5")
    assert set(data) == {"x", "y", "lambda_min", "lambda_max", "ratio", "wcw", "wfw", "wfw_margin", "wcw_margin"}
    assert "wfw_method" not in attrs
    assert "n_mean" not in s


def test_the_plain_sweep_imports_no_solver(tmp_path):
    code = (
        "import sys\n"
        "from cdprstiff.robot import load_robot\n"
        "from cdprstiff.run.sweep import run_sweep\n"
        f"run_sweep(load_robot({str(CONFIGS / 'case1.yaml')!r}).with_grid(n=11), {str(tmp_path / 'a.h5')!r})\n"
        # numba imports scipy's top level (to check its version); the solvers' scipy.sparse stays out
        "print(sorted({'cvxpy', 'clarabel', 'scipy.sparse', 'cdprstiff.kernels.solvers'} & set(sys.modules)))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "[]"


def test_resuming_with_other_options_is_refused(tmp_path):
    from cdprstiff.kernels.fields import Options
    from cdprstiff.run import store
    from cdprstiff.run.sweep import count_keys, grid_axes

    robot = case("case1").with_grid(n=11)
    run_sweep(robot, tmp_path / "lp.h5", workers=1, wfw_method="lp", polygon=8)
    # a partial file of the same LP sweep with no chunk done yet
    out = tmp_path / "x.h5"
    options = Options(wfw_method="lp", polygon=8)
    attrs = {"wfw_method": "lp", "polygon": 8, "solver": solvers.solver_version()}
    specs = options.specs(3)
    layout = store.Layout(grid_axes(robot.grid), specs, 2, count_keys(options))
    with store.SweepWriter(out, layout, store.run_attrs(robot, "elastic", attrs)):
        pass
    with pytest.raises(CdprError, match="it was made with polygon 8, not 16"):
        run_sweep(robot, out, workers=1, wfw_method="lp", polygon=16, resume=True)
    with pytest.raises(CdprError, match="it was made with wfw_method lp, not exact"):
        run_sweep(robot, out, workers=1, resume=True)
    summary = run_sweep(robot, out, workers=1, wfw_method="lp", polygon=8, resume=True)
    assert summary == read_summary_plain(tmp_path / "lp.h5")


def read_summary_plain(path):
    with h5py.File(path, "r") as f:
        return {k: v.item() for k, v in f["summary"].attrs.items()}


# ---------------------------------------------------------------- the CLI


def cli(*args):
    result = CliRunner().invoke(app, [str(a) for a in args])
    assert "Traceback" not in result.output
    return result


def test_cli_sweep_with_the_lp(tmp_path):
    out = tmp_path / "c1.h5"
    result = cli("sweep", "case1", "--n", 21, "-w", 1, "--wfw-method", "lp", "--polygon", 12, "-o", out)
    assert result.exit_code == 0, result.output
    assert "WFW LP not solved at 0 points" in result.output
    assert int(read_summary(out)["polygon"]) == 12
    table = cli("table", out)
    assert table.exit_code == 0, table.output
    assert "case1 (lp 12-gon)" in table.output


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--wfw-method", "lp", "--polygon", 2), "error: --polygon: a polygon needs at least 3 vertices, got 2"),
        (("--wfw-method", "lp", "--polygon", -5), "error: --polygon: a polygon needs at least 3 vertices, got -5"),
        (("--wfw-method", "simplex"), "error: --wfw-method: unknown method 'simplex'; choose one of exact, lp"),
        (("--model", "rigid"), "error: --model: unknown model 'rigid'; choose one of elastic, full"),
    ],
)
def test_cli_bad_options_are_one_line_errors(tmp_path, args, message):
    out = tmp_path / "x.h5"
    result = cli("sweep", "case1", "--n", 5, "-w", 1, "-o", out, *args)
    assert result.exit_code == 2
    assert result.output.strip() == message
    assert not out.exists()


def test_cli_zero_force_disk_with_the_lp_is_an_error(tmp_path):
    robot = tmp_path / "r.yaml"
    robot.write_text((CONFIGS / "case3.yaml").read_text().replace("radius: 0.1", "radius: 0"))
    result = cli("sweep", robot, "--n", 5, "-w", 1, "-o", tmp_path / "x.h5", "--wfw-method", "lp")
    assert result.exit_code == 2
    assert result.output.strip() == "error: --wfw-method lp: the force disk has radius 0, so the polygon has no size"


@pytest.mark.parametrize("option", [("--wfw-method", "lp"), ("--model", "full")])
def test_cli_missing_solver_is_an_error(tmp_path, monkeypatch, option):
    monkeypatch.setitem(sys.modules, "clarabel", None)
    out = tmp_path / "x.h5"
    result = cli("sweep", "case1", "--n", 5, "-w", 1, "-o", out, *option)
    assert result.exit_code == 2
    assert result.output.startswith("error: the LP/QP solver clarabel is not available")
    assert len(result.output.strip().splitlines()) == 1
    assert not out.exists()
    assert not (tmp_path / "x.h5.partial").exists()


def test_cli_solver_failing_to_start_is_an_error(tmp_path, monkeypatch):
    import clarabel

    def refuse(*args, **kwargs):
        raise ValueError("no licence for this")  # any failure of the constructor

    monkeypatch.setattr(clarabel, "DefaultSolver", refuse)
    result = cli("sweep", "case1", "--n", 5, "-w", 1, "-o", tmp_path / "x.h5", "--wfw-method", "lp")
    assert result.exit_code == 2
    assert result.output.strip() == "error: clarabel failed to start the wrench-feasibility LP: no licence for this"
