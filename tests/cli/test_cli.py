"""The command line through typer's CliRunner: sweep, table, and every bad robot file."""

from __future__ import annotations

import ast
import csv
import io
import math
import re
from pathlib import Path

import h5py
import pytest
from helpers import MINIMAL_YAML, assert_one_error_line, invoke, ok, run_cli, strict_json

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

    stem, suffix = name.split(".") if "." in name else (name, "")
    if stem == "loop":
        (tmp_path / name).symlink_to(f"other{suffix and '.' + suffix}")
        (tmp_path / f"other{suffix and '.' + suffix}").symlink_to(name)
    else:
        (tmp_path / name).symlink_to(f"gone.{suffix}")
    before = sorted(p.name for p in tmp_path.iterdir())
    args = [name if a == "LINK" else a for a in args]
    proc = run_cli(*args, cwd=tmp_path)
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


# ---------------------------------------------------------------- one set of conventions


def test_table_without_files_finds_what_paper_wrote(tmp_path, monkeypatch, results):
    # `make paper` writes results/paper/: a bare `table` after it found nothing in results/*.h5
    monkeypatch.chdir(tmp_path)
    (tmp_path / "results" / "paper").mkdir(parents=True)
    for name in ("case1.h5", "case3.h5"):
        (tmp_path / "results" / "paper" / name).write_bytes((results / name).read_bytes())
    rows = strict_json(ok("table", "-f", "json").stdout)
    assert [r["file"] for r in rows] == ["results/paper/case1.h5", "results/paper/case3.h5"]
    # results/*.h5 (what `sweep` writes) first, then results/paper/*.h5, each sorted by name
    (tmp_path / "results" / "two.h5").write_bytes((results / "two.h5").read_bytes())
    rows = strict_json(ok("table", "-f", "json").stdout)
    assert [r["file"] for r in rows] == ["results/two.h5", "results/paper/case1.h5", "results/paper/case3.h5"]


def test_table_without_any_result_names_both_places(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = invoke("table")
    assert_one_error_line(result)
    assert "results/*.h5 and results/paper/*.h5 match nothing" in result.stderr


def _paper(*args):
    return invoke("paper", "--n", 11, "--no-converged", "-q", "-w", 1, *args)


def test_paper_writes_into_o(tmp_path):
    result = _paper("-o", tmp_path / "p")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in (tmp_path / "p").iterdir()) == sorted(
        f"case{i}{suffix}.h5" for i in range(1, 7) for suffix in ("", "_full")
    )
    assert result.stderr == ""
    assert "Table 3" in result.stdout
    assert ok("paper", "--help").stdout.count("--output") == 1


def test_paper_out_is_deprecated_and_still_works(tmp_path):
    result = _paper("--out", tmp_path / "p")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "p" / "case6_full.h5").is_file()
    assert result.stderr.strip() == "note: --out is deprecated; use -o/--output"
    assert not re.search(r"--out\b", ok("paper", "--help").stdout)  # hidden
    both = _paper("--out", tmp_path / "a", "-o", tmp_path / "b")
    assert both.exit_code == 2
    assert "give -o/--output once" in both.stderr
    assert not (tmp_path / "a").exists()
    assert not (tmp_path / "b").exists()


def _one_line(proc) -> str:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: "), proc.stderr
    return lines[0]


@pytest.mark.slow
def test_paper_output_that_cannot_be_used_says_another_directory(tmp_path):
    # issue 30: `paper --out FILE` said "give another path with -o"; paper's -o (formerly --out) is a directory
    (tmp_path / "FILE").write_text("")
    (tmp_path / "dir" / "case1.h5").mkdir(parents=True)
    (tmp_path / "old").mkdir()
    assert run_cli("sweep", "case1", "--n", 5, "-q", "-o", tmp_path / "old" / "case1.h5", cwd=tmp_path).returncode == 0
    for out, says in (
        ("FILE", "FILE: -o names the directory for the result files, and this is not one"),
        ("FILE/sub", "FILE/sub/case1.h5: a parent of it is not a directory"),
        ("dir", "dir/case1.h5: the output exists and is a directory"),
        ("old", "old/case1.h5: exists, made on another grid"),
    ):
        line = _one_line(run_cli("paper", "-o", out, "--n", 11, "-q", "-w", 1, "--no-converged", cwd=tmp_path))
        assert line.startswith(f"error: {says}"), line
        assert line.endswith("give another directory with -o"), line
        assert "another name" not in line
    assert sorted(p.name for p in (tmp_path / "old").iterdir()) == ["case1.h5"]
    assert list((tmp_path / "dir").iterdir()) == [tmp_path / "dir" / "case1.h5"]


