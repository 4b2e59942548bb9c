"""Every command of the CLI for every robot class, driven as a user drives it.

Each test runs ``python -m cdprstiff COMMAND ...`` in a subprocess at a small size and checks
what a user would look at: the exit code, that nothing on stderr is a traceback or a warning,
and that the output means something for the robot's class (the class's fields in the table with
finite numbers, the class's stiffness values from ``point``, a PNG from ``plot`` and ``show
--plot``, value +- error lines from ``integrate``, a Pareto front from ``study``). One
sweep per robot, made once for the module, feeds ``table`` and ``plot``.

The robots: one bundled robot per class (``case1``, ``planar_rigid5``, ``spatial_point8``,
``spatial_rigid8``) and ``spatial_differential``, a spatial point mass whose cables run through
differentials. ``study`` sweeps families of point masses (a study file has no platform), so it
runs a planar and a spatial family, also with ``--converged`` (which integrates every design);
``paper`` sweeps the paper's six cases, planar point masses.

What fails today is marked ``xfail(strict=True, raises=KnownFailure)``: the test raises
KnownFailure only when the command fails with exactly the message it fails with today. Once it
works the test XPASSes, which fails the run (strict): remove the entry from KNOWN. Should it
fail in another way, or succeed with output the test does not accept, the test fails outright.

Every command also gets one bad input (a robot file with a misspelt key, or its analogue for the
commands that read no robot file): exit code 2, one ``error:`` line on stderr naming the file and
the key, nothing on stdout, and no file left behind.
"""

from __future__ import annotations

import json
import math
import os
import re
import struct
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from helpers import ROOT

pytestmark = pytest.mark.slow  # 47 subprocesses, about 80 s of CPU time (1 to 3 s each)

TIMEOUT = 300  # s per command; generous, for a loaded machine
DPI = "50"  # small PNGs: the tests look at the file, not at its detail

# The commands of `cdprstiff --help`; test_help_lists_exactly_these_commands keeps this in step.
COMMANDS = ("sweep", "table", "paper", "plot", "show", "point", "study", "integrate")


@dataclass(frozen=True)
class Robot:
    """A bundled robot and what each command should say about its class."""

    name: str
    robot_class: str
    n: int  # --n of its sweep: n x n, or n x n x n points
    pose: tuple[str, ...]  # point's arguments after ROBOT: X Y [Z] [--phi A | --orientation R P Y]
    fields: tuple[str, ...]  # the class's stiffness fields (Table 3's columns, point's values)
    described: str  # what show's "class:" line says

    @property
    def spatial(self) -> bool:
        return self.robot_class.startswith("spatial")

    @property
    def n_points(self) -> int:
        return self.n ** (3 if self.spatial else 2)


ROBOTS = {
    r.name: r
    for r in (
        Robot("case1", "planar_point", 11, ("-0.2", "0.1"), ("lambda_min", "lambda_max", "ratio"), "planar point mass"),
        Robot(
            "planar_rigid5",
            "planar_rigid",
            11,
            ("0.1", "0", "--phi", "deg(5)"),
            ("lambda_min", "lambda_max", "ratio", "rot"),
            "planar rigid body",
        ),
        Robot(
            "spatial_point8",
            "spatial_point",
            5,
            ("0", "0", "1.5"),
            ("lambda_min", "lambda_mid", "lambda_max", "ratio"),
            "spatial point mass",
        ),
        Robot(
            "spatial_differential",
            "spatial_point",
            5,
            ("0", "0", "0.5"),
            ("lambda_min", "lambda_mid", "lambda_max", "ratio"),
            "spatial point mass",
        ),
        Robot(
            "spatial_rigid8",
            "spatial_rigid",
            5,
            ("0", "0", "1", "--orientation", "0", "0", "deg(5)"),
            ("lambda_min", "lambda_mid", "lambda_max", "ratio", "rot_min", "rot_max"),
            "spatial rigid body",
        ),
    )
}

