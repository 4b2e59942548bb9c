"""The command line through typer's CliRunner: sweep, table, and every bad robot file."""

from __future__ import annotations

import csv
import io
import math

import h5py
import pytest
from helpers import MINIMAL_YAML, assert_one_error_line, invoke, ok, strict_json

from cdprstiff import __version__
from cdprstiff.run.store import read_summary

# the first keys of `table --format json/csv` for a plain sweep, in this order; every other
# root attribute and summary key of the file follows (issue 13: nothing is dropped)
JSON_KEYS = [
    "name",
    "file",
    "robot_class",
    "grid",
    "model",
    "wfw_method",
    "n_points",
    "mean_lambda_min",
    "mean_lambda_max",
    "mean_ratio",
    "wcw_coverage",
    "wfw_coverage",
]
SUMMARY = ["n_wcw", "n_wfw", "cdprstiff_version", "created", "n_cables", "format_version"]
TWO_CABLES = "name: my_robot\npoints: {A: [-1, 0], B: [1, 0]}\ncables: [[A, P], [B, P]]\ngrid: {n: 11}\n"


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Three result files: case1 and case3 (n = 51) and a two-cable robot with an empty WCW."""
    d = tmp_path_factory.mktemp("results")
    ok("sweep", "case1", "--n", 51, "-o", d / "case1.h5", "--workers", 1, "--quiet")
    ok("sweep", "case3", "--n", 51, "-o", d / "case3.h5", "--workers", 1, "--quiet")
    (d / "two.yaml").write_text(TWO_CABLES)
    ok("sweep", d / "two.yaml", "-o", d / "two.h5", "--workers", 1, "--quiet")
    return d


# ---------------------------------------------------------------- sweep


def test_version():
    assert ok("--version").stdout.strip() == f"cdprstiff {__version__}"


def test_sweep_bundled_robot(tmp_path):
    out = tmp_path / "c1.h5"
    result = ok("sweep", "case1", "--n", 51, "-o", out, "--workers", 1)
    assert out.exists()
    assert str(out) in result.stdout
    assert "2601 points" in result.stdout
    assert "WCW" in result.stdout
    assert result.stderr == ""  # not a terminal: no progress display
    s = read_summary(out)
    assert s["name"] == "case1"
    assert s["n_points"] == 2601


def test_sweep_default_output(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ok("sweep", "case1", "--n", 21, "--workers", 1)
    assert (tmp_path / "results" / "case1.h5").exists()
    assert sorted(p.name for p in (tmp_path / "results").iterdir()) == ["case1.h5"]


def test_sweep_robot_file_and_quiet(tmp_path, write_yaml):
    path = write_yaml(MINIMAL_YAML)
    out = tmp_path / "tiny.h5"
    result = ok("sweep", path, "-o", out, "--workers", 2, "--chunk-size", 7, "--quiet")
    assert result.stdout == ""
    assert read_summary(out)["n_points"] == 25  # the file's own grid: n = 5
    with h5py.File(out) as f:
        assert f.attrs["robot_yaml"] == MINIMAL_YAML


def test_sweep_n_overrides_the_file(tmp_path):
    out = tmp_path / "c.h5"
    ok("sweep", "case2", "--n", 7, "-o", out, "--workers", 1, "-q")
    assert read_summary(out)["n_points"] == 49


def test_sweep_unknown_robot_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = invoke("sweep", "case9")
    assert result.exit_code == 2
    assert "case9" in result.stderr
    assert "case1" in result.stderr  # lists the bundled robots
    assert list(tmp_path.iterdir()) == []


def test_sweep_output_is_a_directory(tmp_path):
    result = invoke("sweep", "case1", "--n", 5, "-o", tmp_path, "--workers", 1)
    assert result.exit_code == 2
    assert len(result.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("out", ["", ".", "..", "/", "sub/.."])
def test_sweep_output_without_a_file_name_is_one_line(tmp_path, monkeypatch, out):
    # issue 30: -o "" (or ".") was a ValueError from Path.with_name
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    result = invoke("sweep", "case1", "--n", 5, "-o", out, "--workers", 1, "-q")
    assert_one_error_line(result)
    assert "is a directory, not a file name; give a file name with -o" in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sub"]


def test_sweep_output_under_a_regular_file(tmp_path):
    # the output's parent is a file: a user error, so one line and exit code 2, not a traceback
    (tmp_path / "file").write_text("x")
    result = invoke("sweep", "case1", "--n", 5, "-o", tmp_path / "file" / "out.h5", "--workers", 1)
    assert result.exit_code == 2, (result.exit_code, repr(result.exception))
    assert len(result.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("n", [1, 0])
def test_sweep_grid_too_small(tmp_path, n):
    result = invoke("sweep", "case1", "--n", n, "-o", tmp_path / "x.h5")
    assert result.exit_code == 2
    assert not (tmp_path / "x.h5").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["sweep", "case1", "--n", "-5"], "Invalid value for '--n'"),
        (["sweep", "case1", "--workers", "0"], "Invalid value for '--workers'"),
        (["sweep", "case1", "--chunk-size", "zero"], "Invalid value for '--chunk-size'"),
        (["sweep", "case1", "--bogus"], "No such option: --bogus"),
        (["sweep"], "Missing argument"),
        (["nosuchcommand"], "No such command"),
        (["point", "case1", "0.1"], "Missing argument"),
    ],
)
def test_usage_errors_are_one_error_line(tmp_path, args, message):
    # typer drew these in a box of several lines; the README promises one `error:` line
    result = invoke(*args, *(["-o", tmp_path / "x.h5"] if args[0] == "sweep" and len(args) > 1 else []))
    assert_one_error_line(result)
    assert message in result.output
    assert not any(tmp_path.iterdir())


def test_polygon_has_an_upper_bound(tmp_path):
    # --polygon 10000000 ran for minutes
    result = invoke("sweep", "case1", "--n", 5, "--wfw-method", "lp", "--polygon", 10_000_000, "-o", tmp_path / "p.h5")
    assert_one_error_line(result)
    assert "--polygon: at most 1024 vertices" in result.output
    assert not any(tmp_path.iterdir())


BAD_ROBOTS = {
    "syntax": ("name: tiny\npoints:\n  B1: [0, 1\n  B2: [1, 0]\n", "line 4"),
    "empty": ("", "empty"),
    "misspelt key": (MINIMAL_YAML.replace("cables:", "cabels:"), "cabels"),
    "unknown point": (MINIMAL_YAML.replace("[B1, P]", "[B1, P, B9]"), "cables[0][2]"),
    "no P": (MINIMAL_YAML.replace("[B1, P]", "[B1, B2]"), "cables[0]"),
    "P twice": (MINIMAL_YAML.replace("[B1, P]", "[B1, P, P]"), "cables[0][2]"),
    "one cable": (MINIMAL_YAML.replace("  - [B2, P]\n  - [B3, P]\n", ""), "cables"),
    "three coordinates": (MINIMAL_YAML.replace("B1: [0, 1]", "B1: [0, 1, 2]"), "points.B1"),
    "bad expression": (MINIMAL_YAML.replace("B1: [0, 1]", "B1: [cos(, 1]"), "points.B1[0]"),
    "forbidden name": (MINIMAL_YAML.replace("B1: [0, 1]", "B1: [\"__import__('os')\", 1]"), "points.B1[0]"),
    "exp": (MINIMAL_YAML.replace("B1: [0, 1]", "B1: [exp(1), 1]"), "points.B1[0]"),
    "huge": (MINIMAL_YAML.replace("B1: [0, 1]", "B1: [10**1000, 1]"), "points.B1[0]"),
    "tmin > tmax": (MINIMAL_YAML + "tension: {min: 2, max: 1}\n", "tension"),
    "negative radius": (MINIMAL_YAML + "force: {radius: -1}\n", "force.radius"),
    "E = 0": (MINIMAL_YAML + "cable: {E: 0}\n", "cable.E"),
    "A < 0": (MINIMAL_YAML + "cable: {A: -1}\n", "cable.A"),
    "grid n = 1": (MINIMAL_YAML.replace("grid: {n: 5}", "grid: {n: 1}"), "grid.n"),
    "recursive alias": ("name: tiny\npoints: &x\n  B1: *x\ncables: []\n", "points.B1"),
}


@pytest.mark.parametrize("what", list(BAD_ROBOTS))
def test_bad_robot_file(tmp_path, monkeypatch, write_yaml, what):
    text, key = BAD_ROBOTS[what]
    path = write_yaml(text)
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out.h5"
    for args in (("-o", out), ()):  # with and without an output name
        result = invoke("sweep", path, *args, "--workers", 1)
        assert result.exit_code == 2, result.output
        assert isinstance(result.exception, SystemExit)
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1, result.stderr
        assert str(path) in lines[0]
        assert key in lines[0]
        assert result.stdout == ""
        assert not out.exists()
        assert not (tmp_path / "results").exists()
        assert sorted(p.name for p in tmp_path.iterdir()) == ["robot.yaml"]


def test_missing_robot_file(tmp_path):
    path = tmp_path / "nope.yaml"
    result = invoke("sweep", path, "-o", tmp_path / "x.h5")
    assert result.exit_code == 2
    assert str(path) in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.h5").exists()


LOOP = "a symbolic link loop (too many levels of symbolic links)"


@pytest.mark.parametrize(
    ("args", "name", "why"),
    [
        (["show", "LINK"], "loop", LOOP),  # a name without a suffix: not taken for a bundled robot
        (["show", "LINK"], "loop.yaml", LOOP),
        (["point", "LINK", "0", "0"], "loop.yaml", LOOP),
        (["sweep", "LINK", "-o", "out.h5"], "loop.yaml", LOOP),
        (["study", "LINK", "-o", "out.h5"], "loop.yaml", LOOP),
        (["integrate", "LINK"], "loop.yaml", LOOP),
        (["table", "LINK"], "loop.h5", LOOP),
        (["plot", "LINK"], "loop.h5", LOOP),
        (["study", "--report", "LINK"], "loop.h5", LOOP),
        (["show", "LINK"], "dangling.yaml", "a symbolic link to gone.yaml, which does not exist"),
        (["table", "LINK"], "dangling.h5", "a symbolic link to gone.h5, which does not exist"),
    ],
)
def test_a_symbolic_link_loop_is_not_reported_as_a_missing_file(tmp_path, args, name, why):
    import subprocess
    import sys
    from pathlib import Path

    stem, suffix = name.split(".") if "." in name else (name, "")
    if stem == "loop":
        (tmp_path / name).symlink_to(f"other{suffix and '.' + suffix}")
        (tmp_path / f"other{suffix and '.' + suffix}").symlink_to(name)
    else:
        (tmp_path / name).symlink_to(f"gone.{suffix}")
    before = sorted(p.name for p in tmp_path.iterdir())
    cli = Path(sys.executable).parent / "cdprstiff"
    args = [name if a == "LINK" else a for a in args]
    proc = subprocess.run([str(cli), *args], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == f"error: {name}: {why}\n"
    assert proc.stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == before


# ---------------------------------------------------------------- table


def test_table_text(results):
    out = ok("table", results / "case1.h5", results / "case3.h5", results / "two.h5").stdout
    assert "Table 3" in out
    assert "Table 4" in out
    lines = out.splitlines()
    case1 = [ln for ln in lines if ln.startswith("case1")]
    assert len(case1) == 2  # one row in each table
    s = read_summary(results / "case1.h5")
    assert f"{100 * s['wcw_coverage']:.2f}" in case1[1]
    two = [ln for ln in lines if ln.startswith("my_robot")]
    assert "n/a" in two[0]  # an empty WCW has no means


def test_table_markdown(results):
    out = ok("table", results / "case1.h5", results / "case3.h5", "--format", "markdown").stdout
    rows = [ln for ln in out.splitlines() if ln.startswith("|")]
    assert rows[0].startswith("| robot |")
    assert set(rows[1]) <= set("|-: ")
    assert len(rows) == 2 * 4  # header, rule, two robots; two tables
    assert all(r.endswith("|") for r in rows)


def test_table_csv(results):
    files = [results / "case3.h5", results / "two.h5", results / "case1.h5"]
    out = ok("table", *files, "-f", "csv").stdout
    rows = list(csv.DictReader(io.StringIO(out)))
    assert list(rows[0])[: len(JSON_KEYS)] == JSON_KEYS
    assert set(SUMMARY) <= set(rows[0])
    assert rows[0]["grid"] == "51 51"
    assert [r["name"] for r in rows] == ["case3", "my_robot", "case1"]
    assert rows[1]["mean_lambda_min"] == ""  # undefined for an empty WCW
    s = read_summary(files[2])
    assert float(rows[2]["mean_ratio"]) == s["mean_ratio"]  # full precision
    assert int(rows[2]["n_points"]) == 2601


def test_table_json(results):
    files = [results / "two.h5", results / "case1.h5", results / "case3.h5"]
    rows = strict_json(ok("table", *files, "--format", "json").stdout)
    assert isinstance(rows, list)
    assert [list(r)[: len(JSON_KEYS)] for r in rows] == [JSON_KEYS] * 3  # keys in this order
    assert all(set(SUMMARY) <= set(r) for r in rows)  # and every other key of the file
    assert all(r["wfw_method"] == "exact" and r["robot_class"] == "planar_point" for r in rows)
    assert [r["name"] for r in rows] == ["my_robot", "case1", "case3"]  # argument order
    assert [r["file"] for r in rows] == [str(f) for f in files]
    assert all(r["model"] == "elastic" for r in rows)
    two, case1, _ = rows
    for key in ("mean_lambda_min", "mean_lambda_max", "mean_ratio"):
        assert two[key] is None
    assert two["wcw_coverage"] == 0.0
    assert case1["n_points"] == 2601
    assert isinstance(case1["n_points"], int)
    s = read_summary(files[1])
    for key in JSON_KEYS[6:]:
        assert case1[key] == s[key], key  # fractions, not percent
    assert 0.3 < case1["wcw_coverage"] < 0.45


def test_table_latex(results):
    out = ok("table", results / "case1.h5", results / "two.h5", "--format", "latex").stdout
    assert out.count(r"\begin{tabular}") == 2
    assert out.count(r"\end{tabular}") == 2
    assert r"my\_robot" in out  # _ escaped
    assert r"(\%)" in out
    assert "my_robot" not in out.replace(r"my\_robot", "")


def test_table_default_files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ok("sweep", "case3", "--n", 11, "--workers", 1, "-q")
    ok("sweep", "case1", "--n", 11, "--workers", 1, "-q")
    rows = strict_json(ok("table", "-f", "json").stdout)
    assert [r["name"] for r in rows] == ["case1", "case3"]  # results/*.h5, sorted


def test_table_without_results(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = invoke("table")
    assert result.exit_code == 2
    assert len(result.stderr.strip().splitlines()) == 1


def test_table_missing_file(tmp_path, results):
    path = tmp_path / "missing.h5"
    result = invoke("table", results / "case1.h5", path)
    assert result.exit_code == 2
    assert str(path) in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert result.stdout == ""


def test_table_not_hdf5(tmp_path):
    path = tmp_path / "notes.h5"
    path.write_text("not an HDF5 file")
    result = invoke("table", path)
    assert result.exit_code == 2
    assert str(path) in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_table_hdf5_but_not_a_sweep(tmp_path):
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        f["x"] = [1.0, 2.0]
        f.attrs["format"] = "something.else"
    result = invoke("table", path)
    assert result.exit_code == 2
    assert "cdprstiff" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_table_unknown_format(results):
    result = invoke("table", results / "case1.h5", "--format", "xml")
    assert result.exit_code == 2
    assert "xml" in result.stderr


def test_table_reports_the_sweep_summary(results):
    # what table prints is what the sweep computed: means and coverages straight from the file
    rows = strict_json(ok("table", results / "case1.h5", "-f", "json").stdout)
    with h5py.File(results / "case1.h5") as f:
        attrs = dict(f["summary"].attrs)
    for key in ("mean_lambda_min", "mean_lambda_max", "mean_ratio", "wcw_coverage", "wfw_coverage"):
        assert rows[0][key] == float(attrs[key])
        assert math.isfinite(rows[0][key])
