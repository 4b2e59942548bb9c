"""The HDF5 store: N-D grids, checksums, compression, format 1 files, damaged and crafted files."""

from __future__ import annotations

import math
import os
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
import pytest
from helpers import CONFIGS, TESTS, assert_one_error_line, assert_same_results, invoke, ok, read_file, run_cli

from cdprstiff import __version__
from cdprstiff.errors import CdprError, ResultFileError, SweepError
from cdprstiff.kernels.fields import FIELDS, SPECS
from cdprstiff.robot import load_robot
from cdprstiff.run import store, sweep
from cdprstiff.run.files import check_output, lock_path, partial_path

DATA = TESTS / "data"


# ---------------------------------------------------------------- a synthetic N-D grid


@dataclass(frozen=True)
class FakeTask:
    """Fields that are simple functions of every coordinate of a flat row range of ``axes``
    (what a kernel of a spatial robot class will produce), with the sweep's statistics."""

    axes: tuple
    fail_from: int | None = None
    check_fds: tuple[str, ...] = ()

    def __call__(self, r0: int, r1: int, out: dict) -> sweep.Chunk:
        if self.fail_from is not None and r1 > self.fail_from:
            raise ValueError("injected failure")
        for fd in os.listdir("/proc/self/fd") if self.check_fds else ():
            try:
                target = os.readlink(f"/proc/self/fd/{fd}")
            except OSError:
                continue
            if target in self.check_fds:
                raise AssertionError(f"a worker holds {target} open")
        leading = [len(v) for _, v in self.axes[:-1]]
        index = np.unravel_index(np.arange(r0, r1), leading)
        coords = [self.axes[k][1][i][:, None] for k, i in enumerate(index)]
        x = self.axes[-1][1][None, :]
        rows = r1 - r0
        f = {name: v[:rows] for name, v in out.items()}
        slow = sum((k + 1) * c for k, c in enumerate(coords))
        f["lambda_min"][...] = np.cos(3 * slow) + x * coords[-1]
        f["lambda_max"][...] = f["lambda_min"] + 2.5
        np.divide(f["lambda_min"], f["lambda_max"], out=f["ratio"])
        np.greater(f["lambda_min"], 0.0, out=f["wcw"], casting="unsafe")
        np.greater(f["lambda_min"], 0.5, out=f["wfw"], casting="unsafe")
        np.subtract(f["lambda_min"], 0.5, out=f["wfw_margin"])
        np.copyto(f["wcw_margin"], f["lambda_min"])
        return sweep.make_chunk(r0, r1, f, f["wcw"].view(bool))


def axes3(nz=5, ny=7, nx=9, slow="z"):
    return (
        (slow, np.linspace(-0.5, 0.5, nz) if slow == "z" else np.linspace(-math.pi, math.pi, nz)),
        ("y", np.linspace(-1, 1, ny)),
        ("x", np.linspace(-1, 1, nx)),
    )


ATTRS = {"name": "fake3d", "description": "", "robot_yaml": "fake", "robot_path": "", "model": "elastic"}
ATTRS |= {"cdprstiff_version": __version__, "n_cables": 3}


def want_fields(axes) -> dict[str, np.ndarray]:
    """The whole grid at once, (*leading, nx) per field."""
    shape = tuple(len(v) for _, v in axes)
    n_rows = math.prod(shape[:-1])
    out = {name: np.empty((n_rows, shape[-1]), dtype=s.dtype) for name, s in SPECS.items()}
    FakeTask(axes)(0, n_rows, out)
    return {name: v.reshape(shape) for name, v in out.items()}


def sweep3(out, axes, **kw):
    task = kw.pop("task", FakeTask(axes))
    return sweep.sweep_grid(out, axes, task, SPECS, ATTRS, **kw)


