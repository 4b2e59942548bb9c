"""Fault injection: the real CLI in subprocesses, killed and interrupted at every moment.

Each test drives ``cdprstiff sweep`` (through tests/fault_driver.py, which can slow the
chunks down and pause in the final step) with 2 workers unless it says otherwise, does
something hostile to it, and then checks the README's promises: no process of the sweep is
alive 2 s later, nothing is left in /dev/shm, and ``--resume`` gives a file bitwise equal to
a clean run (the fields, the axes and the summary).
"""

from __future__ import annotations

import contextlib
import os
import random
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import h5py
import pytest
from helpers import CLI, TESTS, assert_same_results, ok

from cdprstiff.robot import load_robot
from cdprstiff.robot.bundled import resolve
from cdprstiff.run import sweep
from cdprstiff.run.files import lock_path, partial_path
from cdprstiff.run.store import CHUNKS

pytestmark = pytest.mark.slow  # every test runs the real CLI in subprocesses and stops it: seconds each

DRIVER = TESTS / "fault_driver.py"
N = 301  # grid points per axis of most tests
CHUNK = N * 8  # 38 chunks of 8 rows
SLOW = 0.03  # s more per chunk: about 0.6 s for the sweep with 2 workers


# ---------------------------------------------------------------- processes


def _stat(pid: int) -> tuple[str, int] | None:
    """State letter and start time of a process, None if it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return fields[0], int(fields[19])
    except (OSError, IndexError, ValueError):
        return None


def _children(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            return [int(p) for p in f.read().split()]
    except OSError:
        return []


class Sweep:
    """A sweep in a subprocess of its own session; every process of its tree is recorded."""

    def __init__(
        self,
        tmp: Path,
        out: Path,
        *args,
        slow: float = SLOW,
        pause: str | None = None,
        workers: int = 2,
        robot: str = "case1",
        n: int = N,
        chunk: int = CHUNK,
    ):
        self.out = out
        self.err_path = tmp / f"{out.name}.{time.monotonic_ns()}.err"
        self.err = open(self.err_path, "w")  # noqa: SIM115
        cmd = [sys.executable, str(DRIVER), "--slow", str(slow)]
        if pause:
            cmd += ["--pause-at", pause]
        cmd += ["--", "sweep", robot, "--n", str(n), "--chunk-size", str(chunk), "-w", str(workers), "-o", str(out)]
        self.proc = subprocess.Popen(
            [*cmd, *args], stdout=subprocess.DEVNULL, stderr=self.err, start_new_session=True, cwd=tmp
        )
        self.seen: dict[int, int] = {}  # pid -> start time
        self.cmdlines: dict[int, bytes] = {}  # pid -> its command line when last seen
        self.polls: dict[int, int] = {}  # pid -> times seen with the main process's command line
        self._stop = threading.Event()
        self._watch = threading.Thread(target=self._record, daemon=True)
        self._watch.start()

    def _record(self) -> None:
        while not self._stop.is_set():
            todo = [self.proc.pid]
            while todo:
                pid = todo.pop()
                st = _stat(pid)
                if st is not None and pid not in self.seen:
                    self.seen[pid] = st[1]
                if st is not None:
                    with contextlib.suppress(OSError):
                        cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
                        self.cmdlines[pid] = cmd
                        if pid != self.proc.pid and cmd == self.cmdlines.get(self.proc.pid):
                            self.polls[pid] = self.polls.get(pid, 0) + 1
                todo += _children(pid)
            time.sleep(0.002)

    def forked(self) -> list[int]:
        """The sweep's workers: processes of the tree seen at least 5 times (10 ms) with the
        main process's command line; a helper that a library forks and execs (ldconfig)
        has its own command line by then."""
        return [pid for pid, polls in self.polls.items() if polls >= 5]

    def wait_for_forked(self, count: int, timeout: float = 30.0) -> None:
        t0 = time.monotonic()
        while len(self.forked()) < count:
            assert self.proc.poll() is None, self.stderr()
            assert time.monotonic() - t0 < timeout, "no workers\n" + self.stderr()
            time.sleep(0.001)

    def workers(self) -> list[int]:
        return [p for p in self.seen if p != self.proc.pid and _stat(p) is not None]

    def wait_for_workers(self, count: int = 2, timeout: float = 30.0) -> list[int]:
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            found = _children(self.proc.pid)
            if len(found) >= count:
                return found
            assert self.proc.poll() is None, self.stderr()
            time.sleep(0.001)
        raise AssertionError("no workers")

    def wait_for_chunks(self, at_least: int = 2, timeout: float = 60.0) -> int:
        """Until the partial file records ``at_least`` chunks as done (not all)."""
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            assert self.proc.poll() is None, "the sweep ended before it could be interrupted\n" + self.stderr()
            try:
                # only raw data changes after creation: reading it unlocked is safe
                with h5py.File(partial_path(self.out), "r", locking=False) as f:
                    done = int(f[CHUNKS]["done"][...].sum())
                    total = f[CHUNKS]["done"].size
            except (OSError, KeyError):
                done, total = 0, 1
            if done >= at_least:
                assert done < total, "every chunk was done before the sweep could be interrupted"
                return done
            time.sleep(0.01)
        raise AssertionError("no progress\n" + self.stderr())

    def wait_for_text(self, text: str, timeout: float = 60.0) -> None:
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if text in self.stderr():
                return
            assert self.proc.poll() is None, self.stderr()
            time.sleep(0.002)
        raise AssertionError(f"no {text!r} on stderr\n" + self.stderr())

    def signal(self, sig: int, group: bool = False) -> None:
        if group:
            os.killpg(self.proc.pid, sig)
        else:
            os.kill(self.proc.pid, sig)

    def wait(self, timeout: float = 60.0) -> int:
        try:
            code = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
            raise AssertionError("the sweep hung\n" + self.stderr()) from None
        self._stop.set()
        self._watch.join()
        self.err.close()
        return code

    def stderr(self) -> str:
        if not self.err.closed:
            self.err.flush()
        return self.err_path.read_text()

    def assert_no_survivors(self, within: float = 2.0) -> None:
        """Every process of the sweep's tree gone (or a zombie) ``within`` seconds."""
        t0 = time.monotonic()
        while True:
            alive = []
            for pid, start in self.seen.items():
                st = _stat(pid)
                if st is not None and st[1] == start and st[0] != "Z":
                    alive.append(pid)
            if not alive:
                return
            if time.monotonic() - t0 > within:
                for pid in alive:
                    os.kill(pid, signal.SIGKILL)
                raise AssertionError(f"processes of the sweep still alive after {within} s: {alive}")
            time.sleep(0.02)


