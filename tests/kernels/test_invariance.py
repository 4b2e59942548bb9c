"""Invariances: turning the robot by 90 degrees or mirroring it leaves the statistics unchanged.

The grid [-1, 1]^2 maps onto itself only if np.linspace gives exactly symmetric values; that
holds for n = 2^k + 1 (step 2^(1-k), every grid value exact) but not for every odd n
(n = 401 misses by an ulp at 172 of its values). Turning by 90 degrees, (x, y) -> (-y, x),
and mirroring, x -> -x, are exact in floating point, so the robot's points map exactly too.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers import CASES, case, robot_from

from cdprstiff.kernels.fields import evaluate
from cdprstiff.kernels.kinematics import geometry_from_robot
from cdprstiff.run.sweep import run_sweep

N = 129  # 2^7 + 1: an exactly symmetric grid, odd so that the axes are grid lines

TRANSFORMS = {
    "rot90": lambda x, y: (-y, x),
    "rot180": lambda x, y: (-x, -y),
    "rot270": lambda x, y: (y, -x),
    "mirror_x": lambda x, y: (-x, y),
    "mirror_y": lambda x, y: (x, -y),
    "mirror_diagonal": lambda x, y: (y, x),
}


def transformed(robot, fn):
    cx, cy = robot.force_center
    return replace(
        robot,
        points={name: fn(x, y) for name, (x, y) in robot.points.items()},
        force_center=fn(cx, cy),
    )


def summary_of(robot, tmp_path, label):
    return run_sweep(robot.with_grid(n=N), tmp_path / f"{label}.h5", workers=1)


def assert_same_statistics(a, b):
    for key in ("n_points", "n_wcw", "n_wfw", "wcw_coverage", "wfw_coverage", "n_wcw_boundary", "n_wfw_boundary"):
        assert a[key] == b[key], key  # counts over a grid that maps onto itself: exactly equal
    for key in ("wcw_area", "wfw_area", "wcw_area_inner", "wcw_area_outer"):
        # the Kuhn split of the cells turns with the grid: the interpolant differs at O(h^2)
        assert a[key] == pytest.approx(b[key], abs=2e-3), key
    for key in ("mean_lambda_min", "mean_lambda_max", "mean_ratio"):
        # the same values summed in another order (rows become columns)
        assert a[key] == pytest.approx(b[key], rel=1e-12, abs=0), key


def test_grid_is_exactly_symmetric():
    xs = case("case1").with_grid(n=N).grid.xs
    assert np.array_equal(xs, -xs[::-1])


@pytest.mark.parametrize("name", CASES)
@pytest.mark.parametrize("transform", list(TRANSFORMS))
def test_paper_cases_statistics_are_invariant(tmp_path, name, transform):
    robot = case(name)
    base = summary_of(robot, tmp_path, "base")
    moved = summary_of(transformed(robot, TRANSFORMS[transform]), tmp_path, "moved")
    assert base["n_wcw"] > 0
    assert_same_statistics(base, moved)


def test_off_centre_force_disk_moves_with_the_robot(tmp_path):
    # a force disk away from 0 is part of the robot: it turns with it
    robot = robot_from(
        {
            "name": "offc",
            "points": {"B1": [0.9, 0.7], "E1": [-0.8, 0.9], "B2": [-1.0, -0.1], "E2": [-0.4, -1.0], "B3": [0.7, -0.9]},
            "cables": [["B1", "P", "E1"], ["B2", "P", "E2", "B3", "P"], ["B3", "P", "B1"], ["E1", "P"]],
            "force": {"radius": 0.05, "center": [0.1, -0.2]},
        }
    )
    base = summary_of(robot, tmp_path, "base")
    for label, fn in TRANSFORMS.items():
        assert_same_statistics(base, summary_of(transformed(robot, fn), tmp_path, label))


def test_fields_turn_with_the_robot():
    # pointwise: the field of the turned robot at the turned point is the field at the point
    robot = case("case1").with_grid(n=N)
    turned = transformed(robot, TRANSFORMS["rot90"])
    xs = robot.grid.xs
    a = evaluate(geometry_from_robot(robot), xs[None, :], xs[:, None])
    b = evaluate(geometry_from_robot(turned), xs[None, :], xs[:, None])
    # (x_i, y_j) -> (-y_j, x_i): a[j, i] sits in b at row i, column N-1-j, which is rot90(b)[j, i]
    b_back = np.rot90(b["lambda_min"])
    np.testing.assert_array_equal(np.isnan(a["lambda_min"]), np.isnan(b_back))
    np.testing.assert_allclose(b_back, a["lambda_min"], rtol=1e-12, atol=1e-15, equal_nan=True)
    np.testing.assert_array_equal(np.rot90(b["wcw"]), a["wcw"])
    np.testing.assert_array_equal(np.rot90(b["wfw"]), a["wfw"])


def test_translation_leaves_the_fields(case1):
    # moving the robot and the points together changes nothing but rounding
    shift = (0.25, -0.5)
    moved = replace(case1, points={k: (x + shift[0], y + shift[1]) for k, (x, y) in case1.points.items()})
    pts = np.random.default_rng(11).uniform(-1, 1, (500, 2))
    a = evaluate(geometry_from_robot(case1), pts[:, 0], pts[:, 1])
    b = evaluate(geometry_from_robot(moved), pts[:, 0] + shift[0], pts[:, 1] + shift[1])
    np.testing.assert_allclose(b["lambda_max"], a["lambda_max"], rtol=1e-9)
    np.testing.assert_allclose(b["ratio"], a["ratio"], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(b["wfw_margin"], a["wfw_margin"], atol=1e-9)
