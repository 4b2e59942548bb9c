"""Design studies: enumeration counted by hand and by brute force, statistics against a plain
sweep, the Pareto front, the study file's errors, the HDF5 file and the CLI."""

from __future__ import annotations

import json
import math
from itertools import permutations, product

import h5py
import numpy as np
import pytest
import yaml
from helpers import CONFIGS, assert_one_error_line, invoke, ok, run_cli, strict_json

from cdprstiff.errors import ResultFileError, RobotFileError
from cdprstiff.kernels.kinematics import geometry_from_robot
from cdprstiff.robot import Cable, Robot, parse_robot
from cdprstiff.run.store import read_study, write_study
from cdprstiff.run.study import (
    OBJECTIVES,
    SUMMARY_KEYS,
    Study,
    cable_shape,
    congruent_designs,
    design_robot,
    design_yaml,
    dominated_by,
    dominates,
    enumerate_designs,
    evaluate_designs,
    family_cables,
    load_study,
    locate,
    objective_matrix,
    pareto_front,
    parse_study,
    route_text,
    run_study,
)
from cdprstiff.run.sweep import run_sweep

FAMILY = CONFIGS / "study_paper_family.yaml"
# Four anchors on the unit circle at 0, 90, 180 and 270 degrees (A0 ... A3), counted by hand below.
SQUARE = {
    "name": "square",
    "anchors": {"circle": {"count": 4, "radius": 1, "phase": 0}},
    "cables": 2,
    "shapes": ["classic"],
    "grid": {"n": 11},
    "cases": [],
}


def study_of(**changes) -> Study:
    """A study from SQUARE with some keys replaced (None removes one), through the validator."""
    data = {**SQUARE, **changes}
    return parse_study(yaml.safe_dump({k: v for k, v in data.items() if v is not None}, sort_keys=False), "<test>")


@pytest.fixture(scope="module")
def family() -> Study:
    return load_study(FAMILY)


@pytest.fixture(scope="module")
def family_designs(family):
    return enumerate_designs(family)


# ---------------------------------------------------------------- counts by hand


@pytest.mark.parametrize(
    ("changes", "count"),
    [
        # 4 single cables, 2 of them as a multiset: 6 pairs + 4 doubled cables
        ({}, 10),
        # y -> -y fixes A0 and A2 and swaps A1, A3: {00} {11,33} {22} {01,03} {02} {12,23} {13}
        ({"mirror": True}, 7),
        # 180 degrees: cable 2 is cable 1 rotated, {A0, A2} or {A1, A3}
        ({"symmetry": 2}, 2),
        ({"symmetry": 2, "mirror": True}, 2),
        # 4 cables, each the one before rotated by 90 degrees: {A0, A1, A2, A3}
        ({"cables": 4, "symmetry": 4}, 1),
        # 4 cables in two 180-degree pairs: {02 02}, {02 13}, {13 13}
        ({"cables": 4, "symmetry": 2}, 3),
        # two-segment: the 6 unordered pairs are the cables; 2 of them as a multiset: 6 + 15
        ({"shapes": ["two-segment"]}, 21),
        # superposed: 4 cables, as for classic
        ({"shapes": [["B", "P", "B", "B", "P"]]}, 10),
        # 4 classic + 4 superposed cables: C(8 + 1, 2)
        ({"shapes": ["classic", "superposed"]}, 36),
        # three-segment: each of the 4 triples is an isosceles right triangle, 2 side lengths to
        # leave passive: 8 cables; with 180-degree symmetry no cable is fixed: 8 / 2
        ({"shapes": ["three-segment"], "symmetry": 2}, 4),
    ],
)
def test_counts_by_hand(changes, count):
    assert len(enumerate_designs(study_of(**changes))) == count


def test_three_segment_cables_by_hand():
    # square: 4 triples x 3 choices of B = 12 routes, but B at the right angle and B at a
    # 45-degree corner (2 ways) leave passive the diagonal or a side: 2 cables per triple
    assert len(family_cables(study_of(shapes=["three-segment"]))) == 8
    # hexagon: 6 triples (1, 1, 4) x 2 + 12 scalene (1, 2, 3) x 3 + 2 equilateral x 1
    hexagon = study_of(anchors={"circle": {"count": 6}}, shapes=["three-segment"])
    assert len(family_cables(hexagon)) == 6 * 2 + 12 * 3 + 2 * 1


def test_paper_family_count(family, family_designs):
    cables = family_cables(family)
    by_shape = {s: sum(cable_shape(k) == s for k in cables) for s in family.shapes}
    # 12 anchors; 220 triples: 4 equilateral (1 cable each), 48 isosceles (2), 168 scalene (3)
    assert by_shape == {"classic": 12, "two-segment": 66, "three-segment": 4 + 96 + 504, "superposed": 12}
    # orbits of 3 cables under 120 degrees, but for the 4 equilateral {k, k+4, k+8}: 230 + 4
    assert len(family_designs) == 234
    shapes = [d.shape for d in family_designs]
    assert {s: shapes.count(s) for s in family.shapes} == {
        "classic": 4,
        "two-segment": 22,
        "three-segment": 204,
        "superposed": 4,
    }
    # 24 rotations and reflections of the 12-gon group the 234 designs into congruent classes
    assert len(set(congruent_designs(family, family_designs).tolist())) == 38


