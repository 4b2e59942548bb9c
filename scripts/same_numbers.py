"""Prove that no number changed: every bundled robot swept by this tree and by a git revision, compared bit for bit.

    python scripts/same_numbers.py --against REV [--n-planar N] [--n-spatial N] [--n-lp-spatial N]
                                   [--keep DIR] [--only CONFIG ...] [--all]
    python scripts/same_numbers.py --against REV --bench [--rounds R] [--keep DIR]

REV is checked out as a detached git worktree (in a temp dir, removed after; or DIR/tree with
``--keep DIR``, made once and reused, with its numba cache and its sweep outputs, DIR/out/).
Each tree runs as a user runs it: ``python -m cdprstiff`` with PYTHONPATH=<tree>, cwd=<tree>.

Cases: every bundled robot of this tree (``cdprstiff.robot.bundled.bundled_names()``, i.e.
configs/*.yaml but study_*.yaml), with ``--model elastic`` and ``--model full``, plus one
``--wfw-method lp`` case per robot class (its first bundled robot), each
``sweep CONFIG --n N --model M [--wfw-method lp] -o FILE --workers 2 --quiet``. N: --n-planar
(41, a 41 x 41 grid) for the planar classes, --n-spatial (9, 9^3 poses) for the spatial ones,
--n-lp-spatial (6) for the spatial LP cases (a spatial rigid LP sweep solves one LP of about
50 ms per pose). A robot bundled in REV but not here is a difference; one new here is listed.

Compared (``compare_files``), every object of the two HDF5 files, byte for byte (dtype, shape
and ``.tobytes()``, so NaN payloads and signed zeros count), and the sets of names equal:
- every root dataset: the fields, the grid axes (the dimension scales x, y, z, phi, cable);
- every attribute of those datasets (units, long_name, CLASS, NAME), and which scales each
  dimension is attached to (by name), instead of DIMENSION_LIST and REFERENCE_LIST (HDF5
  object references: addresses inside the file);
- every attribute of group ``summary`` (and any dataset in it);
- every root attribute (robot_yaml, model, wfw_method, solver, tolerances, complete, ...),
  ``robot_path`` relative to its tree;
- the per-row statistics of group ``chunks`` (n_wcw, sum_lambda_min, ...: one value per grid
  row, whatever the chunks; the summary is computed from them).
Skipped, chunk bookkeeping and run metadata that a change of no number may move:
- root attributes ``created`` (a timestamp) and ``cdprstiff_version`` (a version string);
- ``chunks`` attributes ``rows_per_chunk``, ``n_chunks`` (the chunking, chosen from the work
  per point: a speed change may retune it), ``summary_crc32``, ``axes_crc32`` (CRC-32s of
  what is compared above directly; files before them have none);
- ``chunks/done`` (the chunks' done flags) and ``chunks/crc32`` (per-chunk CRC-32s: they follow
  the chunk boundaries; the bytes they cover are compared above);
- the HDF5 storage layout (contiguous or chunked storage, filters): not values.

One line per case, "same" or the first difference (the object, how many values differ, the
max abs difference; --all: every difference); exit code 1 if any case differs or fails.

``--bench``: the wall clock of ``sweep case1 --n 1501`` and ``sweep spatial_rigid8 --n 17``
(default workers, a fresh output file), each tree's numba cache warmed by one untimed run
first, then R rounds (5) interleaved old, new, old, new, ...; prints the medians and new/old
(exit code 1 above 1.10).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parent.parent  # this tree
PYTHON = sys.executable
SWEEP_TIMEOUT = 900  # s
WORKERS = "2"
RATIO_TARGET = 1.10
BENCH = (("case1", 1501), ("spatial_rigid8", 17))

ROOT_ATTRS_SKIPPED = ("created", "cdprstiff_version")
PATH_ATTRS = ("robot_path",)  # compared relative to their tree
CHUNKS = "chunks"
CHUNK_ATTRS_SKIPPED = ("rows_per_chunk", "n_chunks", "summary_crc32", "axes_crc32")
CHUNK_DATASETS_SKIPPED = ("done", "crc32")
REFERENCE_ATTRS = ("DIMENSION_LIST", "REFERENCE_LIST")  # compared as scale names instead

LISTING = """
import json, cdprstiff
from cdprstiff.robot import load_robot
from cdprstiff.robot.bundled import bundled_names, resolve
robots = {name: load_robot(resolve(name)).robot_class for name in bundled_names()}
print(json.dumps({"package": cdprstiff.__file__, "robots": robots}))
"""


# ---------------------------------------------------------------- comparing two result files


def _plain(value):
    """A stored string (str or bytes, or an array of them) as str, for comparison."""
    if isinstance(value, bytes):
        return value.decode("utf-8", "surrogateescape")
    if isinstance(value, np.ndarray) and value.dtype.kind in "OSU":
        return [_plain(v) for v in value.tolist()]
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


def value_difference(a, b) -> str | None:
    """None when ``a`` and ``b`` are the same bytes (dtype, shape, ``.tobytes()``), else what differs."""
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind in "OSU" or b.dtype.kind in "OSU":  # strings: by value, not by pointer
        if a.dtype.kind != b.dtype.kind or a.shape != b.shape:
            return f"dtype/shape {a.dtype}{a.shape} vs {b.dtype}{b.shape}"
        return None if _plain(a) == _plain(b) else f"{_short(_plain(a))} vs {_short(_plain(b))}"
    if a.dtype != b.dtype:
        return f"dtype {a.dtype} vs {b.dtype}"
    if a.shape != b.shape:
        return f"shape {a.shape} vs {b.shape}"
    if a.tobytes() == b.tobytes():
        return None
    fa, fb = np.ascontiguousarray(a).reshape(-1), np.ascontiguousarray(b).reshape(-1)
    if a.dtype.fields is not None or a.dtype.itemsize == 0:
        return "bytes differ"
    rows_a = fa.view(np.uint8).reshape(fa.size, -1)
    rows_b = fb.view(np.uint8).reshape(fb.size, -1)
    differ = (rows_a != rows_b).any(axis=1)
    da, db = fa[differ], fb[differ]
    parts = [f"{int(differ.sum())} of {fa.size} values differ"]
    if a.dtype.kind in "fc":
        nan_a, nan_b = np.isnan(da), np.isnan(db)
        both = ~nan_a & ~nan_b
        with np.errstate(invalid="ignore", over="ignore"):
            gap = np.abs(da[both].astype(np.complex128 if a.dtype.kind == "c" else np.float64) - db[both])
        gap = np.where(np.isnan(gap), np.inf, gap)  # inf vs -inf
        if both.any():
            parts.append(f"max abs diff {gap.max():.3g}")
            zeros = (da[both] == db[both]).sum()  # equal as numbers: +0 vs -0
            if zeros:
                parts.append(f"{zeros} signed zeros")
        if (nan_a ^ nan_b).any():
            parts.append(f"{int((nan_a ^ nan_b).sum())} NaN vs number")
        if (nan_a & nan_b).any():
            parts.append(f"{int((nan_a & nan_b).sum())} NaN payloads")
    elif a.dtype.kind in "iub":
        gap = np.abs(da.astype(np.float64) - db.astype(np.float64))
        parts.append(f"max abs diff {gap.max():.6g}")
    return ", ".join(parts)


def _short(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _relative(value, tree: Path | None):
    """A path attribute relative to its tree (the two trees' copies of one config)."""
    if tree is None:
        return value
    path = Path(str(_plain(value)))
    try:
        return str(path.resolve().relative_to(tree.resolve()))
    except ValueError:
        return value


def _scales(d: h5py.Dataset) -> list[tuple[str, list[str]]]:
    """Each dimension's label and the names of the scales attached to it."""
    return [(dim.label, sorted(s.name for s in dim.values())) for dim in d.dims]


def _objects(f: h5py.File) -> dict[str, h5py.Group | h5py.Dataset]:
    """Every group and dataset of ``f`` by its path, the root "/" too."""
    found: dict[str, h5py.Group | h5py.Dataset] = {"/": f}

    def add(name: str, obj) -> None:
        found["/" + name] = obj

    f.visititems(add)
    return found


def _skipped_object(path: str) -> bool:
    return path in {f"/{CHUNKS}/{name}" for name in CHUNK_DATASETS_SKIPPED}


def _skipped_attr(path: str, key: str) -> bool:
    if key in REFERENCE_ATTRS:
        return True
    if path == "/":
        return key in ROOT_ATTRS_SKIPPED
    return path == f"/{CHUNKS}" and key in CHUNK_ATTRS_SKIPPED


def _order(path: str) -> tuple[int, str]:
    """Fields and axes first, then the summary, the per-row statistics, the groups."""
    top = path.strip("/").split("/")[0]
    return ({"": 3, "summary": 1, CHUNKS: 2}.get(top, 0), path)


def compare_files(new: Path, old: Path, new_tree: Path | None = None, old_tree: Path | None = None) -> list[str]:
    """What differs between two sweep results (empty: the same), the fields first; see the
    module docstring for what is compared and what is skipped."""
    out: list[str] = []
    with h5py.File(new, "r") as fa, h5py.File(old, "r") as fb:
        objs_a, objs_b = _objects(fa), _objects(fb)
        for path in sorted(set(objs_a) | set(objs_b), key=_order):
            if _skipped_object(path):
                continue
            if path not in objs_b or path not in objs_a:
                out.append(f"{path}: only in the {'new' if path in objs_a else 'old'} file")
                continue
            a, b = objs_a[path], objs_b[path]
            if isinstance(a, h5py.Dataset) != isinstance(b, h5py.Dataset):
                out.append(f"{path}: a dataset in one file, a group in the other")
                continue
            if isinstance(a, h5py.Dataset):
                why = value_difference(a[()], b[()])
                if why:
                    out.append(f"{path}: {why}")
                if _scales(a) != _scales(b):
                    out.append(f"{path}: dimension scales {_scales(a)} vs {_scales(b)}")
            keys = {k for k in (*a.attrs, *b.attrs) if not _skipped_attr(path, k)}
            for key in sorted(keys):
                if key not in a.attrs or key not in b.attrs:
                    out.append(f"{path} attribute {key}: only in the {'new' if key in a.attrs else 'old'} file")
                    continue
                va, vb = a.attrs[key], b.attrs[key]
                if path == "/" and key in PATH_ATTRS:
                    va, vb = _relative(va, new_tree), _relative(vb, old_tree)
                why = value_difference(va, vb)
                if why:
                    out.append(f"{path} attribute {key}: {why}")
    return out


# ---------------------------------------------------------------- running the two trees


def git(*args: str, cwd: Path = ROOT) -> str:
    return subprocess.run(["git", "-C", str(cwd), *args], check=True, capture_output=True, text=True).stdout.strip()


def cli(tree: Path, args: list[str], timeout: float = SWEEP_TIMEOUT) -> subprocess.CompletedProcess:
    """``python -m cdprstiff ARGS`` of ``tree`` (PYTHONPATH and cwd: the tree, so that its own
    package is imported, not this one's)."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    return subprocess.run(
        [PYTHON, "-m", "cdprstiff", *args], cwd=tree, env=env, capture_output=True, text=True, timeout=timeout
    )


def listing(tree: Path) -> dict[str, str]:
    """The bundled robots of ``tree`` and their classes, as its package finds them."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    run = subprocess.run([PYTHON, "-c", LISTING], cwd=tree, env=env, capture_output=True, text=True, timeout=120)
    if run.returncode:
        sys.exit(f"{tree}: cannot list its bundled robots:\n{run.stderr.strip()}")
    found = json.loads(run.stdout.strip().splitlines()[-1])
    if not Path(found["package"]).resolve().is_relative_to(tree.resolve()):
        sys.exit(f"{tree}: python imports cdprstiff from {found['package']}, not from the tree")
    return found["robots"]


def reference_tree(rev: str, keep: Path | None) -> tuple[Path, Path, Path | None]:
    """REV's worktree, the directory of its outputs, and the temp dir to remove (None with --keep)."""
    try:
        sha = git("rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}")
    except subprocess.CalledProcessError:
        sys.exit(f"{rev}: not a commit of {ROOT}")
    base = keep if keep is not None else Path(tempfile.mkdtemp(prefix="same-numbers-"))
    tree = base / "tree"
    if tree.exists():
        held = git("rev-parse", "HEAD", cwd=tree)
        if held != sha:
            sys.exit(f"{tree} holds {held[:12]}, not {rev} ({sha[:12]}): give another --keep directory")
    else:
        base.mkdir(parents=True, exist_ok=True)
        git("worktree", "add", "--detach", "--quiet", str(tree), sha)
    (base / "out").mkdir(exist_ok=True)
    (base / "REV").write_text(f"{rev} {sha}\n")
    return tree, base / "out", None if keep is not None else base


def remove_tree(base: Path | None) -> None:
    if base is None:
        return
    subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base / "tree")], capture_output=True)
    shutil.rmtree(base, ignore_errors=True)
    subprocess.run(["git", "-C", str(ROOT), "worktree", "prune"], capture_output=True)


