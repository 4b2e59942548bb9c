"""Robot files: every bad input of issue 2 gives RobotFileError naming the file and the key, and
the input limits of issue 10 (every limit at its bound and one past it, deep nesting, huge files)."""

from __future__ import annotations

import math

import pytest
from helpers import CASES, MINIMAL_YAML, assert_one_error_line, case, invoke

from cdprstiff.errors import CdprError, RobotFileError
from cdprstiff.robot import load_robot, parse_robot
from cdprstiff.robot.schema import LIMITS


def edit(old: str, new: str, text: str = MINIMAL_YAML) -> str:
    """MINIMAL_YAML with one piece replaced (the piece must be there)."""
    assert old in text, old
    return text.replace(old, new, 1)


def error_of(write_yaml, text: str) -> RobotFileError:
    path = write_yaml(text)
    with pytest.raises(RobotFileError) as info:
        load_robot(path)
    exc = info.value
    assert str(path) in str(exc), "the message must name the file"
    assert "\n" not in str(exc), "one line"
    return exc


def assert_names_key(exc: RobotFileError, key: str) -> None:
    assert exc.key == key, str(exc)
    assert f": {key}: " in str(exc), str(exc)


def test_minimal_file_is_valid(write_yaml):
    robot = load_robot(write_yaml(MINIMAL_YAML))
    assert robot.name == "tiny"
    assert robot.n_cables == 3
    assert robot.points["B2"] == (-1.0, -1.0)
    # defaults are the paper's (Sect. 4): E = 1 Pa, A = 0.001 m^2, 0.1 N <= t <= 1 N, r = 0.1 N
    for cable in robot.cables:
        assert (cable.E, cable.A, cable.tmin, cable.tmax) == (1.0, 0.001, 0.1, 1.0)
    assert robot.force_radius == 0.1
    assert robot.force_center == (0.0, 0.0)
    assert (robot.grid.x, robot.grid.y, robot.grid.nx, robot.grid.ny) == ((-1.0, 1.0), (-1.0, 1.0), 5, 5)


@pytest.mark.parametrize("name", CASES)
def test_paper_cases_load(name):
    robot = case(name)
    assert robot.name == name
    assert robot.n_cables == 3
    assert robot.grid.nx == robot.grid.ny == 401
    # Tables 1 and 2: every ground point of the six cases lies on the unit circle
    assert all(math.isclose(math.hypot(*xy), 1.0, rel_tol=1e-15) for xy in robot.points.values())


def test_case1_points_are_table1(case1):
    pts = case1.points
    # Table 1, Case 1; the expressions evaluate to the same doubles as math does
    assert pts["B1"] == (math.cos(math.pi / 3), math.sin(math.pi / 3))
    assert pts["M2"] == (math.cos(-5 * math.pi / 6), math.sin(-5 * math.pi / 6))
    assert pts["E3"] == (1.0, 0.0)
    assert [c.route for c in case1.cables] == [
        ("B1", "P", "E1", "M1", "P"),
        ("B2", "P", "E2", "M2", "P"),
        ("B3", "P", "E3", "M3", "P"),
    ]


# ---------------------------------------------------------------- file-level problems


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    with pytest.raises(RobotFileError) as info:
        load_robot(path)
    assert str(path) in str(info.value)
    assert "no such file" in str(info.value)


def test_directory_is_not_a_robot_file(tmp_path):
    with pytest.raises(RobotFileError, match="directory"):
        load_robot(tmp_path)


def _cli(*args, cwd):
    """``python -m cdprstiff ARGS`` in a subprocess, as a user runs it."""
    import os
    import subprocess
    import sys

    from helpers import ROOT

    root = str(ROOT)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")]))}
    argv = [sys.executable, "-m", "cdprstiff", *map(str, args)]
    return subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def _hdf5(path, fmt=None, userblock=0):
    import h5py

    with h5py.File(path, "w", userblock_size=userblock) as f:
        if fmt is not None:
            f.attrs["format"] = fmt
    return path


