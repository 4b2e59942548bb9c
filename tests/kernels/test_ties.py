"""Tie-robust workspace decisions in the compiled kernels of every class (issue 14).

References: ``analysis.margins.wcw_margin`` (numpy, the rule as written) on W from the
independent reference Jacobian (``reference_general``); exact geometry for the tie points
(points of a grid in a face plane of the anchors' tetrahedron, counted with fractions); the
issue's own numbers for Case 3 (3204 inside and 87 boundary points at n = 101) and the tie
robot; the exact WCW of Case 3 (3 sqrt(3) / 16 of the square) for the boundary-accurate area.
"""

from __future__ import annotations

import json
import math
import subprocess
from fractions import Fraction

import h5py
import numpy as np
import pytest
import reference_general as rg
import yaml
from helpers import CLI, TIE_ROBOT, case, robot_from
from test_kernels_classes import CLASSES, random_poses, random_robot

from cdprstiff import api
from cdprstiff.analysis import margins
from cdprstiff.kernels import closure
from cdprstiff.kernels.compiled import evaluate_points
from cdprstiff.kernels.geometry import make_geometry
from cdprstiff.run.sweep import run_sweep

CASE3_WCW = 3 * math.sqrt(3) / 16  # the triangle B1 B2 B3 in the square [-1, 1]^2


def test_constants_are_the_references():
    for name in ("ZERO_RTOL", "PARALLEL_RTOL", "SAME_DIRECTION", "DECISION_RTOL"):
        assert getattr(closure, name) == getattr(margins, name), name


@pytest.mark.parametrize("cls", CLASSES)
def test_kernel_margin_with_repeated_and_cancelling_columns(cls):
    # twin cables (one anchor and platform point, twice: one direction), a cable through a
    # pulley at P back to its own anchor (its unit vectors cancel: a zero column) and the
    # poses on the lines between anchors (antiparallel columns): the rule's special cases
    geom, spec = random_robot(cls, 7, differential=False)
    s = geom.ground.shape[0]
    # segments: the robot's, the twin of segment 0, and G2 to segment 0's platform point
    ground = np.vstack([geom.ground, geom.ground[:1], geom.ground[2:3]])
    body = np.vstack([geom.body, geom.body[:1], geom.body[:1]])
    mult = np.zeros((geom.n_cables + 3, s + 2), dtype=np.int64)
    mult[: geom.n_cables, :s] = geom.mult
    mult[geom.n_cables, s] = 1  # the twin of cable 0
    mult[geom.n_cables + 1, 1] = 2  # there and back along segment 1: J = 2 u (the same direction)
    mult[geom.n_cables + 2, [0, s + 1]] = 1  # [G0, b0, G2]: a zero column where p + R b0 is on G0 G2
    rigid = cls.endswith("rigid")
    g = make_geometry(ground, mult, body=body if rigid else None, orientation=geom.orientation, rigid=rigid)
    rng = np.random.default_rng(5)
    pts, _ = random_poses(g, rng, 60, half=0.8)
    n = len(mult)
    cables = [([(ground[k], body[k]) for k in range(s + 2) for _ in range(mult[i, k])], 0.0) for i in range(n)]
    ref = rg.Spec(
        cls, cables, np.ones(n), np.full(n, 0.1), np.ones(n), spec.fc * 0, 0.0, spec.mc * 0, 0.0, spec.orientation
    )
    rot = rg.rotation(ref)
    a, b = g.ground[0], g.ground[2]
    offset = rot @ g.body[0] if rigid else 0.0
    line = np.array([a + t * (b - a) - offset for t in np.linspace(0.2, 0.8, 7)])  # the attachment on G0 G2
    pts = np.vstack([pts, line])
    poses = {k: pts[:, i] for i, k in enumerate(("x", "y", "z")[: g.dim])}
    out = evaluate_points(g, poses)
    W = np.array([-rg.jacobian(ref, p, rot).T for p in pts])
    want = margins.wcw_margin(W)
    assert np.max(np.abs(out["wcw_margin"] - want)) <= 1e-12
    assert np.array_equal(out["wcw"].astype(bool), want > margins.DECISION_RTOL)
    norms = np.linalg.norm(W, axis=1)
    assert (norms[-7:, -1] < 1e-12 * norms[-7:].max(axis=1)).all()  # the zero column is there


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize(
    "order",
    [(0, 0), (0, 1, 1), (1, 1, 0), (0, 0, 1, 1)],
    ids=["column 1 twin of 0", "column 2 twin of 1", "twins first", "two pairs"],
)
def test_a_twin_next_to_its_column_counts_once(cls, order):
    # the twin (the same cable again) right after its column, at the first columns: one
    # direction counts once, so the margin is the robot's without the twin, in the kernel and
    # in the reference rule; the rule without the twin is the reference of both
    geom, spec = random_robot(cls, 11, differential=False)
    n = geom.n_cables
    cols = [*order, *(i for i in range(n) if i not in order)]
    rigid = cls.endswith("rigid")
    twin = make_geometry(
        geom.ground, geom.mult[cols], body=geom.body if rigid else None, orientation=geom.orientation, rigid=rigid
    )
    assert twin.n_cables == len(cols) > n
    rng = np.random.default_rng(11)
    pts, poses = random_poses(geom, rng, 60, half=0.8)
    rot = rg.rotation(spec)
    W = np.array([-rg.jacobian(spec, p, rot).T for p in pts])  # (points, dof, n), the robot without twins
    want = margins.wcw_margin(W)
    assert (want > margins.DECISION_RTOL).any()  # points inside
    assert (want < -margins.DECISION_RTOL).any()  # and outside
    ref = margins.wcw_margin(W[:, :, cols])
    assert np.max(np.abs(ref - want)) <= 1e-12
    got = evaluate_points(twin, poses)["wcw_margin"]
    assert np.max(np.abs(got - want)) <= 1e-12
    assert np.max(np.abs(got - evaluate_points(geom, poses)["wcw_margin"])) <= 1e-12


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_kernel_margin_equals_the_reference(cls, seed):
    geom, spec = random_robot(cls, seed, differential=seed != 2)
    rng = np.random.default_rng(300 + seed)
    pts, poses = random_poses(geom, rng, 80, half=0.8)
    out = evaluate_points(geom, poses)
    rot = rg.rotation(spec)
    W = np.array([-rg.jacobian(spec, p, rot).T for p in pts])
    want = margins.wcw_margin(W)
    assert np.max(np.abs(out["wcw_margin"] - want)) <= 1e-12
    # the decision is margin > tolerance, never the sign of rounding
    assert np.array_equal(out["wcw"].astype(bool), out["wcw_margin"] > closure.DECISION_RTOL)
    assert np.array_equal(out["wfw"].astype(bool), out["wfw_margin"] > closure.wfw_tolerance(geom))