# Table 3's column of each field, and the sweep summary's words for its mean.
COLUMN = {
    "lambda_min": "min (N/m)",
    "lambda_mid": "mid (N/m)",
    "lambda_max": "max (N/m)",
    "ratio": "ratio",
    "rot": "rot (N m/rad)",
    "rot_min": "rot min (N m/rad)",
    "rot_max": "rot max (N m/rad)",
}
SUMMARY = {
    "lambda_min": "mean min",
    "lambda_mid": "mean mid",
    "lambda_max": "mean max",
    "ratio": "mean ratio",
    "rot": "mean rot",
    "rot_min": "mean rot min",
    "rot_max": "mean rot max",
}
TABLE4 = ["robot", "file", "grid", "points", "WCW (%)", "WFW (%)", "WCW ties", "WFW ties"]
TABLE4 += ["WCW area (%)", "WFW area (%)"]

# What fails today: (command, robot) -> the part of the one error line it prints.
KNOWN = {
    ("study --converged", "spatial"): (
        "study --converged: integrate supports planar point masses; this family is spatial"
    ),
}


class KnownFailure(Exception):
    """The command failed exactly as KNOWN says it fails today."""


def robots(command: str, names=ROBOTS) -> list:
    """Every robot (or `names`), as pytest params, those KNOWN to fail with `command` marked xfail(strict)."""
    params = []
    for name in names:
        message = KNOWN.get((command, name))
        marks = ()
        if message is not None:
            reason = f"today `cdprstiff {command}` of {name} exits 2: {message}; remove it from KNOWN once it works"
            marks = pytest.mark.xfail(strict=True, raises=KnownFailure, reason=reason)
        params.append(pytest.param(name, marks=marks, id=name))
    return params


# ---------------------------------------------------------------- running the CLI


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    return env


ENV = _env()


def cli(*args, cwd: Path) -> subprocess.CompletedProcess:
    """`python -m cdprstiff ARGS` in `cwd`, as a user runs it; never a traceback."""
    argv = [sys.executable, "-m", "cdprstiff", *(str(a) for a in args)]
    proc = subprocess.run(argv, cwd=cwd, env=ENV, capture_output=True, text=True, timeout=TIMEOUT)
    shown = f"cdprstiff {' '.join(argv[3:])}"
    assert "Traceback" not in proc.stderr + proc.stdout, f"{shown}: a traceback\n{proc.stderr}"
    proc.shown = shown  # type: ignore[attr-defined]
    return proc


def ok(*args, cwd: Path, known: str | None = None) -> subprocess.CompletedProcess:
    """Run the CLI and require success: exit 0, no error and no warning on stderr.

    When it fails with the message `known` (what it fails with today), raise KnownFailure.
    """
    proc = cli(*args, cwd=cwd)
    if proc.returncode != 0 and known is not None and known in proc.stderr:
        raise KnownFailure(proc.stderr.strip())
    assert proc.returncode == 0, f"{proc.shown}: exit code {proc.returncode}\n{proc.stderr}{proc.stdout}"
    for line in proc.stderr.splitlines():
        assert not line.startswith("error"), f"{proc.shown}: {line}"
        assert "Warning" not in line, f"{proc.shown}: a warning on stderr: {line}"
    return proc


def files_under(path: Path) -> set[Path]:
    return {p.relative_to(path) for p in path.rglob("*")}


def assert_refused(proc: subprocess.CompletedProcess, cwd: Path, before: set[Path], *names: str) -> str:
    """Exit code 2, one `error:` line on stderr naming each of `names`, nothing else, no file made."""
    assert proc.returncode == 2, f"{proc.shown}: exit code {proc.returncode}\n{proc.stderr}{proc.stdout}"
    assert proc.stdout == "", f"{proc.shown}: stdout should be empty: {proc.stdout!r}"
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, f"{proc.shown}: {len(lines)} lines on stderr, one expected:\n{proc.stderr}"
    line = lines[0]
    assert line.startswith("error: "), line
    for name in names:
        assert name in line, f"{proc.shown}: the error does not name {name!r}: {line}"
    assert files_under(cwd) == before, f"{proc.shown}: left {sorted(map(str, files_under(cwd) - before))}"
    return line


