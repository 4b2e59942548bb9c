"""Benchmarks of cdprstiff: kernel throughput, end-to-end sweep time, peak memory.

    .venv/bin/python scripts/bench.py [--quick] [--repeat R]     (or: make bench)

(run with another Python, it starts itself again with .venv/bin/python when cdprstiff is not
importable there). Prints one table of measured figures and the project's targets (PASS/FAIL):

1. kernel throughput: wall clock around the whole ``cdprstiff.run.sweep.iter_chunks`` over a
   grid, in memory, no file (K, eigenvalues, WCW, WFW and margin, plus the per-row
   statistics), for Case 1 and synthetic robots of 6 and 12 three-differential cables, with
   1 and 2 workers. With 2 workers each call starts and stops its own process pool, and that
   is included; "first" is the first call, "best" the best of R calls;
2. the numpy baseline (scripts/baseline_numpy.py: the whole grid at once, einsum on
   (points, n, 2) arrays, angular-gap WCW, loop over facets), from process start to exit,
   and a second run with ``--check`` that compares it point by point with cdprstiff's file;
3. ``cdprstiff sweep case1 --n N -o x.h5`` from process start to exit (best of 3), and the
   fixed costs of the command (interpreter, ``import cdprstiff``, the CLI's imports, a 2 x 2
   grid), with the heavy packages that ``import cdprstiff`` and the sweep path load (none
   expected). ``--imports-only`` runs these import rows alone (seconds);
4. peak RSS of ``cdprstiff sweep case1 --n 4001``: the main process and the largest worker
   (VmHWM from /proc, polled: wait4's ru_maxrss is not used, on Linux it also counts the
   pages of the forking bench process itself, before the exec);
5. the design study of the paper's family (configs/study_paper_family.yaml, 234 designs) at
   201 x 201: enumeration, ``cdprstiff.run.study.evaluate_designs`` with 1 and 2 workers (best of
   R) and ``cdprstiff study ... --n 201`` from process start to exit (best of 3).
   ``--study-only`` runs this section alone (seconds);
6. LP wrench feasibility (``--wfw-method lp``, M = 32) for Case 1 on a 201 x 201 grid:
   iter_chunks with 1 and 2 workers (every grid point one clarabel LP; best of 2), beside
   cvxpy with a fresh problem per point (the readable reference, on 200 of the points) and
   cvxpy's import time; and the full model (``--model full``, closed-form tensions) with 2
   workers. ``--lp-only`` runs this section alone (about a minute);
7. the dask executor (scripts/bench_dask.py): local pool against a local dask cluster of 1
   and 2 workers, the overhead of a sweep through a running cluster;
8. the limit: ``cdprstiff sweep case1 --n 4001 --workers 2`` from process start to exit
   beside scripts/limit_serial.py, a plain serial process that loads the robot, runs the
   same kernel over blocks of 256 rows into a reused buffer, writes each block with one
   h5py call per field and renames the file (first and best of 3 each), as project/limit;
   and the cost of ``--compress lzf|gzip`` (time and size against no compression).
   ``--limit-only`` runs this section alone (about 30 s).

Everything is written into a temporary directory that is removed at the end. Only the
standard library, numpy and cdprstiff are used. The full run takes about 4 minutes on a
2-core machine (227 s measured) and needs 3.4 GB of memory at its peak (the numpy baseline's
whole grid); --quick uses small grids (the targets are then not at their sizes).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV_PYTHON = ROOT / ".venv" / "bin" / "python"

try:
    import numpy as np

    import cdprstiff  # noqa: F401
except ImportError:  # run with a Python that has not got cdprstiff: the project's venv has
    if VENV_PYTHON.exists() and Path(sys.prefix).resolve() != VENV_PYTHON.parent.parent.resolve():
        os.execv(str(VENV_PYTHON), [str(VENV_PYTHON), *sys.argv])
    raise SystemExit(
        "cdprstiff is not installed for this Python: run `make install`, then `.venv/bin/python scripts/bench.py` "
        "(or `make bench`)"
    ) from None

from cdprstiff.kernels.kinematics import geometry_from_robot  # noqa: E402
from cdprstiff.robot import load_robot, parse_robot  # noqa: E402
from cdprstiff.run import sweep as sweep_mod  # noqa: E402

CASE1 = ROOT / "configs" / "case1.yaml"
BASELINE = ROOT / "scripts" / "baseline_numpy.py"
CHUNK = getattr(sweep_mod, "DEFAULT_CHUNK", 65536)
GB = 1e9
# numba is the kernels' runtime dependency now, and it imports scipy's top level to check its version
HEAVY = ("cvxpy", "clarabel", "pandas", "xarray", "matplotlib", "h5netcdf")
# what `import cdprstiff` must not load: its functions import these on first use
IMPORT_HEAVY = ("numpy", "numba", "h5py", "yaml", "typer", "rich", *HEAVY)


# ------------------------------------------------------------------ robots


def synthetic_yaml(n_cables: int) -> str:
    """n three-differential cables [B, P, E, M, P], their 3n ground points evenly on the unit circle."""
    m = 3 * n_cables
    points, cables = [], []
    for i in range(n_cables):
        for j, label in enumerate("BME"):
            k = 3 * i + j
            points.append(f"  {label}{i + 1}: [cos(2*pi*{k}/{m}), sin(2*pi*{k}/{m})]")
        cables.append(f"  - [B{i + 1}, P, E{i + 1}, M{i + 1}, P]")
    return (
        f"name: synthetic{n_cables}\n"
        f"description: {n_cables} three-differential cables, anchors evenly on the unit circle\n"
        "points:\n" + "\n".join(points) + "\ncables:\n" + "\n".join(cables) + "\n"
        "cable: {E: 1.0, A: 0.001}\ntension: {min: 0.1, max: 1.0}\n"
        "force: {radius: 0.1, center: [0, 0]}\ngrid: {x: [-1, 1], y: [-1, 1], n: 401}\n"
    )


# ------------------------------------------------------------------ measurements


def kernel_run(robot, workers: int) -> tuple[float, dict]:
    """Wall time of the whole iter_chunks over the robot's grid, and the summary."""
    geom = geometry_from_robot(robot)
    xs, ys = robot.grid.xs, robot.grid.ys
    t0 = time.perf_counter()
    stats = sweep_mod.Statistics(ys.size, xs.size)
    for chunk in sweep_mod.iter_chunks(geom, xs, ys, workers, CHUNK):
        stats.add(chunk)
    summary = stats.summary()
    return time.perf_counter() - t0, summary


