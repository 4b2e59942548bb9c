"""Converged statistics of a robot: its evaluator, box and singular points, by robot class."""

from __future__ import annotations

from dataclasses import replace

from ..classes import class_of
from ..errors import CdprError
from ..robot.schema import Robot
from .adaptive import DEFAULT_BASE, Integration, Singularity, integrate

# The statistics of the paper's Tables 3 and 4, in the sweep summary's names (the planar point
# mass's; every class's: ``evaluators.statistics_names``).
STATS = ("mean_lambda_min", "mean_lambda_max", "mean_ratio", "wcw_coverage", "wfw_coverage")


def integrand(robot: Robot):
    """(evaluate, box, singular points) of a robot for ``integrate``: for every class, over its
    pose space as its sweep samples it (``evaluators``)."""
    if class_of(robot).twin is None:  # the common twin's classes; the planar point mass's own evaluator below
        from .evaluators import domain

        d = domain(robot)
        return d.evaluate, d.box, d.singular
    from ..kernels.geometry import geometry_from_robot
    from .planar import PlanarEvaluator, singularities

    geom = geometry_from_robot(robot)
    box = (tuple(robot.grid.x), tuple(robot.grid.y))
    return PlanarEvaluator(geom), box, singularities(geom)


MAX_POINTS_3D = 10_000_000  # the evaluation budget of a 3-D pose space (about 5 GB at its peak)


def integrate_robot(
    robot: Robot, rtol: float = 1e-3, *, workers: int = 1, singular: tuple[Singularity, ...] | None = None, **options
) -> Integration:
    """The statistics of Tables 3 and 4 of ``robot``, converged to ``rtol`` over its grid's box.

    WCW and WFW coverage (fractions of the box) and the means over the WCW of lambda_min,
    lambda_max and ratio (integral over the WCW / its area), each with an error bar; see
    ``integrate``. Other classes: over their pose space (x, y, z; phi where a planar rigid
    body's grid sweeps it), the means of every stiffness field of the class as well
    (``evaluators``). ``options`` go to ``integrate`` (``base``, ``max_points``, ...).
    """
    if not (0 < rtol < 1):
        raise CdprError(f"--rtol: the relative tolerance must lie in (0, 1), got {rtol}")
    if class_of(robot).twin is None:  # the common twin's classes; the planar point mass's own evaluator below
        from .evaluators import domain

        d = domain(robot)
        base = options.pop("base", d.base)
        if len(d.box) > 2:  # about 470 bytes a point in 3-D: the default 50 M points would take 24 GB
            options.setdefault("max_points", MAX_POINTS_3D)
        points = d.singular if singular is None else singular
        res = integrate(
            d.evaluate, d.box, singular=points, rtol=rtol, workers=workers, base=base, means=d.means, axes=d.axes,
            **options,
        )  # fmt: skip
        return replace(res, fixed=d.fixed)
    evaluate, box, points = integrand(robot)
    if singular is not None:
        points = singular
    # the paper's grid is robot.grid: the box is its extent, not its points
    base = options.pop("base", DEFAULT_BASE[len(box)])
    return integrate(evaluate, box, singular=points, rtol=rtol, workers=workers, base=base, **options)
