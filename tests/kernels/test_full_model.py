"""The full stiffness model K = J^T D J + (dJ^T/dp) t (paper, Eq. 12) and its tensions.

The spring model behind the finite differences: cable i is a linear spring of constant
stiffness k_i = E_i A_i / l_ti(p0), the whole cable's length at the point p0 (the same k as
the elastic model, the paper's "unstrained length equal to the strained one" of Sect. 4),
with an unstrained length l0_i = l_ti(p0) - t_i / k_i fixed so that the tensions at p0 are
t. Then t_i(p) = k_i (l_ti(p) - l0_i) and -f(p) = J(p)^T t(p) (Eqs. 3 and 10), and
K = d(-f)/dp at p0 (Eq. 13). J and the lengths come from tests/reference/, not from the
package's kernels.
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest
import reference as ref
from helpers import CONFIGS, assert_same_results, case, read_file, robot_from
from typer.testing import CliRunner

from cdprstiff.cli import app
from cdprstiff.kernels.fields import Options, evaluate_options
from cdprstiff.kernels.geometry import geometry_from_robot
from cdprstiff.kernels.planar_point_twin import (
    column_crosses,
    eigenvalues_sym2,
    elastic_stiffness,
    jacobian_rows,
    min_norm_tensions_3,
    tension_stiffness,
)
from cdprstiff.robot import parse_robot
from cdprstiff.run.sweep import run_sweep

# Robots of every route kind (as in test_kernels), n from 2 to 4.
ROUTES = {
    "classic": [["B1", "P"], ["B2", "P"], ["B3", "P"]],
    "3-differential": [["B1", "P", "E1", "M1", "P"], ["B2", "P", "E2", "B3", "P"], ["B3", "P"]],
    "superposed": [["B1", "P", "B1", "B1", "P"], ["B2", "P", "B2", "B2", "P"], ["B3", "P"]],
    "two cables": [["B1", "P", "E1"], ["B2", "P"]],
    "four, passive first": [["E1", "B1", "P"], ["B2", "P", "E2"], ["P", "B3"], ["M1", "P", "E2", "B1"]],
}
POINTS = {
    "B1": [0.9, 0.7],
    "E1": [-0.8, 0.9],
    "M1": [0.1, 1.1],
    "B2": [-1.0, -0.1],
    "E2": [-0.4, -1.0],
    "B3": [0.7, -0.9],
}


def route_robot(name, **extra):
    return robot_from({"name": "r", "points": POINTS, "cables": ROUTES[name], "grid": {"n": 5}, **extra})


def kernel_k(robot, p, t):
    """The package's full K at one point for the tensions t: (2, 2) [N/m]."""
    g = geometry_from_robot(robot)
    px, py = np.array([p[0]]), np.array([p[1]])
    jx, jy, active = jacobian_rows(g, px, py)
    k = [ea / (la + lp) for ea, la, lp in zip(g.ea, active, g.passive, strict=True)]
    e = elastic_stiffness(jx, jy, k)
    s = tension_stiffness(g.anchors, g.mult, px, py, [np.array([ti]) for ti in t])
    kxx, kxy, kyy = (float((a + b)[0]) for a, b in zip(e, s, strict=True))
    return np.array([[kxx, kxy], [kxy, kyy]])


def minus_force(robot, p, k, l0):
    """-f(p) = J(p)^T t(p) with t_i(p) = k_i (l_ti(p) - l0_i): springs of fixed l0 [N]."""
    t = k * (ref.total_lengths(robot, p) - l0)
    return ref.jacobian(robot, p).T @ t


def fd_stiffness(robot, p0, t, h=1e-6):
    """Central differences of -f about p0 for the spring model of the module docstring."""
    k = ref.cable_stiffnesses(robot, p0)  # E A / l_t(p0), held fixed
    l0 = ref.total_lengths(robot, p0) - t / k
    cols = []
    for e in np.eye(2):
        cols.append((minus_force(robot, p0 + h * e, k, l0) - minus_force(robot, p0 - h * e, k, l0)) / (2 * h))
    return np.stack(cols, axis=-1)