def _shm() -> set[str]:
    try:
        return set(os.listdir("/dev/shm"))
    except OSError:
        return set()


@pytest.fixture
def shm_clean():
    """Nothing new is left in /dev/shm by the test."""
    before = _shm()
    yield
    deadline = time.monotonic() + 2.0
    while (left := _shm() - before) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not left, f"left in /dev/shm: {sorted(left)}"


@pytest.fixture(scope="module")
def clean(tmp_path_factory) -> Path:
    """A clean in-process run of the grid of these tests."""
    out = tmp_path_factory.mktemp("clean") / "clean.h5"
    sweep.run_sweep(load_robot(resolve("case1")).with_grid(n=N), out, workers=1, chunk_size=CHUNK)
    return out


def resume(tmp: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    cmd = [str(CLI), "sweep", "case1", "--n", str(N), "--chunk-size", str(CHUNK), "-w", "2", "-o", str(out)]
    result = subprocess.run([*cmd, "--resume", "-q", *extra], capture_output=True, text=True, cwd=tmp, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    return result


def one_line(text: str) -> str:
    lines = [line for line in text.splitlines() if line.strip()]
    assert len(lines) == 1, text
    assert "Traceback" not in text
    return lines[0]


# ---------------------------------------------------------------- kill -9 of the main process


@pytest.mark.parametrize("workers", [1, 2])
def test_sigkill_mid_sweep_then_resume_equals_a_clean_run(tmp_path, clean, shm_clean, workers):
    out = tmp_path / "k.h5"
    run = Sweep(tmp_path, out, workers=workers)
    run.wait_for_chunks(3)
    run.signal(signal.SIGKILL)
    assert run.wait() == -signal.SIGKILL
    run.assert_no_survivors()
    assert not out.exists()
    assert lock_path(out).exists()  # left by the killed process: taken over with a note
    result = resume(tmp_path, out)
    assert "took over the lock" in result.stderr
    assert not lock_path(out).exists()
    assert_same_results(out, clean)


def test_sigkill_at_pool_start(tmp_path, clean, shm_clean):
    out = tmp_path / "p.h5"
    run = Sweep(tmp_path, out)
    run.wait_for_workers(1)
    run.signal(signal.SIGKILL)
    run.wait()
    run.assert_no_survivors()
    resume(tmp_path, out)
    assert_same_results(out, clean)


@pytest.mark.parametrize("where", ["finish", "rename", "unlock"])
def test_sigkill_during_the_final_step(tmp_path, clean, shm_clean, where):
    out = tmp_path / "f.h5"
    run = Sweep(tmp_path, out, pause=where)
    run.wait_for_text(f"PAUSE {where}")
    run.signal(signal.SIGKILL)
    run.wait()
    run.assert_no_survivors()
    if where == "unlock":  # the result was already in place
        assert_same_results(out, clean)
        assert not partial_path(out).exists()
    else:
        assert not out.exists()
    result = resume(tmp_path, out)
    if where == "rename":  # the partial file was complete: resuming only renames it
        assert "starting from the beginning" not in result.stderr
    assert not partial_path(out).exists()
    assert_same_results(out, clean)


def test_sigkill_while_the_partial_file_is_made(tmp_path, clean, shm_clean):
    out = tmp_path / "c.h5"
    run = Sweep(tmp_path, out, pause="create")
    run.wait_for_text("PAUSE create")
    run.signal(signal.SIGKILL)
    run.wait()
    run.assert_no_survivors()
    assert not partial_path(out).exists()  # only a laid-out file ever has the partial file's name
    result = resume(tmp_path, out)
    assert "starting from the beginning" in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("c.h5") and p.suffix != ".err") == ["c.h5"]
    assert_same_results(out, clean)


def test_probe_of_the_stop_hook(tmp_path, shm_clean):
    # the project's before-stop probe: kill -9 after 1.2 s, no child alive 2 s later, --resume works
    out = tmp_path / "p.h5"
    cmd = [str(CLI), "sweep", "case1", "--n", "2501", "-o", str(out), "--workers", "2", "--chunk-size", "20000", "-q"]
    run = Sweep.__new__(Sweep)
    run.out, run.err_path = out, tmp_path / "probe.err"
    run.err = open(run.err_path, "w")  # noqa: SIM115
    run.proc = subprocess.Popen(cmd, stderr=run.err, start_new_session=True, cwd=tmp_path)
    run.seen, run.cmdlines, run.polls, run._stop = {}, {}, {}, threading.Event()
    run._watch = threading.Thread(target=run._record, daemon=True)
    run._watch.start()
    time.sleep(1.2)
    run.signal(signal.SIGKILL)
    run.wait()
    run.assert_no_survivors()
    result = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert out.exists()


# ---------------------------------------------------------------- a worker killed


def test_sigkill_of_one_worker(tmp_path, clean, shm_clean):
    out = tmp_path / "w.h5"
    run = Sweep(tmp_path, out)
    run.wait_for_chunks(2)
    victim = run.workers()[0]
    os.kill(victim, signal.SIGKILL)
    assert run.wait() == 1
    line = one_line(run.stderr())
    assert line.startswith("error: a worker process died unexpectedly")
    assert f"pid {victim}, killed by signal 9" in line
    assert "chunk of rows" in line
    assert "--resume" in line
    run.assert_no_survivors()
    resume(tmp_path, out)
    assert_same_results(out, clean)


# ---------------------------------------------------------------- SIGTERM and SIGINT


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
@pytest.mark.parametrize("when", ["pool start", "mid-sweep"])
def test_sigterm_and_sigint_keep_the_finished_chunks(tmp_path, clean, shm_clean, sig, code, when):
    out = tmp_path / "t.h5"
    run = Sweep(tmp_path, out)
    if when == "pool start":
        run.wait_for_workers(2)
    else:
        run.wait_for_chunks(2)
    run.signal(sig, group=sig == signal.SIGINT)  # Ctrl-C goes to the whole process group
    assert run.wait() == code, run.stderr()
    line = one_line(run.stderr())
    assert line.startswith("interrupted: ")
    if when == "mid-sweep":
        assert "finished chunks of 38 are kept in" in line
        assert "--resume" in line
    run.assert_no_survivors()
    assert not out.exists()
    assert not lock_path(out).exists()  # an interrupted sweep releases its lock
    resume(tmp_path, out)
    assert_same_results(out, clean)


@pytest.mark.parametrize(("sig", "group"), [(signal.SIGTERM, False), (signal.SIGINT, True)])
@pytest.mark.parametrize("where", ["finish", "rename", "unlock"])
def test_a_signal_during_the_final_step_does_not_undo_it(tmp_path, clean, shm_clean, sig, group, where):
    out = tmp_path / "s.h5"
    run = Sweep(tmp_path, out, pause=where)
    run.wait_for_text(f"PAUSE {where}")
    run.signal(sig, group=group)
    assert run.wait() == 0, run.stderr()  # the result is complete: exit code 0, and a note says the signal came
    assert f"note: {signal.Signals(sig).name} came as the sweep finished; the result is complete in {out}" in (
        run.stderr()
    )
    run.assert_no_survivors()
    assert not partial_path(out).exists()
    assert not lock_path(out).exists()
    assert_same_results(out, clean)


def test_sigint_races_at_pool_start(tmp_path, shm_clean):
    # A Ctrl-C 0 to 3 ms after the first worker forks; main went wrong 2 times in 16
    # (a traceback, or a hang). 24 tries catch a 1-in-8 race with a probability of 96 %.
    n = 151
    ref = tmp_path / "ref.h5"
    sweep.run_sweep(load_robot(resolve("case1")).with_grid(n=n), ref, workers=1, chunk_size=n * 4)
    rng = random.Random(10)
    for i in range(24):
        out = tmp_path / f"r{i}.h5"
        cmd = [str(CLI), "sweep", "case1", "--n", str(n), "--chunk-size", str(n * 4), "-w", "2", "-o", str(out)]
        run = Sweep.__new__(Sweep)
        run.out, run.err_path = out, tmp_path / f"r{i}.err"
        run.err = open(run.err_path, "w")  # noqa: SIM115
        run.proc = subprocess.Popen(cmd, stderr=run.err, stdout=subprocess.DEVNULL, start_new_session=True)
        run.seen, run.cmdlines, run.polls, run._stop = {}, {}, {}, threading.Event()
        run._watch = threading.Thread(target=run._record, daemon=True)
        run._watch.start()
        while not _children(run.proc.pid) and run.proc.poll() is None:
            pass  # busy: the first worker's fork
        time.sleep(rng.uniform(0, 0.003))
        with contextlib.suppress(ProcessLookupError):  # already gone: nothing to race
            run.signal(signal.SIGINT, group=True)
        code = run.wait(timeout=30)
        err = run.stderr()
        assert "Traceback" not in err, err
        assert code in (130, 0), f"try {i}: exit code {code}\n{err}"
        if code == 130:
            assert one_line(err).startswith("interrupted: "), err
        run.assert_no_survivors()
        ok("sweep", "case1", "--n", n, "--chunk-size", n * 4, "-w", 1, "-o", out, "--resume", "-q")  # in-process
        assert_same_results(out, ref)


# ---------------------------------------------------------------- every class and model

# (robot, n, chunk size): 20 to 25 chunks of two rows for every class; planar_rigid5 over
# three orientations too (the orientation totals of the summary), the 3-D classes on 7^3 grids
CLASSES = {
    "planar rigid": ("planar_rigid5", 41, 41 * 2),
    "planar rigid, phi": ("planar_rigid5 phi", 13, 13 * 2),
    "spatial point": ("spatial_point8", 7, 7 * 2),
    "spatial rigid": ("spatial_rigid8", 7, 7 * 2),
}
CLASS_SLOW = 0.3  # s per chunk: records of finished chunks are written every 0.5 s (store.COMMIT_EVERY)


def _class_robot(tmp: Path, name: str) -> str:
    if not name.endswith(" phi"):
        return name
    import yaml

    data = yaml.safe_load(resolve(name.split()[0]).read_text())
    data.pop("orientation", None)
    data["grid"] = {**data["grid"], "phi": [-0.3, 0.3], "nphi": 3}
    path = tmp / "phi.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return str(path)


def _recovered(stderr: str) -> tuple[int, int]:
    line = next(line for line in stderr.splitlines() if "resuming:" in line)
    got, total = line.split("resuming: ")[1].split(" chunk")[0].split(" of ")
    return int(got), int(total)


@pytest.mark.parametrize("model", ["elastic", "full"])
@pytest.mark.parametrize("which", list(CLASSES))
def test_every_class_resumes_every_finished_chunk_after_kill_9_and_sigterm(tmp_path, shm_clean, which, model):
    name, n, chunk = CLASSES[which]
    robot = _class_robot(tmp_path, name)
    clean = tmp_path / "clean.h5"
    ok("sweep", robot, "--n", n, "--chunk-size", chunk, "-w", 1, "--model", model, "-o", clean, "-q")
    out = tmp_path / "r.h5"
    args = ("--model", model)
    # kill -9 once some chunks are done: all of them come back on --resume
    run = Sweep(tmp_path, out, *args, robot=robot, n=n, chunk=chunk, slow=CLASS_SLOW)
    done = run.wait_for_chunks(3)
    run.signal(signal.SIGKILL)
    assert run.wait() == -signal.SIGKILL
    run.assert_no_survivors()
    # the resumed run recovers them, and is stopped by SIGTERM in its turn
    run = Sweep(tmp_path, out, *args, "--resume", robot=robot, n=n, chunk=chunk, slow=CLASS_SLOW)
    run.wait_for_text("resuming:")
    got, total = _recovered(run.stderr())
    assert "failed their checksum" not in run.stderr()
    assert done <= got < total, run.stderr()
    later = run.wait_for_chunks(got + 2)
    run.signal(signal.SIGTERM)
    assert run.wait() == 143, run.stderr()
    run.assert_no_survivors()
    # and the last resume recovers those as well, into a file bitwise equal to the clean run's
    cmd = [str(CLI), "sweep", robot, "--n", str(n), "--chunk-size", str(chunk), "-w", "2", *args, "-o", str(out)]
    result = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "failed their checksum" not in result.stderr
    assert _recovered(result.stderr)[0] >= later
    assert_same_results(out, clean)


# ---------------------------------------------------------------- resources


def test_a_worker_count_beyond_the_bound_is_one_line_and_nothing_forks(tmp_path):
    from cdprstiff.options import MAX_WORKERS_PER_CORE, cores

    out = tmp_path / "w.h5"
    most = MAX_WORKERS_PER_CORE * cores()
    t0 = time.monotonic()
    result = subprocess.run(
        [str(CLI), "sweep", "case1", "--n", "21", "-w", "1000000", "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )
    assert time.monotonic() - t0 < 30
    assert result.returncode == 2, result.stderr
    assert one_line(result.stderr) == (
        f"error: --workers: at most {most} worker processes ({MAX_WORKERS_PER_CORE} per core of the {cores()} this "
        "process may use), got 1000000"
    )
    assert sorted(os.listdir(tmp_path)) == []


def test_a_sweep_forks_no_more_workers_than_it_has_chunks(tmp_path, clean, shm_clean):
    from cdprstiff.options import MAX_WORKERS_PER_CORE, cores

    out = tmp_path / "few.h5"
    # 3 chunks of N // 3 + 1 rows: 3 workers however many are asked for
    run = Sweep(tmp_path, out, workers=MAX_WORKERS_PER_CORE * cores(), chunk=N * (N // 3 + 1), slow=0.3)
    assert run.wait() == 0, run.stderr()
    assert len(run.forked()) == 3, (run.cmdlines, run.polls)
    assert_same_results(out, clean)


def test_sigterm_while_the_largest_pool_starts_stops_it(tmp_path, shm_clean):
    from cdprstiff.options import MAX_WORKERS_PER_CORE, cores

    out = tmp_path / "many.h5"
    run = Sweep(tmp_path, out, workers=MAX_WORKERS_PER_CORE * cores())
    run.wait_for_forked(1)
    run.signal(signal.SIGTERM)
    assert run.wait(timeout=20) == 143, run.stderr()
    assert one_line(run.stderr()).startswith("interrupted: ")
    run.assert_no_survivors()
    assert not out.exists()


def test_a_result_larger_than_the_free_space_is_refused_before_anything_is_written(tmp_path):
    out = tmp_path / "huge.h5"
    result = subprocess.run(
        [str(CLI), "sweep", "case1", "--n", "262144", "-w", "2", "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )
    assert result.returncode == 2, result.stderr
    line = one_line(result.stderr)
    # 262144^2 points of case1's fields: 42 bytes a point uncompressed, 2.89 TB
    assert line.startswith(f"error: {out}: the result needs about 2.89 TB and {tmp_path} has ")
    assert line.endswith(" free; free some space or give another path with -o (--force goes on anyway)")
    assert sorted(os.listdir(tmp_path)) == []


def test_a_partial_file_that_cannot_be_resumed_says_the_command_that_starts_over(tmp_path, shm_clean):
    robot = tmp_path / "robot.yaml"
    robot.write_text(resolve("case1").read_text())
    out = tmp_path / "r.h5"
    run = Sweep(tmp_path, out, robot=str(robot))
    run.wait_for_chunks(2)
    run.signal(signal.SIGKILL)
    run.wait()
    with h5py.File(partial_path(out), "r") as f:
        done_at_kill = int(f[CHUNKS]["done"][...].sum())
    robot.write_text(robot.read_text().replace("name: case1", "name: changed"))
    base = [str(CLI), "sweep", str(robot), "--n", str(N), "-w", "2", "-o", str(out), "-q"]
    refused = subprocess.run([*base, "--resume"], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert refused.returncode == 2
    notes, line = refused.stderr.strip().splitlines()  # the killed run's lock, taken over; the error
    assert notes.startswith("note: ")
    assert "took over the lock" in notes
    assert "it was made from a different robot file" in line
    assert line.endswith("run the same command with --force instead of --resume to start over")
    # what it says works (and a run without either flag is refused, naming --force too)
    plain = subprocess.run(base, capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert plain.returncode == 2
    assert one_line(plain.stderr) == (
        f"error: {partial_path(out)}: an interrupted sweep is there ({done_at_kill} of 38 chunks done) that this one "
        "cannot continue (it was made from a different robot file); run the same command with --force to start over"
    )
    forced = subprocess.run([*base, "--force"], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert forced.returncode == 0, forced.stderr
    assert out.is_file()
    assert not partial_path(out).exists()


def test_sigterm_at_any_moment_of_start_up_is_one_line_and_exit_code_143(tmp_path):
    # typer turns a KeyboardInterrupt while it parses the command line into a silent exit
    # code 130; a SIGTERM then must still say so and exit with 143
    rng = random.Random(3)
    seen = set()
    for i in range(24):
        proc = subprocess.Popen(
            [str(CLI), "show", "case1"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=tmp_path
        )
        time.sleep(0.02 * i + rng.uniform(0, 0.02))  # 0 to 0.5 s: imports, typer, click, the command
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
        text = err.decode()
        assert "Traceback" not in text, text
        # 143 with its line, or the default action before the handler is installed or after the
        # interpreter has put it back (-15), or the command was done (0)
        assert proc.returncode in (143, -signal.SIGTERM, 0), (i, proc.returncode, text)
        if proc.returncode == 143:
            assert one_line(text).startswith("interrupted: "), text
        seen.add(proc.returncode)
    assert 143 in seen


# ---------------------------------------------------------------- two writers


def test_a_second_writer_is_refused_before_it_touches_anything(tmp_path, clean, shm_clean):
    out = tmp_path / "two.h5"
    first = Sweep(tmp_path, out, slow=0.6)  # about 12 s: two more CLI starts must fit in it on a loaded machine
    first.wait_for_chunks(2)
    before = partial_path(out).stat()
    for extra in ([], ["--resume"]):
        t0 = time.monotonic()
        second = subprocess.run(
            [str(CLI), "sweep", "case1", "--n", "101", "-o", str(out), *extra],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert time.monotonic() - t0 < 10
        assert second.returncode == 2, second.stderr
        line = one_line(second.stderr)
        assert f"another sweep is writing it (process {first.proc.pid}" in line
        after = partial_path(out).stat()
        assert (after.st_ino, after.st_size) == (before.st_ino, before.st_size)  # not recreated, not truncated
    assert first.wait() == 0, first.stderr()
    first.assert_no_survivors()
    assert_same_results(out, clean)


# ---------------------------------------------------------------- a full disk


def _mount_tmpfs(where: Path, size: str) -> bool:
    if os.geteuid() != 0 or not shutil.which("mount"):
        return False
    where.mkdir()
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)]).returncode == 0


def test_a_full_disk_is_one_line_and_resume_continues_once_there_is_room(tmp_path, clean, shm_clean):
    disk = tmp_path / "disk"
    if not _mount_tmpfs(disk, "1m"):
        pytest.skip("mounting a small tmpfs needs root and mount(8)")
    try:
        out = disk / "full.h5"  # 3.8 MB of fields on a 1 MB file system
        run = Sweep(tmp_path, out, slow=0.0)  # refused before the first chunk: it cannot fit
        assert run.wait() == 2, run.stderr()
        assert "the result needs about 3.82 MB and" in one_line(run.stderr())
        assert list(disk.iterdir()) == []
        run = Sweep(tmp_path, out, "--force", slow=0.0)  # goes on, and the disk fills up
        assert run.wait() == 1, run.stderr()
        line = one_line(run.stderr())
        assert "the disk is full" in line
        assert "free some space and run the same command with --resume" in line
        run.assert_no_survivors()
        assert not out.exists()
        assert partial_path(out).exists()
        subprocess.run(["mount", "-o", "remount,size=16m", str(disk)], check=True)
        resume(tmp_path, out)
        assert_same_results(out, clean)
    finally:
        subprocess.run(["umount", "-l", str(disk)])


# ---------------------------------------------------------------- dask


DASK = pytest.mark.skipif(not shutil.which(str(Path(sys.executable).parent / "dask")), reason="no dask")


@DASK
def test_dask_ctrl_c_is_one_line(tmp_path, clean, shm_clean):
    # main printed about 50 lines of worker tracebacks (KeyboardInterrupt, CancelledError)
    pytest.importorskip("distributed")
    out = tmp_path / "d.h5"
    run = Sweep(tmp_path, out, "--executor", "dask", slow=0.05)
    run.wait_for_chunks(1)
    run.signal(signal.SIGINT, group=True)
    assert run.wait() == 130, run.stderr()
    assert one_line(run.stderr()).startswith("interrupted: ")
    run.assert_no_survivors(within=5.0)
    resume(tmp_path, out)
    assert_same_results(out, clean)


@DASK
def test_dask_kill_9_leaves_no_leak_warning(tmp_path, clean, shm_clean):
    pytest.importorskip("distributed")
    out = tmp_path / "d.h5"
    run = Sweep(tmp_path, out, "--executor", "dask", slow=0.05)
    run.wait_for_chunks(1)
    run.signal(signal.SIGKILL)
    run.wait()
    run.assert_no_survivors()
    time.sleep(0.5)
    assert "leaked" not in run.stderr()  # main: "12 leaked semaphore objects to clean up at shutdown"
    assert "Traceback" not in run.stderr()
    resume(tmp_path, out)
    assert_same_results(out, clean)


@pytest.mark.parametrize("address", ["garbage", "tcp://garbage", "tcp://127.0.0.1:1", "udp://x:1"])
def test_a_bad_scheduler_fails_in_seconds_with_one_line_and_no_file(tmp_path, address):
    out = tmp_path / "g.h5"
    t0 = time.monotonic()
    result = subprocess.run(
        [str(CLI), "sweep", "case1", "--n", "101", "-o", str(out), "--scheduler", address],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert time.monotonic() - t0 < 10
    assert result.returncode == 2, result.stderr
    assert "--scheduler" in one_line(result.stderr)
    assert sorted(p.name for p in tmp_path.iterdir()) == []
