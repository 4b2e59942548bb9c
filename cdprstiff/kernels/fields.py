"""Every per-point field of a planar point-mass sweep (the compiled kernel), and the sweep options
of every robot class (LP wrench feasibility, the full stiffness model) with their
solver-backed fields: ``evaluate_options_rows`` (rows of a grid) and
``evaluate_options_points`` (any poses), through the class's numpy twin (``registry``:
``batch`` for the classes on the common one, ``planar_point_twin.evaluate_options`` for
the planar point mass).

The options are an ``options.Compute``; what of them needs the kernels is here:
``option_specs`` (the stored fields of a class), ``solver_set`` (the solvers of a geometry),
``check_compute`` (the polytope a class can use). ``Options`` is the deprecated old form."""

from __future__ import annotations

import numpy as np

from ..classes import PLANAR_POINT, FieldSpec, class_of, field_specs
from ..options import DEFAULT_POLYGON, Compute
from ..options import MODELS as MODELS
from ..options import WFW_METHODS as WFW_METHODS
from .compiled import evaluate_points, evaluate_rows
from .geometry import Geometry

__all__ = [
    "DTYPES",
    "FIELDS",
    "SPECS",
    "UNITS",
    "Compute",
    "FieldSpec",
    "Options",
    "check_compute",
    "empty_fields",
    "empty_option_fields",
    "evaluate",
    "evaluate_options",  # noqa: F822 (named on first use: __getattr__)
    "evaluate_options_points",
    "evaluate_options_rows",
    "option_specs",
    "solver_set",
]

# The planar point mass's fields (every class's: ``registry.field_specs``).
SPECS = dict(PLANAR_POINT.fields)
FIELDS = tuple(SPECS)
DTYPES = {name: spec.dtype for name, spec in SPECS.items()}
UNITS = {name: spec.units for name, spec in SPECS.items()}


def empty_fields(shape: tuple[int, ...]) -> dict[str, np.ndarray]:
    """Uninitialised output arrays for ``evaluate``."""
    return {name: np.empty(shape, dtype=DTYPES[name]) for name in FIELDS}


def evaluate(
    geom: Geometry, px: np.ndarray, py: np.ndarray, out: dict[str, np.ndarray] | None = None
) -> dict[str, np.ndarray]:
    """Stiffness eigenvalues, WCW and WFW membership and capacity margin at points of a
    planar point mass (the compiled kernel ``planar_point``; other classes:
    ``compiled.evaluate_rows`` / ``evaluate_points``).

    Parameters
    ----------
    geom : Geometry
    px, py : ndarray, broadcastable to shape S [m]
    out : dict of arrays of shape S, optional
        Where to write the results (as made by ``empty_fields``).

    Returns
    -------
    dict of arrays of shape S, keys FIELDS: ``lambda_min``, ``lambda_max`` [N/m] and
    ``ratio`` of K = J^T D J with D = diag(E_i A_i / total length_i) (paper, Eq. 12 without
    the tension term); ``wcw``, ``wfw`` (uint8 0/1); ``wfw_margin`` [N]. Singular points
    (P on the ground point of an active segment) are outside both workspaces with nan
    stiffness and margin.
    """
    if geom.dim != 2 or geom.rigid:  # the (x, y) of a point mass
        from ..errors import CdprError

        raise CdprError(
            f"fields.evaluate is for planar point masses; use compiled.evaluate_points for {geom.robot_class}"
        )
    px = np.asarray(px, dtype=float)
    py = np.asarray(py, dtype=float)
    shape = np.broadcast_shapes(px.shape, py.shape)
    if out is None:
        out = empty_fields(shape)
    if len(shape) == 2 and px.shape == (1, shape[1]) and py.shape == (shape[0], 1):
        return evaluate_rows(geom, px[0], {"y": py[:, 0]}, out)  # a grid: rows of xs
    bx, by = np.broadcast_arrays(px, py)
    return evaluate_points(geom, {"x": bx.reshape(-1), "y": by.reshape(-1)}, out)