@pytest.mark.slow
def test_a_result_file_given_for_a_robot_file_is_named_so_by_every_command(tmp_path):
    # a real result of `cdprstiff sweep`, given where a robot file is expected
    made = _cli("sweep", "case1", "-o", "case1.h5", "--n", "3", "--workers", "1", cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    want = (
        "error: case1.h5: is an HDF5 result file of `cdprstiff sweep`, not a robot file; "
        "read it with `cdprstiff table` or `cdprstiff plot`\n"
    )
    for args in (("show",), ("point", "0", "0"), ("integrate",), ("sweep", "-o", "out.h5")):
        proc = _cli(args[0], "case1.h5", *args[1:], cwd=tmp_path)
        assert (proc.returncode, proc.stdout, proc.stderr) == (2, "", want), args
    proc = _cli("study", "case1.h5", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: case1.h5: is an HDF5 result file of `cdprstiff sweep`, not a study file;")
    assert not (tmp_path / "out.h5").exists()


def test_a_file_that_is_not_utf8_is_named_not_a_text_robot_file(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: tiny\ndescription: café\n".encode("latin-1"))
    proc = _cli("show", path.name, cwd=tmp_path)
    assert (proc.returncode, proc.stdout) == (2, "")
    assert proc.stderr == "error: latin1.yaml: is not a text (UTF-8) robot file: byte 0xe9 on line 2 is not UTF-8\n"


@pytest.mark.parametrize(
    ("fmt", "userblock", "words"),
    [
        ("cdprstiff.sweep", 0, "is an HDF5 result file of `cdprstiff sweep`, not a robot file; read it with"),
        ("cdprstiff.sweep", 1024, "is an HDF5 result file of `cdprstiff sweep`, not a robot"),  # after a user block
        ("cdprstiff.study", 0, "is an HDF5 study result of `cdprstiff study`, not a robot file; read it with"),
        ("someone.else", 0, "is an HDF5 file, not a robot file"),
        (None, 0, "is an HDF5 file, not a robot file"),
    ],
)
def test_an_hdf5_file_is_named_as_what_it_is(tmp_path, fmt, userblock, words):
    path = _hdf5(tmp_path / "x.h5", fmt, userblock)
    with pytest.raises(RobotFileError) as info:
        load_robot(path)
    assert str(info.value).startswith(f"{path}: {words}"), str(info.value)
    assert "codec" not in str(info.value)
    assert "\n" not in str(info.value)


def test_a_damaged_or_large_hdf5_file_is_still_named_an_hdf5_file(tmp_path, monkeypatch):
    from cdprstiff.robot import schema

    path = _hdf5(tmp_path / "x.h5", "cdprstiff.sweep")
    damaged = tmp_path / "damaged.h5"
    damaged.write_bytes(path.read_bytes()[:100])
    with pytest.raises(RobotFileError, match="is an HDF5 file, not a robot file"):
        load_robot(damaged)
    monkeypatch.setattr(schema, "READ_LIMIT", 64)  # a result file larger than the read limit
    with pytest.raises(RobotFileError, match="is an HDF5 result file of `cdprstiff sweep`"):
        load_robot(path)


def test_the_result_formats_named_in_robot_are_those_the_result_files_carry():
    from cdprstiff.robot import schema
    from cdprstiff.run.study_store import STUDY_FORMAT
    from cdprstiff.run.sweep_format import FORMAT

    assert (schema.SWEEP_FORMAT, schema.STUDY_FORMAT) == (FORMAT, STUDY_FORMAT)


@pytest.mark.parametrize("text", ["", "\n\n   \n", "# only a comment\n", "---\n"])
def test_empty_file(write_yaml, text):
    exc = error_of(write_yaml, text)
    assert "empty" in str(exc)


@pytest.mark.parametrize(
    ("text", "line"),
    [
        ("name: tiny\npoints:\n  B1: [0, 1\n  B2: [1, 0]\ncables: []\n", 4),  # unclosed [ seen at line 4
        ("name: tiny\n\tpoints: {}\n", 2),  # a tab cannot start a token
        ('name: "tiny\npoints: {}\n', 3),  # unclosed quote, found at the end
        ("name: a\n---\nname: b\n", 2),  # two documents
    ],
)
def test_yaml_syntax_error_names_the_line(write_yaml, text, line):
    exc = error_of(write_yaml, text)
    assert "YAML" in str(exc)
    assert exc.line == line, str(exc)
    assert f"(line {line})" in str(exc)


@pytest.mark.parametrize("text", ["- a\n- b\n", "just text\n", "~\n", "42\n"])
def test_top_level_must_be_a_mapping(write_yaml, text):
    exc = error_of(write_yaml, text)
    assert "mapping" in str(exc)


def test_recursive_alias_is_an_error_not_a_crash(write_yaml):
    # an alias that contains itself; a naive recursive walk never ends
    exc = error_of(write_yaml, "name: tiny\npoints: &x\n  B1: *x\ncables: []\n")
    assert isinstance(exc, RobotFileError)


def test_aliases_to_points_work(write_yaml):
    text = edit("  B3: [1, -1]", "  B3: &c [1, -1]\n  B4: *c")
    robot = load_robot(write_yaml(text))
    assert robot.points["B4"] == robot.points["B3"] == (1.0, -1.0)


# ---------------------------------------------------------------- keys


@pytest.mark.parametrize(
    ("old", "new", "key", "hint"),
    [
        ("cables:", "cabels:", "cabels", "cables"),
        ("grid: {n: 5}", "gird: {n: 5}", "gird", "grid"),
        ("grid: {n: 5}", "grid: {nn: 5}", "grid.nn", "n"),
        ("grid: {n: 5}", "grid: {n: 5}\ncable: {E: 1, AA: 2}", "cable.AA", "A"),
        ("grid: {n: 5}", "grid: {n: 5}\ntension: {mn: 0.1, max: 1}", "tension.mn", "min"),
        ("grid: {n: 5}", "grid: {n: 5}\nforce: {radious: 0.1}", "force.radious", "radius"),
        ("  - [B1, P]", "  - {route: [B1, P], EE: 1}", "cables[0].EE", "E"),
        ("  - [B1, P]", "  - {rout: [B1, P]}", "cables[0].rout", "route"),
    ],
)
def test_unknown_or_misspelt_key(write_yaml, old, new, key, hint):
    exc = error_of(write_yaml, edit(old, new))
    assert_names_key(exc, key)
    assert f"did you mean {hint!r}" in str(exc)


def test_unknown_key_names_its_line(write_yaml):
    exc = error_of(write_yaml, edit("grid: {n: 5}", "grid: {n: 5}\nfroce: {radius: 0.1}"))
    assert exc.line == 11


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("points: {B1: [0, 0]}\ncables: [[B1, P], [B1, P]]\n", "name"),
        ("name: tiny\ncables: [[B1, P], [B1, P]]\n", "points"),
        ("name: tiny\npoints: {B1: [0, 0]}\n", "cables"),
        ("name: tiny\npoints: {B1: [0, 0]}\ncables:\n  - {E: 2}\n  - [B1, P]\n", "cables[0].route"),
    ],
)
def test_required_key_missing(write_yaml, text, key):
    exc = error_of(write_yaml, text)
    assert_names_key(exc, key)
    assert "missing" in str(exc)


@pytest.mark.parametrize("name", ["my robot", "a/b", "", "x.y"])
def test_bad_name(write_yaml, name):
    exc = error_of(write_yaml, edit("name: tiny", f"name: {name!r}"))
    assert_names_key(exc, "name")


def test_duplicate_key_names_the_full_key(write_yaml):
    exc = error_of(write_yaml, edit("  B3: [1, -1]", "  B3: [1, -1]\n  B1: [2, 2]"))
    assert_names_key(exc, "points.B1")
    assert "duplicate" in str(exc)
    assert exc.line == 6


# ---------------------------------------------------------------- routes and cables


@pytest.mark.parametrize(
    ("old", "new", "key", "words"),
    [
        ("  - [B1, P]", "  - [B1, P, B4]", "cables[0][2]", "unknown point 'B4'"),
        ("  - [B2, P]", "  - [B2, P, b1]", "cables[1][2]", "unknown point 'b1'"),  # names are case-sensitive
        ("  - [B1, P]", "  - [B1, B2]", "cables[0]", "never reaches"),
        ("  - [B1, P]", "  - [B1, P, P, B2]", "cables[0][2]", "twice"),
        ("  - [B1, P]", "  - [P, P]", "cables[0][1]", "twice"),
        ("  - [B1, P]", "  - [P]", "cables[0]", "at least two"),
        ("  - [B1, P]", "  - [B1, [P]]", "cables[0]", "route"),
        ("  - [B1, P]", "  - B1 P", "cables[0]", "route"),
        ("  - [B3, P]", "  - route: [B3, P, B5]", "cables[2].route[2]", "unknown point 'B5'"),
    ],
)
def test_bad_route(write_yaml, old, new, key, words):
    exc = error_of(write_yaml, edit(old, new))
    assert_names_key(exc, key)
    assert words in str(exc)


def test_unknown_point_suggests_a_name(write_yaml):
    exc = error_of(write_yaml, edit("  - [B1, P]", "  - [B11, P]"))
    assert "did you mean 'B1'" in str(exc)


@pytest.mark.parametrize("cables", ["cables: [[B1, P]]", "cables: []", "cables: {a: [B1, P]}", "cables: B1"])
def test_fewer_than_two_cables(write_yaml, cables):
    text = edit("cables:\n  - [B1, P]\n  - [B2, P]\n  - [B3, P]", cables)
    exc = error_of(write_yaml, text)
    assert_names_key(exc, "cables")


@pytest.mark.parametrize(
    ("route", "segments"),
    [
        ("[B1, P]", [("B1", "P")]),
        ("[P, B1]", [("P", "B1")]),
        ("[B1, P, B2]", [("B1", "P"), ("P", "B2")]),
        ("[B1, P, B2, B3, P]", [("B1", "P"), ("P", "B2"), ("B2", "B3"), ("B3", "P")]),
        ("[B1, P, B1, B1, P]", [("B1", "P"), ("P", "B1"), ("B1", "B1"), ("B1", "P")]),
        ("[B2, B3, P]", [("B2", "B3"), ("B3", "P")]),
    ],
)
def test_valid_routes(write_yaml, route, segments):
    robot = load_robot(write_yaml(edit("  - [B1, P]", f"  - {route}")))
    assert robot.cables[0].segments() == segments


def test_numeric_point_names_can_be_used_in_routes(write_yaml):
    # points: {1: ...} is a valid name ("letters, digits, _ and -"); a route must reach it too
    text = "name: tiny\npoints:\n  1: [0, 1]\n  2: [-1, -1]\n  3: [1, -1]\ncables: [[1, P], [2, P], [3, P]]\n"
    robot = load_robot(write_yaml(text))
    assert [c.route for c in robot.cables] == [("1", "P"), ("2", "P"), ("3", "P")]


def test_mapping_form_overrides_e_a_and_tension(write_yaml):
    text = edit(
        "  - [B3, P]",
        "  - route: [B3, P]\n    E: 2.0e11\n    A: 1e-6\n    tension: {min: 0.5}\n"
        "  - route: [B3, P, B1]\n    tension: {min: 0, max: 5}",
    )
    text += "cable: {E: 3, A: 0.002}\ntension: {min: 0.2, max: 2}\n"
    robot = load_robot(write_yaml(text))
    plain, over, both = robot.cables[0], robot.cables[2], robot.cables[3]
    assert (plain.E, plain.A, plain.tmin, plain.tmax) == (3.0, 0.002, 0.2, 2.0)
    # unquoted 2.0e11 and 1e-6 are strings to PyYAML (YAML 1.1 wants a signed exponent): the
    # expression evaluator must still read them as numbers
    assert (over.E, over.A, over.tmin, over.tmax) == (2.0e11, 1e-6, 0.5, 2.0)
    assert over.route == ("B3", "P")
    assert (both.E, both.A, both.tmin, both.tmax) == (3.0, 0.002, 0.0, 5.0)


# ---------------------------------------------------------------- points and expressions


@pytest.mark.parametrize(
    ("value", "got"), [("[0]", "got 1 value"), ("[]", "got 0 values"), ("[0, 1, 2, 3]", "got 4 values")]
)
def test_a_point_of_one_coordinate_is_one_value_not_one_values(tmp_path, value, got):
    (tmp_path / "bad.yaml").write_text(edit("  B1: [0, 1]", f"  B1: {value}"), encoding="utf-8")
    proc = _cli("show", "bad.yaml", cwd=tmp_path)
    assert (proc.returncode, proc.stdout) == (2, "")
    assert proc.stderr == f"error: bad.yaml: points.B1: expected 2 coordinates [x, y], {got} (line 3)\n"


@pytest.mark.parametrize("value", ["[0]", "[0, 1, 2]", "[]", "3", "{x: 0, y: 1}", "null"])
def test_point_needs_exactly_two_coordinates(write_yaml, value):
    exc = error_of(write_yaml, edit("  B1: [0, 1]", f"  B1: {value}"))
    assert_names_key(exc, "points.B1")
    assert exc.line == 3


def test_end_effector_is_not_a_ground_point(write_yaml):
    exc = error_of(write_yaml, edit("  B1: [0, 1]", "  B1: [0, 1]\n  P: [0, 0]"))
    assert_names_key(exc, "points.P")


@pytest.mark.parametrize(
    ("expr", "value"),
    [
        ("cos(pi/3)", math.cos(math.pi / 3)),
        ("deg(60)", math.radians(60)),
        ("sqrt(2)/2", math.sqrt(2) / 2),
        ("2.0e5", 2.0e5),  # a string to PyYAML (no sign in the exponent)
        ("'2.0e5'", 2.0e5),
        ("1e-3", 1e-3),
        ("-sin(deg(30))", -math.sin(math.radians(30))),
        ("(1 + 2) * 3 / 4", 2.25),
        ("2**-1", 0.5),
        ("-2**2", -4.0),  # Python precedence: -(2**2)
        ("e", math.e),
        ("tan(pi/4) + +1", math.tan(math.pi / 4) + 1),
        ("7", 7.0),
    ],
)
def test_expressions_evaluate(write_yaml, expr, value):
    robot = load_robot(write_yaml(edit("  B1: [0, 1]", f"  B1: [{expr}, 1]")))
    # the evaluator calls the same math functions: the same double, bit for bit
    assert robot.points["B1"][0] == value


@pytest.mark.parametrize(
    "expr",
    [
        "cos(",
        "1 +",
        "2 3",
        "'cos(pi/3'",
        "__import__('os')",
        "__import__('os').system('touch pwned')",
        "exp(1)",
        "x",
        "os.system('ls')",
        "(1).real",
        "'lambda: 1'",
        "'[1, 2]'",
        "'1 if 1 else 2'",
        "pi()",
        "sqrt",
        "'sin(1, 2)'",
        "sin(x=1)",
        "'\"abc\"'",
        "True",
        "'1 < 2'",
        "1/0",
        "sqrt(-1)",
        "10.0**400",
        "1e308*10",
        "(-1)**0.5",
        "10**1000",  # exact integer arithmetic overflows float conversion
        "(2**9999)**2",
        "sqrt((-8)**(1/3))",  # a complex intermediate handed to a math function
        "sin((-1)**0.5)",
        "'" + "-" * 5000 + "1'",  # deep unary chain: recursion limit in the parser
        "'" + "(" * 300 + "1" + ")" * 300 + "'",
        ".inf",
        ".nan",
        '"1\\0"',  # a NUL character (double-quoted YAML escape): ast.parse raises ValueError
    ],
)
def test_bad_expression(write_yaml, tmp_path, monkeypatch, expr):
    monkeypatch.chdir(tmp_path)
    exc = error_of(write_yaml, edit("  B1: [0, 1]", f"  B1: [{expr}, 1]"))
    assert_names_key(exc, "points.B1[0]")
    assert exc.line == 3
    assert not (tmp_path / "pwned").exists()


@pytest.mark.parametrize("expr", ["'" + "1" * 5000 + "'", "'" + "-" * 5000 + "1'", "'" + "x+" * 3000 + "1'"])
def test_a_long_bad_expression_is_quoted_short(write_yaml, expr):
    exc = error_of(write_yaml, edit("  B1: [0, 1]", f"  B1: [{expr}, 1]"))
    assert_names_key(exc, "points.B1[0]")
    assert len(str(exc)) < 300
    assert "..." in str(exc)


def test_expression_in_a_number_field(write_yaml):
    robot = load_robot(write_yaml(MINIMAL_YAML + "cable: {E: '2e11', A: pi*(0.5e-3)**2}\n"))
    assert robot.cables[0].E == 2e11
    area = math.pi * 0.5e-3**2
    assert area == robot.cables[0].A
    exc = error_of(write_yaml, MINIMAL_YAML + "cable: {E: exp(1)}\n")
    assert_names_key(exc, "cable.E")


# ---------------------------------------------------------------- numbers with limits


@pytest.mark.parametrize(
    ("extra", "key"),
    [
        ("tension: {min: 2, max: 1}", "tension"),
        ("tension: {min: 1, max: 1}", "tension"),
        ("tension: {min: 1.5}", "tension"),  # above the default max of 1 N
        ("tension: {min: -0.1, max: 1}", "tension.min"),
        ("force: {radius: -0.1}", "force.radius"),
        ("force: {center: [0]}", "force.center"),
        ("cable: {E: 0}", "cable.E"),
        ("cable: {E: -1.0}", "cable.E"),
        ("cable: {A: 0}", "cable.A"),
        ("cable: {A: -1e-6}", "cable.A"),
        ("cable: {E: yes}", "cable.E"),
        ("grid: {x: [1, -1]}", "grid.x"),
        ("grid: {y: [0, 0]}", "grid.y"),
        ("grid: {n: 1}", "grid.n"),
        ("grid: {n: 0}", "grid.n"),
        ("grid: {n: -5}", "grid.n"),
        ("grid: {n: 2.5}", "grid.n"),
        ("grid: {nx: 1}", "grid.nx"),
        ("grid: {n: 5, ny: 1}", "grid.ny"),
    ],
)
def test_out_of_range(write_yaml, extra, key):
    text = edit("grid: {n: 5}", extra) if extra.startswith("grid") else MINIMAL_YAML + extra + "\n"
    exc = error_of(write_yaml, text)
    assert_names_key(exc, key)


@pytest.mark.parametrize(
    ("item", "key"),
    [
        ("{route: [B1, P], E: 0}", "cables[0].E"),
        ("{route: [B1, P], A: -1}", "cables[0].A"),
        ("{route: [B1, P], tension: {min: 0.9, max: 0.5}}", "cables[0].tension"),
        ("{route: [B1, P], tension: {min: 2}}", "cables[0].tension"),
    ],
)
def test_per_cable_out_of_range(write_yaml, item, key):
    exc = error_of(write_yaml, edit("  - [B1, P]", f"  - {item}"))
    assert_names_key(exc, key)


def test_zero_radius_and_zero_tmin_are_allowed(write_yaml):
    robot = load_robot(write_yaml(MINIMAL_YAML + "force: {radius: 0}\ntension: {min: 0, max: 1}\n"))
    assert robot.force_radius == 0.0
    assert robot.cables[0].tmin == 0.0


def test_grid_nx_ny(write_yaml):
    robot = load_robot(write_yaml(edit("grid: {n: 5}", "grid: {x: [0, 2], y: [-1, 0], n: 7, ny: 3}")))
    g = robot.grid
    assert (g.nx, g.ny, g.n_points) == (7, 3, 21)
    assert g.xs.tolist() == pytest.approx([0, 1 / 3, 2 / 3, 1, 4 / 3, 5 / 3, 2], abs=1e-15)
    assert g.ys.tolist() == [-1.0, -0.5, 0.0]


def test_with_grid(case1):
    assert (case1.with_grid(n=11).grid.nx, case1.with_grid(n=11).grid.ny) == (11, 11)
    assert case1.with_grid(nx=3).grid.ny == 401
    with pytest.raises(RobotFileError) as info:
        case1.with_grid(n=1)
    assert info.value.key == "--n"
    assert str(case1.path) in str(info.value)


def test_robot_file_error_is_a_cdpr_error():
    exc = RobotFileError("f.yaml", "points.B1", "bad", 3)
    assert isinstance(exc, CdprError)
    assert str(exc) == "f.yaml: points.B1: bad (line 3)"
    assert str(RobotFileError("f.yaml", None, "bad")) == "f.yaml: bad"


def test_parse_robot_keeps_the_source():
    robot = parse_robot(MINIMAL_YAML, "mem.yaml")
    assert robot.source == MINIMAL_YAML
    assert robot.path == "mem.yaml"


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ("cable: {E: 1" + "0" * 400 + "}", "cable.E"),  # an integer too large for a float
        ("grid: {n: 100000000000000000000000}", "grid.n"),
        ("grid: {nx: 1000000000000, ny: 2}", "grid.nx"),
        ("grid: {x: [-1.0e+308, 1.7e+308], n: 5}", "grid.x[0]"),  # beyond LIMITS["coordinate"]
        ("grid: {n: 1" + "0" * 5000 + "}", "grid.n"),  # more digits than Python converts to an int
        ("cable: {E: 2" + "0" * 4300 + "}", "cable.E"),
        ("description: 2024-02-30", "description"),  # a YAML date that does not exist
    ],
)
def test_numbers_too_large_are_errors_not_tracebacks(write_yaml, change, key):
    text = edit("grid: {n: 5}", change) if change.startswith("grid") else MINIMAL_YAML + change + "\n"
    path = write_yaml(text)
    with pytest.raises(RobotFileError) as info:
        load_robot(path)
    assert info.value.key == key