def points_away_from_anchors(robot, rng, count, keep_away=0.05):
    anchors = np.array(list(robot.points.values()))
    pts = []
    while len(pts) < count:
        p = rng.uniform(-0.9, 0.9, 2)
        if np.min(np.hypot(*(anchors - p).T)) > keep_away:
            pts.append(p)
    return pts


@pytest.mark.parametrize("name", list(ROUTES))
def test_full_k_is_minus_the_force_gradient_of_springs(name):
    robot = route_robot(name)
    rng = np.random.default_rng(7)
    for p in points_away_from_anchors(robot, rng, 20):
        t = rng.uniform(0.1, 1.0, robot.n_cables)  # any positive tensions: Eq. 12 holds for all
        want = fd_stiffness(robot, p, t)
        got = kernel_k(robot, p, t)
        # central differences: O(h^2) truncation and O(eps |f| / h) rounding, about 1e-9 of |K|
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-7 * np.abs(want).max())


@pytest.mark.parametrize("name", ["case1", "case2", "case3"])
def test_full_k_at_the_tension_distribution_matches_finite_differences(name):
    robot = case(name)
    g = geometry_from_robot(robot)
    rng = np.random.default_rng(3)
    checked = 0
    for p in points_away_from_anchors(robot, rng, 60):
        jx, jy, _ = jacobian_rows(g, np.array([p[0]]), np.array([p[1]]))
        t, feasible, decided = min_norm_tensions_3(jx, jy, column_crosses(jx, jy), g.tmin, g.tmax, g.center)
        assert decided[0]
        if not feasible[0]:
            continue
        tt = np.array([ti[0] for ti in t])
        np.testing.assert_allclose(kernel_k(robot, p, tt), fd_stiffness(robot, p, tt), rtol=1e-6, atol=1e-9)
        checked += 1
    assert checked >= 10


def test_tension_term_is_psd_symmetric_and_linear_in_t():
    robot = route_robot("four, passive first")
    g = geometry_from_robot(robot)
    rng = np.random.default_rng(11)
    px, py = rng.uniform(-0.9, 0.9, (2, 500))
    t = [rng.uniform(0.0, 2.0, 500) for _ in range(robot.n_cables)]
    kxx, kxy, kyy = tension_stiffness(g.anchors, g.mult, px, py, t)
    lmin, _ = eigenvalues_sym2(kxx, kxy, kyy)
    assert (lmin >= -1e-12 * (kxx + kyy)).all()
    kxx2, kxy2, kyy2 = tension_stiffness(g.anchors, g.mult, px, py, [3.0 * ti for ti in t])
    # kxy sums terms of both signs: its rounding is relative to the largest entry
    scale = np.abs([kxx, kxy, kyy]).max()
    np.testing.assert_allclose([kxx2, kxy2, kyy2], [3 * kxx, 3 * kxy, 3 * kyy], rtol=1e-14, atol=1e-14 * scale)
    zero = tension_stiffness(g.anchors, g.mult, px, py, [0.0 * ti for ti in t])
    assert all((z == 0).all() for z in zero)


def test_tension_term_of_one_segment_is_t_over_l_across_it():
    # cable [B, P] with B at the origin and P on the x axis: (t / l) e_y e_y^T; the other is slack
    robot = robot_from({"name": "one", "points": {"B": [0, 0], "C": [5, 5]}, "cables": [["B", "P"], ["C", "P"]]})
    g = geometry_from_robot(robot)
    t = [np.array([0.5]), np.array([0.0])]
    kxx, kxy, kyy = tension_stiffness(g.anchors, g.mult, np.array([2.0]), np.array([0.0]), t)
    assert (kxx[0], kxy[0], kyy[0]) == (0.0, 0.0, 0.25)


# ---------------------------------------------------------------- closed-form tensions (n = 3)


def reference_tensions_3(w, tmin, tmax, c0):
    """Minimum-norm feasible t by brute force on the solution line, one point (n = 3)."""

    def cross(a, b):
        return a[0] * b[1] - a[1] * b[0]

    n = np.array([cross(w[:, 1], w[:, 2]), cross(w[:, 2], w[:, 0]), cross(w[:, 0], w[:, 1])])
    tp = np.linalg.lstsq(w, c0, rcond=None)[0]
    s = np.linspace(-50, 50, 200001) / max(np.abs(n).max(), 1e-300)
    t = tp[None, :] + s[:, None] * n[None, :]
    ok = ((t >= tmin - 1e-12) & (t <= tmax + 1e-12)).all(axis=1)
    if not ok.any():
        return None
    return t[ok][np.argmin((t[ok] ** 2).sum(axis=1))], s[1] - s[0], n