def _signature(robot: Robot, mirror: bool = False) -> tuple:
    """What the kernels see of a robot, from geometry_from_robot: per cable the active anchors
    with their multiplicity and the passive length, as a multiset; rounded for hashing."""
    g = geometry_from_robot(robot)
    sign = -1.0 if mirror else 1.0
    cables = []
    for i in range(g.n_cables):
        anchors = []
        for k in np.flatnonzero(g.mult[i]):
            point = (round(float(g.anchors[k, 0]), 6) + 0.0, round(sign * float(g.anchors[k, 1]), 6) + 0.0)
            anchors += [point] * int(g.mult[i, k])
        cables.append((tuple(sorted(anchors)), round(float(g.passive[i]), 6)))
    return tuple(sorted(cables))


def _robot(study: Study, routes) -> Robot:
    names = study.anchor_names
    cables = tuple(
        Cable(route=tuple("P" if a < 0 else names[a] for a in r), E=1.0, A=0.001, tmin=0.1, tmax=1.0) for r in routes
    )
    used = {names[a]: study.anchors[a] for r in routes for a in r if a >= 0}
    return Robot("brute", used, cables, (0.0, 0.0), 0.1, study.grid)


def _all_routes(k: int) -> list[tuple[int, ...]]:
    """Every route as written, in the four shapes (anchors distinct but in the superposed one)."""
    return (
        [(a, -1) for a in range(k)]
        + [(a, -1, b) for a, b in permutations(range(k), 2)]
        + [(b, -1, e, m, -1) for b, e, m in permutations(range(k), 3)]
        + [(a, -1, a, a, -1) for a in range(k)]
    )


@pytest.mark.parametrize("mirror", [False, True])
def test_paper_family_count_by_brute_force(mirror):
    # cable 1 any of the 12 + 132 + 1320 + 12 routes as written, cables 2 and 3 its rotations
    # by 120 and 240 degrees (4 steps of 30); designs told apart only by what the kernels see
    study = load_study(FAMILY)
    if mirror:
        study = parse_study(FAMILY.read_text().replace("mirror: false", "mirror: true"), str(FAMILY))
    seen = set()
    for r in _all_routes(12):
        design = [tuple(a if a < 0 else (a + 4 * j) % 12 for a in r) for j in range(3)]
        robot = _robot(study, design)
        sig = _signature(robot)
        seen.add(min(sig, _signature(robot, mirror=True)) if mirror else sig)
    assert len(enumerate_designs(study)) == len(seen)
    # with mirror: true, (234 + the 28 designs that are their own mirror image) / 2
    assert len(seen) == (131 if mirror else 234)


@pytest.mark.parametrize("shapes", [["classic", "two-segment"], ["three-segment"], ["superposed", "classic"]])
def test_small_family_by_brute_force(shapes):
    # no symmetry: every pair of routes as written, as a multiset of what the kernels see
    study = study_of(shapes=shapes)
    allowed = {
        "classic": lambda r: len(r) == 2,
        "two-segment": lambda r: len(r) == 3,
        "three-segment": lambda r: len(r) == 5 and r[0] != r[2],
        "superposed": lambda r: len(r) == 5 and r[0] == r[2],
    }
    routes = [r for r in _all_routes(4) if any(allowed[s](r) for s in shapes)]
    seen = {_signature(_robot(study, pair)) for pair in product(routes, repeat=2)}
    assert len(enumerate_designs(study)) == len(seen)


def test_design_keys_are_distinct_and_routes_have_their_shape(family_designs):
    assert len({d.key for d in family_designs}) == len(family_designs)
    for d in family_designs:
        assert len(d.routes) == 3
        assert {cable_shape(k) for k in d.key} == {d.shape}


# ---------------------------------------------------------------- the paper's cases


def test_paper_cases_are_in_the_family(family, family_designs):
    index = {d.key: i for i, d in enumerate(family_designs)}
    found = {}
    for robot in family.cases:
        i, why = locate(family, robot, index)
        assert i is not None, (robot.name, why)
        found[robot.name] = i
        # the same robot: what the kernels see agrees, whatever the names
        assert _signature(robot) == _signature(design_robot(family, family_designs[i]))
    assert len(set(found.values())) == 6  # six different robots (3 and 6 are congruent, not equal)
    shapes = {name: family_designs[i].shape for name, i in found.items()}
    assert shapes == {
        "case1": "three-segment",
        "case2": "superposed",
        "case3": "classic",
        "case4": "three-segment",
        "case5": "superposed",
        "case6": "classic",
    }
    congruent = congruent_designs(family, family_designs)
    assert congruent[found["case3"]] == congruent[found["case6"]]
    assert congruent[found["case2"]] == congruent[found["case5"]]
    assert congruent[found["case1"]] != congruent[found["case4"]]


def test_isosceles_routes_are_one_cable(family, family_designs):
    # Case 1's cable 1 is [B1=A2, P, E1=A4, M1=A3, P]; [A4, P, A2, A3, P] leaves |A2 A3| = |A4 A3|
    # passive: the same cable, one design
    index = {d.key: i for i, d in enumerate(family_designs)}
    case1 = next(r for r in family.cases if r.name == "case1")
    swapped = parse_robot(
        case1.source.replace("[B1, P, E1, M1, P]", "[E1, P, B1, M1, P]")
        .replace("[B2, P, E2, M2, P]", "[E2, P, B2, M2, P]")
        .replace("[B3, P, E3, M3, P]", "[E3, P, B3, M3, P]")
    )
    assert locate(family, swapped, index) == locate(family, case1, index)