def test_an_integer_of_5000_digits_is_one_error_line(write_yaml):
    path = write_yaml(MINIMAL_YAML.replace("grid: {n: 5}", "grid: {n: " + "1" * 5000 + "}"))
    result = invoke("show", path)
    assert_one_error_line(result)
    assert result.stderr == f"error: {path}: grid.n: an integer of 5000 digits is too large (line 10)\n"


def test_control_characters_are_a_yaml_error(tmp_path):
    path = tmp_path / "nul.yaml"
    path.write_bytes(b"name: a\x00\n")
    with pytest.raises(RobotFileError, match="YAML error") as info:
        load_robot(path)
    assert "\n" not in str(info.value)  # one line


@pytest.mark.parametrize("name", ["007", "12_3", "yes", "on", "null"])
def test_name_is_kept_as_written(write_yaml, name):
    text = MINIMAL_YAML.replace("name: tiny", f"name: {name}")
    assert load_robot(write_yaml(text)).name == name


def test_description_is_kept_as_written(write_yaml):
    text = MINIMAL_YAML.replace("name: tiny", "name: tiny\ndescription: 2020-01-01")
    assert load_robot(write_yaml(text)).description == "2020-01-01"


def test_source_text_is_kept_byte_for_byte(tmp_path):
    path = tmp_path / "crlf.yaml"
    path.write_bytes(MINIMAL_YAML.replace("\n", "\r\n").encode())
    assert load_robot(path).source == MINIMAL_YAML.replace("\n", "\r\n")


