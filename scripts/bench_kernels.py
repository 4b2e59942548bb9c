"""Compiled kernels of every robot class: compile time and throughput (the kernel rows of bench.py).

    python scripts/bench_kernels.py [--quick] [--repeat R]
    python scripts/bench_kernels.py --against REV [--only LABEL ...] [--rounds R] [--quick]

- compile time: ``compiled.warm_up`` of each class in a fresh process with an empty
  NUMBA_CACHE_DIR (first run: compiles and writes the cache) and again (cached: loads);
- throughput: the grid-rows kernel over a whole grid in blocks of 256 rows into reused
  buffers, 1 worker in-process and 2 forked workers (half the rows each; the parent warms
  up before forking, the pool is running before the clock starts), first and best of R on
  the wall clock (the targets' measure), and the best on the busiest worker's CPU time (the
  kernels' speed where other processes share the machine); for the planar
  point mass side by side with the numpy reference (tests/reference_numpy.py) in the same run.
Robots: Case 1, synthetic 6/12/24-cable planar point masses (bench.synthetic_yaml), and
synthetic spatial point (8 cables), planar rigid (5) and spatial rigid (8) robots.

``--against REV`` compares this tree's kernels with those of a git revision side by side in one
process (``side_by_side``): this machine's speed moves by 30 % within minutes, so two rows
measured minutes apart cannot show a kernel change of 5 or 10 %; alternating rounds can.
"""

from __future__ import annotations

import argparse
import importlib
import multiprocessing
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
sys.path.insert(0, str(ROOT / "tests"))

from cdprstiff.kernels.compiled import warm_up  # noqa: E402

BLOCK = 256
COMPILE_BOUND = 180  # s, a class's kernels compiled with an empty cache (about 90 s today)
CORNERS = np.array([[sx, sy, sz] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)], float)


def package_api(package: str) -> SimpleNamespace:
    """What ``robots`` and ``side_by_side`` use of an importable copy of the package.
    Raises ValueError (one line) for a copy without them (a revision before the compiled
    kernels of every class)."""
    try:
        geometry = importlib.import_module(f"{package}.kernels.geometry")
        robot = importlib.import_module(f"{package}.robot")
        compiled = importlib.import_module(f"{package}.kernels.compiled")
        return SimpleNamespace(
            geometry_from_robot=geometry.geometry_from_robot,
            make_geometry=geometry.make_geometry,
            load_robot=robot.load_robot,
            parse_robot=robot.parse_robot,
            compiled=compiled,
        )
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"{package} has not got the interface the kernel rows use ({exc})") from None