@dataclass(frozen=True)
class Case:
    config: str
    model: str
    method: str
    n: int

    def command(self, output: Path) -> list[str]:
        lp = ["--wfw-method", "lp"] if self.method == "lp" else []
        grid = ["--n", str(self.n), "--model", self.model, *lp]
        return ["sweep", self.config, *grid, "-o", str(output), "--workers", WORKERS, "--quiet"]

    @property
    def file(self) -> str:
        return f"{self.config}-{self.model}-{self.method}-n{self.n}.h5"

    @property
    def label(self) -> str:
        return f"{self.config:22} {self.model:8} {self.method:6} n={self.n:<3}"


def cases(robots: dict[str, str], n_planar: int, n_spatial: int, n_lp_spatial: int) -> list[Case]:
    out, lp_done = [], set()
    for config, cls in robots.items():
        n = n_planar if cls.startswith("planar") else n_spatial
        out += [Case(config, model, "exact", n) for model in ("elastic", "full")]
        if cls not in lp_done:  # the first bundled robot of each class
            lp_done.add(cls)
            out.append(Case(config, "elastic", "lp", n_planar if cls.startswith("planar") else n_lp_spatial))
    return out


def sweep(tree: Path, case: Case, output: Path) -> str | None:
    """Sweep ``case`` with ``tree`` into ``output`` (kept if there already); None, or why it failed."""
    if output.exists():
        return None
    run = cli(tree, case.command(output))
    if run.returncode or not output.exists():
        last = (run.stderr.strip() or run.stdout.strip()).splitlines()[-1:] or ["no output"]
        return f"exit code {run.returncode}: {last[0]}"
    return None