def test_plot_f_is_deprecated_and_still_draws_the_field(tmp_path, results):
    new = ok("plot", results / "case1.h5", "--field", "wfw", "-o", tmp_path / "new.png")
    assert new.stderr == ""
    old = ok("plot", results / "case1.h5", "-f", "wfw", "-o", tmp_path / "old.png")
    assert old.stderr.strip() == "note: plot -f is deprecated; use --field"
    assert old.stdout.strip() == str(tmp_path / "old.png")
    assert (tmp_path / "old.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "old.png").stat().st_size == pytest.approx((tmp_path / "new.png").stat().st_size, rel=0.01)
    text = ok("plot", "--help").stdout
    assert not re.search(r"(?<![\w-])-f\b", text)  # -f is --format (table, study): not shown for plot


@pytest.mark.parametrize("command", ["sweep", "paper", "study", "integrate"])
def test_workers_default_to_every_core_in_every_command(command):
    text = " ".join(ok(command, "--help").stdout.replace("\u2502", " ").split())  # the lines of the box joined
    assert "--workers -w W Worker processes (default: all cores; 1 runs in-process;" in text


def test_integrate_workers_default_to_every_core(monkeypatch):
    import cdprstiff.analysis.robots as robots
    from cdprstiff.options import cores

    calls = []
    real = robots.integrate_robot

    def spy(robot, rtol, *, workers, **options):
        calls.append(workers)
        return real(robot, rtol, workers=1, **options)

    monkeypatch.setattr(robots, "integrate_robot", spy)
    ok("integrate", "case3", "--rtol", "1e-2")
    ok("integrate", "case3", "--rtol", "1e-2", "-w", 1)
    assert calls == [cores(), 1]


# ---------------------------------------------------------------- the CLI calls the API only

# the design's layers (Cli -> Api -> Views, Run -> Analysis -> Kernels -> Robot): the CLI never
# imports these parts of the package, only the API, the errors and the options
BELOW_THE_API = ("robot", "kernels", "analysis", "run", "views", "progress")
CLI_MODULES = ("cli.py", "console.py", "cli_help.py", "__main__.py")
CLI_MAY_IMPORT = {"cdprstiff", "cdprstiff.api", "cdprstiff.errors", "cdprstiff.options", "cdprstiff.cli_help"}
CLI_MAY_IMPORT |= {"cdprstiff.cli", "cdprstiff.console"}


def _package_imports(path):
    """(line, module) of every import of cdprstiff in ``path``, relative imports resolved; a name
    imported from a package counts as its module where it is one (``from . import api``)."""
    package = path.parent
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            yield from ((node.lineno, a.name) for a in node.names if a.name.split(".")[0] == "cdprstiff")
        elif isinstance(node, ast.ImportFrom):
            base = "cdprstiff" + (f".{node.module}" if node.module else "") if node.level else node.module or ""
            if base.split(".")[0] != "cdprstiff":
                continue
            for a in node.names:
                name = f"{base}.{a.name}"
                where = package.joinpath(*name.split(".")[1:])
                module = where.with_suffix(".py").is_file() or (where / "__init__.py").is_file()
                yield node.lineno, name if module else base


def test_the_cli_imports_nothing_below_the_api():
    import cdprstiff

    package = Path(cdprstiff.__file__).parent
    for name in CLI_MODULES:
        for line, module in _package_imports(package / name):
            part = module.split(".")[1] if "." in module else ""
            where = f"{name}:{line} imports {module}"
            assert part.removesuffix(".py") not in BELOW_THE_API, f"{where}: the CLI calls the API only"
            assert module in CLI_MAY_IMPORT, where