def _tetra_robot(grid: dict) -> dict:
    """A spatial point mass hung from four anchors; the face A1 A2 A3 lies in the plane z = 0."""
    return {
        "name": "tetra",
        "points": {"A1": [1, 0, 0], "A2": [-1, 1, 0], "A3": [-1, -1, 0], "A4": [0, 0, 1]},
        "cables": [["A1", "P"], ["A2", "P"], ["A3", "P"], ["A4", "P"]],
        "force": {"radius": 0.0},
        "grid": grid,
    }


TETRA = [(1, 0, 0), (-1, 1, 0), (-1, -1, 0), (0, 0, 1)]


def _det3(m):
    return (
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    )


def _on_surface(p) -> bool:
    """Whether p is on the closed surface of the anchors' tetrahedron, in exact arithmetic:
    barycentric coordinates all >= 0 and one of them 0 (a tie: three cables in a plane)."""
    A = [[Fraction(v) for v in a] for a in TETRA]
    rhs = [Fraction(p[k]) - A[3][k] for k in range(3)]  # p - A4 = sum_i l_i (A_i - A4)
    M = [[A[i][k] - A[3][k] for i in range(3)] for k in range(3)]
    D = _det3(M)
    lam = [_det3([[rhs[k] if j == i else M[k][j] for j in range(3)] for k in range(3)]) / D for i in range(3)]
    lam.append(1 - sum(lam))
    return all(v >= 0 for v in lam) and any(v == 0 for v in lam)


def test_spatial_ties_on_the_anchors_faces_are_boundary_points():
    grid = {"x": [-0.75, 0.75], "y": [-0.75, 0.75], "z": [-0.75, 0.75], "n": 7}  # steps of 1/4: exact
    robot = robot_from(_tetra_robot(grid))
    result = api.sweep(robot)
    (_, zs), (_, ys), (_, xs) = robot.grid.axes
    m = result["wcw_margin"].values
    ties = np.array([[[_on_surface((x, y, z)) for x in xs] for y in ys] for z in zs])
    base = list(zs).index(0.0)
    assert ties[base].sum() > 0
    assert ties.sum() > ties[base].sum()
    # P in the plane of three cables with the fourth on one side: nothing pulls the other way
    assert np.array_equal(np.abs(m) <= 1e-12, ties)
    assert result.attrs["n_wcw_boundary"] == int(ties.sum())
    assert not result["wcw"].values[ties].any()
    # inside the tetrahedron: inside; below its base: outside; on the base: a tie
    above = api.point(robot, 0.0, 0.0, 0.25)
    below = api.point(robot, 0.0, 0.0, -0.25)
    tie = api.point(robot, 0.0, 0.0, 0.0)
    assert (above.wcw_status, below.wcw_status, tie.wcw_status) == ("inside", "outside", "boundary")
    assert tie.wcw is False


