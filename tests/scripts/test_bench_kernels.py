"""scripts/bench_kernels.py --against REV: the side-by-side comparison of two trees' kernels.

Not a timed test: it checks that the comparison runs the right code and reports what it
finds (the speed figures themselves are for the bench, never asserted here)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from helpers import ROOT

sys.path.insert(0, str(ROOT / "scripts"))

import bench_kernels


def test_field_differences_names_what_differs():
    a = {"w": np.array([1.0, np.nan, 0.0]), "wcw": np.array([1, 0, 1], dtype=np.uint8)}
    assert bench_kernels._field_differences(a, {k: v.copy() for k, v in a.items()}) == "bitwise equal"
    b = {"w": np.array([1.0, np.nan, -0.0]), "wcw": np.array([1, 1, 1], dtype=np.uint8)}
    assert bench_kernels._field_differences(a, b) == "differ: w signed zeros; wcw 1 points, max |d| 1"
    c = {"w": np.array([1.5, 2.0, 0.0]), "wcw": a["wcw"]}
    assert bench_kernels._field_differences(a, c) == "differ: w 2 points, max |d| 0.5"
    assert bench_kernels._field_differences(a, {"w": a["w"]}) == "differ: wcw missing or of another shape"


def _run(*args, tmp_path):
    env = {**os.environ, "TMPDIR": str(tmp_path)}  # the checkout and its numba cache
    env.pop("NUMBA_CACHE_DIR", None)
    return subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "bench_kernels.py"), *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )


def test_unknown_revision_is_one_line_and_exit_2(tmp_path):
    proc = _run("--against", "no-such-revision-0123", tmp_path=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"bench_kernels: --against: git does not know the revision 'no-such-revision-0123' in {ROOT}"
    ]
    assert not (tmp_path / "cdprstiff-against").exists()


def _tracked_clean() -> bool:
    proc = subprocess.run(["git", "-C", str(ROOT), "diff", "--quiet", "HEAD", "--", "cdprstiff"])
    return proc.returncode == 0


@pytest.mark.slow
@pytest.mark.skipif(
    subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True).returncode != 0,
    reason="not a git checkout",
)
def test_against_head_runs_the_checkout_and_compares_fields(tmp_path):
    """HEAD against this tree: the checkout is a package of its own (its modules, not this
    tree's, are the A side) and, when the tree has no change to cdprstiff/, the fields are
    bitwise equal."""
    proc = _run("--against", "HEAD", "--quick", "--only", "case1", "--rounds", "1", tmp_path=tmp_path)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("side by side, one process, 1 core: HEAD (A) against this tree (B)")
    rows = [line for line in lines[1:] if line.strip()]
    assert len(rows) == 1, lines
    assert rows[0].startswith("case1 (3 cables), planar point")
    a, b, ratio = (float(rows[0].split(key)[1].split()[0]) for key in (" A ", " B ", "B/A "))
    assert a > 0
    assert b > 0
    assert ratio == pytest.approx(b / a, abs=0.006)
    (checkout,) = (tmp_path / "cdprstiff-against").iterdir()
    assert checkout.name.startswith("cdprstiff_")
    assert (checkout / "kernels" / "planar_point.py").exists()
    # the A side compiled from the checkout's own files (numba's cache next to them)
    assert list((checkout / "kernels" / "__pycache__").glob("planar_point*.nbi"))
    if _tracked_clean():
        assert rows[0].endswith("fields of the first block: bitwise equal")
    else:
        assert "fields of the first block: " in rows[0]