# ---------------------------------------------------------------- options: LP WFW, full model

# WFW_METHODS, MODELS and DEFAULT_POLYGON are the options module's, named here as before.

# Fields a sweep adds with its options (``tension`` has a trailing axis of n cables).
UNSOLVED_LP, UNSOLVED_QP = 1, 2  # bits of ``unsolved``
OPTION_SPECS = {
    "wfw_alpha": FieldSpec(
        np.float64,
        "1",
        "largest scale of the force polygon the cables can apply (LP); wfw = alpha >= 1; "
        "-inf: the LP is infeasible (the centre force is not available); nan: not solved or singular",
    ),
    "tension": FieldSpec(
        np.float64, "N", "minimum 2-norm tensions t with W t = force centre, tmin <= t <= tmax; nan where none"
    ),
    "tension_feasible": FieldSpec(np.uint8, "1", "1 where a tension distribution exists (full model)"),
    "unsolved": FieldSpec(
        np.uint8, "1", "bit 1: the WFW LP did not solve; bit 2: the tension QP did not solve (counted in the summary)"
    ),
}


def check_compute(compute: Compute, geom: Geometry) -> None:
    """Raise CdprError for a polytope the class of ``geom`` cannot use (``polytope.check_polygon``)
    with wfw_method "lp"; the rest of ``compute`` was checked when it was made."""
    if compute.wfw_method == "lp" and class_of(geom).twin is None:  # else: its twin's LP checks
        from .polytope import check_polygon

        check_polygon(geom, compute.polygon)


def option_specs(compute: Compute, n_cables: int, robot_class: str = PLANAR_POINT.name) -> dict[str, FieldSpec]:
    """Every stored field of a sweep of a ``robot_class`` with options ``compute``."""
    out = field_specs(robot_class)
    words = class_of(robot_class).option_text
    if compute.wfw_method == "lp":
        a = OPTION_SPECS["wfw_alpha"]
        out["wfw_alpha"] = FieldSpec(a.dtype, a.units, words.get("wfw_alpha", a.long_name))
    if compute.model == "full":
        t = OPTION_SPECS["tension"]
        out["tension"] = FieldSpec(t.dtype, t.units, words.get("tension", t.long_name), (n_cables,))
        out["tension_feasible"] = OPTION_SPECS["tension_feasible"]
    if not compute.plain:
        out["unsolved"] = OPTION_SPECS["unsolved"]
    return out


def solver_set(compute: Compute, geom: Geometry):
    """The (lazily started) solvers that options ``compute`` need on ``geom``, or None."""
    if compute.plain:
        return None
    from .solvers import SolverSet

    lp = compute.wfw_method == "lp"
    if class_of(geom).twin is not None:  # its twin's LP: the m-gon about the force disk
        return SolverSet(
            geom.tmin, geom.tmax, geom.center, geom.radius, compute.polygon, lp=lp, qp=compute.model == "full"
        )
    vertices = None
    if lp:
        from .polytope import required_vertices

        vertices = required_vertices(geom, compute.polygon)
    return SolverSet(
        geom.tmin,
        geom.tmax,
        geom.wrench_center(),
        geom.force_radius,
        compute.polygon,
        lp=lp,
        qp=compute.model == "full",
        vertices=vertices,
    )


class Options(Compute):
    """Deprecated: an ``options.Compute`` made from the old arguments, in their old order
    ``Options(wfw_method="exact", polygon=DEFAULT_POLYGON, model="elastic")``, with the old
    methods. Checked when made (a wrong value raises there, with the message ``check`` gave).
    New code makes a ``Compute`` and calls ``option_specs``, ``solver_set`` and
    ``check_compute``; the kernels take either."""

    def __init__(
        self, wfw_method: str = "exact", polygon: int = DEFAULT_POLYGON, model: str = "elastic", *, solver=None
    ) -> None:
        super().__init__(model=model, wfw_method=wfw_method, polygon=polygon, solver=solver)

    def check(self, geom: Geometry | None = None) -> None:
        """With ``geom``: ``check_compute`` (the rest was checked when made)."""
        if geom is not None:
            check_compute(self, geom)

    def specs(self, n_cables: int, robot_class: str = PLANAR_POINT.name) -> dict[str, FieldSpec]:
        """``option_specs``."""
        return option_specs(self, n_cables, robot_class)

    def solver_set(self, geom: Geometry):
        """``solver_set``."""
        return solver_set(self, geom)