def number(text: str) -> float:
    """A finite number as the CLI prints it (a table cell, a value), else an AssertionError."""
    try:
        value = float(text.rstrip("%"))
    except ValueError:
        raise AssertionError(f"not a number: {text!r}") from None
    assert math.isfinite(value), f"not finite: {text!r}"
    return value


def assert_png(path: Path) -> tuple[int, int]:
    """A whole, non-empty PNG file; its width and height in pixels."""
    assert path.is_file(), f"{path} was not written"
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    assert data[12:16] == b"IHDR", f"{path} is not a PNG"
    assert data.endswith(b"IEND\xaeB`\x82"), f"{path} is not a whole PNG"
    width, height = struct.unpack(">II", data[16:24])
    assert min(width, height) >= 100, f"{path}: {width} x {height} pixels"
    assert len(data) > 5000, f"{path}: only {len(data)} bytes"
    return width, height


def text_table(out: str, title: str) -> tuple[list[str], list[list[str]]]:
    """The header and rows of the text table under the line starting with `title`.

    The columns are those of the dashed line under the header (so headers with spaces stay whole).
    """
    lines = out.splitlines()
    start = next((i for i, line in enumerate(lines) if line.startswith(title)), None)
    assert start is not None, f"no {title!r} in\n{out}"
    header, dashes = lines[start + 1], lines[start + 2]
    assert set(dashes) <= {"-", " "}, f"no dashed line under {title!r}'s header:\n{out}"
    spans = [m.span() for m in re.finditer(r"-+", dashes)]
    rows = []
    for line in lines[start + 3 :]:
        if not line.strip():
            break
        rows.append([line[a:b].strip() for a, b in spans])
    # a header cell may be wider than its dashes on either side: cut at the gaps between columns
    cells = [header[a : (spans[i + 1][0] if i + 1 < len(spans) else None)].strip() for i, (a, _) in enumerate(spans)]
    return cells, rows


# ---------------------------------------------------------------- one sweep per robot


@dataclass
class Swept:
    proc: subprocess.CompletedProcess
    path: Path


class Sweeps:
    """The sweep of each robot, made on first use and kept for the module."""

    def __init__(self, root: Path):
        self.root = root
        self.runs: dict[str, Swept] = {}

    def run(self, name: str) -> Swept:
        if name not in self.runs:
            where = self.root / name
            where.mkdir()
            out = where / f"{name}.h5"
            proc = cli("sweep", name, "--n", ROBOTS[name].n, "-o", out.name, "--workers", "1", cwd=where)
            self.runs[name] = Swept(proc, out)
        return self.runs[name]

    def result(self, name: str) -> Path:
        """The result file, for the commands that read one; their test fails if the sweep did."""
        swept = self.run(name)
        if swept.proc.returncode != 0 or not swept.path.is_file():
            pytest.fail(f"no result to read: {swept.proc.shown} failed (see test_sweep):\n{swept.proc.stderr}")
        return swept.path


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory) -> Sweeps:
    return Sweeps(tmp_path_factory.mktemp("sweeps"))


# ---------------------------------------------------------------- the commands


def test_help_lists_exactly_these_commands(tmp_path):
    out = ok("--help", cwd=tmp_path).stdout
    listed = re.findall(r"^[│|]\s+([a-z][a-z_-]*)\s{2,}\S", out, flags=re.MULTILINE)
    assert sorted(listed) == sorted(COMMANDS), f"`cdprstiff --help` lists {listed}: test every one of them here"


