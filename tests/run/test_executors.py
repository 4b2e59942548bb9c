"""Executors and resumable output: dask.distributed, interruption, failures, --resume."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest
from helpers import assert_one_error_line, assert_same_results, invoke, ok
from typer.testing import CliRunner

from cdprstiff import cli
from cdprstiff.errors import SweepError
from cdprstiff.robot import load_robot
from cdprstiff.robot.bundled import resolve
from cdprstiff.run import sweep
from cdprstiff.run.store import CHUNKS, partial_path, read_summary

BIN = Path(sys.executable).parent


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """A plain in-process sweep of Case 1 on a 301 x 301 grid."""
    out = tmp_path_factory.mktemp("ref") / "ref.h5"
    sweep.run_sweep(load_robot(resolve("case1")).with_grid(n=301), out, workers=1)
    return out


def _robot():
    return load_robot(resolve("case1")).with_grid(n=301)


# ---------------------------------------------------------------- failures keep the partial file


def _failing(kind: str, from_row: int):
    real = sweep.evaluate_rows

    def evaluate_rows(geom, xs, ys, r0, r1, out=None):
        if r0 >= from_row:
            if kind == "die":
                os._exit(3)
            raise ValueError("injected failure")
        return real(geom, xs, ys, r0, r1, out)

    return evaluate_rows


@pytest.mark.parametrize(("kind", "workers"), [("raise", 1), ("raise", 2), ("die", 2)])
def test_failing_chunk_keeps_partial_and_resume_completes(tmp_path, monkeypatch, reference, kind, workers):
    out = tmp_path / "r.h5"
    with monkeypatch.context() as m:
        m.setattr(sweep, "evaluate_rows", _failing(kind, from_row=150))
        with pytest.raises(SweepError) as info:
            sweep.run_sweep(_robot(), out, workers=workers, chunk_size=301 * 20)
    message = str(info.value)
    assert "chunk of rows" in message
    named = [int(r0) for r0, _ in re.findall(r"(\d+):(\d+)", message)]
    assert any(r0 >= 150 for r0 in named), message  # a failing chunk is named
    assert ("injected failure" in message) if kind == "raise" else ("died" in message)
    assert not out.exists()  # nothing half-written is presented as a result
    with h5py.File(partial_path(out)) as f:
        done = f[CHUNKS]["done"][...]
        assert 0 < done.sum() < done.size
    sweep.run_sweep(_robot(), out, workers=2, resume=True)
    assert not partial_path(out).exists()
    assert_same_results(out, reference)


def test_cli_reports_failed_chunk_with_exit_1(tmp_path, monkeypatch):
    out = tmp_path / "r.h5"
    monkeypatch.setattr(sweep, "evaluate_rows", _failing("raise", from_row=100))
    result = CliRunner().invoke(cli.app, ["sweep", "case1", "--n", "301", "-w", "1", "-o", str(out)])
    assert result.exit_code == 1, result.output
    assert "chunk of rows" in result.output
    assert "injected failure" in result.output
    assert "--resume" in result.output
    assert "Traceback" not in result.output
    assert not out.exists()
    assert partial_path(out).exists()


def test_resume_refuses_a_different_robot_grid_or_model(tmp_path, monkeypatch):
    out = tmp_path / "r.h5"
    with monkeypatch.context() as m:
        m.setattr(sweep, "evaluate_rows", _failing("raise", from_row=100))
        with pytest.raises(SweepError):
            sweep.run_sweep(_robot(), out, workers=1)
    runner = CliRunner()
    for args, reason in (
        (["sweep", "case1", "--n", "201"], "different grid"),
        (["sweep", "case4", "--n", "301"], "different robot"),
    ):
        result = runner.invoke(cli.app, [*args, "-o", str(out), "--resume", "-w", "1"])
        assert result.exit_code == 2, result.output
        assert reason in result.output
        assert str(partial_path(out)) in result.output
    # the same model, another WFW method: named as such (its fields differ too)
    result = runner.invoke(
        cli.app, ["sweep", "case1", "--n", "301", "-o", str(out), "--resume", "-w", "1", "--wfw-method", "lp"]
    )
    assert result.exit_code == 2, result.output
    assert "cannot resume: it was made with wfw_method exact, not lp; run the same command with --force" in (
        result.output
    )
    with h5py.File(partial_path(out), "r+") as f:
        f.attrs["model"] = "full"
    result = runner.invoke(cli.app, ["sweep", "case1", "--n", "301", "-o", str(out), "--resume", "-w", "1"])
    assert result.exit_code == 2, result.output
    assert "different model" in result.output


def test_resume_without_partial_starts_over(tmp_path, reference):
    out = tmp_path / "r.h5"
    result = CliRunner().invoke(cli.app, ["sweep", "case1", "--n", "301", "-o", str(out), "--resume", "-q"])
    assert result.exit_code == 0, result.output
    assert "starting from the beginning" in result.output
    assert_same_results(out, reference)


# ---------------------------------------------------------------- a partial file is never discarded silently


def _interrupted(out, monkeypatch, n=101, from_row=50):
    """A partial file of Case 1 at n x n with the chunks before ``from_row`` done."""
    with monkeypatch.context() as m:
        m.setattr(sweep, "evaluate_rows", _failing("raise", from_row))
        with pytest.raises(SweepError):
            sweep.run_sweep(load_robot(resolve("case1")).with_grid(n=n), out, workers=1, chunk_size=n * 10)
    with h5py.File(partial_path(out), "r") as f:
        done = f[CHUNKS]["done"][...]
    return int(done.sum()), int(done.size)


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


def test_a_dead_worker_names_the_one_chunk_it_ran(tmp_path, monkeypatch):
    out = tmp_path / "r.h5"
    monkeypatch.setattr(sweep, "evaluate_rows", _failing("die", 60))
    with pytest.raises(SweepError) as info:
        sweep.run_sweep(load_robot(resolve("case1")).with_grid(n=101), out, workers=2, chunk_size=101 * 10)
    message = str(info.value)
    running = re.search(r"while running the chunk of rows (\d+):(\d+)", message)
    assert running, message
    assert int(running.group(1)) >= 60
    assert "the chunk of rows" in message
    assert not re.search(r"chunk of rows \d+:\d+, \d+:\d+", message)  # one chunk, not a list


# ---------------------------------------------------------------- dask.distributed


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """A real scheduler and worker on 127.0.0.1, started with the `dask` command."""
    pytest.importorskip("distributed")
    dask = BIN / "dask"
    if not dask.exists():
        pytest.skip("the dask command is not installed")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = tmp_path_factory.mktemp("dask")
    handles = [open(logs / "scheduler.log", "w"), open(logs / "worker.log", "w")]  # noqa: SIM115
    procs = [
        subprocess.Popen(
            [str(dask), "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            stdout=handles[0],
            stderr=subprocess.STDOUT,
        )
    ]
    from distributed import Client

    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                with socket.create_connection(("127.0.0.1", port), timeout=1):
                    break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)
        procs.append(
            subprocess.Popen(
                [str(dask), "worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard"],
                stdout=handles[1],
                stderr=subprocess.STDOUT,
            )
        )
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for h in handles:
            h.close()


# distributed's own servers leave sockets for the garbage collector
DASK_WARNINGS = (
    pytest.mark.filterwarnings("ignore::ResourceWarning"),
    pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning"),
)


@pytest.mark.slow
@DASK_WARNINGS[0]
@DASK_WARNINGS[1]
def test_sweep_on_a_dask_cluster_equals_the_local_run(tmp_path, dask_cluster, reference):
    out = tmp_path / "d.h5"
    args = ["sweep", "case1", "--n", "301", "--chunk-size", "9000", "-o", str(out), "--scheduler", dask_cluster]
    result = CliRunner().invoke(cli.app, [*args, "-q"])
    assert result.exit_code == 0, result.output
    assert_same_results(out, reference)


@pytest.mark.slow
@DASK_WARNINGS[0]
@DASK_WARNINGS[1]
def test_local_dask_executor_equals_the_local_run(tmp_path, reference):
    pytest.importorskip("distributed")
    out = tmp_path / "l.h5"
    sweep.run_sweep(_robot(), out, workers=2, executor="dask")
    assert_same_results(out, reference)
    packed = tmp_path / "z.h5"  # the dask workers compress the HDF5 chunks themselves
    sweep.run_sweep(_robot(), packed, workers=2, executor="dask", compress="gzip", chunk_size=301 * 40)
    assert_same_results(packed, reference)


@DASK_WARNINGS[0]
@DASK_WARNINGS[1]
def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "u.h5"
    port = _free_port()
    args = ["sweep", "case1", "--n", "21", "-o", str(out), "--scheduler", f"tcp://127.0.0.1:{port}"]
    result = CliRunner().invoke(cli.app, args)
    assert result.exit_code == 2, result.output
    assert "--scheduler" in result.output
    assert not out.exists()


def test_progress_lines_when_not_a_terminal(tmp_path, monkeypatch):
    monkeypatch.setattr(cli._Progress, "PLAIN_EVERY", 0.0)
    result = CliRunner().invoke(cli.app, ["sweep", "case1", "--n", "301", "-w", "1", "-o", str(tmp_path / "p.h5")])
    assert result.exit_code == 0, result.output
    assert "points/s" in result.output
    quiet = CliRunner().invoke(cli.app, ["sweep", "case1", "--n", "301", "-q", "-o", str(tmp_path / "q.h5")])
    assert quiet.output == ""


# ---------------------------------------------------------------- reused output buffers


def test_tasks_reuse_their_output_buffers_only_when_no_result_holds_them():
    # a dask worker keeps results until the client fetches them: a buffer is reused only
    # once nothing refers to it, so a held result is never overwritten
    import numpy as np

    from cdprstiff.kernels.kinematics import geometry_from_robot

    robot = load_robot(resolve("case1")).with_grid(n=21)
    task, specs = sweep._task_and_specs(geometry_from_robot(robot), robot.grid.xs, robot.grid.ys, None)
    work = sweep.ChunkWork(task, 5, 21, specs)
    state: dict = {}
    held = work(0, 5, state)
    want = held.fields["lambda_min"].copy()
    for r0 in range(5, 20, 5):
        chunk = work(r0, r0 + 5, state)
        assert not np.shares_memory(chunk.fields["lambda_min"], held.fields["lambda_min"])
        del chunk
    assert np.array_equal(held.fields["lambda_min"], want)  # untouched while held
    pools = list(state["buffers"].values())
    assert [len(p) for p in pools] == [2]  # the one held, and one reused for the others
    del held
    again = work(0, 5, state)
    assert [len(p) for p in state["buffers"].values()] == [2]
    assert np.array_equal(again.fields["lambda_min"], want)


# ---------------------------------------------------------------- bounded resources


@pytest.mark.parametrize("workers", [10**6, 0, -1])
def test_the_api_refuses_a_worker_count_out_of_bounds_with_the_clis_message(tmp_path, workers):
    import cdprstiff
    from cdprstiff.errors import CdprError

    with pytest.raises(CdprError, match=r"^--workers: at (most|least) "):
        cdprstiff.sweep("case1", n=11, workers=workers, output=tmp_path / "w.h5")
    with pytest.raises(CdprError, match=r"^--workers: at (most|least) "):
        cdprstiff.study_file("study_paper_family", tmp_path / "s.h5", n=11, workers=workers)
    assert list(tmp_path.iterdir()) == []


def test_a_result_larger_than_the_free_space_is_refused_and_force_goes_on(tmp_path, monkeypatch):
    import cdprstiff
    from cdprstiff.errors import CdprError
    from cdprstiff.run import files

    real = os.statvfs

    class Full:  # 1 kB free, in blocks of 512 B
        f_bavail, f_frsize = 2, 512

    monkeypatch.setattr(files.os, "statvfs", lambda path: Full())
    out = tmp_path / "s.h5"
    # 100 points of 42 B, the record of its 10 rows (5 int64 each) and of its chunk (8 CRCs): 4632 B
    with pytest.raises(CdprError, match=r"the result needs about 4.63 kB and .* has 1.02 kB free; .*--force goes on"):
        cdprstiff.sweep_file("case1", out, n=10)
    assert list(tmp_path.iterdir()) == []
    cdprstiff.sweep_file("case1", out, n=10, force=True)
    assert out.is_file()
    monkeypatch.setattr(files.os, "statvfs", real)


@pytest.mark.slow
def test_an_in_memory_sweep_larger_than_the_memory_available_is_refused(monkeypatch):
    import cdprstiff
    from cdprstiff.errors import CdprError
    from cdprstiff.run import executors

    monkeypatch.setattr(executors, "available_memory", lambda: 1000)
    # 100 points of 42 B, the record of its 10 rows (5 int64 each) and of its chunk: 4632 B
    with pytest.raises(CdprError, match=r"the sweep of case1 in memory needs about 4.63 kB of memory and 1 kB is"):
        cdprstiff.sweep("case1", n=10, workers=1)
    ds = cdprstiff.sweep("case1", n=10, workers=1, force=True)
    assert ds.sizes == {"y": 10, "x": 10}