def empty_option_fields(geom: Geometry, options: Compute, shape: tuple[int, ...]) -> dict[str, np.ndarray]:
    """Uninitialised arrays of every field of ``option_specs`` (trailing axes included)."""
    specs = option_specs(options, geom.n_cables, geom.robot_class)
    return {name: np.empty((*shape, *spec.extra), dtype=spec.dtype) for name, spec in specs.items()}


def evaluate_options_points(
    geom: Geometry, poses: dict, options: Compute, solvers, out: dict[str, np.ndarray] | None = None
) -> dict[str, np.ndarray]:
    """Every field of ``option_specs(options, n, robot_class)`` at arbitrary poses of any class.

    Parameters
    ----------
    geom : Geometry
    poses : dict of (N,) arrays, as for ``compiled.evaluate_points`` ("x", "y", "z"; "phi";
        "orientation" (N, 3) or (3,))
    options : Compute
    solvers : SolverSet (``solver_set(options, geom)``), or None for the plain options
    out : dict of arrays of N elements (``tension``: N x n), optional

    Returns ``out``. The class's own fields come from the compiled kernel (bitwise those of
    ``compiled.evaluate_points``); with wfw_method "lp", ``wfw`` is the LP's decision
    (alpha >= 1) and ``wfw_alpha`` its optimum, while ``wfw_margin`` stays the exact
    capacity margin; with model "full", the stiffness fields are those of K = J^T D J +
    sum_i t_i Hess(l_i) at the tension distribution t (closed form where n = dof + 1 and W
    has full rank, the QP otherwise), NaN where no feasible t exists or K is singular.
    Points whose LP or QP did not solve have their bit set in ``unsolved``. Singular poses
    are skipped (nan, outside, bit clear). A class with its own numpy twin (the planar point
    mass) runs the twin's (``planar_point_twin.evaluate_options``).
    """
    count = np.asarray(poses["x"]).size
    if out is None:
        out = empty_option_fields(geom, options, (count,))
    specs = option_specs(options, geom.n_cables, geom.robot_class)
    flat, copies = {}, {}
    for name, spec in specs.items():
        a = out[name]
        if a.flags.c_contiguous:
            flat[name] = a.reshape(count, *spec.extra)  # a view
        else:
            flat[name] = copies[name] = np.empty((count, *spec.extra), dtype=spec.dtype)
    twin = class_of(geom).twin_module()
    if twin is not None:
        twin.options_points(geom, poses, options, solvers, flat)
    else:
        _general_options(geom, poses, options, solvers, flat)
    for name, tmp in copies.items():
        out[name][...] = tmp.reshape(out[name].shape)
    return out


def evaluate_options_rows(
    geom: Geometry, xs: np.ndarray, coords: dict, options: Compute, solvers, out: dict[str, np.ndarray] | None = None
) -> dict[str, np.ndarray]:
    """``evaluate_options_points`` for rows of a grid: ``xs`` (nx,) [m] and ``coords`` the
    rows' leading coordinates as for ``compiled.evaluate_rows`` ("y"; "z" for spatial
    classes; "phi" for a planar rigid body, optional); ``out`` arrays (rows, nx) (``tension``
    (rows, nx, n)). Returns ``out``. A class with its own numpy twin (the planar point mass)
    runs the twin's rows (``planar_point_twin.options_rows``: ``evaluate_options`` on the grid)."""
    xs = np.asarray(xs, dtype=float).reshape(-1)
    ys = np.asarray(coords["y"], dtype=float).reshape(-1)
    shape = (ys.size, xs.size)
    if out is None:
        out = empty_option_fields(geom, options, shape)
    twin = class_of(geom).twin_module()
    if twin is not None:
        return twin.options_rows(geom, xs, coords, options, solvers, out)
    poses = {"x": np.tile(xs, ys.size), "y": np.repeat(ys, xs.size)}
    for key in ("z", "phi"):
        if coords.get(key) is not None:
            poses[key] = np.repeat(np.asarray(coords[key], dtype=float).reshape(-1), xs.size)
    return evaluate_options_points(geom, poses, options, solvers, out)