def test_with_grid_rejects_a_huge_grid(case1):
    with pytest.raises(RobotFileError, match="at most"):
        case1.with_grid(n=100_000_000_000)


@pytest.mark.parametrize(
    ("grid", "key"),
    [
        ("{x: [0, 5e-324], n: 5}", "x"),  # the spacing rounds to 0
        ("{y: [0, 4.0e-9], n: 5}", "y"),  # 1e-9 m is the least: 4e-9 over 4 steps is just enough, below it not
        ("{x: [1.0e5, 1.0000000001e5], nx: 3}", "x"),  # far from 0: the relative bound, 1e-12 of 1e5 m
    ],
)
def test_a_grid_whose_spacing_underflows_is_refused(write_yaml, grid, key):
    text = MINIMAL_YAML.replace("grid: {n: 5}", f"grid: {grid}")
    if key == "y":  # at the bound it loads; a hair below it does not
        assert load_robot(write_yaml(text)).grid.ny == 5
        text = text.replace("4.0e-9", "3.9e-9")
    if grid.startswith("{x: [1.0e5"):  # 1e-12 of 1e5 m is 1e-7 m: 5e-6 m is fine, 5e-8 m is not
        assert load_robot(write_yaml(text)).grid.nx == 3
        text = text.replace("1.0000000001e5", "1.000000000001e5")
    with pytest.raises(RobotFileError, match=rf"grid\.{key}: the spacing of \d+ points over .* below the least of"):
        load_robot(write_yaml(text))


