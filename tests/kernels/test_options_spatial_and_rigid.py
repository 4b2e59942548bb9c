"""The kernels' sweep options of the spatial and rigid classes: the full stiffness model and the
LP wrench feasibility (and the deprecated ``fields.Options``, which still works).

Two routes to each number: the batched J and tension term against the single-pose ``pose``
twins and against second differences of the lengths (tests/reference_general.py); the
tension QP against its cvxpy statement, the bounds and W t = c0, and against the closed form
where n = dof + 1; the full-model fields against the reference's K^-1 route; the polytope LP
against cvxpy, against the exact capacity margin (it lies inside the exact WFW) and against
its closed form through the zonotope's facets. The planar point mass's options keep their
own tests (test_full_model.py, test_solvers.py): its numbers are unchanged.

Tolerances follow the solvers: clarabel solves the problems scaled to order one to about
1e-8, so tensions agree to about 1e-6 N here and alpha to about 1e-6.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import reference_general as rg
from test_kernels_classes import random_poses, random_robot

from cdprstiff.errors import CdprError
from cdprstiff.kernels import batch, polytope, solvers
from cdprstiff.kernels import pose as kpose
from cdprstiff.kernels.compiled import evaluate_points
from cdprstiff.kernels.fields import Options, evaluate_options_points, evaluate_options_rows
from cdprstiff.kernels.geometry import make_geometry
from cdprstiff.kernels.solvers import INFEASIBLE, SOLVED
from cdprstiff.kernels.specs import STIFFNESS_FIELDS

OTHER = ("spatial_point", "planar_rigid", "spatial_rigid")
POLYGON = {"spatial_point": 12, "planar_rigid": 8, "spatial_rigid": 6}


def spec_of(geom) -> rg.Spec:
    """The reference's plain description of a Geometry."""
    cables = [
        ([(geom.ground[k], geom.body[k]) for k in range(geom.n_segments) for _ in range(geom.mult[i, k])], pl)
        for i, pl in enumerate(geom.passive)
    ]
    mc = geom.moment_center if geom.rigid else np.zeros(0)
    return rg.Spec(
        geom.robot_class,
        cables,
        geom.ea,
        geom.tmin,
        geom.tmax,
        geom.force_center,
        geom.force_radius,
        mc,
        geom.moment_radius,
        geom.orientation,
    )


CORNERS = np.array([[sx, sy, sz] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)], float)


def feasible_robot(cls: str, seed: int, n: int | None = None):
    """A robot of a class whose required wrench set is small and about zero, so that many
    poses have tension distributions: random point masses (as test_kernels_classes), the
    benchmarks' planar rigid body (a differential through platform pulleys) and IPAnema-like
    spatial one, jittered; and its reference Spec."""
    rng = np.random.default_rng(seed + 50)
    base, _ = random_robot(cls, seed, n=n)
    ground, body, mult = base.ground, base.body, base.mult
    if cls == "planar_rigid" and n is None:
        ang = np.deg2rad([90, 162, 234, 306, 18, 54]) + rng.uniform(-0.05, 0.05, 6)
        ground = 2.0 * np.column_stack([np.cos(ang), np.sin(ang)])
        twist = 0.3 * np.array([1, -1, 1, -1, 1, -1])  # alternate, or every cable turns one way
        body = 0.15 * np.column_stack([np.cos(ang + twist), np.sin(ang + twist)])
        mult = np.zeros((5, 6), dtype=np.int64)
        mult[np.arange(5), np.arange(5)] = 1
        mult[0, 5] = 1
    if cls == "spatial_rigid" and n is None:
        ground = CORNERS * [2.0, 1.5, 1.0] + rng.uniform(-0.05, 0.05, (8, 3))
        body = CORNERS[[1, 0, 3, 2, 5, 4, 7, 6]] * [0.15, 0.1, 0.1]
        mult = np.eye(8, dtype=np.int64)
    k = mult.shape[0]
    dim = ground.shape[1]
    dof = base.dof
    tmin = np.full(k, 0.02)
    tmax = np.full(k, 1.0) + rng.uniform(0, 0.5, k)
    geom = make_geometry(
        ground,
        mult,
        body=body if base.rigid else None,
        passive=rng.uniform(0, 0.3, k),
        ea=rng.uniform(0.5, 2.0, k),
        tmin=tmin,
        tmax=tmax,
        force_center=rng.uniform(-0.02, 0.02, dim),
        force_radius=0.01,
        moment_center=rng.uniform(-0.002, 0.002, dof - dim),
        moment_radius=0.002 if base.rigid else 0.0,
        orientation=base.orientation,
    )
    return geom, spec_of(geom)


