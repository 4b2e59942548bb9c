"""The compiled planar point-mass kernel equals the numpy kernel it replaced, bitwise.

The reference is tests/reference_numpy.py (the package's former numpy kernel, unchanged).
Equality is np.array_equal with NaN equal; +0 and -0 count as equal (an exact-zero margin's
sign of zero follows np.fmin, whose SIMD and scalar paths differ in numpy itself).

The decisions changed deliberately at ties (issue 14): ``wcw`` and ``wfw`` equal the former
kernel's wherever the margin is beyond its decision tolerance, and are 0 within it (where the
former kernel let rounding decide); ``wcw_margin``, new, equals ``analysis.margins``'s rule
(numpy, on the numpy W) to 1e-13.
"""

from __future__ import annotations

import numpy as np
import pytest
import reference_numpy
from helpers import CASES, case
from test_kernels import MIXED, robot_with

from cdprstiff.analysis.planar import planar_margins
from cdprstiff.kernels import fields
from cdprstiff.kernels.closure import DECISION_RTOL, wfw_tolerance
from cdprstiff.kernels.geometry import geometry_from_robot


def assert_bitwise(got, want, geom, px, py):
    assert got.keys() == {*want, "wcw_margin"}
    for name in want:
        assert got[name].dtype == want[name].dtype, name
        if name not in ("wcw", "wfw", "wcw_margin"):  # the reference fills its outputs but this one
            assert np.array_equal(got[name], want[name], equal_nan=True), name
    ref = planar_margins(geom, px, py)["wcw_margin"]
    assert np.allclose(got["wcw_margin"], ref, rtol=0, atol=1e-13, equal_nan=True)
    for w, tol in (("wcw", DECISION_RTOL), ("wfw", wfw_tolerance(geom))):
        clear = ~(np.abs(got[f"{w}_margin"]) <= tol)  # NaN (singular) counts as clear: outside
        assert np.array_equal(got[w][clear], want[w][clear]), w
        assert not got[w][~clear].any(), w  # a tie is never inside


@pytest.mark.parametrize("name", CASES)
def test_paper_cases_equal_the_numpy_kernel_bitwise(name):
    robot = case(name).with_grid(n=301)
    geom = geometry_from_robot(robot)
    xs, ys = robot.grid.xs, robot.grid.ys
    X, Y = xs[None, :], ys[:, None]
    assert_bitwise(fields.evaluate(geom, X, Y), reference_numpy.evaluate(geom, X, Y), geom, X, Y)


@pytest.mark.parametrize("seed", range(6))
def test_random_robots_equal_the_numpy_kernel_bitwise(seed):
    rng = np.random.default_rng(seed)
    points = {k: rng.uniform(-1.3, 1.3, 2).tolist() for k in MIXED["points"]}
    tension = {"min": float(rng.uniform(0, 0.3)), "max": float(rng.uniform(0.5, 2))}
    force = {"radius": float(rng.uniform(0, 0.2)), "center": rng.uniform(-0.1, 0.1, 2).tolist()}
    geom = geometry_from_robot(robot_with(points=points, tension=tension, force=force))
    xs = np.linspace(-1.5, 1.5, 201)
    ys = np.concatenate([np.linspace(-1.5, 1.5, 101), [p[1] for p in points.values()]])  # rows through anchors
    X, Y = xs[None, :], ys[:, None]
    assert_bitwise(fields.evaluate(geom, X, Y), reference_numpy.evaluate(geom, X, Y), geom, X, Y)
    # and scattered points, anchors among them
    px = np.concatenate([rng.uniform(-1.5, 1.5, 500), [p[0] for p in points.values()]])
    py = np.concatenate([rng.uniform(-1.5, 1.5, 500), [p[1] for p in points.values()]])
    assert_bitwise(fields.evaluate(geom, px, py), reference_numpy.evaluate(geom, px, py), geom, px, py)


@pytest.mark.parametrize(("n", "seed"), [(5, 0), (12, 1), (24, 2)])
def test_many_cables_with_their_own_limits_equal_the_numpy_kernel_bitwise(n, seed):
    """Per-cable tension limits (no shared middle or half-range), a differential cable, an
    offset force disk: every branch of the margin, for the cable counts of the benchmarks."""
    from cdprstiff.kernels.geometry import make_geometry

    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0, 2 * np.pi, n + 1))
    ground = 1.6 * np.column_stack([np.cos(ang), np.sin(ang)])
    mult = np.zeros((n, n + 1), dtype=np.int64)
    mult[np.arange(n), np.arange(n)] = 1
    mult[0, n] = 2  # a differential through a pulley at P, twice along one anchor
    tmin = rng.uniform(0.0, 0.3, n)
    geom = make_geometry(
        ground,
        mult,
        passive=rng.uniform(0, 0.4, n),
        ea=rng.uniform(0.5, 2, n),
        tmin=tmin,
        tmax=tmin + rng.uniform(0.5, 1.5, n),
        force_center=rng.uniform(-0.2, 0.2, 2),
        force_radius=0.1,
    )
    xs = np.linspace(-1.2, 1.2, 157)
    ys = np.linspace(-1.2, 1.2, 61)
    X, Y = xs[None, :], ys[:, None]
    assert_bitwise(fields.evaluate(geom, X, Y), reference_numpy.evaluate(geom, X, Y), geom, X, Y)