def test_with_grid_refuses_a_count_whose_spacing_underflows(write_yaml):
    robot = load_robot(write_yaml(MINIMAL_YAML.replace("grid: {n: 5}", "grid: {x: [0, 1.0e-6], n: 5}")))
    assert robot.with_grid(n=1000).grid.nx == 1000  # 1.001e-9 m apart: above the least, 1e-9 m
    with pytest.raises(RobotFileError, match=r"--n: grid\.x: the spacing of 1002 points .* is 9.99e-10 m"):
        robot.with_grid(n=1002)


# ---------------------------------------------------------------- every limit at its bound and one past it

# The rigid body of configs/planar_rigid5.yaml, trimmed: the moment and orientation limits.
RIGID_YAML = """\
name: rigid
points: {A1: [-2, 1.5], A2: [2, 1.5], A3: [2, -1.5], A4: [-2, -1.5]}
platform: {B1: [-0.2, 0.15], B2: [0.2, 0.15], B3: [0.2, -0.15], B4: [-0.2, -0.15]}
cables: [[A1, B1], [A2, B2], [A3, B3], [A4, B4]]
moment: {radius: 1, center: 0}
orientation: 0
grid: {n: 5}
"""


def past(limit: float) -> str:
    """The float next to ``limit`` away from zero, as YAML text (repr is exact)."""
    return repr(math.nextafter(limit, math.copysign(math.inf, limit)))