@pytest.mark.parametrize(("workers", "chunk_size"), [(1, 9), (1, 9 * 5), (1, 10**6), (2, 9 * 3), (2, 9 * 10)])
@pytest.mark.parametrize("compress", [None, "lzf"])
def test_a_3d_grid_is_stored_with_its_axes_as_dimension_scales(tmp_path, workers, chunk_size, compress):
    # chunks of 1, 3, 5 and 10 rows of a 5 x 7 grid of rows: they start and end inside the z slabs
    axes = axes3()
    out = tmp_path / "g.h5"
    summary = sweep3(out, axes, workers=workers, chunk_size=chunk_size, compress=compress)
    want = want_fields(axes)
    with h5py.File(out, "r") as f:
        assert list(f.attrs["axes"]) == ["z", "y", "x"]
        assert int(f.attrs["format_version"]) == store.FORMAT_VERSION
        for name, values in axes:
            assert np.array_equal(f[name][...], values)
            assert h5py.h5ds.is_scale(f[name].id)
            assert f[name].attrs["units"] == "m"
        for name in FIELDS:
            d = f[name]
            assert d.shape == (5, 7, 9)
            assert [d.dims[i][0].name for i in range(3)] == ["/z", "/y", "/x"]
            assert np.array_equal(d[...], want[name], equal_nan=True), name
            assert d.compression == compress
        assert f["summary"].attrs["n_points"] == 5 * 7 * 9
    wcw = want["wcw"].astype(bool)
    assert summary["n_wcw"] == wcw.sum()
    assert summary["mean_lambda_min"] == pytest.approx(want["lambda_min"][wcw].mean(), rel=1e-12)


def test_a_3d_grid_is_bitwise_the_same_for_any_chunking_workers_and_compression(tmp_path):
    axes = axes3(nz=4, ny=6, nx=11)
    ref = tmp_path / "ref.h5"
    sweep3(ref, axes, workers=1, chunk_size=10**6)
    for i, kw in enumerate(
        [{"workers": 2, "chunk_size": 11}, {"workers": 2, "chunk_size": 11 * 5}, {"workers": 1, "compress": "gzip"}]
    ):
        out = tmp_path / f"g{i}.h5"
        sweep3(out, axes, **kw)
        assert_same_results(out, ref)


def test_a_phi_axis_is_in_radians_and_xarray_reads_the_3d_file(tmp_path):
    xr = pytest.importorskip("xarray")
    axes = axes3(slow="phi")
    out = tmp_path / "phi.h5"
    sweep3(out, axes, workers=1, chunk_size=9 * 4)
    with h5py.File(out, "r") as f:
        assert f["phi"].attrs["units"] == "rad"
        assert f["y"].attrs["units"] == "m"
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds["lambda_min"].dims == ("phi", "y", "x")
        assert ds.sizes == {"phi": 5, "y": 7, "x": 9}
    data = store.read_fields(out, ("lambda_min",))
    assert set(data) == {"phi", "y", "x", "lambda_min"}


@pytest.mark.parametrize("workers", [1, 2])
def test_a_3d_sweep_resumes_after_a_failure(tmp_path, workers):
    axes = axes3()
    ref = tmp_path / "ref.h5"
    sweep3(ref, axes, workers=1)
    out = tmp_path / "g.h5"
    with pytest.raises(SweepError, match="injected failure"):
        sweep3(out, axes, task=FakeTask(axes, fail_from=20), workers=workers, chunk_size=9 * 3)
    with h5py.File(partial_path(out), "r") as f:
        done = f[store.CHUNKS]["done"][...]
        assert 0 < done.sum() < done.size
    sweep3(out, axes, workers=2, chunk_size=9 * 7, resume=True)  # the partial file keeps its own chunking
    assert_same_results(out, ref)
    with h5py.File(out, "r") as f:
        assert int(f[store.CHUNKS].attrs["rows_per_chunk"]) == 3


def test_row_boxes_cover_every_row_once_in_few_boxes():
    rng = np.random.default_rng(3)
    for _ in range(300):
        leading = tuple(int(v) for v in rng.integers(1, 6, size=rng.integers(1, 4)))
        n = math.prod(leading)
        r0 = int(rng.integers(0, n))
        r1 = int(rng.integers(r0 + 1, n + 1))
        boxes = store.row_boxes(leading, r0, r1)
        assert len(boxes) <= 2 * len(leading) - 1
        grid = np.arange(n).reshape(leading)
        got = []
        for box, s0, s1 in boxes:
            rows = grid[box].ravel()
            assert rows.tolist() == list(range(s0, s1))
            got += rows.tolist()
        assert got == list(range(r0, r1))


# ---------------------------------------------------------------- the workers and the file


def test_no_worker_holds_the_result_file_or_the_lock_open(tmp_path):
    axes = axes3()
    out = tmp_path / "g.h5"
    task = FakeTask(axes, check_fds=(str(partial_path(out)), str(lock_path(out))))
    sweep3(out, axes, task=task, workers=2, chunk_size=9)  # fails if a worker has either open
    assert out.exists()


