"""Tie-robust margins, boundary-accurate measures and converged statistics with error bars.

- ``margins``: signed, continuous WCW and WFW margins of a wrench matrix in any dimension,
  decision tolerances and tie-robust classification (the reference for compiled kernels).
- ``simplices``: exact volume, linear integrals and 1/r integrals of {interpolant > 0} in
  triangles and tetrahedra.
- ``measure``: areas / volumes and integrals over {margin > 0} of fields on a grid, with a
  bracket, converging like h^2.
- ``adaptive``: ``integrate``, adaptive integration of coverages and means over a box, with error bars,
  for any point evaluator given as a callback.
- ``planar``, ``robots``: the planar point mass's evaluator and singular points; the
  statistics of Tables 3 and 4 of a robot.
"""

from .adaptive import Estimate, Integration, Singularity, integrate
from .margins import BOUNDARY, INSIDE, OUTSIDE, classify, wcw_margin, wcw_tolerance, wfw_margin, wfw_tolerance
from .measure import GridMeasure, grid_measure
from .robots import STATS, integrand, integrate_robot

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
    "wcw_margin",
    "wcw_tolerance",
    "wfw_margin",
    "wfw_tolerance",
]