@pytest.mark.parametrize(
    ("change", "why"),
    [
        (("tension: {min: 0.1, max: 1.0}", "tension: {min: 0.1, max: 2.0}"), "tension"),
        (("M1: [0, 1]", "M1: [0, 0.9]"), "not one of the family's anchors"),
        (("  - [B3, P, E3, M3, P]\n", "  - [B3, P, E3, M3, P]\n  - [B3, P]\n"), "4 cables"),
        (("  - [B3, P, E3, M3, P]", "  - [B3, P]"), "symmetry"),
    ],
)
def test_robots_outside_the_family(family, family_designs, change, why):
    index = {d.key: i for i, d in enumerate(family_designs)}
    case1 = next(r for r in family.cases if r.name == "case1")
    assert change[0] in case1.source
    i, reason = locate(family, parse_robot(case1.source.replace(*change)), index)
    assert i is None
    assert why in reason


# ---------------------------------------------------------------- statistics of a design


def test_statistics_equal_a_plain_sweep(family, family_designs, tmp_path):
    # the same kernels and Statistics: the summary of a sweep of the design's robot file is
    # bitwise the study's, including nan means (an equilateral cable three times: no WCW)
    study = family.with_grid(23)
    index = {d.key: i for i, d in enumerate(family_designs)}
    case1 = locate(study, next(r for r in study.cases if r.name == "case1"), index)[0]
    empty = next(i for i, d in enumerate(family_designs) if len(set(d.key)) == 1)
    picks = [0, 5, case1, 100, empty, len(family_designs) - 1]
    summaries = evaluate_designs(study, [family_designs[i] for i in picks], workers=1)
    for i, summary in zip(picks, summaries, strict=True):
        path = tmp_path / f"d{i}.yaml"
        path.write_text(design_yaml(study, family_designs[i], f"d{i}"))
        robot = parse_robot(path.read_text(), str(path))
        direct = geometry_from_robot(design_robot(study, family_designs[i]))
        for name, value in vars(geometry_from_robot(robot)).items():
            assert np.array_equal(value, getattr(direct, name)), (i, name)  # every number written exactly
        plain = run_sweep(robot, tmp_path / f"d{i}.h5", workers=1)
        for key in SUMMARY_KEYS:
            assert plain[key] == summary[key] or (math.isnan(plain[key]) and math.isnan(summary[key])), (i, key)
    assert math.isnan(summaries[picks.index(empty)]["mean_lambda_min"])
    assert summaries[picks.index(empty)]["n_wcw"] == 0


def test_workers_do_not_change_the_summaries(family, family_designs):
    study = family.with_grid(9)
    one = evaluate_designs(study, family_designs, workers=1)
    two = evaluate_designs(study, family_designs, workers=2)
    assert json.dumps(one) == json.dumps(two)  # nan and all, bitwise


def test_progress_counts_points(family, family_designs):
    study = family.with_grid(5)
    calls = []
    evaluate_designs(study, family_designs[:40], workers=1, progress=lambda done, total: calls.append((done, total)))
    assert calls[0] == (0, 40 * 25)
    assert calls[-1] == (40 * 25, 40 * 25)
    assert [c[0] for c in calls] == sorted(c[0] for c in calls)


# ---------------------------------------------------------------- the Pareto front


def _brute_front(values):
    n = len(values)
    return np.array([not any(dominates(values[j], values[i]) for j in range(n) if j != i) for i in range(n)])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pareto_front_is_non_dominated_and_dominates_the_rest(seed):
    rng = np.random.default_rng(seed)
    values = rng.integers(0, 5, size=(80, 4)).astype(float)  # coarse values: many ties
    values[rng.random(80) < 0.1, :2] = np.nan  # designs with an empty WCW
    front = pareto_front(values)
    assert (front == _brute_front(values)).all()
    f = np.flatnonzero(front)
    assert not any(dominates(values[i], values[j]) for i in f for j in f)
    beaten = dominated_by(values, front)
    for i in np.flatnonzero(~front):
        assert front[beaten[i]]
        assert dominates(values[beaten[i]], values[i])
    assert (beaten[front] == -1).all()


def test_pareto_front_edge_cases():
    assert pareto_front(np.empty((0, 4))).tolist() == []
    assert pareto_front(np.ones((3, 4))).all()  # equal designs do not dominate each other
    nan = np.full((2, 4), np.nan)
    assert pareto_front(nan).all()
    v = np.array([[1.0, 1, 1, 1], [np.nan, np.nan, 0, 0]])
    assert pareto_front(v).tolist() == [True, False]


# ---------------------------------------------------------------- the whole study and its file


@pytest.fixture(scope="module")
def family_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "family.h5"
    study = load_study(FAMILY).with_grid(21)
    result = run_study(study, out, workers=2)
    return study, out, result


@pytest.mark.parametrize(("where", "index"), [("front", 0), ("cases/design", 2), ("designs/mean_lambda_min", 7)])
def test_a_flipped_byte_in_a_study_file_is_one_error_line(family_run, tmp_path, where, index):
    import shutil

    _, out, _ = family_run
    path = tmp_path / "s.h5"
    shutil.copy(out, path)
    with h5py.File(path, "r+") as f:
        ds = f[where]
        at = ds.id.get_offset() + index * ds.dtype.itemsize + ds.dtype.itemsize - 2
    with open(path, "r+b") as fh:  # a high byte: a design number out of range, a mean far off
        fh.seek(at)
        byte = fh.read(1)
        fh.seek(at)
        fh.write(bytes([byte[0] ^ 0x40]))
    result = invoke("study", "--report", path)
    assert_one_error_line(result)
    assert result.output.strip() == f"error: {path}: damaged: its CRC-32 no longer matches; run the study again"
    # a file of before the CRC-32 (none recorded): design numbers out of range are still refused
    with h5py.File(path, "r+") as f:
        del f.attrs["crc32"]
    if where != "designs/mean_lambda_min":
        result = invoke("study", "--report", path)
        assert_one_error_line(result)
        assert f"damaged: {where} holds design numbers outside 0 ... " in result.output