# ---------------------------------------------------------------- damage in a finished chunk


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ref") / "ref.h5"
    sweep.run_sweep(load_robot(CONFIGS / "case1.yaml").with_grid(n=301), out, workers=1)
    return out


def _interrupted_partial(out: Path) -> list[tuple[int, int]]:
    """A case1 301 x 301 partial file with its first chunks done; their row ranges."""
    real = sweep.evaluate_rows

    def failing(geom, xs, ys, r0, r1, out=None):
        if r0 >= 150:
            raise ValueError("injected failure")
        return real(geom, xs, ys, r0, r1, out)

    sweep.evaluate_rows = failing
    try:
        with pytest.raises(SweepError):
            sweep.run_sweep(load_robot(CONFIGS / "case1.yaml").with_grid(n=301), out, workers=1, chunk_size=301 * 20)
    finally:
        sweep.evaluate_rows = real
    with h5py.File(partial_path(out), "r") as f:
        g = f[store.CHUNKS]
        r = int(g.attrs["rows_per_chunk"])
        return [(i * r, min((i + 1) * r, 301)) for i in np.flatnonzero(g["done"][...])]


@pytest.mark.parametrize("where", ["field", "statistics"])
def test_damage_inside_a_finished_chunk_is_found_and_computed_again(tmp_path, reference, where):
    out = tmp_path / "d.h5"
    done = _interrupted_partial(out)
    assert len(done) >= 3
    r0, r1 = done[1]
    rng = np.random.default_rng(9)
    with h5py.File(partial_path(out), "r") as f:
        if where == "field":
            offset = f["lambda_min"].id.get_offset() + r0 * 301 * 8
            size = (r1 - r0) * 301 * 8 // 2
        else:
            offset = f[store.CHUNKS]["sum_lambda_min"].id.get_offset() + r0 * 8
            size = 8
    with open(partial_path(out), "r+b") as fh:
        fh.seek(offset)
        fh.write(rng.bytes(size))
    notes = []
    sweep.run_sweep(load_robot(CONFIGS / "case1.yaml").with_grid(n=301), out, workers=2, resume=True, note=notes.append)
    assert any("1 finished chunk(s) failed their checksum" in n and f"rows {r0}:{r1}" in n for n in notes), notes
    assert_same_results(out, reference)


def test_a_partial_file_whose_metadata_is_destroyed_is_one_error(tmp_path):
    out = tmp_path / "m.h5"
    _interrupted_partial(out)
    with open(partial_path(out), "r+b") as fh:
        fh.write(b"\0" * 4096)  # the superblock
    with pytest.raises(ResultFileError, match="cannot reopen the partial file to resume"):
        sweep.run_sweep(load_robot(CONFIGS / "case1.yaml").with_grid(n=301), out, workers=1, resume=True)


def test_a_partial_file_of_format_1_is_not_resumed(tmp_path):
    out = tmp_path / "old.h5"
    shutil.copy(DATA / "sweep_v1_case1_n11.h5", partial_path(out))
    with h5py.File(partial_path(out), "r+") as f:
        f.create_group("_progress")
    with pytest.raises(ResultFileError, match="file format 1 of an older cdprstiff"):
        sweep.run_sweep(load_robot(CONFIGS / "case1.yaml").with_grid(n=11), out, workers=1, resume=True)


# ---------------------------------------------------------------- compression


def test_compressed_fields_equal_the_plain_ones_and_are_smaller(tmp_path, reference):
    robot = load_robot(CONFIGS / "case1.yaml").with_grid(n=301)
    sizes = {}
    for compress in ("lzf", "gzip"):
        out = tmp_path / f"{compress}.h5"
        sweep.run_sweep(robot, out, workers=2, compress=compress)
        assert_same_results(out, reference)
        with h5py.File(out, "r") as f:
            assert f["lambda_min"].compression == compress
            assert f["lambda_min"].shuffle
        sizes[compress] = out.stat().st_size
    assert max(sizes.values()) < reference.stat().st_size


