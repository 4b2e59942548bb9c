"""Compiled kernels of every robot class against the per-pose reference (tests/reference_general.py).

Two routes to each number: the fields against plain numpy linear algebra, an LP for wrench
closure and a brute-force facet enumeration (SVD normals) for the margin; J and the tension
term against central and second differences of the cable lengths in the pose chart;
invariance under moving the whole robot; the planar classes as slices of the spatial ones;
the grid-rows kernel and the points kernel bitwise equal. Seeded generators throughout.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import reference_general as rg

from cdprstiff.kernels import closure
from cdprstiff.kernels import pose as kpose
from cdprstiff.kernels.compiled import empty_fields, evaluate_points, evaluate_rows, warm_up
from cdprstiff.kernels.geometry import make_geometry
from cdprstiff.kernels.specs import STIFFNESS_FIELDS, field_specs

CLASSES = ("planar_point", "spatial_point", "planar_rigid", "spatial_rigid")
N_CABLES = {"planar_point": 5, "spatial_point": 6, "planar_rigid": 5, "spatial_rigid": 8}


def random_robot(cls: str, seed: int, n: int | None = None, differential: bool = True):
    """A random robot of a class: ground points on a frame around the workspace, small platform
    points, one differential cable (two active segments) when ``differential``; returns the
    Geometry and the reference Spec built from the same numbers."""
    rng = np.random.default_rng(seed)
    n = n or N_CABLES[cls]
    dim = 2 if cls.startswith("planar") else 3
    rigid = cls.endswith("rigid")
    s = n + 1 if differential else n
    if dim == 2:
        ang = np.sort(rng.uniform(0, 2 * np.pi, s))
        ground = np.column_stack([np.cos(ang), np.sin(ang)]) * rng.uniform(1.5, 2.0, (s, 1))
    else:
        ground = rng.normal(size=(s, 3))
        ground /= np.linalg.norm(ground, axis=1)[:, None]
        ground *= rng.uniform(1.5, 2.0, (s, 1))
    body = rng.uniform(-0.2, 0.2, (s, dim)) if rigid else np.zeros((s, dim))
    mult = np.zeros((n, s), dtype=np.int64)
    mult[np.arange(n), np.arange(n)] = 1
    if differential:
        mult[0, s - 1] = 1
    passive = rng.uniform(0, 0.5, n)
    ea = rng.uniform(0.5, 2.0, n)
    tmin = rng.uniform(0.0, 0.2, n)
    tmax = tmin + rng.uniform(0.5, 1.5, n)
    fc = rng.uniform(-0.1, 0.1, dim)
    fr = 0.05
    nm = 0 if not rigid else (1 if dim == 2 else 3)
    mc = rng.uniform(-0.02, 0.02, nm)
    mr = 0.01 if rigid else 0.0
    orient = () if not rigid else ((0.2,) if dim == 2 else (0.1, -0.15, 0.25))
    geom = make_geometry(
        ground,
        mult,
        body=body if rigid else None,
        passive=passive,
        ea=ea,
        tmin=tmin,
        tmax=tmax,
        force_center=fc,
        force_radius=fr,
        moment_center=mc,
        moment_radius=mr,
        orientation=orient,
    )
    cables = [([(ground[k], body[k]) for k in range(s) for _ in range(mult[i, k])], passive[i]) for i in range(n)]
    spec = rg.Spec(cls, cables, ea, tmin, tmax, fc, fr, mc, mr, orient)
    return geom, spec


def random_poses(geom, rng, count, half=0.6):
    pts = rng.uniform(-half, half, (count, geom.dim))
    return pts, {k: pts[:, i] for i, k in enumerate(("x", "y", "z")[: geom.dim])}


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize("seed", [0, 1])
def test_fields_equal_the_reference(cls, seed):
    geom, spec = random_robot(cls, seed)
    rng = np.random.default_rng(100 + seed)
    pts, poses = random_poses(geom, rng, 60)
    out = evaluate_points(geom, poses)
    rot = rg.rotation(spec)
    for k, p in enumerate(pts):
        kmat = rg.stiffness_matrix(spec, p, rot)
        want = rg.stiffness_fields(spec, kmat)
        scale = max(abs(v) for v in want.values() if np.isfinite(v))
        for name, v in want.items():
            # closed-form 3 x 3 eigenvalues: absolute error about eps x the largest; 1e-9 leaves room
            assert abs(out[name][k] - v) <= 1e-9 * scale, (name, k, out[name][k], v)
        w = -rg.jacobian(spec, p, rot).T
        assert bool(out["wcw"][k]) == rg.wrench_closure_lp(w), k
        m = rg.margin_facets(spec, w)
        assert abs(out["wfw_margin"][k] - m) <= 1e-10 * max(1.0, abs(m)), (k, out["wfw_margin"][k], m)
        if abs(m) > 1e-9:
            assert bool(out["wfw"][k]) == (m >= 0)


@pytest.mark.parametrize("cls", CLASSES)
def test_wfw_against_the_lp_with_a_point_set(cls):
    """With zero radii the required set is its centre: WFW iff W t = c has a solution in the bounds."""
    geom, spec = random_robot(cls, 7)
    geom = make_geometry(
        geom.ground,
        geom.mult,
        body=geom.body if geom.rigid else None,
        passive=geom.passive,
        ea=geom.ea,
        tmin=geom.tmin,
        tmax=geom.tmax,
        force_center=geom.force_center * 5,
        moment_center=geom.moment_center * 5,
        orientation=geom.orientation,
    )
    rng = np.random.default_rng(8)
    pts, poses = random_poses(geom, rng, 80)
    out = evaluate_points(geom, poses)
    rot = geom.rotation
    spec.fc, spec.mc, spec.fr, spec.mr = geom.force_center, geom.moment_center, 0.0, 0.0
    for k, p in enumerate(pts):
        w = -rg.jacobian(spec, p, rot).T
        m = out["wfw_margin"][k]
        if abs(m) > 1e-9:  # away from the boundary, where the LP's tolerance decides
            assert (m >= 0) == rg.feasible_lp(w, geom.tmin, geom.tmax, geom.wrench_center()), (k, m)


@pytest.mark.parametrize("cls", CLASSES)
def test_points_kernel_equals_grid_rows_bitwise(cls):
    geom, _ = random_robot(cls, 3)
    xs = np.linspace(-0.7, 0.7, 37)
    ys = np.linspace(-0.5, 0.6, 5)
    coords = {"y": ys}
    if geom.dim == 3:
        coords["z"] = np.linspace(-0.3, 0.4, 5)
    rows = evaluate_rows(geom, xs, coords)
    poses = {"x": np.tile(xs, ys.size), "y": np.repeat(ys, xs.size)}
    if geom.dim == 3:
        poses["z"] = np.repeat(coords["z"], xs.size)
    pts = evaluate_points(geom, poses)
    assert set(rows) == set(field_specs(cls))
    for name in rows:
        a, b = rows[name].reshape(-1), pts[name]
        assert a.dtype == b.dtype == field_specs(cls)[name].dtype
        assert np.array_equal(a.view(np.uint8), b.view(np.uint8)), name  # bitwise, NaN payloads too


@pytest.mark.parametrize("cls", CLASSES)
def test_jacobian_is_the_gradient_of_the_lengths(cls):
    geom, spec = random_robot(cls, 4)
    rng = np.random.default_rng(5)
    h = 1e-6
    for p in random_poses(geom, rng, 5)[0]:
        pose = dict(zip(("x", "y", "z"), p, strict=False))
        j = kpose.jacobian(geom, pose)
        rot = geom.rotation
        fd = np.empty_like(j)
        for c in range(geom.dof):
            dq = np.zeros(geom.dof)
            dq[c] = h
            lp = rg.lengths(spec, *rg.perturbed(spec, p, rot, dq))
            lm = rg.lengths(spec, *rg.perturbed(spec, p, rot, -dq))
            fd[:, c] = (lp - lm) / (2 * h)
        # central differences: error about h^2 |l'''| + eps l / h, both below 1e-8 here
        np.testing.assert_allclose(j, fd, atol=1e-8)
        np.testing.assert_allclose(j, rg.jacobian(spec, p, rot), atol=1e-14)


@pytest.mark.parametrize("cls", CLASSES)
def test_tension_term_is_the_hessian_of_the_lengths(cls):
    """sum_i t_i Hess(l_i) in the exponential chart, against second differences: symmetric."""
    geom, spec = random_robot(cls, 6)
    rng = np.random.default_rng(9)
    t = rng.uniform(0.1, 1.0, geom.n_cables)
    h = 1e-4
    for p in random_poses(geom, rng, 4)[0]:
        pose = dict(zip(("x", "y", "z"), p, strict=False))
        hess = kpose.tension_stiffness(geom, pose, t)
        rot = geom.rotation

        def f(dq, p=p, rot=rot):
            return t @ rg.lengths(spec, *rg.perturbed(spec, p, rot, dq))

        fd = np.empty((geom.dof, geom.dof))
        eye = np.eye(geom.dof) * h
        for a in range(geom.dof):
            for b in range(geom.dof):
                fd[a, b] = (f(eye[a] + eye[b]) - f(eye[a] - eye[b]) - f(eye[b] - eye[a]) + f(-eye[a] - eye[b])) / (
                    4 * h * h
                )
        np.testing.assert_allclose(hess, hess.T, atol=1e-14)
        # second differences: error about h^2 |l''''| + eps |l| / h^2, about 1e-7 here
        np.testing.assert_allclose(hess, fd, atol=2e-6)


def _moved(geom, q, shift):
    """The same robot turned by q (an orthogonal matrix of the points' dimension) and shifted."""
    rigid = geom.rigid
    if rigid and geom.dim == 3:
        from scipy.spatial.transform import Rotation

        orient = tuple(Rotation.from_matrix(q @ geom.rotation).as_euler("xyz"))
    elif rigid:
        orient = (geom.orientation[0] + math.atan2(q[1, 0], q[0, 0]),)
    else:
        orient = ()
    mc = q @ geom.moment_center if geom.dof == 6 else geom.moment_center
    return make_geometry(
        geom.ground @ q.T + shift,
        geom.mult,
        body=geom.body if rigid else None,
        passive=geom.passive,
        ea=geom.ea,
        tmin=geom.tmin,
        tmax=geom.tmax,
        force_center=q @ geom.force_center,
        force_radius=geom.force_radius,
        moment_center=mc,
        moment_radius=geom.moment_radius,
        orientation=orient,
    )


@pytest.mark.parametrize("cls", CLASSES)
def test_fields_are_invariant_under_moving_the_whole_robot(cls):
    geom, _ = random_robot(cls, 11)
    rng = np.random.default_rng(12)
    if geom.dim == 2:
        a = 0.7
        q = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    else:
        q = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        q *= np.sign(np.linalg.det(q))
    shift = rng.uniform(-1, 1, geom.dim)
    moved = _moved(geom, q, shift)
    pts, poses = random_poses(geom, rng, 50)
    mpts = pts @ q.T + shift
    mposes = {k: mpts[:, i] for i, k in enumerate(("x", "y", "z")[: geom.dim])}
    a, b = evaluate_points(geom, poses), evaluate_points(moved, mposes)
    for name in STIFFNESS_FIELDS[cls]:
        # rounding of the rotated coordinates: relative 1e-9 of each field's scale
        np.testing.assert_allclose(b[name], a[name], rtol=1e-9, atol=1e-12 * np.nanmax(np.abs(a[name])))
    np.testing.assert_allclose(b["wfw_margin"], a["wfw_margin"], atol=1e-10)
    sure = np.abs(a["wfw_margin"]) > 1e-8
    assert np.array_equal(a["wfw"][sure], b["wfw"][sure])
    assert np.array_equal(a["wcw"], b["wcw"])


def test_spatial_point_in_a_plane_has_the_planar_stiffness_and_feasibility():
    """Every point at z = 0: K is the planar K bordered by a zero row; the flat zonotope's
    virtual column keeps the sign of the margin exact (r = 0: WFW iff the planar WFW)."""
    pgeom, _ = random_robot("planar_point", 21, differential=True)
    pgeom = make_geometry(
        pgeom.ground,
        pgeom.mult,
        passive=pgeom.passive,
        ea=pgeom.ea,
        tmin=pgeom.tmin,
        tmax=pgeom.tmax,
        force_center=pgeom.force_center * 4,
    )
    sgeom = make_geometry(
        np.column_stack([pgeom.ground, np.zeros(pgeom.n_segments)]),
        pgeom.mult,
        passive=pgeom.passive,
        ea=pgeom.ea,
        tmin=pgeom.tmin,
        tmax=pgeom.tmax,
        force_center=[*pgeom.force_center, 0.0],
    )
    rng = np.random.default_rng(22)
    pts = rng.uniform(-0.6, 0.6, (200, 2))
    a = evaluate_points(pgeom, {"x": pts[:, 0], "y": pts[:, 1]})
    b = evaluate_points(sgeom, {"x": pts[:, 0], "y": pts[:, 1], "z": np.zeros(len(pts))})
    np.testing.assert_allclose(b["lambda_mid"], a["lambda_min"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b["lambda_max"], a["lambda_max"], rtol=1e-9)
    assert np.all(np.abs(b["lambda_min"]) <= 1e-12 * b["lambda_max"])
    assert not b["wcw"].any()  # rank 2 in 3-D
    sure = np.abs(a["wfw_margin"]) > 1e-9
    assert sure.sum() > 150
    # the force fits in the flat zonotope where the planar one holds it, but only on its
    # plane: a boundary point (margin 0 within the tolerance), never inside (issue 14)
    inside = sure & (a["wfw"] == 1)
    assert inside.sum() > 10
    assert np.all(np.abs(b["wfw_margin"][inside]) <= closure.wfw_tolerance(sgeom))
    assert not b["wfw"].any()
    outside = sure & (a["wfw"] == 0)
    assert np.all(b["wfw_margin"][outside] < -closure.wfw_tolerance(sgeom))
    # and a positive force radius cannot fit in a flat zonotope
    rgeom = make_geometry(sgeom.ground, sgeom.mult, tmin=sgeom.tmin, tmax=sgeom.tmax, force_radius=1e-3)
    c = evaluate_points(rgeom, {"x": pts[:, 0], "y": pts[:, 1], "z": np.zeros(len(pts))})
    assert np.all(c["wfw_margin"] < 0)


def test_spatial_rigid_in_a_plane_has_the_planar_rigid_stiffness_matrix():
    pgeom, _ = random_robot("planar_rigid", 23)
    z = np.zeros((pgeom.n_segments, 1))
    sgeom = make_geometry(
        np.hstack([pgeom.ground, z]),
        pgeom.mult,
        body=np.hstack([pgeom.body, z]),
        passive=pgeom.passive,
        ea=pgeom.ea,
        orientation=(0.0, 0.0, pgeom.orientation[0]),
    )
    rng = np.random.default_rng(24)
    t = rng.uniform(0.1, 1, pgeom.n_cables)
    for p in rng.uniform(-0.5, 0.5, (5, 2)):
        kp = kpose.stiffness(pgeom, {"x": p[0], "y": p[1]}, t)
        ks = kpose.stiffness(sgeom, {"x": p[0], "y": p[1], "z": 0.0}, t)
        keep = [0, 1, 5]  # x, y, rotation about z
        np.testing.assert_allclose(ks[np.ix_(keep, keep)], kp, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("cls", CLASSES)
def test_warm_up_and_empty_fields(cls):
    geom, _ = random_robot(cls, 30)
    warm_up(geom)
    out = empty_fields(cls, (3, 4))
    assert set(out) == set(field_specs(cls))
    for name, spec in field_specs(cls).items():
        assert out[name].dtype == spec.dtype
        assert spec.units
        assert spec.long_name


@pytest.mark.parametrize("cls", ["spatial_point", "planar_rigid", "spatial_rigid"])
def test_the_planar_options_entry_names_the_general_ones(cls):
    from cdprstiff.errors import CdprError
    from cdprstiff.kernels.fields import Options, evaluate_options

    geom, _ = random_robot(cls, 40)
    with pytest.raises(CdprError, match="evaluate_options_rows or evaluate_options_points"):
        evaluate_options(geom, np.zeros(1), np.zeros(1), Options(model="full"), None, {})


# ---------------------------------------------------------------- the WFW decision tolerance, written out


def wfw_tolerance_by_hand(robot) -> float:
    """1e-12 (the decision's relative tolerance, the file's wcw_tolerance) x the size of the
    terms of the WFW margin, from the robot file: for each cable its tmax x the bound
    sqrt(1 + |b|^2) of |w| over each of its active segments (ground to platform point b: a
    unit force and a moment |R b x u| <= |b|; b = 0 for a point mass), plus |f0| + r_f, plus
    |m0| + r_m for a rigid body."""
    from itertools import pairwise

    moving = robot.platform or {"P": (0.0,) * robot.dim}
    scale = 0.0
    for cable in robot.cables:
        for a, b in pairwise(cable.route):
            if (a in moving) != (b in moving):
                body = moving[a] if a in moving else moving[b]
                scale += cable.tmax * math.sqrt(1.0 + sum(v * v for v in body))
    scale += math.hypot(*robot.force_center) + robot.force_radius
    if robot.platform:
        scale += math.hypot(*robot.moment_center) + robot.moment_radius
    return 1e-12 * scale


@pytest.mark.parametrize("name", ["planar_rigid5", "spatial_rigid8", "case1", "spatial_point8"])
def test_the_wfw_tolerance_in_the_file_is_the_formula_written_out(name, tmp_path):
    import h5py

    from cdprstiff.robot import load_robot
    from cdprstiff.robot.bundled import resolve
    from cdprstiff.run.sweep import run_sweep

    robot = load_robot(resolve(name)).with_grid(n=3)
    summary = run_sweep(robot, tmp_path / "r.h5", workers=1)
    want = wfw_tolerance_by_hand(robot)
    with h5py.File(tmp_path / "r.h5", "r") as f:
        assert f.attrs["wcw_tolerance"] == 1e-12
        tol = float(f.attrs["wfw_tolerance"])
        margin, wfw = f["wfw_margin"][...], f["wfw"][...].astype(bool)
    assert tol == pytest.approx(want, rel=1e-13, abs=0.0)
    assert np.array_equal(wfw, margin > want)  # the decision is the margin against this tolerance
    assert summary["n_wfw_boundary"] == np.count_nonzero(np.abs(margin) <= want)
