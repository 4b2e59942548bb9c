"""Figures: `cdprstiff plot`, `show --plot` and the paper's Figures 3 to 6, rendered headless.

matplotlib draws through its Figure API (no pyplot, no GUI backend): PNG goes through Agg.
Each figure is checked to be an image of the expected size with non-blank content.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from helpers import MINIMAL_YAML, assert_one_error_line, assert_png, case, invoke, ok, reseal, robot_from

from cdprstiff.errors import CdprError, ResultFileError
from cdprstiff.kernels.fields import FIELDS
from cdprstiff.run.sweep import run_sweep
from cdprstiff.views import plot

N = 41  # grid points per axis: enough for contours, fast to sweep and draw
ONE = (round(plot.SIZE[0] * plot.DPI), round(plot.SIZE[1] * plot.DPI))
PAIR = (round(plot.PAIR_SIZE[0] * plot.DPI), round(plot.PAIR_SIZE[1] * plot.DPI))


def assert_pdf(path: Path, size_in: tuple[float, float]) -> None:
    data = path.read_bytes()
    assert data.startswith(b"%PDF-"), path
    box = re.search(rb"/MediaBox \[ *0 0 ([\d.]+) ([\d.]+) *\]", data)
    assert box, "no MediaBox"
    assert (float(box[1]), float(box[2])) == pytest.approx((72 * size_in[0], 72 * size_in[1]))
    assert len(data) > 10_000, "nearly empty"


def assert_svg(path: Path, size_in: tuple[float, float]) -> None:
    text = path.read_text(encoding="utf-8")
    root = re.search(r'<svg[^>]*width="([\d.]+)pt"[^>]*height="([\d.]+)pt"', text)
    assert root, "no svg root with a size in pt"
    assert (float(root[1]), float(root[2])) == pytest.approx((72 * size_in[0], 72 * size_in[1]))
    assert text.count("<path") > 20, "few paths drawn"
    assert "<image" in text  # the field itself, as an embedded raster


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    """case1.h5 and case4.h5 on an N x N grid, in one directory."""
    folder = tmp_path_factory.mktemp("results")
    for name in ("case1", "case4"):
        run_sweep(case(name).with_grid(n=N), folder / f"{name}.h5", workers=1)
    return folder


@pytest.mark.parametrize("field", FIELDS)
def test_plot_every_field(results, tmp_path, field):
    out = tmp_path / f"{field}.png"
    result = ok("plot", results / "case1.h5", "--field", field, "-o", out)
    assert result.output.strip() == str(out)
    assert_png(out, ONE)


@pytest.mark.parametrize("field", FIELDS)
def test_plot_an_empty_wcw(tmp_path, field):
    # two opposed cables: no grid point is wrench-closed, every stiffness is masked
    robot = robot_from(
        {"name": "two", "points": {"A": [-1, 0], "B": [1, 0]}, "cables": [["A", "P"], ["B", "P"]], "grid": {"n": 11}}
    )
    run_sweep(robot, tmp_path / "two.h5", workers=1)
    ok("plot", tmp_path / "two.h5", "--field", field, "-o", tmp_path / "two.png")
    assert_png(tmp_path / "two.png", ONE, inked=0.02)


def test_plot_constant_fields_and_a_classic_robot(results, tmp_path):
    # a constant field has no colour range of its own; Case 3's lambda_max is clipped near
    # its anchors (colour bar extended): both must draw without a warning
    shutil.copy(results / "case1.h5", tmp_path / "flat.h5")
    with h5py.File(tmp_path / "flat.h5", "r+") as f:
        f["ratio"][...] = 0.5
        f["wfw_margin"][...] = 1.0
    reseal(tmp_path / "flat.h5")  # the readers check the fields against their CRC-32s
    for field in ("ratio", "wfw_margin"):
        ok("plot", tmp_path / "flat.h5", "--field", field, "-o", tmp_path / f"{field}.png")
        assert_png(tmp_path / f"{field}.png", ONE)
    run_sweep(case("case3").with_grid(n=N), tmp_path / "case3.h5", workers=1)
    ok("plot", tmp_path / "case3.h5", "--field", "lambda_max", "-o", tmp_path / "case3.png")
    assert_png(tmp_path / "case3.png", ONE)


def test_plot_default_output_is_beside_the_result(results, tmp_path):
    shutil.copy(results / "case4.h5", tmp_path / "case4.h5")
    result = ok("plot", tmp_path / "case4.h5")
    want = tmp_path / "case4_lambda_min.png"
    assert result.output.strip() == str(want)
    assert_png(want, ONE)
    assert plot.default_output(Path("results/case1.h5"), "ratio") == Path("results/case1_ratio.png")


def test_plot_pdf_and_svg(results, tmp_path):
    ok("plot", results / "case1.h5", "--field", "ratio", "-o", tmp_path / "ratio.pdf")
    assert_pdf(tmp_path / "ratio.pdf", plot.SIZE)
    ok("plot", results / "case1.h5", "--field", "wfw", "-o", tmp_path / "wfw.SVG")
    assert_svg(tmp_path / "wfw.SVG", plot.SIZE)


def test_plot_without_the_robot(results, tmp_path):
    ok("plot", results / "case1.h5", "-o", tmp_path / "a.png", "--no-robot")
    assert_png(tmp_path / "a.png", ONE)


def test_the_same_result_gives_the_same_file(results, tmp_path):
    # no creation date in the metadata, so a figure is reproducible byte for byte
    for name in ("a.png", "b.png"):
        ok("plot", results / "case1.h5", "--field", "wfw_margin", "-o", tmp_path / name)
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


@pytest.mark.parametrize("name", ["figure.jpg", "figure", "figure.png.txt"])
def test_plot_unknown_format(results, tmp_path, name):
    result = invoke("plot", results / "case1.h5", "-o", tmp_path / name)
    assert_one_error_line(result)
    assert "use .png, .pdf or .svg" in result.output
    assert list(tmp_path.iterdir()) == []


def test_plot_unknown_field_lists_the_valid_ones(results, tmp_path):
    result = invoke("plot", results / "case1.h5", "--field", "lambda_mid", "-o", tmp_path / "a.png")
    assert_one_error_line(result)
    assert "no field 'lambda_mid' (spatial robots have it)" in result.output
    assert "the fields of this file are lambda_min, lambda_max, ratio, wcw, wfw, wfw_margin" in result.output
    result = invoke("plot", results / "case1.h5", "--field", "tension", "-o", tmp_path / "a.png")
    assert_one_error_line(result)
    assert "--model full" in result.output
    assert list(tmp_path.iterdir()) == []


def test_plot_a_field_that_is_not_on_the_grid(results, tmp_path):
    result = invoke("plot", results / "case1.h5", "--field", "x", "-o", tmp_path / "a.png")
    assert_one_error_line(result)
    assert "not a field on the grid" in result.output


def test_plot_missing_or_foreign_file(tmp_path):
    assert_one_error_line(invoke("plot", tmp_path / "none.h5"))
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = np.arange(3.0)
    result = invoke("plot", tmp_path / "other.h5")
    assert_one_error_line(result)
    assert "not a cdprstiff sweep" in result.output


def test_the_robot_comes_from_the_result_file(results, tmp_path):
    from cdprstiff.robot import parse_robot
    from cdprstiff.run.store import read_robot_yaml

    assert parse_robot(read_robot_yaml(results / "case4.h5")).points == case("case4").points
    shutil.copy(results / "case1.h5", tmp_path / "bare.h5")
    with h5py.File(tmp_path / "bare.h5", "r+") as f:
        del f.attrs["robot_yaml"]
    result = invoke("plot", tmp_path / "bare.h5", "-o", tmp_path / "a.png")
    assert_one_error_line(result)
    assert "robot_yaml" in result.output


def test_plot_output_is_a_directory(results, tmp_path):
    (tmp_path / "dir.png").mkdir()
    assert_one_error_line(invoke("plot", results / "case1.h5", "-o", tmp_path / "dir.png"))


def test_no_partial_file_is_left(results, tmp_path):
    ok("plot", results / "case1.h5", "-o", tmp_path / "a.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png"]


def test_show_plot(tmp_path):
    out = tmp_path / "robot.png"
    result = ok("show", "case4", "--plot", out)
    assert "B1 - P - E1 - M1 - P" in result.output
    assert f"drawn: {out}" in result.output
    assert_png(out, ONE, inked=0.02)  # lines on white


def test_show_plot_other_formats_and_a_robot_off_the_circle(tmp_path, write_yaml):
    ok("show", write_yaml(MINIMAL_YAML), "--plot", tmp_path / "tiny.svg")
    svg = (tmp_path / "tiny.svg").read_text(encoding="utf-8")
    assert svg.count("<path") > 10
    ok("show", "case1", "--plot", tmp_path / "case1.pdf")
    assert_pdf(tmp_path / "case1.pdf", plot.SIZE)


def test_show_plot_bad_format(tmp_path):
    result = invoke("show", "case1", "--plot", tmp_path / "robot.gif")
    assert_one_error_line(result)


def test_paper_figures(results, tmp_path):
    paths = plot.paper_figures(results, tmp_path / "figures")
    assert [p.name for p in paths] == ["figure3.png", "figure4.png", "figure5.png", "figure6.png"]
    for p in paths:
        assert_png(p, PAIR if p.name == "figure5.png" else ONE)
    assert sorted(p.name for p in (tmp_path / "figures").iterdir()) == [p.name for p in paths]


def test_paper_figures_as_pdf(results, tmp_path):
    paths = plot.paper_figures(results, tmp_path, fmt="pdf")
    assert [p.suffix for p in paths] == [".pdf"] * 4
    assert_pdf(paths[2], plot.PAIR_SIZE)


def test_paper_figures_need_both_cases(results, tmp_path):
    shutil.copy(results / "case1.h5", tmp_path / "case1.h5")
    with pytest.raises(ResultFileError, match=r"case4\.h5: no such file"):
        plot.paper_figures(tmp_path, tmp_path / "figures")
    assert not (tmp_path / "figures").exists()
    with pytest.raises(CdprError, match="unknown image format"):
        plot.paper_figures(results, tmp_path, fmt="jpg")


def test_other_commands_do_not_import_matplotlib():
    done = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "cdprstiff", "sweep", "--help"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert "cdprstiff.cli" in done.stderr  # importtime did report
    assert "matplotlib" not in done.stderr