@pytest.mark.parametrize("center", [(0.0, 0.0), (0.05, -0.2), (-0.3, 0.1)])
def test_closed_form_tensions_batch_equals_single_points_and_brute_force(center):
    robot = robot_from(
        {"name": "r", "points": POINTS, "cables": ROUTES["3-differential"], "force": {"center": list(center)}}
    )
    g = geometry_from_robot(robot)
    rng = np.random.default_rng(5)
    px, py = rng.uniform(-0.9, 0.9, (2, 300))
    jx, jy, _ = jacobian_rows(g, px, py)
    t, feasible, decided = min_norm_tensions_3(jx, jy, column_crosses(jx, jy), g.tmin, g.tmax, g.center)
    assert decided.all()
    assert 20 < feasible.sum() < 280  # both kinds are exercised
    for m in range(0, 300, 7):
        jx1, jy1, _ = jacobian_rows(g, px[m : m + 1], py[m : m + 1])  # a batch of one: the batch must not matter
        t1, f1, _ = min_norm_tensions_3(jx1, jy1, column_crosses(jx1, jy1), g.tmin, g.tmax, g.center)
        assert bool(f1[0]) == feasible[m]
        for i in range(3):
            assert np.array_equal(t1[i][0], t[i][m], equal_nan=True)
        w = -np.array([[jx[i][m] for i in range(3)], [jy[i][m] for i in range(3)]])
        brute = reference_tensions_3(w, g.tmin, g.tmax, g.center)
        if brute is None:
            assert not feasible[m]
            continue
        tb, ds, n = brute
        got = np.array([t[i][m] for i in range(3)])
        # the brute force is exact up to its step on the line
        np.testing.assert_allclose(got, tb, atol=2 * ds * np.abs(n).max() + 1e-12)
        np.testing.assert_allclose(w @ got, g.center, atol=1e-12)


def test_closed_form_leaves_rank_deficient_points_undecided():
    robot = robot_from(
        {
            "name": "line",
            "points": {"A": [-1, 0], "B": [1, 0], "C": [2, 0]},
            "cables": [["A", "P"], ["B", "P"], ["C", "P"]],
        }
    )
    g = geometry_from_robot(robot)
    jx, jy, _ = jacobian_rows(g, np.array([0.0, 0.0]), np.array([0.0, 0.5]))  # on the line, off it
    t, feasible, decided = min_norm_tensions_3(jx, jy, column_crosses(jx, jy), g.tmin, g.tmax, g.center)
    assert decided.tolist() == [False, True]
    assert not feasible[0]
    assert np.isnan(t[0][0])


# ---------------------------------------------------------------- the full model in a sweep


FOUR = {
    "name": "four",
    "points": {"B1": [1, 1], "B2": [-1, 1], "B3": [-1, -1], "B4": [1, -1], "E1": [0, 1.2]},
    "cables": [["B1", "P", "E1"], ["B2", "P"], ["B3", "P"], ["B4", "P"]],
    "force": {"radius": 0.1, "center": [0.0, -0.2]},  # a weight: the tensions are not zero
    "grid": {"nx": 23, "ny": 17},
}


@pytest.fixture(scope="module", params=["case1", "four"])
def full_reference(request, tmp_path_factory):
    robot = case("case1").with_grid(nx=41, ny=31) if request.param == "case1" else robot_from(FOUR)
    out = tmp_path_factory.mktemp("full") / "ref.h5"
    summary = run_sweep(robot, out, workers=1, model="full")
    return robot, out, summary


@pytest.mark.parametrize(("workers", "chunk_size"), [(1, 1), (1, 250), (2, 1), (2, 10**6)])
def test_full_sweep_is_bitwise_identical_for_any_workers_and_chunks(full_reference, tmp_path, workers, chunk_size):
    robot, ref_path, ref_summary = full_reference
    summary = run_sweep(robot, tmp_path / "x.h5", workers=workers, chunk_size=chunk_size, model="full")
    assert_same_results(tmp_path / "x.h5", ref_path)
    assert summary == ref_summary


