"""Sweeps: results independent of workers and chunking, the HDF5 contract, atomic output, the chunking
of small grids, and the options as one SweepOptions or the old keywords."""

from __future__ import annotations

import math
import zlib
from datetime import datetime

import h5py
import numpy as np
import pytest
from helpers import ok, robot_from

from cdprstiff import __version__
from cdprstiff.errors import CdprError
from cdprstiff.kernels.fields import evaluate
from cdprstiff.kernels.kinematics import geometry_from_robot
from cdprstiff.robot import load_robot
from cdprstiff.robot.bundled import resolve
from cdprstiff.run import sweep
from cdprstiff.run.store import CHUNKS
from cdprstiff.run.sweep import run_sweep

FIELD_DTYPES = {
    "lambda_min": np.float64,
    "lambda_max": np.float64,
    "ratio": np.float64,
    "wcw": np.uint8,
    "wfw": np.uint8,
    "wfw_margin": np.float64,
    "wcw_margin": np.float64,
}
SUMMARY_KEYS = (
    "mean_lambda_min",
    "mean_lambda_max",
    "mean_ratio",
    "wcw_coverage",
    "wfw_coverage",
    "n_points",
    "n_wcw",
    "n_wfw",
)


def read_all(path):
    with h5py.File(path, "r") as f:
        data = {name: f[name][...] for name in ("x", "y", *FIELD_DTYPES)}
        summary = dict(f["summary"].attrs)
    return data, summary


@pytest.fixture(scope="module")
def rect_robot(case1):
    # nx != ny and a grid through the anchor (-1, 0): transpositions and singular points show
    return case1.with_grid(nx=61, ny=41)