def test_study_file_contents(family_run, family_designs):
    study, out, result = family_run
    data = read_study(out)
    attrs, d = data["attrs"], data["designs"]
    assert attrs["format"] == "cdprstiff.study"
    assert attrs["format_version"] == 1
    assert attrs["study_yaml"] == FAMILY.read_text()
    assert attrs["n_designs"] == len(family_designs) == result["n_designs"]
    assert (attrs["nx"], attrs["ny"], attrs["n_points"]) == (21, 21, 441)
    assert attrs["objectives"] == list(OBJECTIVES)
    assert d["routes"].shape == (234, 3)
    assert d["routes"][0].tolist() == [route_text(study, r) for r in family_designs[0].routes]
    values = objective_matrix([{k: d[k][i] for k in OBJECTIVES} for i in range(234)])
    front = d["pareto"].astype(bool)
    assert (front == pareto_front(values)).all()
    assert sorted(data["front"].tolist()) == np.flatnonzero(front).tolist()
    stiff = values[data["front"], 0]
    assert (np.diff(stiff) <= 0).all()  # stiffest first
    for i in np.flatnonzero(~front):
        assert front[d["dominated_by"][i]]
        assert dominates(values[d["dominated_by"][i]], values[i])
    assert sorted(c for c in d["case"].tolist() if c) == [f"case{i}" for i in range(1, 7)]
    assert data["cases"]["name"].tolist() == [f"case{i}" for i in range(1, 7)]
    assert (data["cases"]["design"] >= 0).all()
    assert not list(out.parent.glob("*.partial"))
    with h5py.File(out) as f:
        assert f["designs/mean_lambda_min"].attrs["units"] == "N/m"


def test_study_summaries_match_a_direct_evaluation(family_run, family_designs):
    study, out, _ = family_run
    d = read_study(out)["designs"]
    direct = evaluate_designs(study, family_designs[:12], workers=1)
    for i, s in enumerate(direct):
        for key in SUMMARY_KEYS:
            assert d[key][i] == s[key] or (math.isnan(d[key][i]) and math.isnan(s[key]))


def test_failed_write_leaves_no_file(tmp_path):
    out = tmp_path / "s.h5"
    with pytest.raises(TypeError):
        write_study(out, {"bad": object()}, np.zeros((2, 2)), ["A0", "A1"], {}, np.array([0]), {})
    assert list(tmp_path.iterdir()) == []


def test_read_study_of_a_sweep(tmp_path, case1):
    run_sweep(case1.with_grid(n=5), tmp_path / "sweep.h5")
    with pytest.raises(ResultFileError, match="a sweep result, not a study"):
        read_study(tmp_path / "sweep.h5")


# ---------------------------------------------------------------- the study file's errors

BAD = {
    "unknown key": ({"symetry": 2}, "symetry", "did you mean 'symmetry'"),
    "missing anchors": ({"anchors": None}, "anchors", "required"),
    "cables too few": ({"cables": 1}, "cables", "at least 2"),
    "cables not a number": ({"cables": "three"}, "cables", "integer"),
    "symmetry off the anchors": ({"symmetry": 3, "cables": 3}, "symmetry", "does not map them onto themselves"),
    "cables not in groups": ({"cables": 3, "symmetry": 2}, "symmetry", "multiple of the order"),
    "symmetry zero": ({"symmetry": 0}, "symmetry", ">= 1"),
    "unknown shape": ({"shapes": ["classic", "three-segmnet"]}, "shapes[1]", "did you mean 'three-segment'"),
    "unknown pattern": ({"shapes": [["B", "P", "E", "P"]]}, "shapes[0]", "unknown route shape"),
    "shape twice": ({"shapes": ["classic", ["B", "P"]]}, "shapes[1]", "twice"),
    "mirror not symmetric": (
        {"mirror": True, "anchors": {"circle": {"count": 4, "phase": 0.1}}},
        "mirror",
        "not symmetric about the x axis",
    ),
    "mirror not a bool": ({"mirror": "yes please"}, "mirror", "true or false"),
    "one anchor": ({"anchors": {"circle": {"count": 1}}}, "anchors.circle.count", "at least 2"),
    "no anchors, a mapping": ({"anchors": {}}, "anchors", "at least 2 anchors are needed, got 0"),
    "no anchors, a list": ({"anchors": []}, "anchors", "at least 2 anchors are needed, got 0"),
    "one anchor listed": ({"anchors": [[1, 0]]}, "anchors", "at least 2 anchors are needed, got 1"),
    "radius": ({"anchors": {"circle": {"count": 4, "radius": 0}}}, "anchors.circle.radius", "> 0"),
    "circle key": ({"anchors": {"circle": {"count": 4, "radios": 1}}}, "anchors.circle.radios", "radius"),
    "same anchor twice": ({"anchors": [[1, 0], [0, 1], [1.0, 0.0]]}, "anchors", "A0 and A2 are the same point"),
    "anchor not a pair": (
        {"anchors": [[1, 0], [0, 1, 2]]},
        "anchors[1]",
        "3 coordinates where the other anchors have 2",
    ),
    "anchor named P": ({"anchors": {"P": [1, 0], "B": [0, 1]}}, "anchors.P", "not P"),
    "bad expression": ({"anchors": [["cos(", 0], [0, 1]]}, "anchors[0][0]", "cannot parse"),
    "too many designs": ({"max_designs": 5}, "max_designs", "10 designs"),
    "no route fits": ({"anchors": [[1, 0], [0, 1]], "shapes": ["three-segment"]}, "shapes", "no route"),
    "tension": ({"tension": {"min": 2, "max": 1}}, "tension", "min < max"),
    "grid": ({"grid": {"n": 1}}, "grid.n", "at least 2"),
    "unknown case": ({"cases": ["case9"]}, "cases[0]", "case9"),
    "name": ({"name": "a b"}, "name", "letters"),
}