def below(limit: float) -> str:
    """The float next to ``limit`` towards zero."""
    return repr(math.nextafter(limit, 0.0))


def _limit_cases():
    """(text, old, new at the bound, new one past it, the key named) for every number limit."""

    c, (m_lo, m_hi), (ea_lo, ea_hi) = LIMITS["coordinate"], LIMITS["modulus"], LIMITS["EA"]
    t, f, m, a = LIMITS["tension"], LIMITS["force"], LIMITS["moment"], LIMITS["angle"]
    assert (c, m_lo, m_hi, ea_lo, ea_hi, t, f, m, a) == (1e6, 1e-15, 1e15, 1e-15, 1e15, 1e12, 1e12, 1e12, 1e3)
    hi = lambda x: (repr(x), past(x))  # noqa: E731  an upper bound (in magnitude) and the float beyond it
    lo = lambda x: (repr(x), below(x))  # noqa: E731  a lower bound and the float below it
    table = [  # (text, old, new with {} for the number, (at, beyond), key)
        (MINIMAL_YAML, "B1: [0, 1]", "B1: [{}, 1]", hi(c), "points.B1[0]"),
        (MINIMAL_YAML, "B2: [-1, -1]", "B2: [-1, {}]", hi(-c), "points.B2[1]"),
        (MINIMAL_YAML, "grid: {n: 5}", "grid: {{x: [{}, 1], n: 5}}", hi(-c), "grid.x[0]"),
        (MINIMAL_YAML, "grid: {n: 5}", "grid: {{y: [0, {}], n: 5}}", hi(c), "grid.y[1]"),
        # E and A each within [1e-15, 1e15], E A inside its own range at both
        (MINIMAL_YAML, "grid:", "cable: {{E: {}, A: 1e-15}}\ngrid:", hi(m_hi), "cable.E"),
        (MINIMAL_YAML, "grid:", "cable: {{E: {}, A: 1}}\ngrid:", lo(m_lo), "cable.E"),
        (MINIMAL_YAML, "grid:", "cable: {{A: {}, E: 1e-15}}\ngrid:", hi(m_hi), "cable.A"),
        (MINIMAL_YAML, "grid:", "cable: {{A: {}, E: 1}}\ngrid:", lo(m_lo), "cable.A"),
        (MINIMAL_YAML, "- [B3, P]", "- {{route: [B3, P], E: {}, A: 1e-15}}", hi(m_hi), "cables[2].E"),
        (MINIMAL_YAML, "- [B3, P]", "- {{route: [B3, P], A: {}}}", lo(m_lo), "cables[2].A"),
        # E A within [1e-15, 1e15] N: file-wide and per cable (E at the bound, A = 1 and the float next to it)
        (MINIMAL_YAML, "grid:", f"cable: {{{{E: {ea_hi!r}, A: {{}}}}}}\ngrid:", hi(1.0), "cable"),
        (MINIMAL_YAML, "grid:", f"cable: {{{{E: {ea_lo!r}, A: {{}}}}}}\ngrid:", lo(1.0), "cable"),
        (MINIMAL_YAML, "- [B1, P]", f"- {{{{route: [B1, P], E: {ea_hi!r}, A: {{}}}}}}", hi(1.0), "cables[0]"),
        (MINIMAL_YAML, "- [B2, P]", f"- {{{{route: [B2, P], E: {ea_lo!r}, A: {{}}}}}}", lo(1.0), "cables[1]"),
        (MINIMAL_YAML, "grid:", "tension: {{max: {}}}\ngrid:", hi(t), "tension.max"),
        (MINIMAL_YAML, "- [B1, P]", "- {{route: [B1, P], tension: {{max: {}}}}}", hi(t), "cables[0].tension.max"),
        (MINIMAL_YAML, "grid:", "force: {{radius: {}}}\ngrid:", hi(f), "force.radius"),
        (MINIMAL_YAML, "grid:", "force: {{center: [0, {}]}}\ngrid:", hi(-f), "force.center[1]"),
        (RIGID_YAML, "moment: {radius: 1, center: 0}", "moment: {{radius: {}, center: 0}}", hi(m), "moment.radius"),
        (RIGID_YAML, "moment: {radius: 1, center: 0}", "moment: {{radius: 1, center: {}}}", hi(-m), "moment.center"),
        (RIGID_YAML, "orientation: 0", "orientation: {}", hi(a), "orientation"),
        (RIGID_YAML, "orientation: 0\ngrid: {n: 5}", "grid: {{phi: [{}, 0], nphi: 3}}", hi(-a), "grid.phi[0]"),
    ]
    return [(text, old, new.format(at), new.format(beyond), key) for text, old, new, (at, beyond), key in table]


