"""The rough edges a first-time user hit (issue 13): outputs that collide, partial files
discarded silently, the chunking of small grids, help texts, paper's directory and verdict,
messages that name one chunk."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import h5py
import pytest
from helpers import assert_one_error_line, invoke, ok
from typer.testing import CliRunner

from cdprstiff import cli
from cdprstiff.errors import SweepError
from cdprstiff.robot import load_robot
from cdprstiff.robot.bundled import resolve
from cdprstiff.run import sweep
from cdprstiff.run.store import CHUNKS, partial_path, read_summary

COMMANDS = ("sweep", "table", "paper", "plot", "show", "point", "study")


def _failing(from_row: int, die: bool = False):
    real = sweep.evaluate_rows

    def evaluate_rows(geom, xs, ys, r0, r1, out=None):
        if r0 >= from_row:
            if die:
                os._exit(3)
            raise ValueError("injected failure")
        return real(geom, xs, ys, r0, r1, out)

    return evaluate_rows


def _interrupted(out, monkeypatch, n=101, from_row=50):
    """A partial file of Case 1 at n x n with the chunks before ``from_row`` done."""
    with monkeypatch.context() as m:
        m.setattr(sweep, "evaluate_rows", _failing(from_row))
        with pytest.raises(SweepError):
            sweep.run_sweep(load_robot(resolve("case1")).with_grid(n=n), out, workers=1, chunk_size=n * 10)
    with h5py.File(partial_path(out), "r") as f:
        done = f[CHUNKS]["done"][...]
    return int(done.sum()), int(done.size)


# ---------------------------------------------------------------- 6: a partial file is never discarded silently


def test_a_partial_file_is_refused_without_resume_or_force(tmp_path, monkeypatch):
    out = tmp_path / "r.h5"
    done, total = _interrupted(out, monkeypatch)
    assert 0 < done < total
    result = invoke("sweep", "case1", "--n", 101, "-o", out, "-w", 1, "-q")
    assert_one_error_line(result)
    assert f"{partial_path(out)}: an interrupted sweep is there ({done} of {total} chunks done)" in result.output
    assert "--resume" in result.output
    assert "--force" in result.output
    assert not out.exists()
    with h5py.File(partial_path(out), "r") as f:  # untouched
        assert int(f[CHUNKS]["done"][...].sum()) == done


def test_resume_says_how_many_chunks_it_recovered(tmp_path, monkeypatch):
    out = tmp_path / "r.h5"
    done, total = _interrupted(out, monkeypatch)
    result = ok("sweep", "case1", "--n", 101, "-o", out, "-w", 1, "-q", "--resume")
    assert f"note: {partial_path(out)}: resuming: {done} of {total} chunks recovered" in result.output
    assert out.exists()


def test_force_starts_over_and_says_so(tmp_path, monkeypatch):
    out = tmp_path / "r.h5"
    done, total = _interrupted(out, monkeypatch)
    result = ok("sweep", "case1", "--n", 101, "-o", out, "-w", 1, "-q", "--force")
    assert f"{partial_path(out)}: discarded ({done} of {total} chunks done); starting over" in result.output
    assert read_summary(out)["n_points"] == 101 * 101
    assert not partial_path(out).exists()


# ---------------------------------------------------------------- 2: results do not overwrite each other


def test_a_result_of_another_grid_robot_or_model_is_not_overwritten(tmp_path):
    out = tmp_path / "r.h5"
    ok("sweep", "case1", "--n", 11, "-o", out, "-w", 1, "-q")
    before = out.read_bytes()
    for args, why in (
        (["case1", "--n", 13], "made on another grid (11 x 11 (x, y), not 13 x 13 (x, y))"),
        (["case4", "--n", 11], "made from another robot file (case1 from"),
        (["case1", "--n", 11, "--model", "full"], "made with the elastic model, not full"),
        (["case1", "--n", 11, "--wfw-method", "lp"], "made with --wfw-method exact, not lp"),
    ):
        result = invoke("sweep", *args, "-o", out, "-w", 1, "-q")
        assert_one_error_line(result)
        assert f"error: {out}: exists, {why}" in result.output
        assert "--force replaces it" in result.output
        assert out.read_bytes() == before
    ok("sweep", "case1", "--n", 11, "-o", out, "-w", 1, "-q")  # the same sweep again: replaced
    ok("sweep", "case1", "--n", 13, "-o", out, "-w", 1, "-q", "--force")
    assert read_summary(out)["n_points"] == 169
    (tmp_path / "notes.h5").write_text("not a result")
    result = invoke("sweep", "case1", "--n", 11, "-o", tmp_path / "notes.h5", "-w", 1, "-q")
    assert_one_error_line(result)
    assert "is not a cdprstiff result this sweep may replace" in result.output


def test_paper_writes_its_own_directory_and_prints_its_verdict_with_the_tables(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(cli.app, ["paper", "--n", "11", "--check", "--quiet", "-w", "1"])
    assert result.exit_code == 1, result.output  # a coarse grid leaves the tolerances
    assert "check failed:" in result.stdout  # stdout: `make paper-check` tees it into results/paper-tables.txt
    assert "check failed" not in result.stderr
    made = sorted(p.name for p in (tmp_path / "results" / "paper").iterdir())
    assert made == sorted([f"case{i}.h5" for i in range(1, 7)] + [f"case{i}_full.h5" for i in range(1, 7)])
    assert not (tmp_path / "results" / "case1.h5").exists()  # `cdprstiff sweep case1` keeps its own file
    result = CliRunner().invoke(cli.app, ["paper", "--n", "13", "--quiet", "-w", "1"])
    assert result.exit_code == 2
    assert "made on another grid" in result.output
    ok("paper", "--n", 13, "--quiet", "-w", 1, "--force")


def _cli(*args, cwd):
    cli = Path(sys.executable).parent / "cdprstiff"
    return subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=300)


def _one_line(proc) -> str:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: "), proc.stderr
    return lines[0]


def test_paper_output_that_cannot_be_used_says_another_directory(tmp_path):
    # issue 30: `paper --out FILE` said "give another path with -o"; paper's -o (formerly --out) is a directory
    (tmp_path / "FILE").write_text("")
    (tmp_path / "dir" / "case1.h5").mkdir(parents=True)
    (tmp_path / "old").mkdir()
    assert _cli("sweep", "case1", "--n", 5, "-q", "-o", tmp_path / "old" / "case1.h5", cwd=tmp_path).returncode == 0
    for out, says in (
        ("FILE", "FILE: -o names the directory for the result files, and this is not one"),
        ("FILE/sub", "FILE/sub/case1.h5: a parent of it is not a directory"),
        ("dir", "dir/case1.h5: the output exists and is a directory"),
        ("old", "old/case1.h5: exists, made on another grid"),
    ):
        line = _one_line(_cli("paper", "-o", out, "--n", 11, "-q", "-w", 1, "--no-converged", cwd=tmp_path))
        assert line.startswith(f"error: {says}"), line
        assert line.endswith("give another directory with -o"), line
        assert "another name" not in line
    assert sorted(p.name for p in (tmp_path / "old").iterdir()) == ["case1.h5"]
    assert list((tmp_path / "dir").iterdir()) == [tmp_path / "dir" / "case1.h5"]


# ---------------------------------------------------------------- 4: small grids use every worker


@pytest.mark.parametrize(
    ("n", "method", "workers", "least"),
    [(201, "lp", 2, 8), (61, "lp", 2, 8), (401, "exact", 2, 8), (51, "exact", 2, 1), (801, "exact", 1, 1)],
)
def test_the_chunking_is_chosen_from_the_work_per_point_and_the_workers(n, method, workers, least):
    robot = load_robot(resolve("case1")).with_grid(n=n)
    size = sweep.choose_chunk_size(robot, workers, method)
    chunks = len(sweep.plan_chunks(n, n, size))
    assert chunks >= least
    assert size <= (sweep.SOLVER_CHUNK if method == "lp" else sweep.DEFAULT_CHUNK)
    if workers == 1:
        assert size == sweep.DEFAULT_CHUNK
    if method == "exact":
        assert size >= min(sweep.MIN_TASK_POINTS, n * n)  # a task is worth its messages


def test_an_lp_sweep_of_a_small_grid_is_spread_over_both_workers(tmp_path):
    out = tmp_path / "lp.h5"
    ok("sweep", "case1", "--n", 41, "--wfw-method", "lp", "--polygon", 8, "-o", out, "-w", 2, "-q")
    with h5py.File(out, "r") as f:
        assert f[CHUNKS].attrs["n_chunks"] >= 8


# ---------------------------------------------------------------- 7: help texts


def _help(*args):
    result = CliRunner().invoke(cli.app, [*args], env={"COLUMNS": "200", "TERM": "dumb"})
    assert result.exit_code == 0, result.output
    return result.output


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_help_shows_no_typer_types_and_h_works(command):
    args = [command] if command else []
    text = _help(*args, "--help")
    assert _help(*args, "-h") == text
    for leak in ("<bool>", "<str>", "<int", "<float", "<path>", "<list[", "range>", "[x>=", "{robot}", "{"):
        assert leak not in text, (leak, text)


def test_help_shows_the_choices_and_the_partial_files_name():
    sweep_help = _help("sweep", "-h")
    for choices in ("[local|dask]", "[exact|lp]", "[elastic|full]", "[lzf|gzip]"):
        assert choices in sweep_help
    assert "OUT.h5.partial" in sweep_help
    assert "ROBOT" in sweep_help
    assert "[text|markdown|csv|json|latex]" in _help("table", "-h")
    assert "[text|markdown|csv|json]" in _help("study", "-h")
    assert "[elastic|full]" in _help("point", "-h")


def test_a_wrong_choice_is_still_one_line():
    for args, message in (
        (["sweep", "case1", "--executor", "ray"], "--executor: unknown executor 'ray'; choose one of local, dask"),
        (["sweep", "case1", "--compress", "zip"], "--compress: unknown compression 'zip'; choose one of lzf, gzip"),
        (["table", "--format", "xml"], "--format: unknown format 'xml'"),
        (["study", "study_paper_family", "--format", "xml"], "--format: unknown format 'xml'"),
    ):
        result = invoke(*args)
        assert_one_error_line(result)
        assert message in result.output


# ---------------------------------------------------------------- 10: a dead worker names its chunk


def test_a_dead_worker_names_the_one_chunk_it_ran(tmp_path, monkeypatch):
    out = tmp_path / "r.h5"
    monkeypatch.setattr(sweep, "evaluate_rows", _failing(60, die=True))
    with pytest.raises(SweepError) as info:
        sweep.run_sweep(load_robot(resolve("case1")).with_grid(n=101), out, workers=2, chunk_size=101 * 10)
    message = str(info.value)
    running = re.search(r"while running the chunk of rows (\d+):(\d+)", message)
    assert running, message
    assert int(running.group(1)) >= 60
    assert "the chunk of rows" in message
    assert not re.search(r"chunk of rows \d+:\d+, \d+:\d+", message)  # one chunk, not a list


# ---------------------------------------------------------------- figures and studies that cannot be written

CLI_BIN = Path(sys.executable).parent / "cdprstiff"


def _cli(*args, cwd):
    return subprocess.run([str(CLI_BIN), *map(str, args)], capture_output=True, text=True, timeout=300, cwd=cwd)


def test_a_directory_where_the_temporary_file_goes_is_one_error_line(tmp_path):
    ok("sweep", "case1", "--n", "11", "-o", tmp_path / "r.h5", "-q")
    (tmp_path / "p.png.partial").mkdir()
    (tmp_path / "s.h5.partial").mkdir()
    for args, out in (
        (["plot", tmp_path / "r.h5", "-o", tmp_path / "p.png"], tmp_path / "p.png"),
        (["show", "case1", "--plot", tmp_path / "p.png"], tmp_path / "p.png"),
        (["study", "study_paper_family", "--n", "5", "-o", tmp_path / "s.h5", "-q"], tmp_path / "s.h5"),
    ):
        done = _cli(*args, cwd=tmp_path)
        assert "Traceback" not in done.stderr, done.stderr
        assert done.returncode == 2, done.stderr
        line = done.stderr.strip().splitlines()[-1]
        assert line.startswith(f"error: {out}: cannot write: "), done.stderr
        assert not out.exists()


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
    script += f'"{CLI_BIN}" $c 2>&1; echo "rc=$?"; done'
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
