"""Tie-robust margins, boundary-accurate measures and converged statistics with error bars.

- ``margins``: signed, continuous WCW and WFW margins of a wrench matrix in any dimension,
  decision tolerances and tie-robust classification (the reference for compiled kernels).
- ``simplices``: exact volume, linear integrals and 1/r integrals of {interpolant > 0} in
  triangles and tetrahedra.
- ``measure``: areas / volumes and integrals over {margin > 0} of fields on a grid, with a
  bracket, converging like h^2.
- ``adaptive``: ``integrate``, adaptive integration of coverages and means over a box, with error bars,
  for any point evaluator given as a callback; its parts ``families`` (lattice, refinement,
  statistics and errors), ``cells`` (the estimate of a cell) and ``crossings`` (where a
  boundary crosses an edge).
- ``planar``, ``evaluators``, ``robots``: the planar point mass's evaluator and singular points;
  every other class's (its pose space as its sweep samples it, the compiled kernels' fields);
  the statistics of Tables 3 and 4 of a robot of any class (``integrate_robot``).
- ``fast_measure``, ``compile_cache``: the sweep's compiled boundary-accurate measure and the
  on-disk cache of that compiled code.
"""

from .adaptive import Estimate, Integration, Singularity, integrate
from .margins import BOUNDARY, INSIDE, OUTSIDE, classify, wcw_margin, wcw_tolerance, wfw_margin, wfw_tolerance
from .measure import GridMeasure, grid_measure
from .robots import STATS, integrand, integrate_robot


def statistics_names(robot_class: str) -> tuple[str, ...]:
    """The statistics ``integrate_robot`` reports for a robot class (``STATS`` for the planar
    point mass; the others add the means of lambda_mid, rot, rot_min, rot_max as they have them)."""
    from .evaluators import statistics_names as names

    return names(robot_class)


__all__ = [
    "BOUNDARY",
    "INSIDE",
    "OUTSIDE",
    "STATS",
    "Estimate",
    "GridMeasure",
    "Integration",
    "Singularity",
    "classify",
    "grid_measure",
    "integrand",
    "integrate",
    "integrate_robot",
    "statistics_names",
    "wcw_margin",
    "wcw_tolerance",
    "wfw_margin",
    "wfw_tolerance",
]
