"""Standard streams that are closed, full or broken (issue 30): the real CLI in subprocesses.

A command whose output cannot be written (stdout closed, ``> /dev/full``) exits with code 1
and one ``error:`` line on stderr, never 0 and never a traceback; a broken pipe (``| head``)
ends it silently; a closed or failing stderr loses the messages, not the work. A figure or a
study whose file cannot be written (a directory in the way, a read-only directory) is one
``error:`` line with exit code 2, and nothing is left behind.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import CLI, ok, run_cli

from cdprstiff.progress import Progress

FULL = Path("/dev/full")
needs_full = pytest.mark.skipif(not FULL.exists(), reason="no /dev/full")


def run(*args, redirect: str = "", cwd=None) -> subprocess.CompletedProcess:
    """The console script with the shell's ``redirect`` (``>&-``, ``2>&-``, ``>/dev/full``)."""
    script = f'exec "$0" "$@" {redirect}'
    return subprocess.run(
        ["sh", "-c", script, str(CLI), *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=300
    )


def assert_lost(proc: subprocess.CompletedProcess, why: str) -> None:
    assert proc.returncode == 1, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: cannot write the output"), lines
    assert why in lines[0]


@pytest.fixture(scope="module")
def result(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("streams") / "r.h5"
    proc = run("sweep", "case1", "--n", 21, "-q", "-o", out)
    assert proc.returncode == 0, proc.stderr
    return out


def test_a_sweep_with_stderr_closed_writes_its_file(tmp_path):
    out = tmp_path / "r.h5"
    proc = run("sweep", "case1", "--n", 101, "-q", "-o", out, redirect="2>&-")
    assert proc.returncode == 0
    assert out.is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.h5"]


@needs_full
def test_a_sweep_whose_notes_cannot_be_written_still_completes(tmp_path):
    # --resume without a partial file prints a note: a stderr that fails loses it, not the sweep
    out = tmp_path / "r.h5"
    proc = run("sweep", "case1", "--n", 101, "-o", out, "--resume", redirect="2>/dev/full")
    assert proc.returncode == 0
    assert out.is_file()
    assert out.name in proc.stdout  # the summary


def test_point_with_stdout_closed_fails_with_one_line():
    proc = run("point", "case1", "0.1", "0.1", "--json", redirect=">&-")
    assert_lost(proc, "stdout is closed")


def test_point_with_stdout_and_stderr_closed_fails_silently():
    proc = run("point", "case1", "0.1", "0.1", "--json", redirect=">&- 2>&-")
    assert proc.returncode == 1
    assert proc.stdout == proc.stderr == ""


def test_a_quiet_sweep_with_stdout_closed_needs_no_stdout(tmp_path):
    out = tmp_path / "r.h5"
    proc = run("sweep", "case1", "--n", 21, "-q", "-o", out, redirect=">&-")
    assert proc.returncode == 0, proc.stderr
    assert out.is_file()


def test_a_sweep_with_stdout_closed_says_so_after_writing_its_file(tmp_path):
    out = tmp_path / "r.h5"
    proc = run("sweep", "case1", "--n", 21, "-o", out, redirect=">&-")
    assert_lost(proc, "stdout is closed")
    assert proc.stderr.endswith(f"; written all the same: {out}\n")
    assert out.is_file()


@needs_full
@pytest.mark.parametrize(
    ("args", "made"),
    [
        (("sweep", "case1", "--n", "21", "-o", "r.h5"), "r.h5"),
        (("show", "case1", "--plot", "robot.png"), "robot.png"),
        (("plot", "RESULT", "-o", "field.png"), "field.png"),
    ],
    ids=lambda a: a if isinstance(a, str) else a[0],
)
def test_a_file_written_before_the_output_failed_is_named(args, made, result, tmp_path):
    args = [str(result) if a == "RESULT" else a for a in args]
    proc = run(*args, redirect=">/dev/full", cwd=tmp_path)
    assert_lost(proc, "No space left on device")
    assert proc.stderr.endswith(f"; written all the same: {made}\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == [made]


@needs_full
@pytest.mark.parametrize(
    "args",
    [
        ("show", "case1"),
        ("point", "case1", "0.1", "0.1"),
        ("point", "case1", "0.1", "0.1", "--json"),
        ("table", "RESULT"),
        ("table", "RESULT", "--format", "json"),
        ("sweep", "case1", "--n", "21", "-o", "OUT"),
        ("--version",),
        ("--help",),
        ("show", "--help"),
        (),
    ],
    ids=lambda a: " ".join(a) or "no-args",
)
def test_output_to_a_full_disk_is_one_line(args, result, tmp_path):
    args = [str(result) if a == "RESULT" else str(tmp_path / "out.h5") if a == "OUT" else a for a in args]
    proc = run(*args, redirect=">/dev/full")
    assert_lost(proc, "No space left on device")


def _broken_pipe(*args) -> subprocess.CompletedProcess:
    read, write = os.pipe()
    os.close(read)  # the reader is gone before anything is written: every write is EPIPE
    try:
        return subprocess.run([str(CLI), *map(str, args)], stdout=write, stderr=subprocess.PIPE, text=True, timeout=300)
    finally:
        os.close(write)


@pytest.mark.parametrize("args", [("show", "case1"), ("point", "case1", "0.1", "0.1", "--json"), ("--help",)])
def test_a_broken_pipe_ends_silently(args):
    proc = _broken_pipe(*args)
    assert proc.returncode == 1
    assert proc.stderr == ""


def test_a_broken_pipe_after_a_sweep_keeps_its_file(tmp_path):
    out = tmp_path / "r.h5"
    proc = _broken_pipe("sweep", "case1", "--n", 21, "-o", out)
    assert proc.returncode == 1
    assert proc.stderr == ""
    assert out.is_file()


# ---------------------------------------------------------------- figures and studies that cannot be written


@pytest.mark.slow
def test_a_directory_where_the_temporary_file_goes_is_one_error_line(tmp_path):
    ok("sweep", "case1", "--n", "11", "-o", tmp_path / "r.h5", "-q")
    (tmp_path / "p.png.partial").mkdir()
    (tmp_path / "s.h5.partial").mkdir()
    for args, out in (
        (["plot", tmp_path / "r.h5", "-o", tmp_path / "p.png"], tmp_path / "p.png"),
        (["show", "case1", "--plot", tmp_path / "p.png"], tmp_path / "p.png"),
        (["study", "study_paper_family", "--n", "5", "-o", tmp_path / "s.h5", "-q"], tmp_path / "s.h5"),
    ):
        done = run_cli(*args, cwd=tmp_path)
        assert "Traceback" not in done.stderr, done.stderr
        assert done.returncode == 2, done.stderr
        line = done.stderr.strip().splitlines()[-1]
        assert line.startswith(f"error: {out}: cannot write: "), done.stderr
        assert not out.exists()


@pytest.mark.slow
def test_a_read_only_directory_is_one_error_line_for_every_writer(tmp_path):
    import shutil

    if not shutil.which("unshare") or os.geteuid() != 0:
        pytest.skip("needs root and unshare to mount a directory read-only")
    ok("sweep", "case1", "--n", "11", "-o", tmp_path / "ro" / "r.h5", "-q")
    ro = tmp_path / "ro"
    commands = [
        f"plot {ro}/r.h5 -o {ro}/p.png",
        f"plot {ro}/r.h5",  # the default name beside the result
        f"show case1 --plot {ro}/p.png",
        f"study study_paper_family --n 5 -o {ro}/s.h5 -q",
        f"sweep case1 --n 11 -o {ro}/r2.h5 -q",
    ]
    script = f'mount --bind "{ro}" "{ro}" && mount -o remount,ro,bind "{ro}" && for c in "$@"; do '
    script += f'"{CLI}" $c 2>&1; echo "rc=$?"; done'
    done = subprocess.run(
        ["unshare", "-m", "sh", "-c", script, "sh", *commands], capture_output=True, text=True, timeout=600
    )
    if "mount:" in done.stdout + done.stderr:
        pytest.skip("cannot mount here: " + (done.stdout + done.stderr)[:200])
    assert "Traceback" not in done.stdout, done.stdout
    # each command: one error line, then its exit code (2)
    lines = done.stdout.strip().splitlines()
    codes = [line for line in lines if line.startswith("rc=")]
    errors = [line for line in lines if not line.startswith("rc=")]
    assert codes == ["rc=2"] * len(commands), done.stdout
    assert len(errors) == len(commands), done.stdout
    assert all(e.startswith("error: ") and e.endswith("Read-only file system") for e in errors), errors
    assert sorted(p.name for p in ro.iterdir()) == ["r.h5"]


# ---------------------------------------------------------------- the library: progress=True without a stderr


def test_progress_without_a_stderr(monkeypatch):
    monkeypatch.setattr(sys, "stderr", None)
    show = Progress("sweep")
    show.PLAIN_EVERY = 0.0
    show(0, 10)
    show(5, 10)
    show.close()


def test_progress_on_a_stderr_that_fails(monkeypatch):
    class Full:
        def isatty(self):
            return False

        def write(self, text):
            raise OSError(28, "No space left on device")

        def flush(self):
            pass

    monkeypatch.setattr(sys, "stderr", Full())
    show = Progress("sweep")
    show.PLAIN_EVERY = 0.0
    show(0, 10)
    show(5, 10)  # a progress line that cannot be written does not stop the sweep
    show.close()
