"""scripts/same_numbers.py: its comparison of two sweep results, on files the real CLI writes.

Same values in other chunks, at another time, are the same; one flipped bit of a field, another
NaN payload or another summary value is a difference."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from helpers import ROOT, ok

sys.path.insert(0, str(ROOT / "scripts"))

import same_numbers


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> tuple[Path, Path]:
    """Case 1 at n = 9 swept twice: in one chunk, and one row a chunk (other chunk records)."""
    tmp = tmp_path_factory.mktemp("same")
    ok("sweep", "case1", "--n", 9, "-o", tmp / "a.h5", "--workers", 1, "--quiet")
    ok("sweep", "case1", "--n", 9, "-o", tmp / "b.h5", "--workers", 1, "--chunk-size", 9, "--quiet")
    return tmp / "a.h5", tmp / "b.h5"


def _copy(path: Path, tmp_path: Path) -> Path:
    out = tmp_path / "copy.h5"
    shutil.copyfile(path, out)
    return out


def test_identical_files_are_the_same(results, tmp_path):
    a, _ = results
    assert same_numbers.compare_files(a, _copy(a, tmp_path)) == []


def test_other_chunk_bookkeeping_is_the_same(results):
    a, b = results
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        assert fa["chunks/crc32"].shape != fb["chunks/crc32"].shape  # other chunks indeed
        assert fa["chunks"].attrs["rows_per_chunk"] != fb["chunks"].attrs["rows_per_chunk"]
    with h5py.File(b, "r+") as f:
        f.attrs["created"] = "1970-01-01T00:00:00+00:00"
        f.attrs["cdprstiff_version"] = "0.0.0"
    assert same_numbers.compare_files(a, b) == []


def test_one_flipped_bit_of_a_field_differs(results, tmp_path):
    a, _ = results
    b = _copy(a, tmp_path)
    with h5py.File(b, "r+") as f:
        d = f["lambda_min"]
        values = d[...]
        i = np.flatnonzero(np.isfinite(values))[0]
        bits = values.reshape(-1).view(np.uint64)
        bits[i] ^= np.uint64(1)  # the last bit of the mantissa
        d[...] = values
    found = same_numbers.compare_files(a, b)
    assert found[0].startswith("/lambda_min: 1 of 81 values differ, max abs diff ")
    assert len(found) == 1


def test_another_nan_payload_differs(results, tmp_path):
    a, _ = results
    b = _copy(a, tmp_path)
    with h5py.File(b, "r+") as f:
        d = f["lambda_min"]
        values = d[...]
        i = np.flatnonzero(np.isnan(values))[0]  # outside the WCW
        values.reshape(-1)[i] = np.array([0x7FF8_0000_0000_0001], dtype=np.uint64).view(np.float64)[0]
        d[...] = values
    with h5py.File(b, "r") as f:
        assert np.isnan(f["lambda_min"][...].reshape(-1)[i])  # still NaN, as a number the same
    assert same_numbers.compare_files(a, b) == ["/lambda_min: 1 of 81 values differ, 1 NaN payloads"]


def test_another_summary_value_differs(results, tmp_path):
    a, _ = results
    b = _copy(a, tmp_path)
    with h5py.File(b, "r+") as f:
        f["summary"].attrs["n_wcw"] = f["summary"].attrs["n_wcw"] + 1
        f["summary"].attrs["mean_ratio"] = np.float32(f["summary"].attrs["mean_ratio"])
    assert same_numbers.compare_files(a, b) == [
        "/summary attribute mean_ratio: dtype float64 vs float32",
        "/summary attribute n_wcw: 1 of 1 values differ, max abs diff 1",
    ]