@pytest.mark.parametrize("name", robots("sweep"))
def test_sweep(sweeps, name):
    robot = ROBOTS[name]
    swept = sweeps.run(name)
    if swept.proc.returncode != 0 and (message := KNOWN.get(("sweep", name))) and message in swept.proc.stderr:
        raise KnownFailure(swept.proc.stderr.strip())
    assert swept.proc.returncode == 0, f"{swept.proc.shown}: exit {swept.proc.returncode}\n{swept.proc.stderr}"
    assert "Traceback" not in swept.proc.stderr, swept.proc.stderr
    assert "Warning" not in swept.proc.stderr, swept.proc.stderr
    assert swept.path.is_file(), swept.proc.stdout
    assert swept.path.stat().st_size > 0
    made = sorted(p.name for p in swept.path.parent.iterdir())
    sidecar = [swept.path.with_suffix(".xdmf").name] if robot.spatial else []  # ParaView's, for 3-axis grids
    assert made == sorted([swept.path.name, *sidecar]), f"a partial or lock file is left, or no sidecar: {made}"
    # the summary line: "<name>.h5: 121 points, WCW 30.58 %, WFW 25.62 %, ..., mean min 0.00176 N/m, ..."
    summary = swept.proc.stdout.strip().splitlines()[-1]
    assert summary.startswith(f"{swept.path.name}: {robot.n_points} points, WCW "), summary
    for key in ("WCW", "WFW", *(SUMMARY[f] for f in robot.fields)):
        match = re.search(rf"(?:^|, |: ){key} (\S+)", summary)
        assert match, f"the summary has no {key!r}: {summary}"
        number(match.group(1).rstrip(","))
    extra = {"lambda_mid", "rot", "rot_min", "rot_max"} - set(robot.fields)
    for field in extra:
        assert not re.search(rf", {SUMMARY[field]} [-+.0-9]", summary), f"{robot.robot_class} has no {field}: {summary}"


@pytest.mark.parametrize("name", robots("table"))
def test_table(sweeps, name):
    robot = ROBOTS[name]
    path = sweeps.result(name)
    out = ok("table", path.name, cwd=path.parent, known=KNOWN.get(("table", name))).stdout
    grid = " x ".join([str(robot.n)] * (3 if robot.spatial else 2))

    header, rows = text_table(out, "Table 3:")
    assert header == ["robot", "file", "grid", "points", *(COLUMN[f] for f in robot.fields)], out
    assert len(rows) == 1, out
    row = rows[0]
    assert row[:4] == [name, path.name, grid, str(robot.n_points)], out
    values = dict(zip(robot.fields, map(number, row[4:]), strict=True))
    assert 0 < values["ratio"] <= 1, out
    assert 0 < values["lambda_min"] <= values.get("lambda_mid", values["lambda_min"]) <= values["lambda_max"], out

    header, rows = text_table(out, "Table 4:")
    assert header == TABLE4, out
    assert len(rows) == 1, out
    assert rows[0][:4] == [name, path.name, grid, str(robot.n_points)], out
    for cell, value in zip(TABLE4[4:], map(number, rows[0][4:]), strict=True):
        assert 0 <= value <= (100 if "%" in cell else robot.n_points), f"{cell} = {value}\n{out}"


def test_table_of_every_class_at_once(sweeps, tmp_path):
    """One table of the five results, as JSON: every row has its class's means, finite, and no other's."""
    paths = [sweeps.result(name) for name in ROBOTS]
    rows = json.loads(ok("table", *paths, "--format", "json", cwd=tmp_path).stdout)
    assert [row["name"] for row in rows] == list(ROBOTS)
    for row, robot in zip(rows, ROBOTS.values(), strict=True):
        assert row["robot_class"] == robot.robot_class
        assert row["n_points"] == robot.n_points
        for field in robot.fields:
            assert math.isfinite(row[f"mean_{field}"]), (robot.name, field, row)
        for field in set(COLUMN) - set(robot.fields):
            assert row.get(f"mean_{field}") is None, (robot.name, field, row)
        for key in ("wcw_coverage", "wfw_coverage", "wcw_area", "wfw_area"):
            # a fraction of the box; spatial_point8's WCW area is 1.0000000000000007 today
            assert 0 <= row[key] <= 1 + 1e-12, (robot.name, key, row)