def compare(args: argparse.Namespace) -> int:
    old_tree, old_out, temp = reference_tree(args.against, args.keep)
    try:
        mine, theirs = listing(ROOT), listing(old_tree)
        if args.only:
            unknown = sorted(set(args.only) - set(mine))
            if unknown:
                sys.exit(f"not bundled here: {', '.join(unknown)} (bundled: {', '.join(mine)})")
            mine = {k: v for k, v in mine.items() if k in args.only}
            theirs = {k: v for k, v in theirs.items() if k in args.only}
        dirty = " (with uncommitted changes)" if git("status", "--porcelain", "--untracked-files=no") else ""
        print(f"new: {ROOT} at {git('rev-parse', '--short', 'HEAD')}{dirty}")
        print(f"old: {old_tree} at {args.against} ({git('rev-parse', '--short', 'HEAD', cwd=old_tree)})")
        failed = compared = 0
        todo = cases(mine, args.n_planar, args.n_spatial, args.n_lp_spatial)
        with tempfile.TemporaryDirectory(prefix="same-numbers-new-") as tmp:
            for case in todo:
                t0 = time.perf_counter()
                if case.config not in theirs:
                    print(f"{case.label} new: not bundled in {args.against}, nothing to compare", flush=True)
                    continue
                new_file, old_file = Path(tmp) / case.file, old_out / case.file
                why = sweep(ROOT, case, new_file)
                why_old = sweep(old_tree, case, old_file)
                if why or why_old:
                    verdict = f"FAILED: new {why or 'ok'}; old {why_old or 'ok'}"
                else:
                    found = compare_files(new_file, old_file, ROOT, old_tree)
                    more = f" (and {len(found) - 1} more)" if len(found) > 1 else ""
                    verdict = "same" if not found else f"DIFFERS: {found[0]}{more}"
                failed += verdict != "same"
                compared += 1
                print(f"{case.label} {verdict}  [{time.perf_counter() - t0:.1f} s]", flush=True)
                if args.all and not (why or why_old):
                    for line in found[1:]:
                        print(f"    {line}")
                new_file.unlink(missing_ok=True)
        for config in sorted(set(theirs) - set(mine)):
            print(f"{config:22} GONE: bundled in {args.against}, not here")
            failed += 1
        print(f"{failed} differ or fail" if failed else "all the same", f"({compared} cases compared)")
        return 1 if failed else 0
    finally:
        remove_tree(temp)


