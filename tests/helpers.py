"""Helpers shared by the tests: the paper's robot files, small robot files of every class, the
CLI as a user drives it, result files and PNG files."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any, NamedTuple

import yaml

from cdprstiff.robot import Robot, load_robot, parse_robot

TESTS = Path(__file__).resolve().parent  # tests/: this file, conftest.py, the references, data/
ROOT = TESTS.parent  # the checkout: cdprstiff/, configs/, scripts/, examples/, docs/
CONFIGS = ROOT / "configs"
CLI = Path(sys.executable).parent / "cdprstiff"  # the console script of this environment
CASES = tuple(f"case{i}" for i in range(1, 7))

# A small valid robot file; tests replace one line of it to make one thing wrong.
MINIMAL_YAML = """\
name: tiny
points:
  B1: [0, 1]
  B2: [-1, -1]
  B3: [1, -1]
cables:
  - [B1, P]
  - [B2, P]
  - [B3, P]
grid: {n: 5}
"""

# A small valid robot file of each other class (issue 11), for the same kind of edits.
SPATIAL_POINT = """\
name: sp
points:
  A1: [1, 1, 2]
  A2: [-1, 1, 2]
  A3: [-1, -1, 2]
  A4: [1, -1, 2]
  F1: [0, 1.5, 2]
cables:
  - [A1, P, F1, P]
  - [A2, P]
  - [A3, P]
  - [A4, P]
force: {radius: 0.1, center: [0, 0, -1]}
grid: {x: [-0.5, 0.5], y: [-0.4, 0.4], z: [0, 1], n: 5}
"""

PLANAR_RIGID = """\
name: pr
points: {A1: [-2, 1], A2: [2, 1], A3: [2, -1], A4: [-2, -1], F1: [0, 2]}
platform: {B1: [-0.2, 0.1], B2: [0.2, 0.1], B3: [0.2, -0.1], B4: [-0.2, -0.1]}
cables:
  - [A1, B2, F1, B1]
  - [A2, B2]
  - [A3, B3]
  - [A4, B4]
moment: {radius: 0.01, center: 0}
orientation: deg(10)
grid: {x: [-1, 1], y: [-0.5, 0.5], n: 7}
"""

SPATIAL_RIGID = """\
name: sr
points:
  A1: [2, 1.5, 2]
  A2: [-2, 1.5, 2]
  A3: [-2, -1.5, 2]
  A4: [2, -1.5, 2]
  A5: [2, 1.5, 0]
  A6: [-2, 1.5, 0]
  A7: [-2, -1.5, 0]
  F1: [0, 1.5, 2]
platform:
  B1: [0.2, 0.15, 0.1]
  B2: [-0.2, 0.15, 0.1]
  B3: [-0.2, -0.15, 0.1]
  B4: [0.2, -0.15, 0.1]
  B5: [0.2, 0.15, -0.1]
  B6: [-0.2, 0.15, -0.1]
  B7: [-0.2, -0.15, -0.1]
cables:
  - [A1, B2, F1, B1]
  - [A2, B2]
  - [A3, B3]
  - [A4, B4]
  - [A5, B5]
  - [A6, B6]
  - [A7, B7]
force: {radius: 20, center: [0, 0, 100]}
moment: {radius: 2, center: [0, 0, 0]}
orientation: [0, 0, deg(5)]
grid: {x: [-1.6, 1.6], y: [-1.1, 1.1], z: [0.3, 1.7], n: 4}
"""

# Issue 14's tie robot: P = (0.5, 8.75), a point of its grid, is on the line A0-A1 (a WCW tie).
TIE_ROBOT = {
    "name": "tie",
    "points": {"A0": [-7.375, 3.125], "A1": [3.125, 10.625], "A2": [-2.125, -2.75]},
    "cables": [["A1", "P", "A0", "P"], ["A1", "P", "A1", "P", "A0"], ["A2", "P", "A1", "P"]],
    "force": {"radius": 0.0},
    "grid": {"x": [0, 1], "y": [8, 9], "n": 5},
}


def case(name: str) -> Robot:
    """One of the paper's six robots, from configs/."""
    return load_robot(CONFIGS / f"{name}.yaml")


def robot_from(data: dict[str, Any], path: str = "<test>") -> Robot:
    """A robot from a plain dict, through YAML text and the real validator."""
    return parse_robot(yaml.safe_dump(data, sort_keys=False), path)


# ---------------------------------------------------------------- the CLI as a user drives it


def invoke(*args):
    """Run the CLI in-process (typer's CliRunner); never a traceback."""
    from typer.testing import CliRunner

    from cdprstiff.cli import app

    result = CliRunner().invoke(app, [str(a) for a in args])
    assert "Traceback" not in result.output
    return result