def pool_overhead(repeat: int = 3) -> float:
    """Best wall time of iter_chunks with 2 workers on a 4 x 4 grid of 4 chunks: start + stop."""
    robot = load_robot(CASE1).with_grid(n=4)
    geom = geometry_from_robot(robot)
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _chunk in sweep_mod.iter_chunks(geom, robot.grid.xs, robot.grid.ys, 2, 4):
            pass
        best = min(best, time.perf_counter() - t0)
    return best


def timed(cmd: list[str], repeat: int = 1, cwd: Path | None = None) -> tuple[float, subprocess.CompletedProcess]:
    """Best wall time from process start to exit; fails loudly on a non-zero exit."""
    best, proc = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
        dt = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"failed ({proc.returncode}): {' '.join(cmd)}\n{proc.stderr}")
        best = min(best, dt)
    return best, proc


def _children(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            return [int(p) for p in f.read().split()]
    except OSError:
        pass
    out = []  # no CONFIG_PROC_CHILDREN: scan /proc for the parent pid
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                        out.append(int(entry))
            except (OSError, IndexError, ValueError):
                continue
    return out


def _hwm_kb(pid: int) -> int | None:
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None  # a zombie has no VmHWM


def peak_rss(cmd: list[str], cwd: Path) -> dict:
    """Run cmd; peak RSS [bytes] of the main process, of each descendant, of the tree; wall time."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    main_peak = 0
    workers: dict[int, int] = {}
    done = threading.Event()

    def poll() -> None:
        nonlocal main_peak
        while not done.is_set():
            hwm = _hwm_kb(proc.pid)
            if hwm:
                main_peak = max(main_peak, hwm)
            todo = _children(proc.pid)
            while todo:
                pid = todo.pop()
                hwm = _hwm_kb(pid)
                if hwm:
                    workers[pid] = max(workers.get(pid, 0), hwm)
                todo.extend(_children(pid))
            time.sleep(0.005)

    thread = threading.Thread(target=poll, daemon=True)
    thread.start()
    stderr = proc.stderr.read()
    _, status, _usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    done.set()
    thread.join()
    proc.returncode = os.waitstatus_to_exitcode(status)
    proc.stderr.close()
    if proc.returncode != 0:
        raise SystemExit(f"failed ({proc.returncode}): {' '.join(cmd)}\n{stderr.decode()}")
    return {
        "main": main_peak * 1024,
        "worker": max(workers.values(), default=0) * 1024,
        "n_workers": len(workers),
        # not wait4's ru_maxrss: it keeps the high-water mark of the forked copy of this (large)
        # bench process from before the exec (/bin/true reads 900 MB after a full bench)
        "tree": max([main_peak, *workers.values()]) * 1024,  # a list: a run may have no workers
        "wall": wall,
    }


def heavy_imports(cli: str, out: Path, cwd: Path) -> list[str]:
    """Heavy top-level packages loaded by `cdprstiff sweep case1 --n 51` (run in-process)."""
    code = (
        "import sys\n"
        "from cdprstiff.cli import app\n"
        "try:\n"
        f"    app(['sweep', 'case1', '--n', '51', '--workers', '1', '-q', '-o', {str(out)!r}])\n"
        "except SystemExit as e:\n"
        "    assert not e.code, e.code\n"
        f"print(' '.join(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r}))))\n"
    )
    _, proc = timed([sys.executable, "-c", code], cwd=cwd)
    return proc.stdout.split()


def import_cost(repeat: int = 5) -> tuple[float, float, list[str]]:
    """``import cdprstiff`` in a fresh interpreter: best time of ``repeat`` (the interpreter's
    start subtracted, measured alike) and the heavy packages it loaded (none expected)."""
    t_py, _ = timed([sys.executable, "-c", "pass"], repeat)
    loaded = f"sorted({{m.split('.')[0] for m in sys.modules}} & set({IMPORT_HEAVY!r}))"
    code = f"import sys, cdprstiff; print(' '.join({loaded}))"
    t_imp, proc = timed([sys.executable, "-c", code], repeat)
    return t_py, max(t_imp - t_py, 0.0), proc.stdout.split()


def import_rows(table: Table, cli: str, tmp: Path, repeat: int = 5) -> list[str]:
    """The fixed costs: interpreter, import cdprstiff, CLI, the smallest sweep; heavy imports."""
    t_py, t_imp, loaded = import_cost(repeat)
    t_ver, _ = timed([cli, "--version"], repeat)
    t_tiny, _ = timed([cli, "sweep", "case1", "--n", "2", "-o", str(tmp / "tiny.h5")], repeat, tmp)
    table.add("  python -c pass (interpreter start)", f"{t_py:6.2f} s")
    table.add("  import cdprstiff (lazy API), beyond the interpreter", f"{t_imp * 1e3:6.1f} ms")
    table.add("  heavy packages `import cdprstiff` loads", ", ".join(loaded) or "none (they load on first use)")
    table.add("  cdprstiff --version (+ typer, CLI imports)", f"{t_ver:6.2f} s")
    table.add("  sweep --n 2 (+ numpy, yaml, h5py, file)", f"{t_tiny:6.2f} s")
    heavy = heavy_imports(cli, tmp / "imports.h5", tmp)
    table.add("  heavy imports on the sweep path", ", ".join(heavy) or "none")
    return loaded + heavy


def imports_main(args) -> int:
    """Only the import-time rows (a few seconds)."""
    cli = _cli()
    table = Table()
    load_start = os.getloadavg()[0]
    table.section("fixed costs, best of 5, process start to exit")
    with tempfile.TemporaryDirectory(prefix="cdprstiff-bench-") as tmpname:
        heavy = import_rows(table, cli, Path(tmpname))
    table.section("targets")
    table.add("heavy imports by `import cdprstiff` and the sweep path", ", ".join(heavy) or "none", "none", not heavy)
    print(table.render())
    print(f"note: load average (1 min): {load_start:.2f} at the start, {os.getloadavg()[0]:.2f} at the end")
    return 0


def _cli() -> str:
    bindir = Path(sys.executable).parent
    cli = str(bindir / "cdprstiff") if (bindir / "cdprstiff").exists() else shutil.which("cdprstiff")
    if cli is None:
        raise SystemExit("the cdprstiff console script is not installed (run `make install`)")
    return cli


# ------------------------------------------------------------------ report


class Table:
    def __init__(self) -> None:
        self.rows: list[tuple[str, str, str, str]] = []

    def section(self, title: str) -> None:
        self.rows.append((f"-- {title}", "", "", ""))

    def add(self, what: str, value: str, target: str = "", verdict: bool | None = None) -> None:
        self.rows.append((what, value, target, "" if verdict is None else ("PASS" if verdict else "FAIL")))

    def render(self) -> str:
        head = ("measurement", "measured", "target", "")
        widths = [max(len(r[i]) for r in [head, *self.rows] if not r[0].startswith("--")) for i in range(4)]
        line = "  ".join("-" * w for w in widths)
        out = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)).rstrip(), line]
        for r in self.rows:
            if r[0].startswith("--"):
                out.append(r[0])
            else:
                out.append("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())
        return "\n".join(out)


def mb(nbytes: float) -> str:
    return f"{nbytes / 1e6:.0f} MB"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small grids (seconds, not minutes)")
    ap.add_argument("--repeat", type=int, default=None, help="kernel calls per configuration (default 3, quick 2)")
    ap.add_argument("--study-only", action="store_true", help="only section 5, the design study (seconds)")
    ap.add_argument("--lp-only", action="store_true", help="only section 6, the LPs and the full model (a minute)")
    ap.add_argument("--kernels-only", action="store_true", help="only the compiled kernels of every class (8 minutes)")
    ap.add_argument("--limit-only", action="store_true", help="only section 8, the limit and compression (30 s)")
    ap.add_argument("--imports-only", action="store_true", help="only the import times and heavy imports (seconds)")
    args = ap.parse_args(argv)
    if args.imports_only:
        return imports_main(args)
    if args.kernels_only:
        import bench_kernels

        return bench_kernels.main(["--quick"] if args.quick else [])
    if args.study_only:
        return study_main(args)
    if args.lp_only:
        return lp_main(args)
    if args.limit_only:
        return limit_main(args)
    q = args.quick
    n_kernel = 501 if q else 2001
    n_e2e = (301, 501) if q else (1001, 2001)
    n_base = n_e2e[-1]
    n_rss = 1001 if q else 4001
    repeat = args.repeat or (2 if q else 3)
    e2e_repeat = 3

    bindir = Path(sys.executable).parent
    cli = str(bindir / "cdprstiff") if (bindir / "cdprstiff").exists() else shutil.which("cdprstiff")
    if cli is None:
        raise SystemExit("the cdprstiff console script is not installed (run `make install`)")
    t_start = time.perf_counter()
    load_start = os.getloadavg()[0]
    table = Table()
    notes = []
    print(f"cdprstiff bench{' (quick)' if q else ''}: {os.cpu_count()} CPUs, numpy {np.__version__}", file=sys.stderr)

    with tempfile.TemporaryDirectory(prefix="cdprstiff-bench-") as tmpname:
        tmp = Path(tmpname)

        # 0. compiled kernels of every class -----------------------------------
        import bench_kernels

        table.section(f"compiled kernels, every class, grid rows in blocks of 256 (first / best of {repeat})")
        for what, measured, target, verdict in bench_kernels.kernel_rows(q, repeat):
            table.add(what, measured, target, verdict)

        # 1. kernel throughput ------------------------------------------------
        robots = [
            ("case1 (3 cables)", load_robot(CASE1)),
            ("synthetic 6 cables", parse_robot(synthetic_yaml(6), "<synthetic6>")),
            ("synthetic 12 cables", parse_robot(synthetic_yaml(12), "<synthetic12>")),
        ]
        table.section(f"kernel: whole iter_chunks, {n_kernel} x {n_kernel} grid, in memory (first / best of {repeat})")
        kernel_case1_2w = None
        for label, robot in robots:
            robot = robot.with_grid(n=n_kernel)
            npts = robot.grid.n_points
            summaries = []
            for workers in (1, 2):
                print(f"  kernel {label}, {workers} worker(s)", file=sys.stderr)
                times = []
                for _ in range(repeat):
                    dt, s = kernel_run(robot, workers)
                    times.append(dt)
                summaries.append(s)
                first, best = npts / times[0] / 1e6, npts / min(times) / 1e6
                if label.startswith("case1") and workers == 2:
                    kernel_case1_2w = best
                plural = "s" if workers > 1 else ""
                table.add(f"{label}, {workers} worker{plural}", f"{first:5.2f} / {best:5.2f} M pts/s")
            same = json.dumps(summaries[0], sort_keys=True) == json.dumps(summaries[1], sort_keys=True)
            if not same:
                notes.append(f"{label}: the summaries with 1 and 2 workers differ!")
        overhead = pool_overhead()
        table.add("pool start + stop (2 workers, 4 x 4 grid)", f"{overhead * 1e3:5.0f} ms")

        # 3. end to end (first: its 2001 file is the baseline's reference) -----
        table.section(f"end to end: `cdprstiff sweep case1 --n N -o x.h5`, process start to exit, best of {e2e_repeat}")
        e2e = {}
        for n in n_e2e:
            print(f"  cdprstiff sweep case1 --n {n}", file=sys.stderr)
            e2e[n], _ = timed([cli, "sweep", "case1", "--n", str(n), "-o", str(tmp / f"x{n}.h5")], e2e_repeat, tmp)
            table.add(f"n = {n} ({n * n / 1e6:.1f} M points)", f"{e2e[n]:6.2f} s  ({n * n / e2e[n] / 1e6:.2f} M pts/s)")
        t_py, _ = timed([sys.executable, "-c", "pass"], e2e_repeat)
        heavy = import_rows(table, cli, tmp, e2e_repeat)

        # 2. baseline -----------------------------------------------------------
        table.section(f"numpy baseline (scripts/baseline_numpy.py case1 {n_base}), process start to exit")
        print(f"  baseline, {n_base} x {n_base}, whole grid at once", file=sys.stderr)
        base_cmd = [sys.executable, str(BASELINE), str(CASE1), str(n_base)]
        base = peak_rss(base_cmd, tmp)
        table.add(
            "whole grid at once",
            f"{base['wall']:6.2f} s  ({n_base**2 / base['wall'] / 1e6:.2f} M pts/s, peak RSS {mb(base['tree'])})",
        )
        print(f"  baseline --check against cdprstiff's {n_base} file (16 pieces)", file=sys.stderr)
        proc = subprocess.run(
            [*base_cmd, "--pieces", "16", "--check", str(tmp / f"x{n_base}.h5")], capture_output=True, text=True
        )
        try:
            result = json.loads(proc.stdout)
        except json.JSONDecodeError:
            result = {"check": [proc.stderr.strip() or "no output"]}
        agrees = proc.returncode == 0 and result.get("check") == "agrees"
        table.add(
            "  16 row blocks, compute only (for comparison)",
            f"{result.get('compute_s', float('nan')):6.2f} s",
        )
        ties = result.get("ties", {})
        table.add(
            "  agrees with cdprstiff (pointwise; coverage, means)",
            "yes" if agrees else "NO: " + "; ".join(result.get("check", [])),
        )
        if ties.get("wcw") or ties.get("wfw"):
            notes.append(f"baseline check: membership decided by rounding at {ties} points (ties)")

        speedup = base["wall"] / e2e[n_base]
        ref = n_base**2 / 0.5e6 + t_py

        # 4. memory -------------------------------------------------------------
        print(f"  peak RSS, cdprstiff sweep case1 --n {n_rss}", file=sys.stderr)
        rss = peak_rss([cli, "sweep", "case1", "--n", str(n_rss), "-o", str(tmp / "big.h5")], tmp)
        peak = max(rss["main"], rss["worker"], rss["tree"])
        table.section(f"memory: `cdprstiff sweep case1 --n {n_rss}` ({rss['wall']:.1f} s, {rss['n_workers']} workers)")
        table.add("peak RSS, main process", mb(rss["main"]))
        table.add("peak RSS, largest worker", mb(rss["worker"]))
        table.add("peak RSS, largest process of the tree (VmHWM)", mb(rss["tree"]))

        # 5. design study -------------------------------------------------------
        study_e2e, study_eval = study_section(table, cli, tmp, q, repeat)

        # 6. LP wrench feasibility, full model ------------------------------------
        lp_rate = lp_section(table, q)

        # 7. dask executor ----------------------------------------------------------
        dask_section(table, q)

        # 8. the limit, compression ---------------------------------------------------
        ratio = limit_section(table, cli, tmp, q)

    table.section("targets")
    table.add(
        "kernel, case1, 2 workers (best; pool start included)",
        f"{kernel_case1_2w:6.2f} M pts/s",
        ">= 10 M pts/s",
        kernel_case1_2w >= 10,
    )
    table.add(
        f"end-to-end speed-up over the baseline, --n {n_base}",
        f"{speedup:6.1f} x  ({base['wall']:.2f} s / {e2e[n_base]:.2f} s)",
        ">= 10 x",
        speedup >= 10,
    )
    table.add(
        "  the same against a reference kernel of 0.5 M pts/s (n^2 / 0.5e6 s)",
        f"{ref / e2e[n_base]:6.1f} x  ({ref:.2f} s / {e2e[n_base]:.2f} s)",
    )
    table.add(f"peak RSS, sweep --n {n_rss}, any process", mb(peak), "< 1 GB", peak < GB)
    table.add("baseline agrees with cdprstiff", "yes" if agrees else "no", "yes", agrees)
    table.add("heavy imports by `import cdprstiff` and the sweep path", ", ".join(heavy) or "none", "none", not heavy)
    study_target(table, study_e2e, study_eval, q)
    lp_target(table, lp_rate)
    limit_target(table, ratio, q)

    print(table.render())
    if q:
        notes.append("--quick: small grids; the targets are meant for 2001 x 2001 (kernel, speed-up) and 4001 x 4001")
    notes.append(
        "RSS of forked workers counts pages shared with the main process; tree = largest single process (VmHWM)"
    )
    load_end = os.getloadavg()[0]
    notes.append(f"load average (1 min): {load_start:.2f} at the start, {load_end:.2f} at the end")
    if load_start > 0.5:
        notes.append("other processes were running at the start: the figures are pessimistic, rerun on an idle machine")
    for note in notes:
        print(f"note: {note}")
    print(f"bench took {time.perf_counter() - t_start:.0f} s")
    return 0


# ------------------------------------------------------------------ 7. dask executor


def dask_section(table: Table, quick: bool) -> None:
    """The dask.distributed executor against the process pool (scripts/bench_dask.py)."""
    sys.path.insert(0, str(ROOT / "scripts"))
    from bench_dask import measure

    n = 501 if quick else 2001
    table.section(f"dask executor: run_sweep of case1 {n} x {n} with the file (best of 2)")
    for label, value in measure(n):
        table.add(label, value)


# ------------------------------------------------------------------ 5. design study

STUDY = ROOT / "configs" / "study_paper_family.yaml"


def study_section(table: Table, cli: str, tmp: Path, quick: bool, repeat: int) -> tuple[float, float]:
    """The paper's design family at 201 x 201 (101 with --quick); returns the CLI's wall time
    and the best evaluate_designs time with 2 workers."""
    from cdprstiff.run.study import enumerate_designs, evaluate_designs, load_study

    n = 101 if quick else 201
    study = load_study(STUDY).with_grid(n)
    t0 = time.perf_counter()
    designs = enumerate_designs(study)
    t_enum = time.perf_counter() - t0
    points = len(designs) * study.grid.n_points
    table.section(f"design study: {STUDY.name}, {len(designs)} designs at {n} x {n} (best of {repeat})")
    table.add("enumerate the distinct designs", f"{t_enum * 1e3:6.1f} ms")
    best = {}
    for workers in (1, 2):
        print(f"  study, evaluate_designs, {workers} worker(s)", file=sys.stderr)
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            evaluate_designs(study, designs, workers=workers)
            times.append(time.perf_counter() - t0)
        best[workers] = min(times)
        table.add(
            f"evaluate_designs, {workers} worker" + ("s (pool start included)" if workers > 1 else ", in-process"),
            f"{best[workers]:6.2f} s  ({len(designs) / best[workers]:.0f} designs/s, "
            f"{points / best[workers] / 1e6:.2f} M pts/s)",
        )
    table.add("  per 1000 designs, 2 workers", f"{best[2] * 1000 / len(designs):6.2f} s")
    cmd = [cli, "study", str(STUDY), "--n", str(n), "-o", str(tmp / "study.h5"), "-q"]
    print(f"  cdprstiff study {STUDY.name} --n {n}", file=sys.stderr)
    wall, _ = timed(cmd, 3, tmp)
    table.add(f"`cdprstiff study {STUDY.name} --n {n}`, process start to exit", f"{wall:6.2f} s")
    return wall, best[2]


# evaluate_designs of the paper family at 201 x 201 with 2 workers when issue 12 was filed
STUDY_BEFORE = 1.18


def study_target(table: Table, wall: float, evaluate: float, quick: bool) -> None:
    n = 101 if quick else 201
    table.add(f"design study, paper family at {n} x {n}, end to end", f"{wall:6.2f} s", "< 60 s", wall < 60)
    table.add(
        f"design study, evaluate_designs at {n} x {n}, 2 workers",
        f"{evaluate:6.2f} s",
        f"<= {STUDY_BEFORE / 2:.2f} s (2x {STUDY_BEFORE} s)",
        evaluate <= STUDY_BEFORE / 2 if not quick else None,
    )


def study_main(args) -> int:
    """Only the design study section and its target."""
    bindir = Path(sys.executable).parent
    cli = str(bindir / "cdprstiff") if (bindir / "cdprstiff").exists() else shutil.which("cdprstiff")
    if cli is None:
        raise SystemExit("the cdprstiff console script is not installed (run `make install`)")
    table = Table()
    load_start = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="cdprstiff-bench-") as tmpname:
        wall, evaluate = study_section(table, cli, Path(tmpname), args.quick, args.repeat or (2 if args.quick else 3))
    table.section("targets")
    study_target(table, wall, evaluate, args.quick)
    print(table.render())
    print(f"note: load average (1 min): {load_start:.2f} at the start, {os.getloadavg()[0]:.2f} at the end")
    return 0


# ------------------------------------------------------------------ 6. LP wrench feasibility

LP_TARGET = 5000  # grid points per second, Case 1, 2 workers


def lp_run(robot, workers: int, options) -> float:
    """Wall time of the whole iter_chunks over the robot's grid with ``options``."""
    geom = geometry_from_robot(robot)
    xs, ys = robot.grid.xs, robot.grid.ys
    t0 = time.perf_counter()
    stats = sweep_mod.Statistics(ys.size, xs.size, sweep_mod.count_keys(options))
    for chunk in sweep_mod.iter_chunks(geom, xs, ys, workers, CHUNK, options=options):
        stats.add(chunk)
    dt = time.perf_counter() - t0
    summary = stats.summary()
    if summary.get("n_lp_unsolved") or summary.get("n_qp_unsolved"):
        print(
            f"  note: {summary.get('n_lp_unsolved')} LPs, {summary.get('n_qp_unsolved')} QPs not solved",
            file=sys.stderr,
        )
    return dt


def lp_section(table: Table, quick: bool) -> float:
    """LPs per second for Case 1 (1 and 2 workers) beside cvxpy per point; returns the 2-worker rate."""
    from cdprstiff.kernels import solvers
    from cdprstiff.kernels.kinematics import jacobian_rows
    from cdprstiff.options import Compute

    n = 101 if quick else 201
    repeat = 2
    robot = load_robot(CASE1).with_grid(n=n)
    npts = robot.grid.n_points
    lp = Compute(wfw_method="lp")
    table.section(f"LP wrench feasibility (M = 32), case1, {n} x {n} grid, iter_chunks in memory (best of {repeat})")
    rates = {}
    for workers in (1, 2):
        print(f"  LP, case1 {n} x {n}, {workers} worker(s)", file=sys.stderr)
        best = min(lp_run(robot, workers, lp) for _ in range(repeat))
        rates[workers] = npts / best
        plural = "s (pool start included)" if workers > 1 else ", in-process"
        table.add(f"clarabel, one solver updated per point, {workers} worker{plural}", f"{rates[workers]:7.0f} pts/s")
    # cvxpy, a fresh problem per point, on points spread over the grid (inside and outside the WFW)
    geom = geometry_from_robot(robot)
    rng = np.random.default_rng(0)
    m = 50 if quick else 200
    px, py = rng.uniform(-1, 1, (2, m))
    jx, jy, _ = jacobian_rows(geom, px, py)
    ws = [-np.array([[a[p] for a in jx], [a[p] for a in jy]]) for p in range(m)]
    print(f"  LP, cvxpy per point, {m} points", file=sys.stderr)
    solvers.wfw_alpha_cvxpy(ws[0], geom.tmin, geom.tmax, geom.center, geom.radius)  # imports cvxpy
    t0 = time.perf_counter()
    for w in ws:
        solvers.wfw_alpha_cvxpy(w, geom.tmin, geom.tmax, geom.center, geom.radius)
    cvx = m / (time.perf_counter() - t0)
    table.add("cvxpy, a fresh problem per point, 1 worker (for comparison)", f"{cvx:7.0f} pts/s")
    t_py, _ = timed([sys.executable, "-c", "pass"], 3)
    t_cvx, _ = timed([sys.executable, "-c", "import cvxpy"], 3)
    table.add("  cvxpy import (paid only where a cvxpy model is solved)", f"{t_cvx - t_py:7.2f} s")
    # the full model: closed-form tensions for three cables, vectorised like the elastic path
    nf = 501 if quick else 1001
    full_robot = load_robot(CASE1).with_grid(n=nf)
    print(f"  full model, case1 {nf} x {nf}, 2 workers", file=sys.stderr)
    best = min(lp_run(full_robot, 2, Compute(model="full")) for _ in range(repeat))
    table.add(
        f"full model (closed-form tensions), case1 {nf} x {nf}, 2 workers", f"{nf * nf / best / 1e6:7.2f} M pts/s"
    )
    return rates[2]


def lp_target(table: Table, rate: float) -> None:
    table.add(
        "LP wrench feasibility, case1, 2 workers", f"{rate:7.0f} pts/s", f">= {LP_TARGET} pts/s", rate >= LP_TARGET
    )


def lp_main(args) -> int:
    """Only the LP section and its target."""
    table = Table()
    load_start = os.getloadavg()[0]
    rate = lp_section(table, args.quick)
    table.section("targets")
    lp_target(table, rate)
    print(table.render())
    print(f"note: load average (1 min): {load_start:.2f} at the start, {os.getloadavg()[0]:.2f} at the end")
    return 0


# ------------------------------------------------------------------ 8. the limit, compression

LIMIT = ROOT / "scripts" / "limit_serial.py"


def _first_best(cmd: list[str], cwd: Path, repeat: int = 3) -> tuple[float, float, subprocess.CompletedProcess]:
    times, proc = [], None
    for _ in range(repeat):
        t, proc = timed(cmd, 1, cwd)
        times.append(t)
    return times[0], min(times), proc


def limit_section(table: Table, cli: str, tmp: Path, quick: bool) -> float:
    """The sweep end to end beside the serial limit process; the cost of compression.
    Returns project / limit (best of 3 each)."""
    n = 1001 if quick else 4001
    load = os.getloadavg()[0]
    table.section(f"the limit: case1 --n {n}, process start to exit (first / best of 3; load {load:.2f})")
    print(f"  limit: scripts/limit_serial.py case1 {n}", file=sys.stderr)
    lim_first, lim_best, proc = _first_best([sys.executable, str(LIMIT), "case1", str(n), str(tmp / "lim.h5")], tmp)
    parts = json.loads(proc.stdout)
    print(f"  limit: cdprstiff sweep case1 --n {n} --workers 2", file=sys.stderr)
    cmd = [cli, "sweep", "case1", "--n", str(n), "--workers", "2", "-q", "-o", str(tmp / "proj.h5")]
    pro_first, pro_best, _ = _first_best(cmd, tmp)
    npts = n * n
    table.add(
        "limit: serial, 256-row blocks, one h5py write per field",
        f"{lim_first:6.2f} / {lim_best:5.2f} s  (kernel {parts['kernel_s']:.2f} s, writes {parts['write_s']:.2f} s)",
    )
    table.add(
        "cdprstiff sweep --workers 2 (pool, checksums, record of chunks)",
        f"{pro_first:6.2f} / {pro_best:5.2f} s  ({npts / pro_best / 1e6:.2f} M pts/s)",
    )
    ratio = pro_best / lim_best
    table.add("  project / limit (best of 3 each)", f"{ratio:6.2f}")
    nc = 501 if quick else 2001
    table.section(f"--compress: case1 --n {nc}, 2 workers, process start to exit (best of 3)")
    base = None
    for compress in (None, "lzf", "gzip"):
        out = tmp / f"c{compress}.h5"
        extra = ["--compress", compress] if compress else []
        cmd = [cli, "sweep", "case1", "--n", str(nc), "--workers", "2", "-q", "-o", str(out), *extra]
        print(f"  {' '.join(cmd[1:])}", file=sys.stderr)
        _, best, _ = _first_best(cmd, tmp)
        size = out.stat().st_size
        if base is None:
            base = (best, size)
        table.add(
            f"{compress or 'uncompressed'}",
            f"{best:6.2f} s ({best / base[0]:.1f} x)  {mb(size)} ({100 * size / base[1]:.0f} %)",
        )
    return ratio


def limit_target(table: Table, ratio: float, quick: bool) -> None:
    n = 1001 if quick else 4001
    table.add(f"end to end, sweep case1 --n {n} -w 2 / the serial limit", f"{ratio:6.2f}", "<= 1.0", ratio <= 1.0)


def limit_main(args) -> int:
    cli = str(Path(sys.executable).parent / "cdprstiff")
    table = Table()
    with tempfile.TemporaryDirectory(prefix="cdprstiff-bench-") as tmpname:
        ratio = limit_section(table, cli, Path(tmpname), args.quick)
    table.section("targets")
    limit_target(table, ratio, args.quick)
    print(table.render())
    print(f"note: load average (1 min) at the end: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
