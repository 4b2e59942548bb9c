"""Converged statistics of a robot: its evaluator, box and singular points, by robot class."""

from __future__ import annotations

from ..errors import CdprError
from ..robot.schema import Robot
from .adaptive import DEFAULT_BASE, Integration, Singularity, integrate

# The statistics of the paper's Tables 3 and 4, in the sweep summary's names.
STATS = ("mean_lambda_min", "mean_lambda_max", "mean_ratio", "wcw_coverage", "wfw_coverage")


def integrand(robot: Robot):
    """(evaluate, box, singular points) of a robot for ``integrate``.

    Raises CdprError for the classes whose point evaluators are not written yet.
    """
    if robot.dim != 2 or robot.rigid:  # the planar point mass's evaluator only, so far
        raise CdprError(
            f"{robot.path or robot.name}: integrate supports planar point masses until the evaluators of "
            f"the other robot classes are in; this robot is a {robot.robot_class}"
        )
    from ..kernels.geometry import geometry_from_robot
    from .planar import PlanarEvaluator, singularities

    geom = geometry_from_robot(robot)
    box = (tuple(robot.grid.x), tuple(robot.grid.y))
    return PlanarEvaluator(geom), box, singularities(geom)


def integrate_robot(
    robot: Robot, rtol: float = 1e-3, *, workers: int = 1, singular: tuple[Singularity, ...] | None = None, **options
) -> Integration:
    """The statistics of Tables 3 and 4 of ``robot``, converged to ``rtol`` over its grid's box.

    WCW and WFW coverage (fractions of the box) and the means over the WCW of lambda_min,
    lambda_max and ratio (integral over the WCW / its area), each with an error bar; see
    ``integrate``. ``options`` go to ``integrate`` (``base``, ``max_points``, ...).
    """
    if not (0 < rtol < 1):
        raise CdprError(f"--rtol: the relative tolerance must lie in (0, 1), got {rtol}")
    evaluate, box, points = integrand(robot)
    if singular is not None:
        points = singular
    # the paper's grid is robot.grid: the box is its extent, not its points
    base = options.pop("base", DEFAULT_BASE[len(box)])
    return integrate(evaluate, box, singular=points, rtol=rtol, workers=workers, base=base, **options)
