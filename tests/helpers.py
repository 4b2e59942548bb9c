"""Helpers shared by the tests: the paper's robot files and small robot-file builders."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml

from cdprstiff.robot import Robot, load_robot, parse_robot

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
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