def _failed_at_row_150(out: Path, compress: str | None, workers: int = 2):
    """A case1 301 x 301 sweep into ``out`` whose chunks from row 150 on fail: its partial
    file keeps the chunks before. Returns the robot."""
    real = sweep.evaluate_rows

    def failing(geom, xs, ys, r0, r1, out=None):
        if r0 >= 150:
            raise ValueError("injected failure")
        return real(geom, xs, ys, r0, r1, out)

    robot = load_robot(CONFIGS / "case1.yaml").with_grid(n=301)
    sweep.evaluate_rows = failing
    try:
        with pytest.raises(SweepError):
            sweep.run_sweep(robot, out, workers=workers, chunk_size=301 * 20, compress=compress)
    finally:
        sweep.evaluate_rows = real
    return robot


def test_a_compressed_sweep_resumes(tmp_path, reference):
    out = tmp_path / "c.h5"
    robot = _failed_at_row_150(out, "gzip")
    sweep.run_sweep(robot, out, workers=2, resume=True)  # the file keeps its compression
    assert_same_results(out, reference)
    with h5py.File(out, "r") as f:
        assert f["wcw"].compression == "gzip"


@pytest.mark.parametrize(("first", "then"), [(None, "lzf"), ("gzip", None), ("gzip", "lzf")])
def test_a_resume_that_asks_for_another_compression_says_it_keeps_the_files(tmp_path, reference, first, then):

    out = tmp_path / "c.h5"
    _failed_at_row_150(out, first, workers=1)
    extra = ["--compress", then] if then else []
    done = run_cli("sweep", "case1", "--n", "301", "-w", "2", "-o", out, "--resume", "-q", *extra, timeout=120)
    assert done.returncode == 0, done.stderr
    kept = f"compressed with {first}" if first else "uncompressed"
    asked = f"--compress {then}" if then else "no --compress"
    assert (
        f"note: {partial_path(out)}: the partial file is {kept} and the resumed sweep keeps it so ({asked} does not "
        "apply to it); run with --force instead of --resume to start over with it"
    ) in done.stderr.splitlines()
    assert_same_results(out, reference)
    with h5py.File(out, "r") as f:
        assert f["wcw"].compression == first


def test_an_unknown_compression_is_refused(tmp_path):
    result = invoke("sweep", "case1", "--n", "11", "--compress", "zip", "-o", tmp_path / "z.h5")
    assert result.exit_code == 2, result.output
    assert "--compress: unknown compression 'zip'" in result.output
    assert not any(tmp_path.iterdir())


# ---------------------------------------------------------------- format 1 files are still read


@pytest.mark.parametrize("name", ["sweep_v1_case1_n11.h5", "sweep_v1_case1_full_n7.h5"])
def test_format_1_files_written_by_the_previous_cdprstiff_are_read(tmp_path, name):
    # tests/data/sweep_v1_*.h5 were written by cdprstiff 0.1.0 at commit f144b77 (format 1)
    path = DATA / name
    with h5py.File(path, "r") as f:
        assert int(f.attrs["format_version"]) == 1
        assert "axes" not in f.attrs
        assert "chunks" not in f
    summary = store.read_summary(path)
    assert summary["name"] == "case1"
    data = store.read_fields(path, ("lambda_min", "wcw"))
    assert data["lambda_min"].shape == (data["y"].size, data["x"].size)
    n = data["x"].size
    robot = load_robot(CONFIGS / "case1.yaml").with_grid(n=n)
    model = "full" if "full" in name else "elastic"
    now = tmp_path / "now.h5"
    sweep.run_sweep(robot, now, workers=1, model=model)
    got, _, got_s = read_file(now)
    old, _, old_s = read_file(path)
    for key in old:
        assert np.array_equal(got[key], old[key], equal_nan=True), key  # the numbers did not change
    assert {k: got_s[k] for k in old_s} == old_s  # and more now: the ties, the areas (issue 14)
    table = invoke("table", path, "--format", "json")
    assert table.exit_code == 0, table.output
    plot = invoke("plot", path, "-o", tmp_path / "p.png")
    assert plot.exit_code == 0, plot.output


# ---------------------------------------------------------------- crafted and damaged result files