def _general_options(geom: Geometry, poses: dict, options: Compute, solvers, out: dict[str, np.ndarray]) -> None:
    """``evaluate_options_points`` of the spatial point mass and the rigid bodies, into flat ``out``."""
    from . import batch
    from .compiled import evaluate_points
    from .solvers import SOLVED, UNSOLVED

    evaluate_points(geom, poses, {name: out[name] for name in field_specs(geom.robot_class)})
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        jac, active, sing = batch.jacobians(geom, poses)
    count = jac.shape[0]
    regular = ~sing
    w = -np.swapaxes(jac, 1, 2)  # (N, dof, n)
    unsolved = np.zeros(count, dtype=np.uint8)

    if options.wfw_method == "lp":
        todo = np.flatnonzero(regular)
        alpha = np.full(count, np.nan)
        a, status = solvers.lp.solve_w(w[todo])
        alpha[todo] = a
        unsolved[todo[status == UNSOLVED]] |= UNSOLVED_LP
        out["wfw_alpha"][...] = alpha
        np.greater_equal(alpha, 1.0, out=out["wfw"], casting="unsafe")  # nan, -inf: outside

    if options.model == "full":
        n = geom.n_cables
        tension = np.full((count, n), np.nan)
        feasible = np.zeros(count, dtype=bool)
        need = regular
        if n == geom.dof + 1:
            t, ok, decided = batch.min_norm_tensions(w, geom.tmin, geom.tmax, geom.wrench_center())
            use = regular & decided
            tension[use] = t[use]
            feasible[use] = ok[use]
            need = regular & ~decided
        todo = np.flatnonzero(need)
        if todo.size:
            tq, status = solvers.qp.solve_w(w[todo])
            tension[todo] = tq
            feasible[todo] = status == SOLVED
            unsolved[todo[status == UNSOLVED]] |= UNSOLVED_QP
        tension[~feasible] = np.nan
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            k = batch.elastic_stiffness(geom, jac, active)
            k += batch.tension_stiffness(geom, poses, np.where(feasible[:, None], tension, 0.0))
        _stiffness_from_k(geom, k, ~feasible, out)
        out["tension"][...] = tension
        out["tension_feasible"][...] = feasible
    out["unsolved"][...] = unsolved


def _stiffness_from_k(geom: Geometry, k: np.ndarray, none: np.ndarray, out: dict[str, np.ndarray]) -> None:
    """The class's stiffness fields of K (N, dof, dof) by its compiled kernel's own code
    (``stiffness_fields`` of ``registry.KernelModule``), NaN where ``none``."""
    from . import batch

    rc = class_of(geom)
    count = k.shape[0]
    bk = batch.packed(k)
    sing = np.ascontiguousarray(none, dtype=np.uint8)
    res = {name: np.empty(count) for name in rc.stiffness}
    mod = rc.kernel()
    if count:
        scratch = np.empty((mod.STIFFNESS_SCRATCH, count))
        mod.stiffness_fields(bk, sing, count, scratch, tuple(res[name] for name in rc.stiffness), 0, False)
    for name, v in res.items():
        out[name][...] = v


def __getattr__(name: str):
    # ``fields.evaluate_options`` is the planar point mass's twin's (planar_point_twin), which
    # reads this module: named on first use, not imported here, so there is no import circle
    if name == "evaluate_options":
        import importlib

        return importlib.import_module(f"{__package__}.planar_point_twin").evaluate_options
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