def pose_dict(geom, p):
    return dict(zip(("x", "y", "z"), p, strict=False))


# ---------------------------------------------------------------- batched J and tension term


@pytest.mark.parametrize("cls", ["planar_point", *OTHER])
def test_batched_j_and_tension_term_equal_the_single_pose_loop(cls):
    geom, _ = random_robot(cls, 60)
    rng = np.random.default_rng(61)
    pts, poses = random_poses(geom, rng, 25)
    if cls == "planar_rigid":
        poses["phi"] = rng.uniform(-0.5, 0.5, len(pts))
    if cls == "spatial_rigid":
        poses["orientation"] = rng.uniform(-0.4, 0.4, (len(pts), 3))
    t = rng.uniform(0.1, 1.0, (len(pts), geom.n_cables))
    jac, active, sing = batch.jacobians(geom, poses)
    kt = batch.tension_stiffness(geom, poses, t)
    ke = batch.elastic_stiffness(geom, jac, active)
    assert not sing.any()
    for k, p in enumerate(pts):
        pose = pose_dict(geom, p)
        if cls == "planar_rigid":
            pose["phi"] = poses["phi"][k]
        if cls == "spatial_rigid":
            pose["orientation"] = poses["orientation"][k]
        # the same formulas in another order of operations: rounding only
        np.testing.assert_allclose(jac[k], kpose.jacobian(geom, pose), rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(active[k], kpose.lengths(geom, pose)[0], rtol=1e-14)
        np.testing.assert_allclose(kt[k], kpose.tension_stiffness(geom, pose, t[k]), rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(ke[k], kpose.elastic_stiffness(geom, pose), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("cls", OTHER)
def test_batched_tension_term_is_the_hessian_of_the_lengths(cls):
    geom, spec = random_robot(cls, 62)
    rng = np.random.default_rng(63)
    pts, poses = random_poses(geom, rng, 3)
    t = rng.uniform(0.1, 1.0, geom.n_cables)
    kt = batch.tension_stiffness(geom, poses, np.tile(t, (len(pts), 1)))
    h = 1e-4
    rot = geom.rotation
    eye = np.eye(geom.dof) * h
    for k, p in enumerate(pts):

        def f(dq, p=p):
            return t @ rg.lengths(spec, *rg.perturbed(spec, p, rot, dq))

        fd = np.array(
            [
                [(f(eye[a] + eye[b]) - f(eye[a] - eye[b]) - f(eye[b] - eye[a]) + f(-eye[a] - eye[b])) / (4 * h * h)]
                for a in range(geom.dof)
                for b in range(geom.dof)
            ]
        ).reshape(geom.dof, geom.dof)
        np.testing.assert_allclose(kt[k], kt[k].T, atol=1e-14)
        # second differences: error about h^2 |l''''| + eps |l| / h^2, about 1e-7 here
        np.testing.assert_allclose(kt[k], fd, atol=2e-6)


def test_packed_is_the_kernels_upper_triangle():
    k = np.arange(2 * 36, dtype=float).reshape(2, 6, 6)
    rows = batch.packed(k)
    assert rows.shape == (21, 2)
    assert rows[7, 1] == k[1, 1, 2]  # sym_index(1, 2, 6) == 7
    assert rows[20, 0] == k[0, 5, 5]


# ---------------------------------------------------------------- the tension distribution


@pytest.mark.parametrize("cls", OTHER)
def test_tension_qp_satisfies_w_t_and_the_bounds_and_equals_cvxpy(cls):
    geom, _ = feasible_robot(cls, 64)
    rng = np.random.default_rng(65)
    pts, poses = random_poses(geom, rng, 30)
    jac, _, _ = batch.jacobians(geom, poses)
    w = -np.swapaxes(jac, 1, 2)
    c0 = geom.wrench_center()
    qp = solvers.TensionQP(geom.tmin, geom.tmax, c0)
    t, status = qp.solve_w(w)
    assert {SOLVED, INFEASIBLE} <= set(status.tolist())  # both outcomes occur
    for k in range(len(pts)):
        assert (status[k] == SOLVED) == rg.feasible_lp(w[k], geom.tmin, geom.tmax, c0), k
        if status[k] != SOLVED:
            assert np.isnan(t[k]).all()
            continue
        np.testing.assert_allclose(w[k] @ t[k], c0, atol=1e-7)
        assert (t[k] >= geom.tmin - 1e-7).all()
        assert (t[k] <= geom.tmax + 1e-7).all()
    for k in np.flatnonzero(status == SOLVED)[:4]:
        st, tc = solvers.tensions_cvxpy(w[k], geom.tmin, geom.tmax, c0)
        assert st == SOLVED
        np.testing.assert_allclose(t[k], tc, atol=1e-6)


@pytest.mark.parametrize("cls", OTHER)
def test_closed_form_tensions_for_dof_plus_one_cables_equal_the_qp(cls):
    dof = {"spatial_point": 3, "planar_rigid": 3, "spatial_rigid": 6}[cls]
    geom, _ = feasible_robot(cls, 66, n=dof + 1)
    if cls == "spatial_rigid":  # random 7-cable platforms hardly close: IPAnema's frame less a cable
        geom = make_geometry(
            CORNERS[:7] * [2.0, 1.5, 1.0],
            np.eye(7, dtype=int),
            body=CORNERS[[1, 0, 3, 2, 5, 4, 7]] * [0.15, 0.1, 0.1],
            tmin=np.full(7, 0.02),
            tmax=np.full(7, 1.0),
            force_center=[0.0, 0.0, -0.01],
            moment_center=[0.001, 0.0, 0.0],
        )
    if cls == "planar_rigid":  # a square frame, attachments twisted both ways
        ang = np.deg2rad([45, 135, 225, 315])
        twist = 0.3 * np.array([1, -1, 1, -1])
        geom = make_geometry(
            2.0 * np.column_stack([np.cos(ang), np.sin(ang)]),
            np.eye(4, dtype=int),
            body=0.15 * np.column_stack([np.cos(ang + twist), np.sin(ang + twist)]),
            tmin=np.full(4, 0.02),
            tmax=np.full(4, 1.0),
            force_center=[0.01, -0.01],
            moment_center=[0.001],
        )
    rng = np.random.default_rng(67)
    _, poses = random_poses(geom, rng, 200)
    jac, _, _ = batch.jacobians(geom, poses)
    w = -np.swapaxes(jac, 1, 2)
    c0 = geom.wrench_center()
    t, feasible, decided = batch.min_norm_tensions(w, geom.tmin, geom.tmax, c0)
    assert decided.all()
    tq, status = solvers.TensionQP(geom.tmin, geom.tmax, c0).solve_w(w)
    np.testing.assert_array_equal(feasible, status == SOLVED)
    assert feasible.any()
    np.testing.assert_allclose(t[feasible], tq[feasible], atol=1e-6)
    assert np.isnan(t[~feasible]).all()
    # a rank-deficient W is left to the QP
    flat = w.copy()
    flat[:, :, -1] = flat[:, :, 0]
    flat[:, :, -2] = flat[:, :, 0]
    assert not batch.min_norm_tensions(flat, geom.tmin, geom.tmax, c0)[2].any()


@pytest.mark.parametrize("cls", OTHER)
def test_full_model_fields_are_those_of_the_full_k(cls):
    geom, spec = feasible_robot(cls, 68)
    rng = np.random.default_rng(69)
    pts, poses = random_poses(geom, rng, 40)
    options = Options(model="full")
    out = evaluate_options_points(geom, poses, options, options.solver_set(geom))
    elastic = evaluate_points(geom, poses)
    feasible = out["tension_feasible"].astype(bool)
    assert 5 <= feasible.sum() < len(pts)
    assert not out["unsolved"].any()
    for name in ("wcw", "wfw", "wfw_margin"):  # the kernel's own fields are untouched
        np.testing.assert_array_equal(out[name], elastic[name])
    rot = rg.rotation(spec)
    for k, p in enumerate(pts):
        if not feasible[k]:
            assert np.isnan(out["tension"][k]).all()
            assert all(np.isnan(out[name][k]) for name in STIFFNESS_FIELDS[cls])
            continue
        t = out["tension"][k]
        kmat = rg.stiffness_matrix(spec, p, rot) + kpose.tension_stiffness(geom, pose_dict(geom, p), t)
        want = rg.stiffness_fields(spec, kmat)
        scale = max(abs(v) for v in want.values())
        for name, v in want.items():
            # closed-form eigenvalues and a Schur complement against eigh of K^-1's blocks
            assert abs(out[name][k] - v) <= 1e-9 * scale, (name, k, out[name][k], v)


@pytest.mark.parametrize("cls", OTHER)
def test_options_rows_equal_points_bitwise(cls):
    geom, _ = feasible_robot(cls, 70)
    xs = np.linspace(-0.5, 0.5, 7)
    coords = {"y": np.linspace(-0.4, 0.3, 3)}
    if geom.dim == 3:
        coords["z"] = np.linspace(-0.2, 0.3, 3)
    options = Options(model="full", wfw_method="lp", polygon=POLYGON[cls] // 2 + 2)
    ss = options.solver_set(geom)
    rows = evaluate_options_rows(geom, xs, coords, options, ss)
    poses = {"x": np.tile(xs, 3), "y": np.repeat(coords["y"], xs.size)}
    if geom.dim == 3:
        poses["z"] = np.repeat(coords["z"], xs.size)
    pts = evaluate_options_points(geom, poses, options, ss)
    assert set(rows) == set(options.specs(geom.n_cables, cls))
    for name, a in rows.items():
        b = pts[name].reshape(a.shape)
        assert np.array_equal(a.view(np.uint8), b.view(np.uint8)), name


def test_full_model_of_an_indefinite_rigid_k_keeps_its_sign():
    """The tension term of a rigid body can make K indefinite; its Schur complements are then
    still defined (NaN only where a pivot vanishes), and negative where K pulls away."""
    geom, _ = random_robot("planar_rigid", 71)
    poses = {"x": np.array([0.1]), "y": np.array([-0.2])}
    jac, active, _ = batch.jacobians(geom, poses)
    k = batch.elastic_stiffness(geom, jac, active)
    k[0, 2, 2] = -abs(k[0, 2, 2]) - 1.0  # an unstable rotation
    out = {name: np.empty(1) for name in STIFFNESS_FIELDS["planar_rigid"]}
    from cdprstiff.kernels.fields import _stiffness_from_k

    _stiffness_from_k(geom, k, np.zeros(1, bool), out)
    kinv = np.linalg.inv(k[0])
    assert out["rot"][0] == pytest.approx(1.0 / kinv[2, 2], rel=1e-10)
    assert out["rot"][0] < 0


# ---------------------------------------------------------------- the polytope LP


def test_polytopes_contain_their_balls_and_count_their_vertices():
    from scipy.spatial import ConvexHull

    for m in (4, 12, 32):
        v = polytope.ball_vertices(3, 2.0, m)
        hull = ConvexHull(v)
        assert len(hull.vertices) == m  # every lattice point is a vertex
        assert np.min(-hull.equations[:, -1]) == pytest.approx(2.0, rel=1e-12)  # inradius = r
    v = polytope.ball_vertices(2, 1.0, 8)
    assert np.allclose(np.hypot(*v.T), 1.0 / math.cos(math.pi / 8))
    counts = {"spatial_point": 12, "planar_rigid": 24, "spatial_rigid": 144}
    for cls, count in counts.items():
        geom, _ = feasible_robot(cls, 72)
        verts = polytope.required_vertices(geom, 12)
        assert verts.shape == (count, geom.dof) == (polytope.vertex_count(geom, 12), geom.dof)
        # the required set's support lies inside the polytope's, in any direction
        rng = np.random.default_rng(73)
        c0 = geom.wrench_center()
        for c in rng.normal(size=(50, geom.dof)):
            hr = c @ c0 + geom.force_radius * np.linalg.norm(c[: geom.dim])
            hr += geom.moment_radius * np.linalg.norm(c[geom.dim :])
            assert np.max(verts @ c) >= hr - 1e-12


@pytest.mark.parametrize("cls", OTHER)
def test_lp_wfw_lies_inside_the_exact_wfw_and_equals_its_closed_form(cls):
    geom, spec = feasible_robot(cls, 74)
    rng = np.random.default_rng(75)
    pts, poses = random_poses(geom, rng, 40)
    options = Options(wfw_method="lp", polygon=POLYGON[cls])
    out = evaluate_options_points(geom, poses, options, options.solver_set(geom))
    alpha = out["wfw_alpha"]
    assert not out["unsolved"].any()
    assert (alpha >= 1).sum() >= 3  # both outcomes occur
    assert np.isneginf(alpha).sum() >= 3
    # inside the exact WFW: the polytope contains the required set (solver tolerance)
    assert (out["wfw_margin"][alpha >= 1] >= -1e-7).all()
    np.testing.assert_array_equal(out["wfw"], (alpha >= 1).astype(np.uint8))
    vertices = polytope.required_vertices(geom, POLYGON[cls])
    rot = rg.rotation(spec)
    for k, p in enumerate(pts):
        w = -rg.jacobian(spec, p, rot).T
        want = rg.lp_alpha_facets(spec, w, vertices)
        if math.isinf(want):
            assert np.isneginf(alpha[k]), k
        else:
            assert alpha[k] == pytest.approx(want, rel=1e-5, abs=1e-6), k


@pytest.mark.parametrize("cls", OTHER)
def test_lp_native_path_equals_cvxpy(cls):
    geom, _ = feasible_robot(cls, 76)
    rng = np.random.default_rng(77)
    _, poses = random_poses(geom, rng, 10)
    jac, _, _ = batch.jacobians(geom, poses)
    w = -np.swapaxes(jac, 1, 2)
    vertices = polytope.required_vertices(geom, 4 if geom.dim == 3 else 6)
    lp = solvers.WfwLP.for_vertices(geom.tmin, geom.tmax, geom.wrench_center(), vertices)
    alpha, status = lp.solve_w(w)
    for k in range(len(w)):
        st, a = solvers.wfw_alpha_cvxpy(w[k], geom.tmin, geom.tmax, geom.wrench_center(), vertices=vertices)
        assert st == status[k], k
        if st == SOLVED:
            assert alpha[k] == pytest.approx(a, rel=1e-6, abs=1e-6), k
        else:
            assert np.isneginf(a)
            assert np.isneginf(alpha[k])


def test_lp_options_are_checked_per_class():
    geom, _ = feasible_robot("spatial_point", 78)
    with pytest.raises(CdprError, match="at least 4 vertices"):
        Options(wfw_method="lp", polygon=3).check(geom)
    Options(wfw_method="lp", polygon=3).check(feasible_robot("planar_rigid", 78)[0])
    big, _ = feasible_robot("spatial_rigid", 78)
    with pytest.raises(CdprError, match="tension variables"):
        Options(wfw_method="lp", polygon=64).check(big)
    flat = make_geometry(geom.ground, geom.mult, tmin=geom.tmin, tmax=geom.tmax)  # radius 0
    with pytest.raises(CdprError, match="radius 0"):
        Options(wfw_method="lp").check(flat)


def test_option_specs_of_every_class():
    for cls, n in (("planar_point", 3), ("spatial_point", 8), ("planar_rigid", 5), ("spatial_rigid", 8)):
        specs = Options(model="full", wfw_method="lp").specs(n, cls)
        assert set(STIFFNESS_FIELDS[cls]) <= set(specs)
        assert specs["tension"].extra == (n,)
        assert {"wfw_alpha", "tension_feasible", "unsolved"} <= set(specs)
    assert Options().specs(3) == Options().specs(3, "planar_point")
    assert not Options(model="full").solves_per_point(4, 3)
    assert Options(model="full").solves_per_point(5, 3)


@pytest.mark.parametrize("cls", OTHER)
def test_singular_poses_are_skipped_by_the_solvers(cls):
    geom, _ = feasible_robot(cls, 79)
    # the attachment point of the first segment on its ground point, and a regular pose
    at = geom.ground[0] - geom.rotation @ geom.body[0]
    poses = {k: np.array([at[i], 0.05]) for i, k in enumerate(("x", "y", "z")[: geom.dim])}
    options = Options(model="full", wfw_method="lp", polygon=POLYGON[cls] // 2 + 2)
    out = evaluate_options_points(geom, poses, options, options.solver_set(geom))
    assert np.isnan(out["wfw_alpha"][0])
    assert out["wfw"][0] == out["wcw"][0] == out["tension_feasible"][0] == out["unsolved"][0] == 0
    assert np.isnan(out["tension"][0]).all()
    assert all(np.isnan(out[name][0]) for name in STIFFNESS_FIELDS[cls])
    assert np.isnan(out["wfw_margin"][0])
    assert not np.isnan(out["wfw_alpha"][1])


@pytest.mark.parametrize("cls", OTHER)
def test_options_do_not_depend_on_the_poses_evaluated_together(cls):
    """Bitwise the same for any chunking: each pose's numbers are its own (no BLAS sums)."""
    geom, _ = feasible_robot(cls, 80)
    _, poses = random_poses(geom, np.random.default_rng(81), 37)
    options = Options(model="full")
    ss = options.solver_set(geom)
    whole = evaluate_options_points(geom, poses, options, ss)
    parts = [
        evaluate_options_points(geom, {k: v[sl] for k, v in poses.items()}, options, ss)
        for sl in (slice(0, 5), slice(5, 37))
    ]
    for name, a in whole.items():
        b = np.concatenate([p[name] for p in parts])
        assert np.array_equal(a.view(np.uint8), b.view(np.uint8)), name


# ---------------------------------------------------------------- the deprecated fields.Options


def test_the_old_options_of_the_kernels_still_work():
    """``fields.Options`` (deprecated): a Compute from the old arguments in their old order, with the old methods."""
    import dataclasses
    import pickle

    from cdprstiff.kernels.fields import check_compute, option_specs, solver_set
    from cdprstiff.options import Compute

    old = Options("lp", 12, "full")
    assert isinstance(old, Compute)
    assert (old.wfw_method, old.polygon, old.model, old.solver) == ("lp", 12, "full", None)
    assert Options() == Options("exact", 32, "elastic")
    assert Options().plain
    new = Compute(model="full", wfw_method="lp", polygon=12)
    assert old.as_dict() == new.as_dict()
    geom, _ = feasible_robot("spatial_point", 78)
    assert old.specs(geom.n_cables, geom.robot_class) == option_specs(new, geom.n_cables, geom.robot_class)
    assert Options().specs(3) == option_specs(Compute(), 3)
    assert type(old.solver_set(geom)) is type(solver_set(new, geom))
    assert Options().solver_set(geom) is None is solver_set(Compute(), geom)
    old.check()
    old.check(geom)
    check_compute(new, geom)
    with pytest.raises(CdprError, match="at least 4 vertices"):
        Options(wfw_method="lp", polygon=3).check(geom)
    with pytest.raises(CdprError, match="at least 4 vertices"):
        check_compute(Compute(wfw_method="lp", polygon=3), geom)
    with pytest.raises(CdprError, match="--wfw-method: unknown method 'qp'; choose one of exact, lp"):
        Options(wfw_method="qp")  # checked when made now, with the message check() gave
    assert dataclasses.replace(old, polygon=16).polygon == 16
    assert pickle.loads(pickle.dumps(old)) == old
    # the kernels take either, with the same numbers
    _, poses = random_poses(geom, np.random.default_rng(82), 5)
    a = evaluate_options_points(geom, poses, old, old.solver_set(geom))
    b = evaluate_options_points(geom, poses, new, solver_set(new, geom))
    for name in a:
        assert np.array_equal(a[name].view(np.uint8), b[name].view(np.uint8)), name
