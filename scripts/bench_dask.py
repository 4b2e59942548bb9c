"""Benchmarks of the dask.distributed executor against the local process pool.

    python scripts/bench_dask.py [--n N]

Prints, for Case 1 on an N x N grid (default 2001), the wall time and throughput of
``run_sweep`` (file written) with the local pool and with a local dask cluster of 1 and 2
workers (cluster start-up included, and reported on its own), then the fixed overhead of a
sweep through an already running cluster (`dask scheduler` + `dask worker` on 127.0.0.1) on
a tiny grid, against the local pool. Also called by scripts/bench.py.
"""

from __future__ import annotations

import argparse
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from cdprstiff.robot import load_robot
from cdprstiff.robot.bundled import resolve
from cdprstiff.run.sweep import run_sweep

BIN = Path(sys.executable).parent


def _timed_sweep(robot, out: Path, **kw) -> float:
    t0 = time.perf_counter()
    run_sweep(robot, out, **kw)
    return time.perf_counter() - t0


def _cluster_start(workers: int) -> float:
    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    with LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=":0") as c, Client(c):
        pass
    return time.perf_counter() - t0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _with_running_cluster(fn):
    """Call fn(address) with a scheduler and a 2-process worker running on 127.0.0.1."""
    from distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = str(BIN / "dask")
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [
        subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"], **quiet)
    ]
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)
        procs.append(
            subprocess.Popen([dask, "worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard"], **quiet)
        )
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        return fn(address)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=30)


def measure(n: int = 2001) -> list[tuple[str, str]]:
    """Rows (label, measured) of the dask benchmarks."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        return [("dask executor", "skipped: dask.distributed is not installed")]
    robot = load_robot(resolve("case1")).with_grid(n=n)
    points = n * n
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "x.h5"
        for workers in (1, 2):
            t_local = min(_timed_sweep(robot, out, workers=workers) for _ in range(2))
            t_dask = min(_timed_sweep(robot, out, workers=workers, executor="dask") for _ in range(2))
            start = _cluster_start(workers)
            rows.append(
                (
                    f"case1 {n} x {n}, {workers} worker(s): local pool / dask (start-up incl.)",
                    f"{points / t_local / 1e6:.2f} / {points / t_dask / 1e6:.2f} M pts/s "
                    f"({t_local:.2f} s / {t_dask:.2f} s; cluster start-up {start:.2f} s)",
                )
            )
        tiny = load_robot(resolve("case1")).with_grid(n=11)

        def overhead(address: str) -> float:
            return min(_timed_sweep(tiny, out, scheduler=address) for _ in range(5))

        t_cluster = _with_running_cluster(overhead)
        t_pool = min(_timed_sweep(tiny, out, workers=2) for _ in range(5))
        rows.append(
            ("sweep overhead, 11 x 11 grid: running cluster / local pool", f"{t_cluster:.3f} s / {t_pool:.3f} s")
        )
        big = 2 * n - 1
        robot_big = load_robot(resolve("case1")).with_grid(n=big)

        def through(address: str) -> float:
            return _timed_sweep(robot_big, out, scheduler=address)

        t_big = _with_running_cluster(through)
        rows.append(
            (
                f"case1 {big} x {big} through a running 2-worker cluster",
                f"{big * big / t_big / 1e6:.2f} M pts/s ({t_big:.2f} s)",
            )
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=2001)
    args = parser.parse_args()
    rows = measure(args.n)
    width = max(len(r[0]) for r in rows)
    for label, value in rows:
        print(f"{label:<{width}}  {value}")


if __name__ == "__main__":
    main()
