"""Every per-point field of a planar point-mass sweep (the compiled kernel), and the sweep options
(LP wrench feasibility, the full stiffness model) with their solver-backed fields."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .compiled import evaluate_points, evaluate_rows
from .kinematics import Geometry, jacobian_rows, singular
from .specs import PLANAR_POINT, FieldSpec
from .stiffness import eigenvalues_sym2, elastic_stiffness
from .workspace import column_crosses

__all__ = ["DTYPES", "FIELDS", "SPECS", "UNITS", "FieldSpec", "Options", "empty_fields", "evaluate", "evaluate_options"]

# The planar point mass's fields (every class's: ``specs.field_specs``).
SPECS = PLANAR_POINT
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
    if geom.robot_class != "planar_point":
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

WFW_METHODS = ("exact", "lp")
MODELS = ("elastic", "full")
DEFAULT_POLYGON = 32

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


@dataclass(frozen=True)
class Options:
    """What a sweep computes besides the default (exact WFW, elastic K).

    wfw_method : "exact" (capacity margin) or "lp" (one LP per point, polygon of
        ``polygon`` vertices circumscribed about the force disk)
    model : "elastic" (K = J^T D J) or "full" (plus the tension term, at the tension
        distribution)
    """

    wfw_method: str = "exact"
    polygon: int = DEFAULT_POLYGON
    model: str = "elastic"

    @property
    def plain(self) -> bool:
        """True for the default sweep: the exact, solver-free hot path."""
        return self.wfw_method == "exact" and self.model == "elastic"

    def check(self) -> None:
        """Raise CdprError for an unknown method or model or a polygon of fewer than 3 vertices."""
        from ..errors import CdprError

        if self.wfw_method not in WFW_METHODS:
            raise CdprError(f"--wfw-method: unknown method {self.wfw_method!r}; choose one of {', '.join(WFW_METHODS)}")
        if self.model not in MODELS:
            raise CdprError(f"--model: unknown model {self.model!r}; choose one of {', '.join(MODELS)}")
        if self.wfw_method == "lp" and self.polygon < 3:
            raise CdprError(f"--polygon: a polygon needs at least 3 vertices, got {self.polygon}")

    def solves_per_point(self, n_cables: int) -> bool:
        """Whether each grid point costs a solver call (an LP, or a QP for n != 3)."""
        return self.wfw_method == "lp" or (self.model == "full" and n_cables != 3)

    def specs(self, n_cables: int) -> dict[str, FieldSpec]:
        """Every stored field of a sweep with these options."""
        out = dict(SPECS)
        if self.wfw_method == "lp":
            out["wfw_alpha"] = OPTION_SPECS["wfw_alpha"]
        if self.model == "full":
            t = OPTION_SPECS["tension"]
            out["tension"] = FieldSpec(t.dtype, t.units, t.long_name, (n_cables,))
            out["tension_feasible"] = OPTION_SPECS["tension_feasible"]
        if not self.plain:
            out["unsolved"] = OPTION_SPECS["unsolved"]
        return out

    def solver_set(self, geom: Geometry):
        """The (lazily started) solvers these options need, or None."""
        if self.plain:
            return None
        from .solvers import SolverSet

        return SolverSet(
            geom.tmin,
            geom.tmax,
            geom.center,
            geom.radius,
            self.polygon,
            lp=self.wfw_method == "lp",
            qp=self.model == "full",
        )


def evaluate_options(
    geom: Geometry, px: np.ndarray, py: np.ndarray, options: Options, solvers, out: dict[str, np.ndarray]
) -> dict[str, np.ndarray]:
    """``evaluate`` plus what ``options`` ask for, into ``out`` (every field of ``options.specs``).

    With wfw_method "lp", ``wfw`` is the LP's decision (alpha >= 1) and ``wfw_alpha`` its
    optimum, while ``wfw_margin`` stays the exact capacity margin. With model "full",
    ``lambda_min``, ``lambda_max`` and ``ratio`` are those of K = J^T D J + (dJ^T/dp) t
    (Eq. 12), D as in ``evaluate`` (k_i = E_i A_i / whole cable length), t the tension
    distribution: the closed form for three cables, the QP otherwise and where W is
    rank-deficient; nan where no feasible t exists. Points whose LP or QP did not solve
    have their bit set in ``unsolved``, are outside the WFW (LP) or have no tensions (QP),
    and nan values. Singular points are skipped (nan, outside, bit clear).
    """
    from .solvers import SOLVED, UNSOLVED
    from .stiffness import min_norm_tensions_3, tension_stiffness

    if geom.robot_class != "planar_point":
        from ..errors import CdprError

        raise CdprError(
            f"--wfw-method lp and --model full are available for planar point masses only, not {geom.robot_class}"
        )

    px = np.asarray(px, dtype=float)
    py = np.asarray(py, dtype=float)
    shape = np.broadcast_shapes(px.shape, py.shape)
    evaluate(geom, px, py, out={name: out[name] for name in FIELDS})
    unsolved = np.zeros(shape, dtype=np.uint8)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        jx, jy, active = jacobian_rows(geom, px, py)
    jx = tuple(np.broadcast_to(v, shape) for v in jx)
    jy = tuple(np.broadcast_to(v, shape) for v in jy)
    sing = singular(geom, px, py)
    regular = np.ones(shape, bool) if sing is None else ~np.broadcast_to(sing, shape)
    flat_unsolved = unsolved.reshape(-1)

    if options.wfw_method == "lp":
        todo = np.flatnonzero(regular)
        alpha = np.full(shape, np.nan)
        a, status = solvers.lp.solve(jx, jy, todo)
        alpha.reshape(-1)[todo] = a
        flat_unsolved[todo[status == UNSOLVED]] |= UNSOLVED_LP
        np.copyto(out["wfw_alpha"], alpha)
        np.greater_equal(alpha, 1.0, out=out["wfw"], casting="unsafe")  # nan, -inf: outside

    if options.model == "full":
        n = geom.n_cables
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if n == 3:
                t3, feasible, decided = min_norm_tensions_3(
                    jx, jy, column_crosses(jx, jy), geom.tmin, geom.tmax, geom.center
                )
                tension = np.stack(t3, axis=-1)
                need = regular & ~decided
            else:
                tension = np.full((*shape, n), np.nan)
                feasible = np.zeros(shape, bool)
                need = regular
        feasible = feasible & regular
        todo = np.flatnonzero(need)
        if todo.size:
            tq, status = solvers.qp.solve(jx, jy, todo)
            tension.reshape(-1, n)[todo] = tq
            feasible.reshape(-1)[todo] = status == SOLVED
            flat_unsolved[todo[status == UNSOLVED]] |= UNSOLVED_QP
        tension[~feasible] = np.nan
        t = tuple(tension[..., i] for i in range(n))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            k = [ea / (la + lp) if lp else ea / la for ea, la, lp in zip(geom.ea, active, geom.passive, strict=True)]
            e = elastic_stiffness(jx, jy, k)
            s = tension_stiffness(geom.anchors, geom.mult, px, py, t)
            lmin, lmax = eigenvalues_sym2(e[0] + s[0], e[1] + s[1], e[2] + s[2])
            np.copyto(out["lambda_min"], np.where(feasible, lmin, np.nan))
            np.copyto(out["lambda_max"], np.where(feasible, lmax, np.nan))
            np.divide(out["lambda_min"], out["lambda_max"], out=out["ratio"])
        np.copyto(out["tension"], tension)
        np.copyto(out["tension_feasible"], feasible)
    np.copyto(out["unsolved"], unsolved)
    return out
