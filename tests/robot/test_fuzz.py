"""Fuzzed robot files through the real `sweep` command (issue 10): exit code 0 or 2, never a
traceback, never an output file after an error, never a NaN mean in a file that exit 0
produced for a robot with a non-empty WCW. Robot files of every class, valid and broken."""

from __future__ import annotations

import math

import pytest
import yaml
from helpers import invoke
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdprstiff.run.store import read_summary

NUMBERS = st.one_of(
    st.floats(min_value=-3, max_value=3, allow_nan=False),
    st.integers(min_value=-3, max_value=3),
    st.sampled_from(
        [
            "cos(pi/3)",
            "sqrt(2)/2",
            "deg(30)",
            "1e308",
            "-1e308",
            "tan(pi/2)",
            "e**700",
            "1e7",
            "1e-300",
            "0",
            "nan",
            "inf",
            "abc",
            "1/0",
            "(-8)**(1/3)",
            "2**10000",
        ]
    ),
    st.floats(allow_nan=True, allow_infinity=True),
    st.none(),
    st.booleans(),
)
GROUND = ["A", "B", "C", "D", "E", "F"]
BODY = ["Q1", "Q2", "Q3", "Q4"]


def vectors(size: int):
    return st.one_of(
        st.lists(NUMBERS, min_size=size, max_size=size),
        st.lists(NUMBERS, min_size=0, max_size=4),  # a wrong length now and then
    )