@pytest.mark.parametrize("name", robots("plot"))
def test_plot(sweeps, name):
    path = sweeps.result(name)
    png = path.with_name(f"{path.stem}_lambda_min.png")  # the default output, beside the result
    png.unlink(missing_ok=True)
    out = ok("plot", path.name, "--dpi", DPI, cwd=path.parent, known=KNOWN.get(("plot", name))).stdout
    assert png.name in out, f"plot does not say where it drew: {out!r}"
    assert_png(png)


@pytest.mark.parametrize("name", robots("show"))
def test_show(tmp_path, name):
    robot = ROBOTS[name]
    png = tmp_path / f"{name}.png"
    out = ok("show", name, "--plot", png.name, "--dpi", DPI, cwd=tmp_path, known=KNOWN.get(("show", name))).stdout
    lines = out.splitlines()
    assert lines[0].startswith(f"{name}: "), out
    assert f"class: {robot.described} " in out, out
    assert re.search(r"^ground points \[m\] \(\d+\):", out, flags=re.MULTILINE), out
    assert ("platform points, body frame" in out) == robot.robot_class.endswith("rigid"), out
    assert re.search(r"^cables \(\d+\)", out, flags=re.MULTILINE), out
    assert re.search(r"^grid: x \[.*\] m, y \[.*\] m" + (r", z \[.*\] m" if robot.spatial else ""), out, re.M), out
    assert lines[-1] == f"drawn: {png.name}", out
    assert_png(png)


POINT_VALUE = re.compile(r"^(lambda_min|lambda_mid|lambda_max|rot|rot_min|rot_max) (\S+) (N/m|N m/rad) (along|about) ")


@pytest.mark.parametrize("name", robots("point"))
def test_point(tmp_path, name):
    robot = ROBOTS[name]
    out = ok("point", name, *robot.pose, cwd=tmp_path, known=KNOWN.get(("point", name))).stdout
    values = {m.group(1): number(m.group(2)) for m in map(POINT_VALUE.match, out.splitlines()) if m}
    assert sorted(values) == sorted(f for f in robot.fields if f != "ratio"), out
    assert all(v > 0 for v in values.values()), out
    assert values["lambda_min"] <= values.get("lambda_mid", values["lambda_min"]) <= values["lambda_max"], out
    if "rot_min" in values:
        assert values["rot_min"] <= values["rot_max"], out
    ratio = re.search(r"^ratio (\S+)$", out, flags=re.MULTILINE)
    assert ratio, out
    assert number(ratio.group(1)) == pytest.approx(values["lambda_min"] / values["lambda_max"], rel=1e-5), out
    assert re.search(r"^K \[", out, flags=re.MULTILINE), out
    assert "WCW: yes   WFW: yes   capacity margin " in out, out  # every pose above is inside both


INTEGRATE_LINE = re.compile(r"^  (\S.*?)\s{2,}(\S+) \+- (\S+)  \((\S+) relative\)$")
INTEGRATED = (
    "WCW coverage (% of the box)",
    "WFW coverage (% of the box)",
    "mean lambda_min over the WCW (N/m)",
    "mean lambda_max over the WCW (N/m)",
    "mean ratio over the WCW",
)