@pytest.fixture(scope="module")
def small(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("small") / "small.h5"
    sweep.run_sweep(load_robot(CONFIGS / "case1.yaml").with_grid(n=11), out, workers=1)
    return out


def _crafted(tmp_path: Path, small: Path, change) -> Path:
    path = tmp_path / "crafted.h5"
    shutil.copy(small, path)
    with h5py.File(path, "r+") as f:
        change(f)
    return path


def _empty_summary(f):
    for key in list(f["summary"].attrs):
        del f["summary"].attrs[key]


CRAFTS = {
    "format_version 'one'": (lambda f: f.attrs.__setitem__("format_version", "one"), "'format_version' is 'one'"),
    "format_version 99": (lambda f: f.attrs.__setitem__("format_version", 99), "newer than this cdprstiff reads"),
    # a bool is an int in Python (True == 1): it must not pass for format 1
    "format_version True": (lambda f: f.attrs.__setitem__("format_version", True), "'format_version' is True, not"),
    "format_version 1.0": (lambda f: f.attrs.__setitem__("format_version", 1.0), "'format_version' is 1.0, not"),
    "format_version 0": (lambda f: f.attrs.__setitem__("format_version", 0), "format_version 0 is not one this"),
    "format_version 3": (lambda f: f.attrs.__setitem__("format_version", 3), "format_version 3 is newer than"),
    "empty summary": (_empty_summary, "summary: no 'mean_lambda_min'"),
    "no name": (lambda f: f.attrs.__delitem__("name"), "attribute 'name' is None"),
    "text mean": (lambda f: f["summary"].attrs.__setitem__("mean_ratio", "abc"), "summary.mean_ratio is 'abc'"),
    "no summary": (lambda f: f.__delitem__("summary"), "has no summary group"),
    "incomplete": (lambda f: f.attrs.__setitem__("complete", 0), "the sweep is not complete"),
    "text field": (lambda f: f.__delitem__("lambda_min") or f.create_dataset("lambda_min", data="x"), "not numeric"),
}


@pytest.mark.parametrize("craft", sorted(CRAFTS))
def test_crafted_result_files_are_one_error_line(tmp_path, small, craft):
    change, message = CRAFTS[craft]
    path = _crafted(tmp_path, small, change)
    for args in (["table", path], ["plot", path, "-o", tmp_path / "p.png"]):
        if craft in ("text mean", "empty summary", "no summary", "no name") and args[0] == "plot":
            continue  # plot reads the fields, not the summary
        if craft == "text field" and args[0] == "table":
            continue
        result = invoke(*args)
        assert_one_error_line(result)
        assert message in result.output, result.output
        assert not (tmp_path / "p.png").exists()


@pytest.mark.parametrize("field", ["lambda_min", "wcw"])
def test_a_flipped_byte_in_a_finished_file_is_found_by_every_reader(tmp_path, field):

    import cdprstiff

    path = tmp_path / "r.h5"
    sweep.run_sweep(load_robot(CONFIGS / "case1.yaml").with_grid(n=41), path, workers=1, chunk_size=41 * 10)
    clean = {
        "table": cdprstiff.table(path, "json"),
        "open_result": cdprstiff.open_result(path)[field].values.copy(),
    }
    with h5py.File(path, "r") as f:
        item = f[field].dtype.itemsize
        at = f[field].id.get_offset() + (23 * 41 + 7) * item  # row 23: the third chunk, rows 20:30
    with open(path, "r+b") as fh:
        fh.seek(at)
        byte = fh.read(1)
        fh.seek(at)
        fh.write(bytes([byte[0] ^ 0x10]))
    message = f"{path}: damaged: field {field!r} does not match its checksum in rows 20:30; sweep it again"
    for args in (["table", str(path)], ["plot", str(path), "--field", field, "-o", str(tmp_path / "p.png")]):
        done = run_cli(*args, timeout=120)
        assert done.returncode == 2, (args, done.stderr)
        assert done.stderr == f"error: {message}\n", args
        assert done.stdout == ""
    assert not (tmp_path / "p.png").exists()
    with pytest.raises(ResultFileError) as err:
        cdprstiff.open_result(path)
    assert str(err.value) == message
    with pytest.raises(ResultFileError):
        cdprstiff.table(path)
    # verify=False reads it as it is: the flipped value, where the clean file had another
    damaged = cdprstiff.open_result(path, verify=False)[field].values
    assert (
        np.count_nonzero((damaged != clean["open_result"]) & ~(np.isnan(damaged) & np.isnan(clean["open_result"]))) == 1
    )


@pytest.mark.parametrize("where", ["summary", "axis"])
def test_a_changed_summary_value_or_axis_in_a_finished_file_is_found(tmp_path, small, where):
    import cdprstiff

    path = tmp_path / "s.h5"
    shutil.copy(small, path)
    with h5py.File(path, "r+") as f:
        if where == "summary":  # one bit of a mean: the table would print another number
            value = np.float64(f["summary"].attrs["mean_lambda_min"])
            f["summary"].attrs.modify("mean_lambda_min", (value.view(np.uint64) ^ np.uint64(1 << 52)).view(np.float64))
        else:
            x = f["x"][...]
            x[5] = 8.6e-78
            f["x"][...] = x
    what = "the summary" if where == "summary" else "the grid axes"
    message = f"{path}: damaged: {what} (its CRC-32 no longer matches); sweep it again"
    for args in (["table", path], ["plot", path, "-o", tmp_path / "p.png"]):
        result = invoke(*args)
        assert_one_error_line(result)
        assert result.output.strip() == f"error: {message}"
    assert not (tmp_path / "p.png").exists()
    with pytest.raises(ResultFileError, match=re.escape(message)):
        cdprstiff.open_result(path)


def test_a_damaged_global_heap_is_one_error_line(tmp_path, small):
    # 'wrong version number in global heap': the heap of the variable-length text attributes
    path = tmp_path / "heap.h5"
    data = bytearray(small.read_bytes())
    at = data.find(b"GCOL")
    assert at > 0
    data[at + 4] = 7  # the heap's version
    path.write_bytes(bytes(data))
    for args in (["table", path], ["plot", path, "-o", tmp_path / "p.png"]):
        assert_one_error_line(invoke(*args))


@pytest.mark.slow
def test_random_damage_never_gives_a_traceback(tmp_path, small):
    data = small.read_bytes()
    rng = np.random.default_rng(12)
    path = tmp_path / "r.h5"
    for k in range(60):
        damaged = bytearray(data)
        at = int(rng.integers(0, len(data) - 64))
        damaged[at : at + 16] = rng.bytes(16)
        path.write_bytes(bytes(damaged))
        commands = [["table", path]] + ([["plot", path, "-o", tmp_path / "p.png"]] if k % 6 == 0 else [])
        for args in commands:
            result = invoke(*args)
            assert result.exit_code in (0, 2), (at, result.output)
            assert result.exception is None or isinstance(result.exception, SystemExit), (at, result.exception)
            if result.exit_code == 2:
                assert len(result.output.strip().splitlines()) == 1, (at, result.output)
    half = tmp_path / "half.h5"
    half.write_bytes(data[: len(data) // 2])
    assert_one_error_line(invoke("table", half))


# ---------------------------------------------------------------- outputs that must not be written


def test_an_output_that_is_not_a_regular_file_is_refused(tmp_path):
    fifo = tmp_path / "fifo.h5"
    os.mkfifo(fifo)
    folder = tmp_path / "dir.h5"
    folder.mkdir()
    target = tmp_path / "target.h5"
    target.write_bytes(b"keep")
    link = tmp_path / "link.h5"
    link.symlink_to(target)
    for out, kind in ((fifo, "a named pipe"), (folder, "a directory"), (link, "a symbolic link")):
        result = invoke("sweep", "case1", "--n", "11", "-o", out)
        assert result.exit_code == 2, result.output
        assert f"exists and is {kind}" in result.output
        assert len(result.output.strip().splitlines()) == 1
    assert target.read_bytes() == b"keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.h5", "fifo.h5", "link.h5", "target.h5"]
    with pytest.raises(CdprError, match="/dev/null: the output exists and is a character device"):
        check_output(Path("/dev/null"))  # -o /dev/null as root once replaced the device node
    partial_dir = tmp_path / "p.h5.partial"
    partial_dir.mkdir()
    with pytest.raises(CdprError, match="the partial file exists and is a directory"):
        check_output(tmp_path / "p.h5")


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
    assert store.read_summary(out)["n_points"] == 169
    (tmp_path / "notes.h5").write_text("not a result")
    result = invoke("sweep", "case1", "--n", 11, "-o", tmp_path / "notes.h5", "-w", 1, "-q")
    assert_one_error_line(result)
    assert "is not a cdprstiff result this sweep may replace" in result.output


@pytest.mark.parametrize("length", [250, 300])
def test_an_output_name_too_long_is_one_line(tmp_path, length):
    out = tmp_path / ("n" * (length - 3) + ".h5")
    result = invoke("sweep", "case1", "--n", "11", "-o", out)
    assert result.exit_code == 2, result.output
    assert "the file name is too long for this file system" in result.output
    assert len(result.output.strip().splitlines()) == 1
    assert not any(tmp_path.iterdir())
