"""`integrate` for every robot class, checked against plain fine grids of the sweep's own fields.

The independent check: a uniform grid of cell midpoints over the class's pose space (the box of
the robot's grid; phi too where a planar rigid body's grid sweeps it), its fields from the
kernels' ``evaluate_rows`` as a sweep computes them, the coverages as the fraction of points in
each workspace and the means as plain averages over the WCW points. Such a grid converges like
h (a boundary point is in or out), so its error is taken as the change from the grid of half
as many points per axis: integrate's value must lie within its own error bar plus that of the
grid (``GRID_SLACK`` x the change), and within a stated tolerance (``TOL``) of the fine grid.
The real command line runs one spatial class end to end (``sweep`` + ``table`` against
``integrate --json``), and the spatial point mass, whose WCW is its whole box, is checked
against an exact-to-1e-6 tensor Gauss quadrature of its fields.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import yaml
from helpers import CONFIGS, ok, robot_from, strict_json

from cdprstiff.analysis import integrate_robot, statistics_names
from cdprstiff.analysis.evaluators import mean_fields
from cdprstiff.kernels.compiled import evaluate_points, evaluate_rows
from cdprstiff.kernels.kinematics import geometry_from_robot
from cdprstiff.robot import load_robot

NON_PLANAR = ("spatial_point8", "spatial_differential", "planar_rigid5", "spatial_rigid8")
GRID_SLACK = 2.0  # a first-order grid's error is about its change from the grid of half the points
# stated tolerances of integrate against the fine grid: coverages in fractions of the box, means relative;
# the sweep's own grid (its points on the box's faces and a boundary point in or out) at 81^3: 2 % for the means
TOL = {"coverage": 5e-3, "mean": 1e-2, "sweep_mean": 2e-2}


def bundled(name: str):
    return load_robot(CONFIGS / f"{name}.yaml")


def phi_sweep():
    """planar_rigid5 swept over phi in [-0.3, 0.3] rad (a 3-D pose space: x, y, phi)."""
    data = yaml.safe_load((CONFIGS / "planar_rigid5.yaml").read_text())
    del data["orientation"]  # the grid sweeps it instead
    data["grid"] = {"x": [-1.6, 1.6], "y": [-1.2, 1.2], "phi": [-0.3, 0.3], "n": 21, "nphi": 7}
    return robot_from(data)


def midpoints(lo: float, hi: float, n: int) -> np.ndarray:
    return lo + (np.arange(n) + 0.5) * (hi - lo) / n


def grid_statistics(robot, n: int) -> dict[str, float]:
    """Coverages and WCW means on a grid of n midpoints per axis, through ``evaluate_rows``."""
    geom = geometry_from_robot(robot)
    grid = robot.grid
    xs = midpoints(*grid.x, n)
    ys = midpoints(*grid.y, n)
    lead = [(name, midpoints(*getattr(grid, name), n)) for name in ("z", "phi") if getattr(grid, name, None)]
    if lead:
        ((name, values),) = lead
        A, Y = np.meshgrid(values, ys, indexing="ij")
        coords = {name: A.ravel(), "y": Y.ravel()}
    else:
        coords = {"y": ys}
    out = evaluate_rows(geom, xs, coords)
    wcw = out["wcw"].astype(bool)
    stats = {"wcw_coverage": wcw.mean(), "wfw_coverage": out["wfw"].astype(bool).mean()}
    for f in mean_fields(robot.robot_class):
        stats[f"mean_{f}"] = float(out[f][wcw].mean())
    return stats


def check_against_grid(res, fine: dict, coarse: dict) -> list[str]:
    """The disagreements of an Integration with a fine grid (empty: it agrees)."""
    bad = []
    for key, e in res.stats.items():
        grid_error = GRID_SLACK * abs(fine[key] - coarse[key])
        diff = abs(e.value - fine[key])
        tol = TOL["coverage"] if key.endswith("_coverage") else TOL["mean"] * abs(fine[key])
        if not (diff <= e.error + grid_error and diff <= tol):
            bad.append(f"{key}: integrate {e.value:.7g} +- {e.error:.2g}, grid {fine[key]:.7g} (+- {grid_error:.2g})")
    return bad


CHECKS = {
    # name: (robot, rtol, grid points per axis)
    "spatial_point8": (lambda: bundled("spatial_point8"), 1e-2, 64),
    "spatial_differential": (lambda: bundled("spatial_differential"), 1e-2, 96),
    "planar_rigid5": (lambda: bundled("planar_rigid5"), 1e-3, 801),
    "spatial_rigid8": (lambda: bundled("spatial_rigid8"), 2e-2, 64),
    "planar_rigid5_phi": (phi_sweep, 1e-2, 96),
}


@pytest.mark.parametrize("name", list(CHECKS))
def test_agrees_with_a_fine_grid_of_the_sweeps_fields(name):
    make, rtol, n = CHECKS[name]
    robot = make()
    res = integrate_robot(robot, rtol)
    assert res.converged
    assert set(res.stats) == set(statistics_names(robot.robot_class))
    fine, coarse = grid_statistics(robot, n), grid_statistics(robot, n // 2)
    assert not check_against_grid(res, fine, coarse), check_against_grid(res, fine, coarse)


def test_the_pose_space_is_the_sweeps():
    # spatial: x, y, z; a rigid body at the file's orientation, or over phi where its grid sweeps it
    cases = {
        "spatial_point8": (("x", "y", "z"), ()),
        "planar_rigid5": (("x", "y"), (("phi", 0.0),)),
        "spatial_rigid8": (("x", "y", "z"), (("roll", 0.0), ("pitch", 0.0), ("yaw", 0.0))),
    }
    for name, (axes, fixed) in cases.items():
        res = integrate_robot(bundled(name), 0.3, max_points=1)  # the base grid alone
        assert res.axes == axes, name
        assert res.fixed == fixed, name
        grid = bundled(name).grid
        assert res.box == tuple(tuple(getattr(grid, a)) for a in axes)
    res = integrate_robot(phi_sweep(), 0.3, max_points=1)
    assert res.axes == ("x", "y", "phi")
    assert res.fixed == ()
    assert res.box[2] == (-0.3, 0.3)


def test_a_rigid_body_at_another_orientation_is_integrated_there():
    robot = bundled("planar_rigid5")
    turned = robot.replace(orientation=0.2)
    a = integrate_robot(turned, 0.05)
    assert a.fixed == (("phi", 0.2),)
    # the sweep of one orientation phi = 0.2 samples the same poses
    geom = geometry_from_robot(turned)
    xs = midpoints(*robot.grid.x, 201)
    ys = midpoints(*robot.grid.y, 201)
    out = evaluate_rows(geom, xs, {"y": ys})
    assert abs(a.stats["wcw_coverage"].value - out["wcw"].mean()) <= a.stats["wcw_coverage"].error + 5e-3


def gauss_box_means(robot, panels: int = 8, order: int = 6) -> dict[str, float]:
    """Box means of the stiffness fields by composite tensor Gauss-Legendre quadrature."""
    geom = geometry_from_robot(robot)
    xg, wg = np.polynomial.legendre.leggauss(order)
    nodes, weights = [], []
    for lo, hi in (robot.grid.x, robot.grid.y, robot.grid.z):
        edges = np.linspace(lo, hi, panels + 1)
        half = np.diff(edges)[:, None] / 2
        nodes.append(((edges[:-1, None] + edges[1:, None]) / 2 + half * xg).ravel())
        weights.append((half * wg).ravel())
    X, Y, Z = np.meshgrid(*nodes, indexing="ij")
    W = np.einsum("i,j,k->ijk", *weights).ravel()
    out = evaluate_points(geom, {"x": X.ravel(), "y": Y.ravel(), "z": Z.ravel()})
    assert out["wcw"].all()  # the WCW is the whole box
    return {f"mean_{f}": float((out[f] * W).sum() / W.sum()) for f in mean_fields(robot.robot_class)}


def test_spatial_point_means_over_a_full_box_against_gauss_quadrature():
    robot = bundled("spatial_point8")
    exact = gauss_box_means(robot)
    res = integrate_robot(robot, 1e-2)
    assert res.stats["wcw_coverage"].contains(1.0)
    assert res.stats["wcw_coverage"].value <= 1.0
    for key, value in exact.items():
        e = res.stats[key]
        assert e.contains(value), (key, e, value)
        assert e.error <= 1e-2 * abs(e.value)


def run_cli(*args: str) -> str:
    proc = subprocess.run([sys.executable, "-m", "cdprstiff", *args], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_the_command_line_end_to_end_on_a_spatial_robot(tmp_path):
    # integrate --json against sweep + table on two grids, the real commands in subprocesses
    data = json.loads(run_cli("integrate", "spatial_differential", "--rtol", "1e-2", "--json"))
    assert data["converged"] is True
    assert data["axes"] == ["x", "y", "z"]
    assert data["box"] == [[-1, 1], [-1, 1], [0.1, 1.5]]
    assert set(data["stats"]) == set(statistics_names("spatial_point"))
    rows = {}
    for n in (41, 81):
        out = tmp_path / f"g{n}.h5"
        run_cli("sweep", "spatial_differential", "--n", str(n), "-o", str(out), "-q")
        (rows[n],) = json.loads(run_cli("table", str(out), "--format", "json"))
    fine, coarse = rows[81], rows[41]
    # the sweep's boundary-accurate areas (h^2) and its grid counts and means (h)
    for key, grid_key in (("wcw_coverage", "wcw_area"), ("wfw_coverage", "wfw_area")):
        e = data["stats"][key]
        slack = GRID_SLACK * abs(fine[grid_key] - coarse[grid_key])
        assert abs(e["value"] - fine[grid_key]) <= e["error"] + slack, (key, e, fine[grid_key], slack)
        assert abs(e["value"] - fine[grid_key]) <= TOL["coverage"]
    for key in ("mean_lambda_min", "mean_lambda_max", "mean_lambda_mid", "mean_ratio"):
        e = data["stats"][key]
        slack = GRID_SLACK * abs(fine[key] - coarse[key])
        assert abs(e["value"] - fine[key]) <= e["error"] + slack, (key, e, fine[key], slack)
        assert abs(e["value"] - fine[key]) <= TOL["sweep_mean"] * abs(fine[key])


def test_text_output_names_the_axes_and_the_orientation():
    out = ok("integrate", "planar_rigid5", "--rtol", "5e-2").output
    assert "over the box x [-1.6, 1.6] m, y [-1.2, 1.2] m at phi = 0 rad (rtol 0.05)" in out
    assert "mean rot over the WCW (N m/rad)" in out
    data = strict_json(ok("integrate", "spatial_rigid8", "--rtol", "0.3", "--json").output)
    assert data["axes"] == ["x", "y", "z"]
    assert data["fixed"] == {"roll": 0.0, "pitch": 0.0, "yaw": 0.0}
    assert set(data["stats"]) == set(statistics_names("spatial_rigid"))
    assert all(math.isfinite(s["value"]) and s["error"] > 0 for s in data["stats"].values())


def test_workers_give_the_same_result_for_a_spatial_robot(monkeypatch):
    from cdprstiff.analysis import adaptive

    monkeypatch.setattr(adaptive, "_PARALLEL_MIN", 1000)  # send every batch to the pool
    robot = bundled("spatial_differential")
    one, two = integrate_robot(robot, 3e-2, workers=1), integrate_robot(robot, 3e-2, workers=2)
    assert one.stats == two.stats  # the kernel evaluator pickles to the workers; pointwise: bitwise equal
    assert one.points == two.points
