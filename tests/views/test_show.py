"""`cdprstiff show` (views.probe, views.show): one robot as text, of every class; its routes,
passive segments and errors."""

from __future__ import annotations

import pytest
from helpers import MINIMAL_YAML, PLANAR_RIGID, assert_one_error_line, invoke, ok, robot_from

from cdprstiff.robot import parse_robot
from cdprstiff.views import probe

# ---------------------------------------------------------------- the planar point mass


def test_show_case4():
    out = ok("show", "case4").output
    for words in (
        "case4: 3-differential cables with distinct segments",
        "ground points [m] (9)",
        "B1 - P - E1 - M1 - P",
        "active:  B1-P, P-E1, M1-P  (3)",
        "passive: E1-M1 1 m",
        "E 1 Pa, A 0.001 m^2, EA 0.001 N, tension 0.1 .. 1 N",
        "force disk: radius 0.1 N around (0, 0) N",
        "grid: x [-1, 1] m, y [-1, 1] m, 401 x 401 = 160801 points",
        "note: E1 = B2 coincide",
    ):
        assert words in out, words


def test_describe_robot_routes():
    robot = robot_from(
        {
            "name": "routes",
            "points": {"B1": [0, 1], "B2": [-1, -1], "E2": [-1, 1], "B3": [1, -1], "E3": [1, 1]},
            "cables": [
                ["P", "B1"],  # written from P: the winch is B1
                ["E2", "B2", "P"],  # a passive segment first
                {"route": ["B3", "P", "E3"], "E": 3.0, "tension": {"min": 0.2, "max": 2.0}},
            ],
        }
    )
    info = probe.describe_robot(robot)
    c1, c2, c3 = info["cables"]
    assert c1["winch"] == "B1"
    assert c1["passive"] == []
    assert c2["winch"] == "E2"
    assert c2["active"] == [["B2", "P"]]
    assert c2["passive"] == [{"segment": ["E2", "B2"], "length": 2.0, "on_platform": False}]
    assert (c3["E"], c3["EA"], c3["tmin"], c3["tmax"]) == (3.0, 3.0 * 0.001, 0.2, 2.0)
    assert info["coincident"] == []
    text = probe.format_robot(info)
    assert "passive: none" in text
    assert "passive: E2-B2 2 m" in text


def test_show_missing_robot():
    result = invoke("show", "no_such_robot")
    assert_one_error_line(result)
    assert "bundled" in result.output


def test_show_bad_robot_file(write_yaml):
    path = write_yaml(MINIMAL_YAML.replace("[B2, P]", "[B2, P, Q]"))
    result = invoke("show", path)
    assert_one_error_line(result)
    assert "unknown point 'Q'" in result.output


# ---------------------------------------------------------------- every class


@pytest.mark.parametrize(
    ("config", "words"),
    [
        (
            "spatial_point8",
            ["class: spatial point mass", "A1  -2.000000   1.500000   3.000000", "force ball", "z [0.2, 2.8] m"],
        ),
        ("spatial_differential", ["B1 - P - E1 - M1 - P", "41 x 41 x 41 = 68921 points"]),
        (
            "planar_rigid5",
            [
                "class: planar rigid body",
                "platform points, body frame [m] (4)",
                "A1 - B2 - F1 - B1",
                "active:  A1-B2, B2-F1, F1-B1  (3)",
                "moment interval: 0 +- 1 N m",
                "orientation: phi 0 deg",
            ],
        ),
        (
            "spatial_rigid8",
            [
                "class: spatial rigid body",
                "moment ball: radius 2 N m around (0, 0, 0) N m",
                "roll 0, pitch 0, yaw 0 deg",
            ],
        ),
    ],
)
def test_show_prints_every_class(config, words):
    out = ok("show", config).output
    for w in words:
        assert w in out, w


def test_show_a_platform_to_platform_segment():
    assert "- [A2, B2]\n" in PLANAR_RIGID
    robot = parse_robot(PLANAR_RIGID.replace("- [A2, B2]\n", "- [A2, B2, B3, A3]\n"))
    info = probe.describe_robot(robot)
    assert info["cables"][1]["active"] == [["A2", "B2"], ["B3", "A3"]]
    [seg] = info["cables"][1]["passive"]
    assert seg["segment"] == ["B2", "B3"]
    assert seg["on_platform"]
    assert seg["length"] == pytest.approx(0.2)
    assert "B2-B3 0.2 m (on the platform)" in probe.format_robot(info)
