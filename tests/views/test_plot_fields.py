"""`plot` draws every field of every robot class: each bundled class swept once with every
sweep option (--model full --wfw-method lp --polygon 8, so that wfw_alpha, tension, tension_feasible and
unsolved exist too), then every field the file holds drawn, through the real CLI in a
subprocess for the planar rigid body and through ``views.plot`` for the other classes.

Each figure is a valid PNG; a numeric field's colour-mapped image is not blank (its pixels
vary). The grids are small and the dpi low, to keep the file fast.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from helpers import CONFIGS, assert_one_error_line, assert_png, invoke

from cdprstiff.robot import load_robot
from cdprstiff.views import plot

DPI = 30  # small PNGs: the checks look at content, not at detail
CLASSES = ("case1", "planar_rigid5", "spatial_point8", "spatial_rigid8", "spatial_differential")
BY_CLI = "planar_rigid5"  # drawn through `python -m cdprstiff plot`, one process per field
REGIONS = ("wcw", "wfw", "tension_feasible", "unsolved")  # 0/1 (and bit) fields: filled regions
OPTIONS = ("wfw_alpha", "tension", "tension_feasible", "unsolved")
ONE = (round(plot.SIZE[0] * DPI), round(plot.SIZE[1] * DPI))
LEAST = (ONE[0], 0.8 * ONE[1])  # a figure of one panel, or wider; a row of panels is lower


@pytest.fixture(scope="module")
def swept(sweep_result) -> dict[str, Path]:
    """Every class swept once, with the full model and the LP WFW: every optional field."""
    out = {}
    for name in CLASSES:
        robot = load_robot(CONFIGS / f"{name}.yaml")
        robot = robot.with_grid(n=5 if robot.dim == 3 else 9)
        out[name] = sweep_result(robot, wfw_method="lp", polygon=8, model="full").path
    return out


def grid_datasets(path: Path) -> list[str]:
    """The datasets of a result file on its grid (not the axes, the cable labels, the groups)."""
    with h5py.File(path, "r") as f:
        axes = [a.decode() if isinstance(a, bytes) else str(a) for a in f.attrs["axes"]]
        shape = tuple(f[a].size for a in axes)
        return [
            name
            for name, item in f.items()
            if isinstance(item, h5py.Dataset) and name not in axes and item.shape[: len(shape)] == shape
        ]


def slice_of(path: Path) -> str | None:
    """The z-slice of a spatial grid with the most WCW points (one panel a field, fast), None
    for a planar grid."""
    with h5py.File(path, "r") as f:
        if "z" not in f:
            return None
        z, wcw = f["z"][...], f["wcw"][...]
    return f"z={float(z[np.argmax(wcw.sum(axis=(1, 2)))])!r}"


def assert_field_drawn(fig, field: str) -> None:
    """Every panel shows the field as an image whose pixels vary (not blank, not one colour)."""
    axes = [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != "<colorbar>"]
    assert axes, field
    for ax in axes:
        # the colour-mapped field (2-D data; the LP's grey 'infeasible' layer is an RGBA image)
        (image,) = [im for im in ax.get_images() if im.get_array().ndim == 2]
        rgba = image.to_rgba(image.get_array(), bytes=True)  # the pixels painted, masked: transparent
        shown = rgba[rgba[..., 3] > 0][:, :3].astype(float)
        assert len(shown) >= 2, (field, ax.get_title())
        assert shown.std(axis=0).max() > 5, (field, ax.get_title(), "one colour")


def draw(path: Path, field: str, out: Path) -> None:
    """Draw a field as `plot` does (``plot_result``), checking the figure and the PNG."""
    where = slice_of(path)
    cable = None
    if field == "tension" and where is not None:
        cable = 2  # one cable at one slice: one panel (a planar grid: a panel per cable)
    fig = plot.result_figure(path, field, where=where, cable=cable, dpi=DPI)
    if field not in REGIONS:
        assert_field_drawn(fig, field)
    plot.save_figure(fig, out, "png", dpi=DPI)
    size = assert_png(out, least=LEAST, inked=0.03)
    if field != "tension":
        assert size == ONE, (field, size)


@pytest.mark.parametrize("name", CLASSES)
def test_the_plot_fields_are_the_files(swept, name):
    # what `plot` offers is what the file holds, the options' fields included
    fields = plot.result_fields(swept[name])
    assert sorted(fields) == sorted(grid_datasets(swept[name]))
    assert set(OPTIONS) <= set(fields)
    assert fields["tension"].extra == (load_robot(CONFIGS / f"{name}.yaml").n_cables,)


@pytest.mark.slow
@pytest.mark.parametrize("name", [c for c in CLASSES if c != BY_CLI])
def test_every_field_draws(swept, tmp_path, name):
    for field in grid_datasets(swept[name]):  # the file's own, not what plot says it has
        draw(swept[name], field, tmp_path / f"{field}.png")


@pytest.mark.slow
def test_every_field_draws_through_the_cli(swept, tmp_path):
    path = swept[BY_CLI]
    for field in grid_datasets(path):
        out = tmp_path / f"{field}.png"
        done = subprocess.run(
            [sys.executable, "-m", "cdprstiff", "plot", str(path), "--field", field, "-o", str(out), "--dpi", str(DPI)],
            capture_output=True,
            text=True,
            check=False,
        )
        assert done.returncode == 0, (field, done.stdout, done.stderr)
        assert done.stdout.strip() == str(out)
        assert_png(out, least=LEAST, inked=0.03)
        # the same file as the checked figure of views.plot (a figure is reproducible byte for byte)
        mine = tmp_path / f"{field}_api.png"
        draw(path, field, mine)
        assert out.read_bytes() == mine.read_bytes(), field


def test_tension_of_a_spatial_grid_needs_a_cable_or_a_slice(swept, tmp_path):
    result = invoke("plot", swept["spatial_point8"], "--field", "tension", "-o", tmp_path / "t.png")
    assert_one_error_line(result)
    assert "give --cable 1 ... 8 (that cable's slices) or --slice z=VALUE (every cable at that slice)" in result.output
    assert not (tmp_path / "t.png").exists()