def robots(quick: bool, api=None):
    """(label, geometry, xs, list of row-coordinate dicts of at most BLOCK rows, n_points).

    ``api`` (``package_api``) builds the geometries with another copy of the package; default
    this tree's."""
    from bench import synthetic_yaml

    api = api or package_api("cdprstiff")
    out = []

    def planar(label, robot, n):
        g = api.geometry_from_robot(robot)
        xs = np.linspace(-1, 1, n)
        ys = np.linspace(-1, 1, n)
        out.append((label, g, xs, [{"y": ys[i : i + BLOCK]} for i in range(0, n, BLOCK)], n * n))

    n2 = 501 if quick else 2001
    planar("case1 (3 cables), planar point", api.load_robot(ROOT / "configs" / "case1.yaml"), n2)
    planar("synthetic 6 cables, planar point", api.parse_robot(synthetic_yaml(6)), n2 // 2 + 1)
    planar("synthetic 12 cables, planar point", api.parse_robot(synthetic_yaml(12)), n2 // 2 + 1)
    planar("synthetic 24 cables, planar point", api.parse_robot(synthetic_yaml(24)), n2 // 4 + 1)

    # spatial point mass, 8 cables from the corners of a 4 x 3 x 2 m frame
    sp = api.make_geometry(CORNERS * [2.0, 1.5, 1.0], np.eye(8, dtype=int), force_center=[0, 0, 0.3], force_radius=0.1)
    n3 = 41 if quick else 101
    out.append(("spatial point, 8 cables", sp, *_grid3(n3, [1.6, 1.1, 0.7]), n3**3))

    # planar rigid body, 5 cables (one a differential through platform pulleys)
    ang = np.deg2rad([90, 162, 234, 306, 18, 54])
    ground = 2.0 * np.column_stack([np.cos(ang), np.sin(ang)])
    twist = 0.3 * np.array([1, -1, 1, -1, 1, -1])  # alternating: wrench-closed over the grid
    body = 0.15 * np.column_stack([np.cos(ang + twist), np.sin(ang + twist)])
    mult = np.zeros((5, 6), dtype=np.int64)
    mult[np.arange(5), np.arange(5)] = 1
    mult[0, 5] = 1
    pr = api.make_geometry(ground, mult, body=body, force_center=[0, 0.1], force_radius=0.05, moment_radius=0.01)
    xs = np.linspace(-1.2, 1.2, n2 // 2 + 1)
    ys = np.linspace(-1.2, 1.2, n2 // 2 + 1)
    out.append(
        (
            "planar rigid, 5 cables",
            pr,
            xs,
            [{"y": ys[i : i + BLOCK]} for i in range(0, ys.size, BLOCK)],
            xs.size * ys.size,
        )
    )

    # spatial rigid body, 8 cables (IPAnema-like crossed cables)
    srg = api.make_geometry(
        CORNERS * [2.0, 1.5, 1.0],
        np.eye(8, dtype=int),
        body=CORNERS[[1, 0, 3, 2, 5, 4, 7, 6]] * [0.15, 0.1, 0.1],
        tmin=np.full(8, 0.1),
        tmax=np.full(8, 10.0),
        force_center=[0, 0, -5],
        force_radius=1.0,
        moment_radius=0.1,
        orientation=(0.0, 0.0, 0.1),
    )
    n6 = 21 if quick else 51
    out.append(("spatial rigid, 8 cables", srg, *_grid3(n6, [1.5, 1.0, 0.6]), n6**3))
    return out


def _grid3(n, half):
    xs = np.linspace(-half[0], half[0], n)
    ys = np.linspace(-half[1], half[1], n)
    zs = np.linspace(-half[2], half[2], n)
    zz, yy = np.meshgrid(zs, ys, indexing="ij")
    zz, yy = zz.ravel(), yy.ravel()
    return xs, [{"z": zz[i : i + BLOCK], "y": yy[i : i + BLOCK]} for i in range(0, zz.size, BLOCK)]


def _run_blocks(geom, xs, blocks, numpy_ref=False, compiled=None):
    """The blocks in turn into one reused buffer, through this tree's compiled kernels, or
    ``compiled`` (another copy's ``kernels.compiled``, ``package_api``), or the numpy
    reference; returns the count of WCW points."""
    compiled = compiled or package_api("cdprstiff").compiled
    out = compiled.empty_fields(geom.robot_class, (BLOCK, xs.size))
    args = compiled.kernel_module(geom.robot_class).kernel_args(geom)
    wcw = 0
    for b in blocks:
        k = b["y"].size
        view = {name: v[:k] for name, v in out.items()}
        if numpy_ref:
            import reference_numpy

            reference_numpy.evaluate(geom, xs[None, :], b["y"][:, None], out=view)
        else:
            compiled.evaluate_rows(geom, xs, b, view, args)
        wcw += int(np.count_nonzero(view["wcw"]))
    return wcw


_JOB: dict = {}


def _worker(part: int) -> float:
    """CPU seconds of this worker's half of the grid."""
    geom, xs, blocks, numpy_ref = _JOB["job"]
    c0 = time.process_time()
    _run_blocks(geom, xs, blocks[part::2], numpy_ref)
    return time.process_time() - c0


def _ready(_: int) -> int:
    return os.getpid()


def throughput(geom, xs, blocks, workers: int, numpy_ref=False) -> tuple[float, float]:
    """(wall seconds, CPU seconds of the busiest worker) for the whole grid with 1 worker
    in-process or 2 forked workers.

    The pool is started (and its workers running) before the clock starts: the rows measure
    the kernels, not process start-up (the end-to-end rows of bench.py include it). The CPU
    time is what the wall time would be with a core per worker: on a machine that other
    processes share, it shows the kernels' speed where the wall clock shows the machine's.
    """
    warm_up(geom)
    if workers == 1:
        t0, c0 = time.perf_counter(), time.process_time()
        _run_blocks(geom, xs, blocks, numpy_ref)
        return time.perf_counter() - t0, time.process_time() - c0
    _JOB["job"] = (geom, xs, blocks, numpy_ref)
    with multiprocessing.get_context("fork").Pool(workers) as pool:
        pool.map(_ready, range(workers))
        t0 = time.perf_counter()
        cpu = pool.map(_worker, range(workers), chunksize=1)
        return time.perf_counter() - t0, max(cpu)


def checkout_package(rev: str) -> str:
    """Import name of the package as it is at git revision ``rev``: ``git archive`` of its
    cdprstiff/ into a directory of the temp dir named after the commit, kept between runs
    (its numba cache too, so a second side-by-side run with the same revision loads), and put
    on sys.path as package ``cdprstiff_<commit[:12]>`` (the package's imports are relative).
    Raises ValueError (one line) for a revision git does not know."""
    proc = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}"],
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        raise ValueError(f"--against: git does not know the revision {rev!r} in {ROOT}")
    sha = proc.stdout.strip()
    name = f"cdprstiff_{sha[:12]}"
    base = Path(tempfile.gettempdir()) / "cdprstiff-against"
    if not (base / name / "__init__.py").exists():
        base.mkdir(exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=base, prefix=f".{name}-"))
        try:
            archive = subprocess.run(
                ["git", "-C", str(ROOT), "archive", sha, "cdprstiff"], capture_output=True, check=True
            ).stdout
            subprocess.run(["tar", "-x", "-C", str(tmp)], input=archive, check=True)
            # a rename: a run killed here leaves no half-extracted package under the name
            os.replace(tmp / "cdprstiff", base / name)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    if str(base) not in sys.path:
        sys.path.insert(0, str(base))
    return name


def _field_differences(a: dict, b: dict) -> str:
    """'bitwise equal', or per field that differs the number of its points that differ (NaN
    equal to NaN) and the largest finite difference."""
    diffs = []
    for name, x in a.items():
        y = b.get(name)
        if y is None or x.shape != y.shape:
            diffs.append(f"{name} missing or of another shape")
            continue
        if x.tobytes() == y.tobytes():
            continue
        fx, fy = x.astype(float), y.astype(float)
        same = (fx == fy) | (np.isnan(fx) & np.isnan(fy))
        d = np.abs(fx - fy)[~same]
        d = d[np.isfinite(d)]
        size = f", max |d| {d.max():.2g}" if d.size else ""
        diffs.append(f"{name} {np.count_nonzero(~same)} points{size}" if (~same).any() else f"{name} signed zeros")
    return "bitwise equal" if not diffs else "differ: " + "; ".join(diffs)


def side_by_side(rev: str, only: list[str], rounds: int, quick: bool) -> list[str]:
    """This tree's kernels against those of git revision ``rev`` in one process, on one core.

    Per robot of ``robots`` (those whose label contains a string of ``only``, or all): each
    copy builds its geometry and runs the grid as the throughput rows do (``_run_blocks``),
    first one block untimed (compiles or loads), then ``rounds`` rounds alternating
    REV, this tree; best of the rounds. The fields of the first pass are compared byte for
    byte. Returns the printed lines."""
    ref = package_api(checkout_package(rev))
    this = package_api("cdprstiff")
    lines = [f"side by side, one process, 1 core: {rev} (A) against this tree (B), best of {rounds} alternating rounds"]
    print(lines[0], flush=True)
    pairs = zip(robots(quick, ref), robots(quick, this), strict=True)
    for (label, geom_a, xs, blocks, npts), (_, geom_b, *_) in pairs:
        if only and not any(w in label for w in only):
            continue
        sides = ((ref.compiled, geom_a, []), (this.compiled, geom_b, []))
        first = [compiled.evaluate_rows(geom, xs, blocks[0]) for compiled, geom, _ in sides]  # compiles
        for _ in range(rounds):
            for compiled, geom, times in sides:
                t0 = time.perf_counter()
                _run_blocks(geom, xs, blocks, compiled=compiled)
                times.append(time.perf_counter() - t0)
        a, b = (npts / min(times) / 1e6 for _, _, times in sides)
        line = (
            f"{label:36s} A {a:6.2f}  B {b:6.2f} M pts/s  B/A {b / a:5.2f}   "
            f"fields of the first block: {_field_differences(*first)}"
        )
        lines.append(line)
        print(line, flush=True)
    return lines


COMPILE_CODE = """
import time, sys
t0 = time.perf_counter()
sys.path.insert(0, {scripts!r})
from bench_kernels import robots
from cdprstiff.kernels.compiled import warm_up
t1 = time.perf_counter()
seen = set()
for label, geom, *_ in robots(True):
    if geom.robot_class in seen:
        continue
    seen.add(geom.robot_class)
    t = time.perf_counter()
    warm_up(geom)
    print(geom.robot_class, time.perf_counter() - t)
print("imports", t1 - t0)
"""


def compile_times() -> dict[str, tuple[float, float]]:
    """Per class: (first run with an empty cache, cached run) of warm_up, in fresh processes."""
    with tempfile.TemporaryDirectory(prefix="cdprstiff-numba-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        runs = []
        for _ in range(2):
            code = COMPILE_CODE.format(scripts=str(ROOT / "scripts"))
            proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
            runs.append({line.split()[0]: float(line.split()[1]) for line in proc.stdout.splitlines()})
    return {k: (runs[0][k], runs[1][k]) for k in runs[0]}


def kernel_rows(quick: bool, repeat: int) -> list[tuple[str, str, str, bool | None]]:
    """The rows (what, measured, target, verdict) of the kernel section."""
    rows = []
    for cls, (first, cached) in compile_times().items():
        # the project's own bound on a first sweep's compile (not issue 12's): it caught six
        # inlined copies of the 3-D fold that took 588 s
        bound = COMPILE_BOUND if cls != "imports" else None
        rows.append(
            (
                f"compile {cls}: empty cache / cached (warm_up, fresh process)",
                f"{first:6.2f} s / {cached:5.3f} s",
                f"empty <= {bound} s" if bound else "",
                None if bound is None else first <= bound,
            )
        )
    targets = {
        "case1 (3 cables), planar point": 25,
        "synthetic 12 cables, planar point": 4,
        "spatial point, 8 cables": 5,
        "planar rigid, 5 cables": 8,
        "spatial rigid, 8 cables": 0.5,
    }
    for label, geom, xs, blocks, npts in robots(quick):
        for workers in (1, 2):
            runs = [throughput(geom, xs, blocks, workers) for _ in range(repeat)]
            rate = [npts / wall / 1e6 for wall, _ in runs]
            cpu_rate = max(npts / cpu / 1e6 for _, cpu in runs)
            measured = f"{rate[0]:6.2f} / {max(rate):6.2f} M pts/s (CPU time: {cpu_rate:6.2f})"
            target = targets.get(label) if workers == 2 else None
            verdict = None if target is None else max(rate) >= target
            rows.append(
                (
                    f"{label}, {workers} worker{'s' if workers > 1 else ''}",
                    measured,
                    f">= {target} M pts/s" if target else "",
                    verdict,
                )
            )
            if geom.robot_class == "planar_point":
                t = min(throughput(geom, xs, blocks, workers, numpy_ref=True)[0] for _ in range(max(1, repeat - 1)))
                rows.append(
                    (
                        f"  numpy reference, same grid, {workers} worker{'s' if workers > 1 else ''}",
                        f"{npts / t / 1e6:6.2f} M pts/s",
                        "",
                        None,
                    )
                )
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--against", metavar="REV", help="side by side with the kernels of git revision REV (one process)")
    ap.add_argument(
        "--only", action="append", default=[], metavar="LABEL", help="with --against: robots whose label has LABEL"
    )
    ap.add_argument("--rounds", type=int, default=7, help="with --against: alternating rounds (best of them)")
    args = ap.parse_args(argv)
    if args.against:
        try:
            side_by_side(args.against, args.only, args.rounds, args.quick)
        except ValueError as exc:
            print(f"bench_kernels: {exc}", file=sys.stderr)
            return 2
        return 0
    load0 = os.getloadavg()
    rows = kernel_rows(args.quick, args.repeat)
    width = max(len(r[0]) for r in rows)
    for what, measured, target, verdict in rows:
        v = "" if verdict is None else ("PASS" if verdict else "FAIL")
        print(f"{what:<{width}}  {measured:<46}  {target:<15}  {v}")
    loads = ", ".join(f"{x:.2f}" for x in load0), ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"note: load average (1, 5, 15 min) {loads[0]} at the start, {loads[1]} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