def test_full_sweep_file_tensions_and_summary(full_reference):
    robot, path, _ = full_reference
    data, attrs, s = read_file(path)
    n = robot.n_cables
    ny, nx = robot.grid.ny, robot.grid.nx
    assert attrs["model"] == "full"
    assert attrs["wfw_method"] == "exact"
    assert "polygon" not in attrs
    assert data["tension"].shape == (ny, nx, n)
    assert data["tension"].dtype == np.float64
    assert data["tension_feasible"].dtype == np.uint8
    with h5py.File(path, "r") as f:
        assert f["tension"].dims[0][0] == f["y"]
        assert f["tension"].dims[1][0] == f["x"]
        assert f["tension"].attrs["units"] == "N"
    feasible = data["tension_feasible"].astype(bool)
    assert 0 < feasible.sum() < feasible.size
    t = data["tension"]
    assert np.isnan(t[~feasible]).all()
    assert np.isnan(data["lambda_min"][~feasible]).all()
    assert not np.isnan(t[feasible]).any()
    assert not np.isnan(data["lambda_min"][feasible]).any()
    g = geometry_from_robot(robot)
    tol = 1e-7 * g.tmax.max()  # the QP's tolerance; the closed form is exact to rounding
    assert (t[feasible] >= g.tmin - tol).all()
    assert (t[feasible] <= g.tmax + tol).all()
    # W t = c0 at every feasible point
    px, py = np.meshgrid(data["x"], data["y"])
    with np.errstate(divide="ignore", invalid="ignore"):
        jx, jy, _ = jacobian_rows(g, px, py)
    fx = -sum(jx[i] * t[..., i] for i in range(n))
    fy = -sum(jy[i] * t[..., i] for i in range(n))
    np.testing.assert_allclose(fx[feasible], g.center[0], atol=1e-6)
    np.testing.assert_allclose(fy[feasible], g.center[1], atol=1e-6)
    # the means are over the WCW points with feasible tensions
    mask = data["wcw"].astype(bool) & feasible
    assert s["n_mean"] == mask.sum()
    assert s["n_tension_feasible"] == feasible.sum()
    assert s["n_qp_unsolved"] == 0
    for name in ("lambda_min", "lambda_max", "ratio"):
        assert s[f"mean_{name}"] == pytest.approx(data[name][mask].mean(), rel=1e-12), name
    # and the eigenvalues are those of the kernels' K at the stored tensions
    for j, i in [(ny // 2, nx // 2), (ny // 3, nx // 2 + 1)]:
        if feasible[j, i]:
            lmin, lmax = np.linalg.eigvalsh(kernel_k(robot, (px[j, i], py[j, i]), t[j, i]))
            assert data["lambda_min"][j, i] == pytest.approx(lmin, rel=1e-9)
            assert data["lambda_max"][j, i] == pytest.approx(lmax, rel=1e-9)


def slack_version(robot_dict):
    """The robot with tmin = 0 and no force: the tension distribution is t = 0 everywhere."""
    return robot_from({**robot_dict, "tension": {"min": 0.0, "max": 1.0}, "force": {"radius": 0.1, "center": [0, 0]}})


def test_full_model_with_zero_tension_equals_elastic(tmp_path):
    text = (CONFIGS / "case1.yaml").read_text().replace("tension: {min: 0.1, max: 1.0}", "tension: {min: 0, max: 1}")
    robot = parse_robot(text.replace("grid: {x: [-1, 1], y: [-1, 1], n: 401}", "grid: {n: 31}"))
    run_sweep(robot, tmp_path / "e.h5", workers=1)
    run_sweep(robot, tmp_path / "f.h5", workers=1, model="full")
    e, _, es = read_file(tmp_path / "e.h5")
    f, _, fs = read_file(tmp_path / "f.h5")
    regular = ~np.isnan(e["lambda_min"])
    assert (f["tension_feasible"] == regular).all()  # t = 0 is feasible wherever P is regular
    assert (f["tension"][regular] == 0).all()
    for name in ("lambda_min", "lambda_max", "ratio"):
        # the closed form gives t = 0 exactly and K_t = 0 exactly: bitwise the elastic K
        assert np.array_equal(f[name], e[name], equal_nan=True), name
        assert fs[f"mean_{name}"] == es[f"mean_{name}"]


def test_full_model_with_zero_tension_equals_elastic_through_the_qp(tmp_path):
    robot = slack_version(FOUR)
    run_sweep(robot, tmp_path / "e.h5", workers=1)
    run_sweep(robot, tmp_path / "f.h5", workers=1, model="full")
    e, _, _ = read_file(tmp_path / "e.h5")
    f, _, _ = read_file(tmp_path / "f.h5")
    regular = ~np.isnan(e["lambda_min"])  # the corners are anchors
    assert (f["tension_feasible"] == regular).all()
    # the QP's t = 0 up to its tolerance (1e-8 on the scaled problem): K_t = t / l is that small
    assert np.nanmax(np.abs(f["tension"])) < 1e-7
    for name in ("lambda_min", "lambda_max"):
        np.testing.assert_allclose(f[name], e[name], rtol=1e-6, atol=1e-6)


def test_an_infeasible_tension_point_is_marked_with_nan_stiffness(tmp_path):
    # Case 1: (0.9, 0.9) is outside the WCW (no positive t with W t = 0); (0.3, 0.1) is
    # inside, and with tmax / tmin = 1.01 no tensions of the allowed range balance there
    g = geometry_from_robot(case("case1"))
    narrow = geometry_from_robot(case("case1"))
    from dataclasses import replace

    narrow = replace(narrow, tmax=1.01 * narrow.tmin)
    px, py = np.array([0.9, 0.3]), np.array([0.9, 0.1])
    for geom, want in ((g, [0, 1]), (narrow, [0, 0])):
        options = Options(model="full")
        out = {name: np.empty((2, *s.extra), s.dtype) for name, s in options.specs(3).items()}
        evaluate_options(geom, px, py, options, options.solver_set(geom), out)
        assert out["tension_feasible"].tolist() == want
        assert out["wcw"].tolist() == [0, 1]
        bad = ~out["tension_feasible"].astype(bool)
        assert np.isnan(out["lambda_min"][bad]).all()
        assert np.isnan(out["lambda_max"][bad]).all()
        assert np.isnan(out["ratio"][bad]).all()
        assert np.isnan(out["tension"][bad]).all()
        assert not out["unsolved"].any()  # decided: infeasible, not unsolved


def test_the_rank_deficient_fallback_uses_the_qp(tmp_path):
    # three anchors on a line: on it W has rank 1 and the closed form hands the point to the QP
    robot = robot_from(
        {
            "name": "line",
            "points": {"A": [-1, 0], "B": [1, 0], "C": [0.5, 1]},
            "cables": [["A", "P"], ["B", "P"], ["C", "P"]],
            "tension": {"min": 0.0, "max": 1.0},
            "grid": {"n": 5},
        }
    )
    g = geometry_from_robot(robot)
    options = Options(model="full")
    px, py = np.array([0.0, 0.1]), np.array([0.0, 0.3])
    out = {name: np.empty((2, *s.extra), s.dtype) for name, s in options.specs(3).items()}
    evaluate_options(g, px, py, options, options.solver_set(g), out)
    assert out["tension_feasible"].tolist() == [1, 1]  # t = 0 is feasible everywhere
    assert np.abs(out["tension"]).max() < 1e-7


def test_cli_sweep_full_model_and_table(tmp_path):
    runner = CliRunner()
    out = tmp_path / "c1.h5"
    result = runner.invoke(app, ["sweep", "case1", "--n", "21", "-w", "1", "--model", "full", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "WCW points with feasible tensions; tension QP not solved at 0 points" in result.output
    elastic = tmp_path / "e.h5"
    assert runner.invoke(app, ["sweep", "case1", "--n", "21", "-w", "1", "-q", "-o", str(elastic)]).exit_code == 0
    table = runner.invoke(app, ["table", str(elastic), str(out)])
    assert table.exit_code == 0, table.output
    lines = table.output.splitlines()
    assert any(line.startswith("case1 (full) ") for line in lines)
    assert any(line.startswith("case1 ") and "(full)" not in line for line in lines)
