"""LPs and QPs of a sweep: wrench feasibility against a polytope and the tension distribution.

Each problem is written once with cvxpy (``*_cvxpy``: the readable statement of the model and
the reference of the tests) and solved in the sweep through clarabel's native API: one solver
per process and problem, its constraint matrix updated point by point (``WfwLP``,
``TensionQP``). cvxpy is imported only inside the ``*_cvxpy`` functions, clarabel only when a
solver is built; neither is imported by the exact elastic sweep.

Both problems are solved in tensions scaled by ``tau = max(tmax)``, so that the data are of
order one whatever the units. Equilibration is off (so the template data a solver is built
from do not matter) and clarabel starts every solve afresh (no warm start): a point's result
does not depend on the points solved before it, and results are bitwise the same for any
chunking and worker count.

Status codes, per point (uint8): SOLVED, INFEASIBLE (clarabel proved the problem infeasible)
and UNSOLVED (any other outcome: iteration limit, numerical trouble, almost solved or almost
infeasible, an exception). Only the first two decide anything.
"""

from __future__ import annotations

import math
import os
import sys
from contextlib import contextmanager
from typing import Any

import numpy as np

from ..errors import CdprError
from ..options import DEFAULT_POLYGON as DEFAULT_POLYGON

SOLVED, INFEASIBLE, UNSOLVED = 0, 1, 2
MAX_ITER = 50  # clarabel takes about 8 iterations here (Case 1); this bounds a hopeless point's cost


class SolverError(CdprError):
    """A solver that is missing, fails to start or fails as a whole."""


# ------------------------------------------------------------------ the models, in cvxpy


def polygon_vertices(center, radius: float, m: int) -> np.ndarray:
    """Vertices of the regular m-gon circumscribed about the force disk, shape (m, 2) [N].

    Vertex k is at angle 2 pi k / m, at distance radius / cos(pi / m) from the centre, so
    that the polygon contains the disk (an inner approximation of the WFW).
    """
    theta = 2.0 * np.pi * np.arange(m) / m
    big = radius / math.cos(math.pi / m)
    return np.asarray(center, float) + big * np.stack([np.cos(theta), np.sin(theta)], axis=-1)


def _cvxpy():
    try:
        import cvxpy
    except ImportError as exc:  # pragma: no cover - a dependency
        raise SolverError(f"the cvxpy reference model needs cvxpy: {exc}") from None
    return cvxpy


def wfw_alpha_cvxpy(
    w: np.ndarray, tmin, tmax, center, radius: float = 0.0, m: int = DEFAULT_POLYGON, vertices=None
) -> tuple[int, float]:
    """Largest scale alpha of a polytope about ``center`` that the cables can apply.

    maximise alpha  subject to  W t_k = c0 + alpha (v_k - c0),  tmin <= t_k <= tmax,
    k = 1..M (one tension vector per vertex v_k). P is wrench-feasible for the polytope iff
    alpha >= 1 (sufficient for a required set inside the polytope).

    Parameters
    ----------
    w : ndarray, shape (d, n)
        Wrench matrix W = -J^T at the point [-].
    tmin, tmax : array_like, shape (n,) [N]
    center : array_like, shape (d,) [N, N m]
    radius : float [N], > 0; m : int, >= 3
        The planar point mass's polygon: the regular m-gon circumscribed about the force disk
        (``polygon_vertices``), used when ``vertices`` is not given.
    vertices : array_like, shape (M, d), optional
        The polytope's vertices (``polytope.required_vertices``).

    Returns
    -------
    status : int
        SOLVED, INFEASIBLE or UNSOLVED.
    alpha : float
        The optimum; -inf when infeasible (no scale fits: c0 itself is not available), nan
        when unsolved.
    """
    cp = _cvxpy()
    w = np.asarray(w, float)
    n = w.shape[1]
    c0 = np.asarray(center, float)
    v = polygon_vertices(c0, radius, m) if vertices is None else np.asarray(vertices, float)
    t = cp.Variable((n, v.shape[0]))
    alpha = cp.Variable()
    constraints = [
        w @ t == c0[:, None] + alpha * (v - c0).T,  # column k: W t_k = c0 + alpha (v_k - c0)
        t >= np.asarray(tmin, float)[:, None],
        t <= np.asarray(tmax, float)[:, None],
    ]
    problem = cp.Problem(cp.Maximize(alpha), constraints)
    status = _solve_cvxpy(problem)
    if status == SOLVED:
        return status, float(alpha.value)
    return status, -math.inf if status == INFEASIBLE else math.nan