@st.composite
def valid_robots(draw) -> dict:
    """A valid robot file of any class, as data: enough cables for a WCW now and then."""
    dim = draw(st.sampled_from([2, 3]))
    rigid = draw(st.booleans())
    dof = {(2, False): 2, (3, False): 3, (2, True): 3, (3, True): 6}[dim, rigid]

    # ground points around the grid (on a circle or sphere of radius 2): a WCW is common
    def around(azimuth: int, elevation: int) -> list[float]:
        a, e = math.radians(azimuth), math.radians(elevation)
        v = [2 * math.cos(a) * math.cos(e), 2 * math.sin(a) * math.cos(e), 2 * math.sin(e)]
        return [round(c, 3) for c in v[:dim]]

    grounds = draw(st.lists(st.sampled_from(GROUND), min_size=3, max_size=6, unique=True))
    # spread evenly in azimuth (alternately up and down in space), each a little off
    offset = draw(st.integers(0, 359))
    jitter = st.integers(-25, 25)
    places = [
        (offset + 360 * k // len(grounds) + draw(jitter), (40 if k % 2 else -40) + draw(jitter) if dim == 3 else 0)
        for k in range(len(grounds))
    ]
    data: dict = {"name": "fz", "points": {g: around(*at) for g, at in zip(grounds, places, strict=True)}}
    if rigid:
        small = st.floats(min_value=-0.3, max_value=0.3, allow_nan=False).map(lambda v: round(v, 2))
        bodies = draw(st.lists(st.sampled_from(BODY), min_size=1, max_size=4, unique=True))
        data["platform"] = {b: draw(st.lists(small, min_size=dim, max_size=dim)) for b in bodies}
    moving = list(data.get("platform", {"P": None}))
    routes = []
    for _ in range(draw(st.integers(min_value=dof, max_value=dof + 4))):
        # ground and platform points in turn: every other segment is active
        k = draw(st.integers(min_value=1, max_value=2))
        route = []
        for _ in range(k):
            route += [draw(st.sampled_from(grounds)), draw(st.sampled_from(moving))]
        if draw(st.booleans()):
            route.reverse()  # a route may start at the platform
        routes.append(route)
    data["cables"] = routes
    data["force"] = {"radius": draw(st.sampled_from([0.0, 0.01, 0.1])), "center": [0.0] * dim}
    if rigid:
        data["moment"] = {"radius": draw(st.sampled_from([0.0, 0.01])), "center": [0.0] * (1 if dim == 2 else 3)}
    n = draw(st.integers(min_value=2, max_value=5))
    data["grid"] = {"n": n, "x": [-0.4, 0.4], "y": [-0.4, 0.4], **({"z": [-0.4, 0.4]} if dim == 3 else {})}
    if rigid and dim == 2 and draw(st.booleans()):
        data["grid"].update(phi=[-0.2, 0.2], nphi=draw(st.integers(min_value=2, max_value=3)))
    return data


def _damage(draw, data: dict) -> None:
    """One thing made wrong, in place."""
    kind = draw(st.sampled_from(["number", "route", "key", "name", "limits", "grid", "class", "type"]))
    if kind == "number":
        where = draw(st.sampled_from(["points", "platform", "force", "cable"]))
        if where == "points" or (where == "platform" and "platform" in data):
            table = data[where]
            key = draw(st.sampled_from(sorted(table)))
            table[key] = draw(vectors(len(table[key])))
        elif where == "force":
            data["force"] = {"radius": draw(NUMBERS), "center": draw(vectors(len(data["force"]["center"])))}
        else:
            data["cable"] = {"E": draw(NUMBERS), "A": draw(NUMBERS)}
    elif kind == "route":
        i = draw(st.integers(0, len(data["cables"]) - 1))
        data["cables"][i] = draw(st.lists(st.sampled_from([*GROUND, *BODY, "P", "Z9"]), min_size=0, max_size=5))
    elif kind == "key":
        data[draw(st.sampled_from(["grdi", "moment", "orientation", "platform"]))] = draw(
            st.one_of(NUMBERS, vectors(3))
        )
    elif kind == "name":
        data["name"] = draw(st.sampled_from(["bad name", "", 7, None, "x" * 300]))
    elif kind == "limits":
        data["tension"] = {"min": draw(NUMBERS), "max": draw(NUMBERS)}
    elif kind == "grid":
        data["grid"][draw(st.sampled_from(["n", "nx", "z", "phi", "nphi", "x"]))] = draw(st.one_of(NUMBERS, vectors(2)))
    elif kind == "class":
        data["orientation"] = draw(st.one_of(NUMBERS, vectors(draw(st.integers(0, 4)))))
    else:
        data[draw(st.sampled_from(["points", "cables", "grid", "force"]))] = draw(st.one_of(NUMBERS, vectors(2)))


@st.composite
def robot_files(draw) -> str:
    """A robot file as text: valid about half the time, else with one or two things wrong."""
    data = draw(valid_robots())
    for _ in range(draw(st.sampled_from([0, 0, 1, 2]))):
        _damage(draw, data)
    text = yaml.safe_dump(data, sort_keys=False)
    if draw(st.integers(0, 19)) == 0:  # raw damage: a character dropped or doubled
        i = draw(st.integers(0, len(text) - 1))
        text = text[:i] + text[i + 1 :] if draw(st.booleans()) else text[:i] + text[i] + text[i:]
    return text


@pytest.mark.slow
@settings(
    max_examples=150,
    deadline=None,
    derandomize=True,  # the same files every run: CI stays reproducible
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(text=robot_files())
def test_fuzzed_robot_files(tmp_path, text):
    path = tmp_path / "fuzz.yaml"
    path.write_text(text, encoding="utf-8")
    out = tmp_path / "fuzz.h5"
    for stale in (out, out.with_name(out.name + ".partial"), out.with_suffix(".xdmf")):
        stale.unlink(missing_ok=True)
    result = invoke("sweep", path, "-o", out, "--workers", 1, "--quiet")  # invoke asserts: no traceback
    assert result.exit_code in (0, 2), result.output
    if result.exit_code == 2:
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1, result.stderr
        assert lines[0].startswith("error: "), result.stderr
        assert not out.exists()
        assert not out.with_name(out.name + ".partial").exists()
        return
    summary = read_summary(out)
    if summary["n_wcw"] > 0:
        for key, value in summary.items():
            if key.startswith("mean_"):
                assert math.isfinite(value), (key, value, text)