@pytest.mark.parametrize("what", sorted(BAD))
def test_bad_study_file(tmp_path, monkeypatch, what):
    changes, key, message = BAD[what]
    data = {**SQUARE, **changes}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({k: v for k, v in data.items() if v is not None}, sort_keys=False))
    monkeypatch.chdir(tmp_path)
    result = invoke("study", path, "-o", tmp_path / "out.h5", "-q")
    assert_one_error_line(result)
    assert result.stdout == ""
    assert result.stderr.startswith(f"error: {path}: {key}: "), result.stderr
    assert message in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]
    with pytest.raises(RobotFileError) as err:
        load_study(path)
    assert err.value.key == key


def test_an_integer_of_5000_digits_is_one_error_line(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(f"name: s\nanchors: [[1, 0], [0, 1], [-1, {'9' * 5000}]]\ncables: 2\n")
    result = invoke("study", path, "-o", tmp_path / "out.h5", "-q")
    assert_one_error_line(result)
    assert result.stderr == f"error: {path}: anchors[2][1]: an integer of 5000 digits is too large (line 2)\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


def test_yaml_errors_name_the_line(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("name: s\nanchors: [[1, 0], [0, 1]]\ncables: 2\ncables: 3\n")
    with pytest.raises(RobotFileError, match=r"s\.yaml: cables: duplicate key \(line 4\)"):
        load_study(path)
    path.write_text("name: s\nanchors: [[1, 0], [0, 1]\n")
    with pytest.raises(RobotFileError, match="YAML syntax error"):
        load_study(path)
    with pytest.raises(RobotFileError, match="no such file"):
        load_study(tmp_path / "missing.yaml")


def test_defaults():
    s = parse_study("name: s\nanchors: [[1, 0], [0, 1], [-1, 0]]\ncables: 2\ncases: []\n")
    assert s.shapes == ("classic", "two-segment", "three-segment", "superposed")
    assert (s.symmetry, s.mirror) == (1, False)
    assert (s.grid.nx, s.grid.ny) == (101, 101)  # coarse: a study is many sweeps
    assert (s.E, s.A, s.tmin, s.tmax, s.force_radius) == (1.0, 0.001, 0.1, 1.0, 0.1)
    assert s.anchor_names == ("A0", "A1", "A2")
    named = parse_study("name: s\nanchors: {B: [1, 0], C: [0, 1]}\ncables: 2\ncases: []\n")
    assert named.anchor_names == ("B", "C")
    assert [c.name for c in load_study(FAMILY).cases] == [f"case{i}" for i in range(1, 7)]


# ---------------------------------------------------------------- the command line


def test_cli_study_report_and_plot(tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    out = tmp_path / "fam.h5"
    result = ok("study", FAMILY, "--n", 11, "-o", out, "--workers", 1)
    assert "234 designs on 11 x 11 points" in result.stdout
    assert "case1 = design" in result.stdout
    assert out.exists()
    report = ok("study", "--report", out)
    assert "Pareto front" in report.stdout
    assert "Reference cases:" in report.stdout
    for i in range(1, 7):
        assert f"case{i}" in report.stdout
    assert "on the front" in report.stdout or "dominated by design" in report.stdout
    as_json = strict_json(ok("study", "--report", out, "--format", "json").stdout)
    assert len(as_json["front"]) == read_study(out)["attrs"]["n_front"]
    assert [c["case"] for c in as_json["cases"]] == [f"case{i}" for i in range(1, 7)]
    csv_lines = ok("study", "--report", out, "--format", "csv").stdout.strip().splitlines()
    assert csv_lines[0].startswith("design,shape,routes,mean_lambda_min")
    assert len(csv_lines) == 1 + len(as_json["front"])
    assert ok("study", "--report", out, "--format", "markdown").stdout.count("**") == 4
    png = tmp_path / "front.png"
    ok("study", "--report", out, "--plot", png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob("*.partial"))


def test_cli_default_output(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "sq.yaml"
    path.write_text(yaml.safe_dump(SQUARE))
    assert ok("study", path, "-q", "--workers", 1).stdout == ""
    assert (tmp_path / "results" / "studies" / "square.h5").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((), "give a study file"),
        ((FAMILY, "--report", "x.h5"), "not both"),
        (("--report", "x.h5", "--n", 5), "not for --report"),
        (("--report", "missing.h5"), "missing.h5: no such file"),
        ((FAMILY, "--format", "xml"), "--format"),
        (("no_such_study",), "no bundled study"),
        (("--report", "sweep.h5"), "a sweep result, not a study"),
        (("--report", "fam.h5", "--plot", "x.gif"), "unknown image format"),
    ],
)
def test_cli_usage_errors(tmp_path, monkeypatch, family_run, case1, args, message):
    monkeypatch.chdir(tmp_path)
    run_sweep(case1.with_grid(n=3), tmp_path / "sweep.h5")
    (tmp_path / "fam.h5").write_bytes(family_run[1].read_bytes())
    result = invoke("study", *args)
    assert_one_error_line(result)
    assert message in result.stderr


@pytest.mark.slow
# distributed's own servers leave sockets for the garbage collector
@pytest.mark.filterwarnings("ignore::ResourceWarning")
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_designs_on_a_dask_cluster(family):
    distributed = pytest.importorskip("distributed")
    study = family.with_grid(7)
    designs = enumerate_designs(study)
    local = evaluate_designs(study, designs, workers=1)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=":0"
    ) as cluster:
        remote = evaluate_designs(study, designs, scheduler=cluster.scheduler_address)
    assert json.dumps(remote) == json.dumps(local)


# ---------------------------------------------------------------- families far too large


@pytest.mark.parametrize(
    ("anchors", "shapes"), [(3000, ["classic", "two-segment"]), (3000, None), (100_000, None), (10**9, ["classic"])]
)
def test_a_family_far_too_large_is_refused_at_once(tmp_path, anchors, shapes):
    # main enumerated the cables first: 43 s and 1.8 GB for 3000 anchors, forever for 100000
    import time

    study = {"name": "big", "anchors": {"circle": {"count": anchors}}, "cables": 3}
    if shapes:
        study["shapes"] = shapes
    path = tmp_path / "big.yaml"
    path.write_text(yaml.safe_dump(study))
    t0 = time.monotonic()
    result = run_cli("study", path, "-o", tmp_path / "s.h5", timeout=30)
    assert time.monotonic() - t0 < 10  # a hang guard, not a timing test: the count is arithmetic
    assert result.returncode == 2, result.stderr
    assert result.stderr.startswith(f"error: {path}: max_designs: the family has ")
    assert f"({anchors} anchors), more than 100000" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.yaml"]


def test_the_lower_bound_never_exceeds_the_exact_count():
    from cdprstiff.run.study import Family, design_lower_bound

    for count, cables, symmetry, mirror in [(6, 2, 1, False), (12, 3, 3, False), (8, 4, 2, True), (5, 3, 1, False)]:
        text = yaml.safe_dump(
            {"name": "f", "anchors": {"circle": {"count": count}}, "cables": cables, "symmetry": symmetry}
            | ({"mirror": True} if mirror else {})
            | {"cases": []}
        )
        study = parse_study(text)
        exact = len(enumerate_designs(study))
        bound, _ = design_lower_bound(count, study.shapes, cables, symmetry, mirror)
        assert bound <= exact <= Family(study).count(), (count, cables, symmetry)


# ---------------------------------------------------------------- spatial families (issue 11)

SPATIAL_FAMILY = CONFIGS / "study_spatial_family.yaml"


def test_a_spatial_family_from_circles_at_heights():
    study = load_study(SPATIAL_FAMILY)
    assert study.dim == 3
    assert len(study.anchors) == 8
    assert study.anchors[0] == (1.0, 0.0, 0.0)
    np.testing.assert_allclose(study.anchors[4], (math.cos(math.pi / 4), math.sin(math.pi / 4), 1.5))
    assert study.cases == ()  # the paper's cases are planar: none by default
    assert study.grid.shape == (15, 15, 15)
    # the 90-degree rotation about z maps the floor square onto itself and the top one too
    assert study.rotation == (1, 2, 3, 0, 5, 6, 7, 4)
    designs = enumerate_designs(study)
    assert len(designs) == 55  # 8 classic + 28 two-segment cables: 9 orbits of 4; C(10, 2) pairs


def test_spatial_designs_equal_a_plain_sweep_of_their_robot_file(tmp_path):
    study = load_study(SPATIAL_FAMILY).with_grid(7)
    designs = enumerate_designs(study)
    picks = [0, 9, 25, len(designs) - 1]
    summaries = evaluate_designs(study, [designs[i] for i in picks], workers=2)
    for i, summary in zip(picks, summaries, strict=True):
        path = tmp_path / f"d{i}.yaml"
        path.write_text(design_yaml(study, designs[i], f"d{i}"))
        robot = parse_robot(path.read_text(), str(path))
        assert robot.robot_class == "spatial_point"
        assert robot.grid.shape == (7, 7, 7)
        plain = run_sweep(robot, tmp_path / f"d{i}.h5", workers=1)
        for key in SUMMARY_KEYS:
            assert plain[key] == summary[key] or (math.isnan(plain[key]) and math.isnan(summary[key])), (i, key)
    assert any(s["n_wcw"] > 0 for s in summaries)


def test_a_spatial_study_runs_from_the_cli(tmp_path):
    out = tmp_path / "s.h5"
    result = ok("study", "study_spatial_family", "--n", 5, "-o", out, "-w", 1)
    assert "55 designs on 5 x 5 x 5 points" in result.stdout
    report = ok("study", "--report", out).stdout
    assert "grid 5 x 5 x 5" in report
    data = read_study(out)
    assert data["anchors"].shape == (8, 3)


@pytest.mark.parametrize(
    ("change", "key", "words"),
    [
        (
            {"anchors": {"circles": [{"count": 4, "height": 0}, {"count": 4}]}},
            "anchors",
            "every circle a height",
        ),
        ({"anchors": {"circle": {"count": 4}, "circles": []}}, "anchors", "not both"),
        ({"anchors": [[1, 0, 0], [0, 1]]}, "anchors[1]", "coordinates"),
        ({"cases": ["case1"]}, "cases[0]", "planar point"),
        ({"force": {"center": [0, 0]}}, "force.center", "3 coordinates"),
    ],
)
def test_bad_spatial_study_file(tmp_path, change, key, words):
    data = yaml.safe_load(SPATIAL_FAMILY.read_text())
    data.update(change)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    result = invoke("study", path, "-o", tmp_path / "out.h5", "-q")
    assert_one_error_line(result)
    assert f": {key}: " in result.stderr, result.stderr
    assert words in result.stderr, result.stderr


def test_congruence_in_space_keeps_the_vertical_axis():
    from cdprstiff.run.study import isometries

    study = load_study(SPATIAL_FAMILY)
    perms = isometries(np.array(study.anchors), 1e-9)
    # the square antiprism's symmetries that keep z: 4 rotations and 4 vertical mirrors
    assert len(perms) == 8
    for p in perms:  # floor anchors stay at the floor
        assert set(p[:4]) == {0, 1, 2, 3}


# ---------------------------------------------------------------- converged statistics (issue 14)

SMALL_FAMILY = {
    "name": "small_family",
    "anchors": {"circle": {"count": 6, "radius": 1, "phase": 0}},
    "cables": 3,
    "shapes": ["classic", "two-segment"],
    "symmetry": 3,
    "mirror": False,
    "cable": {"E": 1.0, "A": 0.001},
    "tension": {"min": 0.1, "max": 1.0},
    "force": {"radius": 0.1, "center": [0, 0]},
    "grid": {"x": [-1, 1], "y": [-1, 1], "n": 41},
    "cases": [],
}


def _front_by_loops(values: np.ndarray) -> np.ndarray:
    """The Pareto front (every objective maximised, nan worst) by a plain double loop."""
    v = np.where(np.isnan(values), -np.inf, values)
    front = []
    for i in range(len(v)):
        beaten = any(all(v[j] >= v[i]) and any(v[j] > v[i]) for j in range(len(v)) if j != i)
        front.append(not beaten)
    return np.array(front)


def test_study_converged_ranks_by_converged_statistics(tmp_path):
    from cdprstiff.analysis import integrate_robot

    path = tmp_path / "small.yaml"
    path.write_text(yaml.safe_dump(SMALL_FAMILY, sort_keys=False))
    out = tmp_path / "small.h5"
    result = ok("study", path, "-o", out, "--converged", "--rtol", "1e-2", "-w", "2")
    data = read_study(out)
    d = data["designs"]
    objectives = ("mean_lambda_min", "mean_ratio", "wcw_coverage", "wfw_coverage")
    conv = np.column_stack([d[f"{k}_converged"] for k in objectives])
    errors = np.column_stack([d[f"{k}_error"] for k in objectives])
    some = d["wcw_coverage_converged"] > 0  # a design with an empty WCW has exact zeros (and nan means)
    assert (errors[some] > 0).all()
    assert some.sum() >= 5
    front = d["pareto_converged"].astype(bool)
    assert np.array_equal(front, _front_by_loops(conv))
    changed = np.flatnonzero(front != d["pareto"].astype(bool))
    assert data["attrs"]["n_front_changes"] == changed.size
    assert data["attrs"]["n_front_converged"] == front.sum()
    assert f"{changed.size} front membership" in result.output
    # a design's converged statistics are integrate's for its robot (independent call)
    study = load_study(path)
    robot = design_robot(study, enumerate_designs(study)[0])
    direct = integrate_robot(robot, 1e-2)
    for k in objectives:
        assert d[f"{k}_converged"][0] == pytest.approx(direct.stats[k].value, rel=1e-12)


def test_study_converged_refuses_spatial_families(tmp_path):
    out = tmp_path / "x.h5"
    result = invoke("study", CONFIGS / "study_spatial_family.yaml", "-o", out, "--converged")
    assert_one_error_line(result)
    assert "planar point masses" in result.output
    assert not out.exists()


# ---------------------------------------------------------------- design 0 is a design


TRIANGLE_FAMILY = {
    "name": "tri",
    "anchors": {"circle": {"count": 3, "radius": 1, "phase": 90}},
    "cables": 3,
    "shapes": ["classic", "two-segment"],
    "symmetry": 3,
    "grid": {"n": 11},
}


def test_a_case_that_is_design_0_is_in_the_family(tmp_path):
    # two designs: 0 the classic triangle, 1 its two-segment cables; design 0's own robot file is
    # a reference case (in the family, as design 0), case1 is not (its anchors are not these)
    study_path = tmp_path / "tri.yaml"
    study_path.write_text(yaml.safe_dump({**TRIANGLE_FAMILY, "cases": []}, sort_keys=False))
    study = load_study(study_path)
    designs = enumerate_designs(study)
    assert [cable_shape(designs[0].key[0])] == ["classic"]
    (tmp_path / "d0.yaml").write_text(design_yaml(study, designs[0], name="d0"))
    study_path.write_text(yaml.safe_dump({**TRIANGLE_FAMILY, "cases": ["d0.yaml", "case1"]}, sort_keys=False))
    out = tmp_path / "tri.h5"
    run = ok("study", study_path, "-o", out, "-w", 1).stdout
    assert "d0 = design 0, on the front" in run
    assert "case1 not in the family" in run
    data = read_study(out)
    assert data["cases"]["design"].tolist() == [0, -1]  # -1: not in the family, in the file
    d = data["designs"]
    report = ok("study", "--report", out).stdout
    cases = report.split("Reference cases:\n", 1)[1].splitlines()
    d0 = [ln for ln in cases if ln.startswith("d0 ")]
    assert len(d0) == 1
    cells = d0[0].split()
    assert cells[:5] == ["d0", "0", "on", "the", "front"], d0
    assert cells[5:8] == [f"{d[k][0]:.4g}" for k in ("mean_lambda_min", "mean_lambda_max", "mean_ratio")]
    assert cells[8:] == [f"{100 * d[k][0]:.2f}" for k in ("wcw_coverage", "wfw_coverage")]
    (c1,) = [ln for ln in cases if ln.startswith("case1 ")]
    assert c1.split()[:5] == ["case1", "not", "in", "the", "family:"]
    as_json = strict_json(ok("study", "--report", out, "--format", "json").stdout)
    j0, j1 = as_json["cases"]
    assert (j0["case"], j0["design"], j0["on_front"], j0["dominated_by"]) == ("d0", 0, True, None)
    assert j0["mean_lambda_min"] == d["mean_lambda_min"][0]
    assert (j1["case"], j1["design"]) == ("case1", None)
    assert "on_front" not in j1
    front = {r["design"]: r for r in as_json["front"]}
    assert front[0]["case"] == "d0"
    md = ok("study", "--report", out, "--format", "markdown").stdout
    assert "| d0 | 0 | on the front |" in md


def test_a_study_file_with_format_version_true_is_refused(tmp_path):
    study_path = tmp_path / "tri.yaml"
    study_path.write_text(yaml.safe_dump({**TRIANGLE_FAMILY, "cases": []}, sort_keys=False))
    out = tmp_path / "tri.h5"
    ok("study", study_path, "-o", out, "-w", 1, "-q")
    with h5py.File(out, "r+") as f:
        assert f.attrs["format_version"] == 1
        f.attrs["format_version"] = True  # a bool is an int in Python (True == 1), not format 1
    result = invoke("study", "--report", out)
    assert_one_error_line(result)
    assert "attribute 'format_version' is True, not an integer" in result.output


# ---------------------------------------------------------------- the report has the columns of the family's class


def cli(*args, cwd):
    """``python -m cdprstiff ARGS`` in a subprocess, as a user runs it; exit 0 and no stderr required."""
    import os
    import subprocess
    import sys

    root = str(CONFIGS.parent)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")]))}
    argv = [sys.executable, "-m", "cdprstiff", *map(str, args)]
    proc = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    assert (proc.returncode, proc.stderr) == (0, ""), (args, proc.stderr)
    return proc.stdout


def _header(text: str, first: str) -> list[str]:
    """The column titles of the table whose header line starts with ``first`` (two spaces apart)."""
    line = next(ln for ln in text.splitlines() if ln.startswith(first))
    return [t.strip() for t in line.split("  ") if t.strip()]


@pytest.mark.slow
def test_a_spatial_study_report_has_the_columns_a_spatial_sweep_has(tmp_path):
    cli("study", "study_spatial_family", "--n", 5, "-o", "s.h5", "-w", 1, cwd=tmp_path)
    report = strict_json(cli("study", "--report", "s.h5", "--format", "json", cwd=tmp_path))
    assert report["study"]["nz"] == 5
    assert report["study"]["robot_class"] == "spatial_point"
    best = report["front"][0]
    # the study's means are a sweep's of the design's robot file, as `table` shows them: mid among them
    study = load_study(SPATIAL_FAMILY).with_grid(5)
    (tmp_path / "best.yaml").write_text(design_yaml(study, enumerate_designs(study)[best["design"]], "best"))
    cli("sweep", "best.yaml", "-o", "best.h5", "-w", 1, cwd=tmp_path)
    (swept,) = strict_json(cli("table", "best.h5", "--format", "json", cwd=tmp_path))
    for key in ("mean_lambda_min", "mean_lambda_mid", "mean_lambda_max", "mean_ratio", "wcw_coverage"):
        assert best[key] == swept[key], key
    assert all(math.isfinite(row["mean_lambda_mid"]) for row in report["front"])
    # the text report's statistics are Table 3's columns of that sweep, then the coverages
    table3 = _header(cli("table", "best.h5", cwd=tmp_path), "robot")[4:]
    assert table3 == ["min (N/m)", "mid (N/m)", "max (N/m)", "ratio"]
    text = cli("study", "--report", "s.h5", cwd=tmp_path)
    assert _header(text, "design") == ["design", "shape", *table3, "WCW (%)", "WFW (%)", "case", "routes", "congruent"]
    csv_header = cli("study", "--report", "s.h5", "--format", "csv", cwd=tmp_path).splitlines()[0]
    assert csv_header.startswith("design,shape,routes,mean_lambda_min,mean_lambda_mid,mean_lambda_max,mean_ratio,")
    with h5py.File(tmp_path / "s.h5") as f:
        assert f["designs/mean_lambda_mid"].attrs["units"] == "N/m"


def test_a_planar_study_report_has_the_columns_of_a_planar_sweep(family_run):
    from cdprstiff.views.report import render_study

    _, out, _ = family_run
    data = read_study(out)
    assert "mean_lambda_mid" not in data["designs"]
    assert data["attrs"]["robot_class"] == "planar_point"
    text = render_study(data)
    assert _header(text, "design")[2:9] == ["min (N/m)", "max (N/m)", "ratio", "WCW (%)", "WFW (%)", "case", "routes"]
    study = strict_json(render_study(data, "json"))["study"]
    assert "nz" not in study
    assert study["robot_class"] == "planar_point"


ONE_DESIGN = """\
name: one
anchors: {circle: {count: 3, radius: 1, phase: 0}}
cables: 3
shapes: [classic]
symmetry: 3
cases: []
grid: {x: [-1, 1], y: [-1, 1], n: 5}
"""


def test_a_study_of_one_design_reports_one_design(tmp_path):
    (tmp_path / "one.yaml").write_text(ONE_DESIGN, encoding="utf-8")
    cli("study", "one.yaml", "-o", "one.h5", "-w", 1, cwd=tmp_path)
    for fmt in ("text", "markdown"):
        title = cli("study", "--report", "one.h5", "--format", fmt, cwd=tmp_path).splitlines()[:2]
        assert title[0] == "Study one: 1 design of 3 cables (classic; 120-degree symmetry), grid 5 x 5."
        assert title[1].startswith("Pareto front: 1 design that no other design beats on mean lambda_min")