def tensions_cvxpy(w: np.ndarray, tmin, tmax, center) -> tuple[int, np.ndarray]:
    """Minimum 2-norm tensions that apply the wrench ``center``: the tension distribution.

    minimise |t|^2  subject to  W t = c0,  tmin <= t <= tmax;  W (d, n), c0 (d,).

    Returns
    -------
    status : int
        SOLVED, INFEASIBLE or UNSOLVED.
    t : ndarray, shape (n,) [N]
        nan unless solved.
    """
    cp = _cvxpy()
    w = np.asarray(w, float)
    n = w.shape[1]
    t = cp.Variable(n)
    constraints = [w @ t == np.asarray(center, float), t >= np.asarray(tmin, float), t <= np.asarray(tmax, float)]
    problem = cp.Problem(cp.Minimize(cp.sum_squares(t)), constraints)
    status = _solve_cvxpy(problem)
    return status, (np.asarray(t.value, float) if status == SOLVED else np.full(n, np.nan))


def _solve_cvxpy(problem: Any) -> int:
    cp = _cvxpy()
    try:
        problem.solve(solver=cp.CLARABEL)
    except cp.error.SolverError:
        return UNSOLVED
    if problem.status == cp.OPTIMAL:
        return SOLVED
    if problem.status == cp.INFEASIBLE:
        return INFEASIBLE
    return UNSOLVED  # optimal_inaccurate, infeasible_inaccurate, unbounded, ...


# ------------------------------------------------------------------ the same models, native clarabel


def _clarabel():
    try:
        import clarabel
    except ImportError as exc:
        raise SolverError(
            f"the LP/QP solver clarabel is not available ({exc}); install it with `pip install clarabel`"
        ) from None
    return clarabel


# The QP's objective |t|^2 / 2 is strongly convex, so a gap g on it leaves an error of up to
# sqrt(2 g) in t: the default 1e-8 gave tensions of 7e-5 N where the answer is 0 (measured).
# 1e-14 brings that to about 1e-7 and still converged at every point tried.
QP_GAP_TOL = 1e-14


def _settings(clarabel, gap_tol: float | None = None):
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.presolve_enable = False  # data updates need it off
    s.input_sparse_dropzeros = False  # a W entry that is zero at one point is not at the next
    s.equilibrate_enable = False  # the data are scaled to order one; see the module docstring
    # Iterative refinement halves the speed (measured); without it every LP of the paper's six
    # cases still solves and agrees with the exact WFW (tests/test_solvers.py).
    s.iterative_refinement_enable = False
    s.max_iter = MAX_ITER
    s.max_threads = 1  # one solver per worker process
    if gap_tol is not None:
        s.tol_gap_abs = s.tol_gap_rel = gap_tol
    return s


class _Native:
    """One clarabel solver whose constraint matrix carries W at fixed places.

    ``places`` (k,) are positions in A's CSC data and ``sources`` (k,) the entries of
    W.ravel() (shape (2, n), row-major) that go there.
    """

    def __init__(self, what: str, P, q, A, b, cones, sources: np.ndarray, places: np.ndarray, gap_tol=None):
        clarabel = _clarabel()
        self.data = A.data.copy()
        self.sources, self.places = sources, places
        try:
            self.solver = clarabel.DefaultSolver(P, q, A, b, cones, _settings(clarabel, gap_tol))
        except BaseException as exc:  # a Rust panic is a BaseException
            if isinstance(exc, KeyboardInterrupt | SystemExit):
                raise
            raise SolverError(f"clarabel failed to start the {what}: {exc}") from None
        if not self.solver.is_data_update_allowed():
            raise SolverError(f"clarabel does not allow data updates for the {what} (presolve is on?)")
        self.status_codes = {clarabel.SolverStatus.Solved: SOLVED, clarabel.SolverStatus.PrimalInfeasible: INFEASIBLE}

    def solve_one(self, wrow: np.ndarray):
        """Solve with W.ravel() = ``wrow``; returns (status code, solution x or None)."""
        self.data[self.places] = wrow[self.sources]
        try:
            self.solver.update(A=self.data)
            sol = self.solver.solve()
        except BaseException as exc:
            if isinstance(exc, KeyboardInterrupt | SystemExit):
                raise
            return UNSOLVED, None
        code = self.status_codes.get(sol.status, UNSOLVED)
        return code, (sol.x if code == SOLVED else None)