def test_rigid_platform_without_moment_arms_is_a_boundary_everywhere():
    # every attachment at the body origin: W has a zero moment row, rank 2 < 3
    ground = np.array([[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0], [0.0, -2.0]])
    geom = make_geometry(ground, np.eye(4, dtype=np.int64), body=np.zeros((4, 2)), orientation=(0.0,), rigid=True)
    out = evaluate_points(geom, {"x": np.array([0.0, 0.3]), "y": np.array([0.1, -0.2])})
    assert np.array_equal(out["wcw_margin"], [0.0, 0.0])
    assert not out["wcw"].any()


def test_case3_counts_its_tie_column_as_boundary(tmp_path):
    robot = case("case3").with_grid(n=101)
    summary = run_sweep(robot, tmp_path / "c3.h5", workers=1)
    assert (summary["n_wcw"], summary["n_wcw_boundary"]) == (3204, 87)
    assert round(100 * summary["wcw_coverage"], 2) == 31.41
    # the in-memory sweep gives the same summary, and the counts are the fields' own
    memory = api.sweep(robot)
    for key in ("n_wcw", "n_wcw_boundary", "n_wfw_boundary", "wcw_area", "wfw_area", "wcw_area_inner"):
        assert memory.attrs[key] == summary[key], key
    with h5py.File(tmp_path / "c3.h5") as f:
        wcm, wfm = f["wcw_margin"][...], f["wfw_margin"][...]
        tol_f = f.attrs["wfw_tolerance"]
        assert f.attrs["wcw_tolerance"] == 1e-12
    assert summary["n_wcw_boundary"] == np.count_nonzero(np.abs(wcm) <= 1e-12)
    assert summary["n_wfw_boundary"] == np.count_nonzero(np.abs(wfm) <= tol_f)
    assert summary["n_wcw"] == np.count_nonzero(wcm > 1e-12)


def test_boundary_accurate_area_converges_like_h2():
    errors = []
    for n in (51, 101, 201):
        s = api.sweep(case("case3").with_grid(n=n)).attrs
        assert s["wcw_area_inner"] <= s["wcw_area"] <= s["wcw_area_outer"]
        errors.append(abs(s["wcw_area"] - CASE3_WCW))
    assert errors[1] < 5e-4
    # h^2: a grid 4 times finer divides the error by about 16 (a grid count's by about 4);
    # the step between two grids is noisier (Case 3's tie column x = 0.5 comes and goes)
    assert errors[2] < errors[0] / 10, errors


def test_area_in_slabs_equals_the_whole_field():
    from cdprstiff.analysis.fast_measure import measure_in_slabs, region_measure

    r = case("case1").with_grid(n=301)
    m = api.sweep(r)["wcw_margin"].values
    axes = [a for _, a in r.grid.axes]
    whole = region_measure(m, axes, 1e-12)
    parts = measure_in_slabs(lambda i0, i1: m[i0:i1], axes, 1e-12, slab=37)
    for key in ("measure", "inner", "outer"):
        assert parts[key] == pytest.approx(whole[key], rel=1e-12), key


@pytest.mark.slow
def test_point_reports_the_tie_as_a_boundary(tmp_path):
    path = tmp_path / "tie.yaml"
    path.write_text(yaml.safe_dump(TIE_ROBOT, sort_keys=False))
    run = subprocess.run([str(CLI), "point", str(path), "0.5", "8.75", "--json"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout)
    assert report["wcw"] is False
    assert report["wcw_status"] == "boundary"
    assert abs(report["wcw_margin"]) <= 1e-12
    text = subprocess.run([str(CLI), "point", str(path), "0.5", "8.75"], capture_output=True, text=True).stdout
    assert "WCW: no (on the boundary)" in text
    # the sweep of its grid: the tie is its one boundary point
    out = tmp_path / "tie.h5"
    run = subprocess.run([str(CLI), "sweep", str(path), "-o", str(out), "-q"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert api.summary(out)["n_wcw_boundary"] == 1