@pytest.fixture(scope="module")
def reference_run(rect_robot, tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "ref.h5"
    summary = run_sweep(rect_robot, out, workers=1)
    return out, summary


@pytest.mark.parametrize(("workers", "chunk_size"), [(1, 1), (1, 100), (1, 10**6), (2, 1), (2, 200), (2, 65536)])
def test_bitwise_identical_for_any_workers_and_chunks(rect_robot, reference_run, tmp_path, workers, chunk_size):
    ref_path, ref_summary = reference_run
    out = tmp_path / "run.h5"
    summary = run_sweep(rect_robot, out, workers=workers, chunk_size=chunk_size)
    want, want_attrs = read_all(ref_path)
    got, got_attrs = read_all(out)
    for name in want:
        assert got[name].dtype == want[name].dtype, name
        # array_equal with equal_nan: identical bits for the numbers, nan at the same places
        assert np.array_equal(got[name], want[name], equal_nan=True), name
    assert got_attrs.keys() == want_attrs.keys()
    for key in SUMMARY_KEYS:
        assert got_attrs[key] == want_attrs[key], key
        assert summary[key] == ref_summary[key], key


def test_many_chunks_in_two_processes_equal_one_process(case1, tmp_path):
    robot = case1.with_grid(n=201)
    one = run_sweep(robot, tmp_path / "one.h5", workers=1)
    two = run_sweep(robot, tmp_path / "two.h5", workers=2, chunk_size=3000)  # 14 chunks of 14 rows
    assert one == two
    a, _ = read_all(tmp_path / "one.h5")
    b, _ = read_all(tmp_path / "two.h5")
    for name in a:
        assert np.array_equal(a[name], b[name], equal_nan=True), name


def test_fields_are_the_kernels_on_the_grid(rect_robot, reference_run):
    path, _ = reference_run
    data, _ = read_all(path)
    g = rect_robot.grid
    np.testing.assert_array_equal(data["x"], np.linspace(-1, 1, 61))
    np.testing.assert_array_equal(data["y"], np.linspace(-1, 1, 41))
    want = evaluate(geometry_from_robot(rect_robot), g.xs[None, :], g.ys[:, None])
    for name in FIELD_DTYPES:
        assert data[name].shape == (41, 61), name  # (ny, nx)
        assert np.array_equal(data[name], want[name], equal_nan=True), name
    # field[j, i] is at (x[i], y[j]): the singular anchor B2 = (-1, 0) is at row 20, column 0
    assert data["x"][0] == -1.0
    assert data["y"][20] == 0.0
    assert np.isnan(data["lambda_min"][20, 0])
    assert np.isnan(data["lambda_min"][20, 60])  # E3 = (1, 0)
    assert np.count_nonzero(np.isnan(data["lambda_min"])) <= len(rect_robot.points)


def test_hdf5_contract(case1, tmp_path):
    out = tmp_path / "c1.h5"
    run_sweep(case1.with_grid(n=21), out, workers=1)
    with h5py.File(out, "r") as f:
        for axis, size in (("x", 21), ("y", 21)):
            assert f[axis].shape == (size,)
            assert f[axis].dtype == np.float64
            assert h5py.h5ds.is_scale(f[axis].id), axis
        for name, dtype in FIELD_DTYPES.items():
            d = f[name]
            assert d.shape == (21, 21), name
            assert d.dtype == dtype, name
            assert d.dims[0][0] == f["y"], name
            assert d.dims[1][0] == f["x"], name
        a = f.attrs
        assert a["format"] == "cdprstiff.sweep"
        assert int(a["format_version"]) == 2
        assert list(a["axes"]) == ["y", "x"]  # slowest to fastest
        assert int(a["complete"]) == 1
        for axis in ("x", "y"):
            assert f[axis].attrs["units"] == "m"
        g = f["chunks"]  # the record of the chunks stays: checksums and per-row statistics
        assert g["done"][...].all()
        assert g["crc32"].shape == (g["done"].size, len(FIELD_DTYPES) + 1)
        assert g["n_wcw"][...].sum() == f["summary"].attrs["n_wcw"]
        assert a["name"] == "case1"
        assert a["robot_yaml"] == case1.source
        assert "B1: [cos(pi/3), sin(pi/3)]" in a["robot_yaml"]
        assert a["model"] == "elastic"
        assert a["cdprstiff_version"] == __version__
        created = datetime.fromisoformat(a["created"])  # ISO 8601
        assert created.tzinfo is not None  # an unambiguous instant
        s = f["summary"].attrs
        assert set(SUMMARY_KEYS) <= set(s)
        assert int(s["n_points"]) == 441


def test_xarray_opens_it_with_coordinates(case1, tmp_path):
    xr = pytest.importorskip("xarray")
    out = tmp_path / "c1.h5"
    run_sweep(case1.with_grid(nx=21, ny=11), out, workers=1)
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert set(ds.coords) >= {"x", "y"}
        assert ds["lambda_min"].dims == ("y", "x")
        assert ds.sizes == {"y": 11, "x": 21}
        np.testing.assert_array_equal(ds["x"].values, np.linspace(-1, 1, 21))
        np.testing.assert_array_equal(ds["y"].values, np.linspace(-1, 1, 11))
        # selecting by coordinate finds the singular anchor B2 = (-1, 0)
        assert np.isnan(float(ds["lambda_min"].sel(x=-1.0, y=0.0)))
        assert int(ds["wcw"].sel(x=0.0, y=0.0)) == 1
        assert ds.attrs["format"] == "cdprstiff.sweep"


@pytest.mark.parametrize("options", [{"model": "full"}, {"wfw_method": "lp"}])
def test_xarray_opens_the_files_of_the_other_models(case1, tmp_path, options):
    xr = pytest.importorskip("xarray")
    out = tmp_path / "c1.h5"
    run_sweep(case1.with_grid(nx=9, ny=7), out, workers=1, **options)
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds["lambda_min"].dims == ("y", "x")
        if "model" in options:  # the tensions have a third axis, the cables
            assert ds["tension"].dims == ("y", "x", "cable")
            np.testing.assert_array_equal(ds["cable"].values, [1, 2, 3])
        else:
            assert ds["wfw_alpha"].dims == ("y", "x")


@pytest.mark.parametrize("name_grid", [("case1", 101), ("case4", 64)])
def test_summary_equals_statistics_of_the_stored_fields(cases, tmp_path, name_grid):
    name, n = name_grid
    out = tmp_path / "s.h5"
    summary = run_sweep(cases[name].with_grid(n=n), out, workers=1)
    data, attrs = read_all(out)
    wcw = data["wcw"].astype(bool)
    wfw = data["wfw"].astype(bool)
    assert set(np.unique(data["wcw"])) <= {0, 1}
    assert attrs["n_points"] == n * n
    assert attrs["n_wcw"] == wcw.sum()
    assert attrs["n_wfw"] == wfw.sum()
    assert attrs["wcw_coverage"] == wcw.sum() / (n * n)  # fractions of all grid points (Table 4)
    assert attrs["wfw_coverage"] == wfw.sum() / (n * n)
    for field in ("lambda_min", "lambda_max", "ratio"):
        # means over the WCW points; the ratio is the mean of per-point ratios (METHODS.md).
        # np.mean sums pairwise, the sweep exactly: they agree to rounding
        assert attrs[f"mean_{field}"] == pytest.approx(np.mean(data[field][wcw]), rel=1e-12), field
        assert summary[f"mean_{field}"] == attrs[f"mean_{field}"]
    assert attrs["mean_ratio"] != pytest.approx(attrs["mean_lambda_min"] / attrs["mean_lambda_max"], rel=1e-3)


def test_empty_wcw_gives_nan_means(tmp_path):
    # two cables never positively span the plane: the WCW is empty, the means undefined
    robot = robot_from({"name": "two", "points": {"A": [-1, 0], "B": [1, 0]}, "cables": [["A", "P"], ["B", "P"]]})
    summary = run_sweep(robot.with_grid(n=11), tmp_path / "two.h5", workers=1)
    assert summary["n_wcw"] == 0
    assert summary["wcw_coverage"] == 0.0
    assert all(math.isnan(summary[f"mean_{k}"]) for k in ("lambda_min", "lambda_max", "ratio"))


def test_no_partial_file_left(case1, tmp_path):
    out = tmp_path / "deep" / "dir" / "c1.h5"  # parents are created
    run_sweep(case1.with_grid(n=11), out, workers=1)
    assert out.exists()
    assert sorted(p.name for p in out.parent.iterdir()) == ["c1.h5"]


def test_output_appears_only_when_complete(case1, tmp_path):
    out = tmp_path / "c1.h5"
    seen = []

    def progress(done, total):
        seen.append((done, total, out.exists()))

    run_sweep(case1.with_grid(n=31), out, workers=1, chunk_size=100, progress=progress)
    assert len(seen) > 3
    assert not any(exists for _, _, exists in seen), "the result file existed before the sweep finished"
    assert seen[-1][:2] == (961, 961)
    assert out.exists()


class Interrupt(Exception):
    pass


@pytest.mark.parametrize("workers", [1, 2])
def test_failed_sweep_leaves_no_file(case1, tmp_path, workers):
    out = tmp_path / "c1.h5"
    calls = []

    def progress(done, total):
        calls.append(done)
        if len(calls) == 2:
            raise Interrupt

    with pytest.raises(Interrupt):
        run_sweep(case1.with_grid(n=41), out, workers=workers, chunk_size=41 * 4, progress=progress)
    assert not out.exists()
    # anything left over (finished chunks, for a resume) is under another name
    assert all(p.name.endswith(".partial") for p in tmp_path.iterdir())


def test_failed_sweep_keeps_an_older_file(case1, tmp_path):
    out = tmp_path / "c1.h5"
    out.write_bytes(b"older result")

    def progress(done, total):
        raise Interrupt

    with pytest.raises(Interrupt):
        run_sweep(case1.with_grid(n=11), out, workers=1, progress=progress)
    assert out.read_bytes() == b"older result"


# ---------------------------------------------------------------- a short last chunk


def test_a_short_last_chunk_is_recorded_in_its_own_slot(case1, tmp_path):
    from helpers import assert_same_results

    from cdprstiff.kernels.fields import SPECS
    from cdprstiff.run import interrupt, store
    from cdprstiff.run.files import partial_path

    robot = case1.with_grid(nx=7, ny=11)  # 11 rows of 7 points, 3 rows a chunk: 0:3, 3:6, 6:9 and 9:11
    plan = [(0, 3), (3, 6), (6, 9), (9, 11)]
    out = tmp_path / "short.h5"

    def stop_when_all_are_in(count, total):  # Ctrl-C once the last chunk is recorded, before the finish
        if count == total:
            raise KeyboardInterrupt

    with pytest.raises(interrupt.Interrupted) as info:
        run_sweep(robot, out, workers=1, chunk_size=3 * 7, progress=stop_when_all_are_in)
    tmp = partial_path(out)
    assert info.value.note == f"the 4 finished chunks of 4 are kept in {tmp}"
    with h5py.File(tmp, "r") as f:
        g = f[store.CHUNKS]
        assert int(g.attrs["rows_per_chunk"]) == 3
        assert g["done"][...].tolist() == [1, 1, 1, 1]
        crc = g["crc32"][...]
        fields = {name: f[name][...] for name in SPECS}
    assert crc.shape == (4, len(SPECS) + 1)
    for i, (r0, r1) in enumerate(plan):  # each chunk's checksums, of its own rows, in its own slot
        want = [zlib.crc32(np.ascontiguousarray(fields[name][r0:r1]).tobytes()) for name in SPECS]
        assert crc[i, : len(SPECS)].tolist() == want, i
    notes = []
    run_sweep(robot, out, workers=1, chunk_size=3 * 7, resume=True, note=notes.append)
    assert f"{tmp}: resuming: 4 of 4 chunks recovered" in notes
    assert not any("failed their checksum" in n for n in notes), notes
    fresh = tmp_path / "fresh.h5"
    run_sweep(robot, fresh, workers=1, chunk_size=3 * 7)
    assert_same_results(out, fresh)
    with h5py.File(fresh, "r") as f:  # the complete file keeps the record: every chunk done
        assert f[store.CHUNKS]["done"][...].tolist() == [1, 1, 1, 1]
        assert np.array_equal(f[store.CHUNKS]["crc32"][...], crc)


# ---------------------------------------------------------------- small grids use every worker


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


# ---------------------------------------------------------------- the options: a SweepOptions or the old keywords


def _file_contents(path) -> dict:
    """Every dataset's bytes and every attribute of a result file, but the time it was made."""
    import h5py

    out = {}

    def bits(value):
        if isinstance(value, h5py.Reference):
            return f[value].name  # a dimension scale: the dataset it names
        a = np.asarray(value)
        if a.dtype.names:  # REFERENCE_LIST: (dataset, dimension) records
            return [tuple(bits(r[n]) for n in a.dtype.names) for r in a.reshape(-1)]
        if a.dtype.kind == "O":
            return [bits(v) for v in a.reshape(-1)]
        return (a.dtype.str, a.tolist()) if a.dtype.kind in "SU" else (a.dtype.str, a.tobytes())

    def visit(name, obj):
        out[name, "attrs"] = {k: bits(v) for k, v in obj.attrs.items() if k != "created"}
        if isinstance(obj, h5py.Dataset):
            out[name] = (obj.dtype.str, obj.shape, obj[()].tobytes())

    with h5py.File(path, "r") as f:
        visit("/", f)
        f.visititems(visit)
    return out


@pytest.mark.parametrize(
    "kwargs",
    [
        {"workers": 1},
        {"workers": 2, "chunk_size": 21 * 4, "model": "full"},
        {"workers": 1, "wfw_method": "lp", "polygon": 8, "compress": "lzf"},
    ],
)
def test_run_sweep_takes_the_options_or_the_old_keywords(case1, tmp_path, kwargs):
    from cdprstiff.options import SweepOptions
    from cdprstiff.run.sweep import run_sweep, sweep_memory

    robot = case1.with_grid(n=21)
    old = run_sweep(robot, tmp_path / "old.h5", **kwargs)
    new = run_sweep(robot, tmp_path / "new.h5", SweepOptions(**kwargs))
    assert old == new
    a, b = _file_contents(tmp_path / "old.h5"), _file_contents(tmp_path / "new.h5")
    assert a.keys() == b.keys()
    for key in a:
        assert a[key] == b[key], key
    kwargs.pop("compress", None)
    memory = sweep_memory(robot, SweepOptions(**kwargs))
    assert memory.summary == sweep_memory(robot, **kwargs).summary == new
    with pytest.raises(TypeError, match="not both"):
        run_sweep(robot, tmp_path / "both.h5", SweepOptions(), workers=1)


def test_run_sweep_checks_the_old_keywords_as_the_cli(case1, tmp_path):
    from cdprstiff.run.sweep import run_sweep

    robot = case1.with_grid(n=5)
    with pytest.raises(CdprError, match="--executor: unknown executor 'slurm'; choose one of local, dask"):
        run_sweep(robot, tmp_path / "x.h5", executor="slurm")
    with pytest.raises(CdprError, match="--polygon: at most 1024 vertices, got 2000"):
        run_sweep(robot, tmp_path / "x.h5", wfw_method="lp", polygon=2000)
    with pytest.raises(CdprError, match="--solver: names the solver of the LP"):
        run_sweep(robot, tmp_path / "x.h5", solver="HIGHS")
    assert not list(tmp_path.iterdir())


def test_choose_chunk_size_takes_a_compute_or_the_old_texts(case1):
    from cdprstiff.options import Compute
    from cdprstiff.run.sweep import choose_chunk_size

    robot = case1.with_grid(n=201)
    for method, model in (("exact", "elastic"), ("lp", "elastic"), ("exact", "full")):
        compute = Compute(model=model, wfw_method=method)
        want = choose_chunk_size(robot, 2, compute)
        assert choose_chunk_size(robot, 2, method, model) == want
        assert choose_chunk_size(robot, 2, wfw_method=method, model=model) == want
    assert choose_chunk_size(robot, 2) == choose_chunk_size(robot, 2, Compute())