def _w_rows(jx, jy, todo: np.ndarray) -> np.ndarray:
    """W.ravel() = (-jx_0 .. -jx_n-1, -jy_0 .. -jy_n-1) at the points ``todo``, shape (k, 2n)."""
    return -np.stack([np.ravel(a)[todo] for a in (*jx, *jy)], axis=-1)


def w_rows(w: np.ndarray) -> np.ndarray:
    """W.ravel() (row-major (d, n)) of each of k points: w (k, d, n) -> (k, d n)."""
    w = np.asarray(w, dtype=float)
    return np.ascontiguousarray(w.reshape(w.shape[0], -1))


def _csc(rows, cols, vals, shape):
    from scipy import sparse

    a = sparse.csc_matrix((np.asarray(vals, float), (rows, cols)), shape=shape)
    a.sort_indices()
    return a


def _w_places(a, w_axis: np.ndarray, var_cable: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Where W sits in the CSC data of ``a``: (sources, places).

    ``w_axis`` (rows,) is the row of W (0 .. d - 1) a constraint row holds, -1 otherwise;
    ``var_cable`` (cols,) is the cable of a tension variable, -1 for other variables.
    """
    col_of = np.repeat(np.arange(a.shape[1]), np.diff(a.indptr))
    row_of = a.indices
    places = np.flatnonzero((w_axis[row_of] >= 0) & (var_cable[col_of] >= 0))
    sources = w_axis[row_of[places]] * n + var_cable[col_of[places]]
    return sources, places


class WfwLP:
    """The polytope LP of ``wfw_alpha_cvxpy``, one clarabel solver reused point by point.

    ``WfwLP(tmin, tmax, center, radius, m)``: the planar point mass's m-gon circumscribed
    about the force disk; ``WfwLP.for_vertices(tmin, tmax, center, vertices)``: any
    polytope (``polytope.required_vertices``) in d dimensions.

    Variables, in tensions scaled by tau = max(tmax): x = (t_1, ..., t_M, rho) with
    t_k (n,) and rho = alpha R / tau, R the largest vertex distance from c0 (the m-gon's:
    radius / cos(pi / m)) and u_k = (v_k - c0) / R. Rows: W t_k - rho u_k = c0 / tau
    (d M, zero cone), t_k <= tmax / tau and -t_k <= -tmin / tau (2 n M, nonnegative cone).
    Maximise rho.
    """

    def __init__(self, tmin, tmax, center, radius: float, m: int = DEFAULT_POLYGON):
        if m < 3:
            raise SolverError(f"--polygon: a polygon needs at least 3 vertices, got {m}")
        if not radius > 0:
            raise SolverError("--wfw-method lp: the force disk has radius 0, so the polygon has no size")
        theta = 2.0 * np.pi * np.arange(m) / m
        u = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        self._build(tmin, tmax, center, u, float(radius) / math.cos(math.pi / m))
        self.scale = self.tau * math.cos(math.pi / m) / float(radius)  # alpha = scale * rho, as always

    @classmethod
    def for_vertices(cls, tmin, tmax, center, vertices) -> WfwLP:
        """The LP of the polytope with ``vertices`` (M, d) about ``center`` (d,)."""
        c0 = np.asarray(center, float)
        dirs = np.asarray(vertices, float) - c0
        reach = float(np.max(np.sqrt(np.sum(dirs * dirs, axis=1)))) if dirs.size else 0.0
        if not reach > 0:
            raise SolverError("--wfw-method lp: the required wrench set has radius 0, so the polytope has no size")
        self = cls.__new__(cls)
        self._build(tmin, tmax, c0, dirs / reach, reach)
        return self

    def _build(self, tmin, tmax, center, u: np.ndarray, reach: float) -> None:
        tmin, tmax = np.asarray(tmin, float), np.asarray(tmax, float)
        n = tmin.size
        m, d = u.shape
        self.n, self.m, self.d, self.reach = n, m, d, reach
        self.tau = tau = float(tmax.max())
        self.scale = tau / reach  # alpha = scale * rho
        nv = n * m + 1
        eq = d * m
        rows, cols, vals = [], [], []
        for k in range(m):
            for ax in range(d):
                # W's row ax times t_k (placeholders, set per point), then -rho u_k
                rows += [d * k + ax] * (n + 1)
                cols += [*range(k * n, (k + 1) * n), nv - 1]
                vals += [1.0] * n + [-u[k, ax]]
        rows += list(range(eq, eq + 2 * n * m))
        cols += list(range(n * m)) * 2
        vals += [1.0] * (n * m) + [-1.0] * (n * m)
        shape = (eq + 2 * n * m, nv)
        a = _csc(rows, cols, vals, shape)
        w_axis = np.full(shape[0], -1)
        w_axis[:eq] = np.arange(eq) % d
        var_cable = np.full(nv, -1)
        var_cable[: n * m] = np.arange(n * m) % n
        sources, places = _w_places(a, w_axis, var_cable, n)
        c = np.asarray(center, float) / tau
        b = np.concatenate([np.tile(c, m), np.tile(tmax / tau, m), -np.tile(tmin / tau, m)])
        q = np.zeros(nv)
        q[-1] = -1.0  # maximise rho
        clarabel = _clarabel()
        cones = [clarabel.ZeroConeT(eq), clarabel.NonnegativeConeT(2 * n * m)]
        zero = _csc([], [], [], (nv, nv))
        self.native = _Native("wrench-feasibility LP", zero, q, a, b, cones, sources, places)

    def solve(self, jx, jy, todo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """alpha and status at the flat indices ``todo`` of the points of jx, jy (planar: tuples
        of n arrays). Returns alpha (k,) float64 (-inf infeasible, nan unsolved) and status
        (k,) uint8."""
        return self._solve_rows(_w_rows(jx, jy, todo))

    def solve_w(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """alpha and status of k points from their wrench matrices w (k, d, n)."""
        return self._solve_rows(w_rows(w))

    def _solve_rows(self, wrows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = wrows.shape[0]
        alpha = np.full(k, np.nan)
        status = np.full(k, UNSOLVED, dtype=np.uint8)
        solve_one, scale = self.native.solve_one, self.scale
        for p in range(k):
            code, x = solve_one(wrows[p])
            status[p] = code
            if code == SOLVED:
                alpha[p] = scale * x[-1]
            elif code == INFEASIBLE:
                alpha[p] = -math.inf
        return alpha, status


class TensionQP:
    """The tension QP of ``tensions_cvxpy``, one clarabel solver reused point by point.

    Variables t / tau (n,), tau = max(tmax); rows W t = c0 (d = len(center), zero cone), the
    bounds (2n, nonnegative cone); minimise |t|^2 / 2.
    """

    def __init__(self, tmin, tmax, center):
        tmin, tmax = np.asarray(tmin, float), np.asarray(tmax, float)
        center = np.asarray(center, float).reshape(-1)
        n = self.n = tmin.size
        d = self.d = center.size
        self.tau = tau = float(tmax.max())
        rows = [r for r in range(d) for _ in range(n)] + list(range(d, d + 2 * n))
        cols = list(range(n)) * (d + 2)
        vals = [1.0] * ((d + 1) * n) + [-1.0] * n
        a = _csc(rows, cols, vals, (d + 2 * n, n))
        w_axis = np.full(d + 2 * n, -1)
        w_axis[:d] = np.arange(d)
        sources, places = _w_places(a, w_axis, np.arange(n), n)
        b = np.concatenate([center / tau, tmax / tau, -tmin / tau])
        clarabel = _clarabel()
        cones = [clarabel.ZeroConeT(d), clarabel.NonnegativeConeT(2 * n)]
        P = _csc(range(n), range(n), np.ones(n), (n, n))
        self.native = _Native("tension QP", P, np.zeros(n), a, b, cones, sources, places, QP_GAP_TOL)

    def solve(self, jx, jy, todo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tensions (k, n) [N] (nan unless solved) and status (k,) uint8 at the flat indices
        ``todo`` (planar: jx, jy tuples of n arrays)."""
        return self._solve_rows(_w_rows(jx, jy, todo))

    def solve_w(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tensions (k, n) and status (k,) of k points from their wrench matrices w (k, d, n)."""
        return self._solve_rows(w_rows(w))

    def _solve_rows(self, wrows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = wrows.shape[0]
        t = np.full((k, self.n), np.nan)
        status = np.full(k, UNSOLVED, dtype=np.uint8)
        solve_one, tau = self.native.solve_one, self.tau
        for p in range(k):
            code, x = solve_one(wrows[p])
            status[p] = code
            if code == SOLVED:
                t[p] = x
        t *= tau
        return t, status


class SolverSet:
    """The solvers of a sweep, started on first use in each process.

    A sweep's task carries one of these to its workers; pickling drops the started solvers
    (clarabel objects stay in the process that made them), so each process starts its own.
    ``start`` starts them now, to fail early with a SolverError. ``vertices`` (M, d), when
    given, is the LP's polytope (every class but the planar point mass, whose LP is the
    m-gon of ``radius`` and ``polygon``).
    """

    def __init__(self, tmin, tmax, center, radius: float, polygon: int, *, lp: bool, qp: bool, vertices=None):
        self.args = (np.asarray(tmin, float), np.asarray(tmax, float), np.asarray(center, float), float(radius))
        self.polygon, self.need_lp, self.need_qp = polygon, lp, qp
        self.vertices = None if vertices is None else np.asarray(vertices, float)
        self._lp: WfwLP | None = None
        self._qp: TensionQP | None = None

    @property
    def lp(self) -> WfwLP:
        if self._lp is None:
            if self.vertices is None:
                self._lp = WfwLP(*self.args, self.polygon)
            else:
                self._lp = WfwLP.for_vertices(*self.args[:3], self.vertices)
        return self._lp

    @property
    def qp(self) -> TensionQP:
        if self._qp is None:
            self._qp = TensionQP(*self.args[:3])
        return self._qp

    def start(self) -> SolverSet:
        if self.need_lp:
            _ = self.lp
        if self.need_qp:
            _ = self.qp
        return self

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_lp": None, "_qp": None}


def solver_version() -> str:
    """``clarabel <version>``, for the result file."""
    return f"clarabel {_clarabel().__version__}"


# ------------------------------------------------------------------ the LP through cvxpy, any solver


def cvxpy_solver(name: str) -> str:
    """The installed cvxpy solver ``name`` (any case), as cvxpy names it (``"HIGHS"``).

    Raises SolverError (one line, exit code 2) for a name cvxpy does not know or a solver
    that is not installed, listing the installed ones.
    """
    cp = _cvxpy()
    key = str(name).strip().upper()
    installed = cp.installed_solvers()
    if key not in installed:
        known = key in getattr(cp.settings, "SOLVERS", ())
        why = "is not installed" if known else "is not a cvxpy solver"
        raise SolverError(f"--solver: {name!r} {why}; the installed cvxpy solvers are {', '.join(installed)}")
    return key


def cvxpy_version(solver: str) -> str:
    """``cvxpy <version> <SOLVER>``, for the result file."""
    return f"cvxpy {_cvxpy().__version__} {solver}"


def wfw_lp_model(w: np.ndarray, tmin, tmax, center, vertices) -> dict[str, Any]:
    """The wrench-feasibility LP of one pose as a cvxpy problem, to solve or to extend.

    maximise alpha  subject to  W t_k = c0 + alpha (v_k - c0),  tmin <= t_k <= tmax,
    k = 1 .. M: one tension vector t_k per vertex v_k of a polytope about the required
    wrench set's centre c0; the pose is wrench-feasible for the polytope iff alpha >= 1.
    ``wfw_alpha_cvxpy`` states the same model; this one keeps W a cvxpy Parameter (the
    problem is DPP: set ``W.value`` and solve again for another pose) and hands everything
    out, so that constraints can be added.

    Parameters
    ----------
    w : ndarray, shape (d, n)
        Wrench matrix W = -J^T at the pose [-; m for moments].
    tmin, tmax : array_like, shape (n,) [N]
    center : array_like, shape (d,) [N, N m]
    vertices : array_like, shape (M, d) [N, N m]

    Returns
    -------
    dict with ``problem`` (cvxpy.Problem), ``alpha`` (Variable, scalar), ``t`` (Variable,
    shape (n, M), column k the tensions for vertex k) [N], ``W`` (Parameter, shape (d, n)),
    ``constraints`` (the list the problem was made of) and ``vertices`` (M, d).
    """
    cp = _cvxpy()
    w = np.asarray(w, float)
    d, n = w.shape
    c0 = np.asarray(center, float).reshape(-1)
    v = np.asarray(vertices, float).reshape(-1, d)
    wpar = cp.Parameter((d, n), name="W", value=w)
    t = cp.Variable((n, v.shape[0]), name="t")
    alpha = cp.Variable(name="alpha")
    constraints = [
        wpar @ t == c0[:, None] + alpha * (v - c0).T,  # column k: W t_k = c0 + alpha (v_k - c0)
        t >= np.asarray(tmin, float).reshape(-1, 1),
        t <= np.asarray(tmax, float).reshape(-1, 1),
    ]
    problem = cp.Problem(cp.Maximize(alpha), constraints)
    return {"problem": problem, "alpha": alpha, "t": t, "W": wpar, "constraints": constraints, "vertices": v}


@contextmanager
def _quiet_stdout():
    """File descriptor 1 to /dev/null for the block (what a C library prints there too)."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no descriptor 1
        yield
        return
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


class CvxpyWfwLP:
    """The LP of ``wfw_lp_model`` solved through cvxpy with the installed ``solver``, point by
    point: the interface of ``WfwLP`` (``solve``, ``solve_w``). One parametrised problem per
    process, no warm start (a point's result does not depend on the points before it)."""

    def __init__(self, tmin, tmax, center, vertices, solver: str):
        tmin = np.asarray(tmin, float)
        center = np.asarray(center, float).reshape(-1)
        self.solver = solver
        self.n, self.d = tmin.size, center.size
        self.model = wfw_lp_model(np.zeros((self.d, self.n)), tmin, tmax, center, vertices)
        cp = _cvxpy()
        try:  # once now: a solver that cannot take an LP fails here, before any file is made
            with _quiet_stdout():  # some solvers print a banner at their first solve (HiGHS)
                self.model["problem"].solve(solver=solver, warm_start=False)
        except (cp.error.SolverError, ValueError, TypeError) as exc:
            raise SolverError(f"--solver {solver}: cannot solve the wrench-feasibility LP: {exc}") from None

    def solve(self, jx, jy, todo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """As ``WfwLP.solve``: alpha (k,) and status (k,) at the flat indices ``todo``."""
        return self.solve_w(_w_rows(jx, jy, todo).reshape(-1, 2, self.n))

    def solve_w(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """alpha (k,) (-inf infeasible, nan unsolved) and status (k,) from wrench matrices (k, d, n)."""
        cp = _cvxpy()
        w = np.asarray(w, float).reshape(-1, self.d, self.n)
        problem, wpar, alpha_var = self.model["problem"], self.model["W"], self.model["alpha"]
        alpha = np.full(w.shape[0], np.nan)
        status = np.full(w.shape[0], UNSOLVED, dtype=np.uint8)
        for p in range(w.shape[0]):
            wpar.value = w[p]
            try:
                problem.solve(solver=self.solver, warm_start=False)
            except cp.error.SolverError:
                continue
            if problem.status == cp.OPTIMAL:
                status[p], alpha[p] = SOLVED, float(alpha_var.value)
            elif problem.status == cp.INFEASIBLE:
                status[p], alpha[p] = INFEASIBLE, -math.inf
        return alpha, status


class CvxpySolverSet(SolverSet):
    """A ``SolverSet`` whose LP is solved through cvxpy with ``solver`` (``--solver NAME``);
    the QP stays clarabel's native one. Made from the sweep's own solver set, so the LP's
    polytope is the same."""

    def __init__(self, base: SolverSet, solver: str):
        self.__dict__.update(base.__dict__)
        self.solver = solver
        self._lp = None
        self._qp = None

    @property
    def lp(self) -> CvxpyWfwLP:
        if self._lp is None:
            tmin, tmax, center, radius = self.args
            vertices = getattr(self, "vertices", None)
            if vertices is None:  # the planar point mass's m-gon about the force disk
                if self.polygon < 3:
                    raise SolverError(f"--polygon: a polygon needs at least 3 vertices, got {self.polygon}")
                if not radius > 0:
                    raise SolverError("--wfw-method lp: the force disk has radius 0, so the polygon has no size")
                vertices = polygon_vertices(center, radius, self.polygon)
            self._lp = CvxpyWfwLP(tmin, tmax, center, vertices, self.solver)
        return self._lp