@pytest.mark.parametrize(("text", "old", "at", "beyond", "key"), _limit_cases())
def test_every_number_limit_at_its_bound_and_one_past_it(write_yaml, text, old, at, beyond, key):
    load_robot(write_yaml(edit(old, at, text)))  # the bound itself is allowed
    exc = error_of(write_yaml, edit(old, beyond, text))
    assert_names_key(exc, key)
    assert "range" in str(exc), str(exc)


def test_per_cable_e_a_overrides_get_the_e_a_range_check(write_yaml):
    # each of E and A within its own range, their product not: E A = 1e20 N and 1e-20 N
    for item, ea in (
        ("{route: [B2, P], E: 1e10, A: 1e10}", "1e+20"),
        ("{route: [B2, P], E: 1e-10, A: 1e-10}", "1e-20"),
    ):
        exc = error_of(write_yaml, edit("  - [B2, P]", f"  - {item}"))
        assert_names_key(exc, "cables[1]")
        assert f"E A = {ea} N is out of range" in str(exc), str(exc)
    # an override of E alone is checked with the file-wide A: 1e13 x 1e3 = 1e16 N
    exc = error_of(
        write_yaml, edit("  - [B3, P]", "  - {route: [B3, P], E: 1e13}", MINIMAL_YAML + "cable: {A: 1000}\n")
    )
    assert_names_key(exc, "cables[2]")


@pytest.mark.parametrize("where", ["[{}]", "{{route: [{}]}}"])
def test_max_route_at_its_bound_and_one_past_it(write_yaml, where):
    from cdprstiff.robot.schema import MAX_ROUTE

    assert MAX_ROUTE == 64

    def route(k: int) -> str:  # B1, P, then a pulley B2 and P in turn: k points
        return where.format(", ".join((["B1"] + ["P", "B2"] * MAX_ROUTE)[:k]))

    robot = load_robot(write_yaml(edit("[B1, P]", route(MAX_ROUTE))))
    assert len(robot.cables[0].route) == MAX_ROUTE
    exc = error_of(write_yaml, edit("[B1, P]", route(MAX_ROUTE + 1)))
    assert exc.key in ("cables[0]", "cables[0].route"), str(exc)
    assert f"a route of {MAX_ROUTE + 1} points; at most {MAX_ROUTE}" in str(exc), str(exc)