@pytest.mark.parametrize("name", robots("integrate"))
def test_integrate(tmp_path, name):
    rtol = 0.05
    out = ok("integrate", name, "--rtol", rtol, cwd=tmp_path, known=KNOWN.get(("integrate", name))).stdout
    assert out.startswith(f"{name}: converged statistics over the box x ["), out
    stats = {m.group(1): m.groups()[1:] for m in map(INTEGRATE_LINE.match, out.splitlines()) if m}
    missing = [s for s in INTEGRATED if s not in stats]
    assert not missing, f"integrate prints no {missing}:\n{out}"
    for label, (value, error, relative) in stats.items():
        value, error, relative = number(value), number(error), number(relative)
        assert value > 0, f"{label}: {value} +- {error}\n{out}"
        assert 0 <= error <= rtol * value, f"{label}: {value} +- {error}\n{out}"
        assert relative <= rtol, f"{label}: {relative} relative\n{out}"
    assert re.search(r"^work: \d+ points evaluated", out, flags=re.MULTILINE), out


# Tiny study families: 3 cables on 6 points in the plane (7 designs), 8 classic cables in space.
STUDIES = {
    "planar": """\
name: tiny_planar
anchors: {circle: {count: 6, radius: 1, phase: 0}}
cables: 3
shapes: [classic, two-segment]
symmetry: 3
grid: {x: [-1, 1], y: [-1, 1], n: 11}
""",
    "spatial": """\
name: tiny_spatial
anchors:
  circles:
    - {count: 4, radius: 1, phase: 0, height: 0}
    - {count: 4, radius: 1, phase: deg(45), height: 1.5}
cables: 8
shapes: [classic]
symmetry: 4
force: {radius: 0.05, center: [0, 0, 0]}
grid: {x: [-0.7, 0.7], y: [-0.7, 0.7], z: [0.1, 1.4], n: 5}
""",
}


@pytest.mark.parametrize("family", list(STUDIES))
def test_study_and_its_report(tmp_path, family):
    (tmp_path / "family.yaml").write_text(STUDIES[family], encoding="utf-8")
    out = ok("study", "family.yaml", "-o", "study.h5", "--workers", "1", "--plot", "front.png", cwd=tmp_path).stdout
    match = re.match(r"study\.h5: (\d+) designs on [\d x]+ points, (\d+) on the Pareto front", out)
    assert match, out
    n_designs, n_front = map(int, match.groups())
    assert 1 <= n_front <= n_designs, out
    assert "drawn: front.png" in out, out
    assert_png(tmp_path / "front.png")

    report = json.loads(ok("study", "--report", "study.h5", "--format", "json", cwd=tmp_path).stdout)
    assert report["study"]["n_designs"] == n_designs, report["study"]
    assert report["study"]["n_front"] == n_front, report["study"]
    assert len(report["front"]) == n_front
    for design in report["front"]:
        assert design["routes"], design
        for key in ("mean_lambda_min", "mean_ratio", "wcw_coverage", "wfw_coverage"):
            assert math.isfinite(design[key]), (key, design)


# --converged integrates every design (as integrate does): the smallest families, the loosest tolerance
CONVERGED = {
    "planar": STUDIES["planar"].replace("[classic, two-segment]", "[classic]"),  # 2 designs
    "spatial": STUDIES["spatial"],  # 3 designs
}


@pytest.mark.parametrize("family", robots("study --converged", CONVERGED))
def test_study_converged(tmp_path, family):
    (tmp_path / "family.yaml").write_text(CONVERGED[family], encoding="utf-8")
    args = ("study", "family.yaml", "-o", "study.h5", "--workers", "1", "--converged", "--rtol", "0.05")
    out = ok(*args, cwd=tmp_path, known=KNOWN.get(("study --converged", family))).stdout
    match = re.search(r"^converged statistics \(rtol 0.05\): (\d+) on the Pareto front", out, flags=re.MULTILINE)
    assert match, out
    assert int(match.group(1)) >= 1, out