# ---------------------------------------------------------------- the bench


def timed(tree: Path, args: list[str], tmp: Path) -> float:
    output = tmp / "bench.h5"
    t0 = time.perf_counter()
    run = cli(tree, [*args, "-o", str(output)])
    elapsed = time.perf_counter() - t0
    output.unlink(missing_ok=True)
    if run.returncode:
        sys.exit(f"{tree}: cdprstiff {' '.join(args)} failed:\n{run.stderr.strip()}")
    return elapsed


def bench(args: argparse.Namespace) -> int:
    old_tree, _, temp = reference_tree(args.against, args.keep)
    try:
        trees = {"old": old_tree, "new": ROOT}
        print(f"new: {ROOT} at {git('rev-parse', '--short', 'HEAD')}; old: {args.against}")
        print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}; {os.cpu_count()} cores")
        over = 0
        with tempfile.TemporaryDirectory(prefix="same-numbers-bench-") as tmp:
            for config, n in BENCH:
                command = ["sweep", config, "--n", str(n)]
                for tree in trees.values():  # warm: the numba cache, the OS's file cache
                    timed(tree, command, Path(tmp))
                times: dict[str, list[float]] = {"old": [], "new": []}
                for _ in range(args.rounds):
                    for label, tree in trees.items():
                        times[label].append(timed(tree, command, Path(tmp)))
                old, new = statistics.median(times["old"]), statistics.median(times["new"])
                ratio = new / old
                over += ratio > RATIO_TARGET
                flag = "ok" if ratio <= RATIO_TARGET else f"OVER {RATIO_TARGET}"
                print(
                    f"cdprstiff {' '.join(command):28} old {old:6.2f} s  new {new:6.2f} s  new/old {ratio:.3f}  {flag}"
                )
                for label in times:
                    print(f"    {label}: {' '.join(f'{t:.2f}' for t in times[label])}")
        print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
        return 1 if over else 0
    finally:
        remove_tree(temp)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--against", required=True, metavar="REV", help="the git revision to compare with")
    p.add_argument("--n-planar", type=int, default=41, metavar="N", help="grid points per axis, planar (41)")
    p.add_argument("--n-spatial", type=int, default=9, metavar="N", help="grid points per axis, spatial (9)")
    p.add_argument("--n-lp-spatial", type=int, default=6, metavar="N", help="the spatial --wfw-method lp cases (6)")
    p.add_argument("--keep", type=Path, metavar="DIR", help="keep REV's tree and outputs in DIR (reused)")
    p.add_argument("--only", nargs="+", metavar="CONFIG", help="these bundled robots only")
    p.add_argument("--all", action="store_true", help="print every difference of a case, not only the first")
    p.add_argument("--bench", action="store_true", help="time the two trees' sweeps instead")
    p.add_argument("--rounds", type=int, default=5, metavar="R", help="bench rounds per tree (5, at least 3)")
    args = p.parse_args(argv)
    if args.keep is not None:
        args.keep = args.keep.resolve()
    if args.rounds < 3:
        p.error("--rounds: at least 3")
    return bench(args) if args.bench else compare(args)


if __name__ == "__main__":
    sys.exit(main())