def test_yaml_nesting_at_its_bound_and_one_past_it(write_yaml):
    from cdprstiff.robot.schema import MAX_DEPTH

    assert MAX_DEPTH == 32
    # the root mapping is level 0, the description's outermost list level 1
    at = error_of(write_yaml, MINIMAL_YAML + "description: " + "[" * MAX_DEPTH + "]" * MAX_DEPTH + "\n")
    assert "must be text" in str(at), str(at)  # read, then refused for what it is, not its depth
    beyond = error_of(write_yaml, MINIMAL_YAML + "description: " + "[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1) + "\n")
    assert f"nested more than {MAX_DEPTH} levels deep" in str(beyond), str(beyond)


@pytest.mark.parametrize(
    ("grid", "key", "words"),
    [
        ("{nx: 10000000, ny: 2}", None, ""),  # MAX_AXIS points along one axis
        ("{nx: 10000001, ny: 2}", "grid.nx", "at most 10000000 points per axis, got 10000001"),
        ("{n: 2, ny: 10000001}", "grid.ny", "at most 10000000 points per axis"),
        ("{n: 10000001}", "grid.n", "at most 10000000 points per axis"),
        ("{nx: 262144, ny: 262144}", None, ""),  # MAX_POINTS = 2^36 grid points
        ("{nx: 262144, ny: 262145}", "grid", f"at most {2**36} grid points, got 262145 x 262144"),
        ("{n: 262145}", "grid.n", f"at most {2**36} grid points"),
        ("{nx: 2, ny: 2}", None, ""),  # at least 2 points per axis
        ("{nx: 2, ny: 1}", "grid.ny", "at least 2 points per axis, got 1"),
    ],
)
def test_grid_sizes_at_their_bounds_and_one_past_them(write_yaml, grid, key, words):
    from cdprstiff.robot.schema import MAX_AXIS, MAX_POINTS

    assert (MAX_AXIS, MAX_POINTS) == (10_000_000, 2**36)
    text = edit("grid: {n: 5}", f"grid: {grid}")
    if key is None:
        g = load_robot(write_yaml(text)).grid
        assert min(g.nx, g.ny) >= 2
        assert max(g.nx, g.ny) <= MAX_AXIS
        assert g.nx * g.ny <= MAX_POINTS
        return
    exc = error_of(write_yaml, text)
    assert_names_key(exc, key)
    assert words in str(exc), str(exc)


def test_read_limit_at_its_bound_and_one_past_it(tmp_path, monkeypatch):
    from cdprstiff.robot import schema

    assert schema.READ_LIMIT == 16 * 2**20  # the real bound; a file of that size takes seconds to parse
    text = MINIMAL_YAML + "# padding\n"
    monkeypatch.setattr(schema, "READ_LIMIT", len(text.encode()))
    at, beyond = tmp_path / "at.yaml", tmp_path / "beyond.yaml"
    at.write_text(text)
    beyond.write_text(text + "\n")
    assert load_robot(at).source == text
    with pytest.raises(RobotFileError, match="larger than 0 MB: not a robot file"):
        load_robot(beyond)


@pytest.mark.parametrize(
    ("old", "new", "key", "digits"),
    [
        ("grid: {n: 5}", "cable: {E: 0x" + "f" * 5000 + ", A: 1}\ngrid: {n: 5}", "cable.E", 6021),
        ("grid: {n: 5}", "cable: {E: 0b" + "1" * 20000 + ", A: 1}\ngrid: {n: 5}", "cable.E", 6021),
        ("grid: {n: 5}", "grid: {n: 0x" + "f" * 5000 + "}", "grid.n", 6021),
    ],
)
def test_a_huge_hexadecimal_or_binary_integer_is_one_error(write_yaml, old, new, key, digits):
    # int() of a hex or binary text has no digit limit; float() and str() of the result fail
    with pytest.raises(RobotFileError, match=rf"{key}: an integer of {digits} digits is too large|{key}: a number of "):
        load_robot(write_yaml(MINIMAL_YAML.replace(old, new)))


@pytest.mark.parametrize(("key", "value"), [("cable", {"E": 10**5000, "A": 1e-3}), ("grid", {"n": 10**5000})])
def test_a_huge_python_integer_in_a_mapping_is_one_error(key, value):
    import yaml

    import cdprstiff

    data = yaml.safe_load(MINIMAL_YAML)
    data[key] = value
    with pytest.raises(RobotFileError, match=r"an integer of 5001 digits is too large"):
        cdprstiff.load_robot(data)


# ---------------------------------------------------------------- issue 10, items 12 and 13: nesting, ranges, file size


@pytest.mark.parametrize(
    "text",
    [
        "points: " + "[" * 10_000 + "]" * 10_000 + "\n",
        "points: " + "{a: " * 5_000 + "1" + "}" * 5_000 + "\n",
        "name: x\npoints:\n" + "".join("  " * (i + 1) + f"k{i}:\n" for i in range(40)) + "  " * 41 + "v\n",
    ],
    ids=["list 10000 deep", "mapping 5000 deep", "block mapping 40 deep"],
)
def test_deep_nesting_is_one_line(write_yaml, text):
    exc = error_of(write_yaml, text)
    assert "nested" in str(exc) or "deep" in str(exc), str(exc)


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("B1: [0, 1]", "B1: [1e308, 1]", "points.B1[0]"),
        ("B1: [0, 1]", "B1: [tan(pi/2), 1]", "points.B1[0]"),  # 1.6e16
        ("B1: [0, 1]", "B1: [e**700, 1]", "points.B1[0]"),
        ("grid: {n: 5}", "cable: {E: 1e308}\ngrid: {n: 5}", "cable.E"),
        ("grid: {n: 5}", "cable: {A: 1e308}\ngrid: {n: 5}", "cable.A"),
        ("grid: {n: 5}", "cable: {E: 1e-308, A: 1e-308}\ngrid: {n: 5}", "cable.E"),
        ("grid: {n: 5}", "cable: {E: 1e-10, A: 1e-10}\ngrid: {n: 5}", "cable"),  # E A = 1e-20 N
        ("grid: {n: 5}", "cable: {E: 1e14, A: 1e14}\ngrid: {n: 5}", "cable"),  # E A = 1e28 N
        ("grid: {n: 5}", "grid: {x: [-1e308, 1], n: 5}", "grid.x[0]"),
        ("grid: {n: 5}", "grid: {y: [-1, 2e6], n: 5}", "grid.y[1]"),
        ("grid: {n: 5}", "tension: {max: 1e300}\ngrid: {n: 5}", "tension.max"),
        ("grid: {n: 5}", "force: {radius: 1e300}\ngrid: {n: 5}", "force.radius"),
        ("grid: {n: 5}", "force: {center: [1e300, 0]}\ngrid: {n: 5}", "force.center[0]"),
        ("- [B2, P]", "- {route: [B2, P], E: 1e300}", "cables[1].E"),
    ],
)
def test_numbers_outside_the_sensible_range_are_refused(write_yaml, old, new, key):
    exc = error_of(write_yaml, edit(old, new))
    assert exc.key == key, str(exc)
    assert "range" in str(exc), str(exc)


def test_the_limits_leave_real_robots_alone():
    # steel cable, 4 mm: E = 200 GPa, A = 1.26e-5 m^2; a 1 km stadium camera; a 1 mm micro-robot
    for modulus, a, size in ((2e11, 1.26e-5, 1000.0), (1.0, 1e-3, 1.0), (7e10, 1e-8, 1e-3)):
        text = MINIMAL_YAML.replace("grid: {n: 5}", f"cable: {{E: {modulus!r}, A: {a!r}}}\ngrid: {{n: 5}}")
        text = text.replace("[0, 1]", f"[0, {size!r}]")
        robot = parse_robot(text)
        assert modulus == robot.cables[0].E
    assert LIMITS["coordinate"] >= 1e4  # a 10 km cable robot still fits


def test_load_robot_refuses_a_huge_file(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_bytes(b"#" * (17 * 2**20))
    with pytest.raises(RobotFileError, match="larger than"):
        load_robot(path)


@pytest.mark.parametrize("name", ["case1", "planar_rigid5", "spatial_point8", "spatial_rigid8", "spatial_differential"])
def test_replacing_anything_with_what_the_robot_has_gives_the_same_robot(name):
    import cdprstiff

    robot = cdprstiff.load_robot(name)
    for key in ("points", "platform", "cables", "orientation", "grid"):
        assert robot.replace(**{key: getattr(robot, key)}).to_yaml() == robot.to_yaml(), key
    swapped = robot.replace(cables={0: robot.cables[1]})  # a Cable given for one cable
    assert swapped.cables[0] == robot.cables[1]