def test_paper(tmp_path):
    out = ok("paper", "--n", "11", "-o", "paper", "--workers", "1", "--no-converged", "--quiet", cwd=tmp_path).stdout
    cases = [f"case{i}" for i in range(1, 7)]
    expected = sorted([f"{c}.h5" for c in cases] + [f"{c}_full.h5" for c in cases])
    assert sorted(p.name for p in (tmp_path / "paper").iterdir()) == expected
    for title in ("Table 3 (grid 11 x 11)", "Table 4 (grid 11 x 11)", "Table 3 for both models (grid 11 x 11)"):
        start = out.find(title)
        assert start >= 0, f"no {title!r} in\n{out}"
        lines = out[start:].splitlines()
        first = next(i for i, line in enumerate(lines) if line.startswith("case1 "))
        for case, line in zip(cases, lines[first : first + 6], strict=True):
            cells = line.split()
            assert cells[0] == case, f"{title}: {line}"
            number(cells[1])  # the computed value; published values and differences follow


# ---------------------------------------------------------------- one bad input per command

BAD_ROBOT = """\
name: bad
points: {B1: [0, 1], B2: [-1, -1], B3: [1, -1]}
cables: [[B1, P], [B2, P], [B3, P]]
grdi: {n: 5}
"""
BAD_STUDY = """\
name: bad_study
anchors: {circle: {count: 6, radius: 1, phase: 0}}
cables: 3
symmetry: 3
grdi: {n: 5}
"""


@pytest.mark.parametrize(
    ("command", "args"),
    [
        ("sweep", ("bad.yaml", "-o", "out.h5")),
        ("show", ("bad.yaml", "--plot", "out.png")),
        ("point", ("bad.yaml", "0", "0")),
        ("integrate", ("bad.yaml", "--rtol", "0.05")),
    ],
)
def test_a_robot_file_with_a_wrong_key_is_one_error_line(tmp_path, command, args):
    (tmp_path / "bad.yaml").write_text(BAD_ROBOT, encoding="utf-8")
    before = files_under(tmp_path)
    line = assert_refused(cli(command, *args, cwd=tmp_path), tmp_path, before, "bad.yaml", "grdi")
    assert line.startswith("error: bad.yaml: grdi: unknown key"), line


def test_a_study_file_with_a_wrong_key_is_one_error_line(tmp_path):
    (tmp_path / "bad.yaml").write_text(BAD_STUDY, encoding="utf-8")
    before = files_under(tmp_path)
    line = assert_refused(cli("study", "bad.yaml", "-o", "out.h5", cwd=tmp_path), tmp_path, before, "bad.yaml", "grdi")
    assert line.startswith("error: bad.yaml: grdi: unknown key"), line


def test_table_of_a_robot_file_is_one_error_line(tmp_path):
    """table reads results: a robot file given instead is named, not parsed."""
    (tmp_path / "bad.yaml").write_text(BAD_ROBOT, encoding="utf-8")
    before = files_under(tmp_path)
    assert_refused(cli("table", "bad.yaml", cwd=tmp_path), tmp_path, before, "bad.yaml")


def test_plot_of_a_wrong_field_is_one_error_line(sweeps, tmp_path):
    """plot's key into a result is its field: a misspelt one names the file, the field and the file's fields."""
    path = sweeps.result("case1")
    before = files_under(tmp_path)
    proc = cli("plot", path, "--field", "lambda_mn", "-o", "out.png", cwd=tmp_path)
    line = assert_refused(proc, tmp_path, before, path.name, "lambda_mn", "lambda_min")
    assert not path.with_name(f"{path.stem}_lambda_mn.png").exists(), line


def test_paper_into_a_file_is_one_error_line(tmp_path):
    """paper reads no robot file; its one input that names a file is -o."""
    (tmp_path / "taken").write_text("", encoding="utf-8")
    before = files_under(tmp_path)
    proc = cli("paper", "--n", "11", "-o", "taken", "--workers", "1", "--no-converged", "-q", cwd=tmp_path)
    assert_refused(proc, tmp_path, before, "taken", "-o")