def ok(*args):
    """Run the CLI and require exit code 0."""
    result = invoke(*args)
    assert result.exit_code == 0, result.output
    return result


def run_cli(*args, cwd=None, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run the console script in a subprocess, as a user does; its output as text."""
    return subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=timeout)


def strict_json(text: str):
    """Parse JSON that must not contain NaN or Infinity."""

    def refuse(name):
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def assert_one_error_line(result) -> None:
    """Exit code 2 and a single ``error: ...`` line."""
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1, result.output
    assert lines[0].startswith("error: ")


# ---------------------------------------------------------------- result files


def read_file(path):
    """Every dataset of a result file, its root attributes and its summary attributes."""
    import h5py

    with h5py.File(path, "r") as f:
        data = {name: f[name][...] for name in f if isinstance(f[name], h5py.Dataset)}
        return data, dict(f.attrs), dict(f["summary"].attrs)


def assert_same_results(got_path, want_path) -> None:
    """The same datasets, bitwise (dtype included, NaN where NaN), and the same summary."""
    import numpy as np

    got, _, got_s = read_file(got_path)
    want, _, want_s = read_file(want_path)
    assert got.keys() == want.keys()
    for name in want:
        assert got[name].dtype == want[name].dtype, name
        assert np.array_equal(got[name], want[name], equal_nan=True), name
    assert got_s == want_s


class Swept(NamedTuple):
    """A robot swept into a result file (the ``sweep_result`` fixture), and its summary."""

    robot: Robot
    path: Path
    summary: dict


def reseal(path) -> None:
    """Record the CRC-32s of a result file's fields, summary and axes as they are now: for
    tests that change a finished file on purpose (the readers check them)."""
    import h5py
    import numpy as np

    from cdprstiff.run.store import CHUNKS, axes_crc, checksum, summary_crc

    with h5py.File(path, "r+") as f:
        g = f[CHUNKS]
        step = int(g.attrs["rows_per_chunk"])
        columns = [c.decode() if isinstance(c, bytes) else str(c) for c in g["crc32"].attrs["columns"]]
        axes = [a.decode() if isinstance(a, bytes) else str(a) for a in f.attrs["axes"]]
        n_rows = int(np.prod([f[a].size for a in axes[:-1]]))
        crc = g["crc32"][...]
        for j, name in enumerate(columns):
            if name == "rows":
                continue
            flat = f[name][...].reshape(n_rows, *f[name].shape[len(axes) - 1 :])
            for i, r0 in enumerate(range(0, n_rows, step)):
                crc[i, j] = checksum(flat[r0 : r0 + step])
        g["crc32"][...] = crc
        if "summary_crc32" in g.attrs:
            g.attrs["summary_crc32"] = np.uint32(summary_crc(f["summary"].attrs))
        if "axes_crc32" in g.attrs:
            g.attrs["axes_crc32"] = np.uint32(axes_crc([f[a][...] for a in axes]))


# ---------------------------------------------------------------- figures

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def assert_png(
    path,
    size: tuple[int, int] | None = None,
    *,
    least: tuple[float, float] = (0, 0),
    colours: int = 100,
    spread: float = 20.0,
    inked: float = 0.1,
) -> tuple[int, int]:
    """A whole PNG file with real content; returns its width and height in pixels.

    ``size``: exactly these pixels, else at least ``least``. Real content: more than
    ``colours`` colours, a spread of the pixel values (their standard deviation) above
    ``spread`` (not one flat tone), and more than the fraction ``inked`` of the pixels drawn on
    (not white)."""
    import numpy as np
    from PIL import Image

    path = Path(path)
    assert path.is_file(), f"{path} was not written"
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, f"{path} is not a PNG"
    assert data.endswith(b"IEND\xaeB`\x82"), f"{path} is not a whole PNG"
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        assert im.format == "PNG", path
        pixels = np.asarray(im.convert("RGB"))
    height, width = pixels.shape[:2]
    if size is not None:
        assert (width, height) == tuple(size), f"{path}: {width} x {height} pixels, not {size[0]} x {size[1]}"
    assert width >= least[0], f"{path}: {width} pixels wide"
    assert height >= least[1], f"{path}: {height} pixels high"
    packed = pixels.astype(np.uint32) @ np.array([1 << 16, 1 << 8, 1], dtype=np.uint32)
    found = np.unique(packed).size
    assert found > colours, f"{path}: only {found} colours"
    assert pixels.std() > spread, f"{path}: nearly blank"
    drawn = (pixels.min(axis=2) < 235).mean()
    assert drawn > inked, f"{path}: {drawn:.3f} of the pixels drawn on"
    return width, height
