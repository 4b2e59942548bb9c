"""Figures of every robot class and grid kind: `plot` (z-slices, phi panels, totals, options'
fields) and `show --plot` (platforms, 3-D robots), with their options and one-line errors.

Figures are checked through their artists (``result_figure`` and ``robot_figure`` build them
without writing), and a few as PNG files at a low dpi, to keep the tests fast.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import CONFIGS, ROOT, assert_one_error_line, assert_png, case, invoke, ok, robot_from
from matplotlib import colors as mcolors
from matplotlib.image import AxesImage
from matplotlib.patches import Circle, Polygon
from PIL import Image

from cdprstiff.kernels.compiled import evaluate_points
from cdprstiff.kernels.geometry import geometry_from_robot
from cdprstiff.kernels.specs import field_specs
from cdprstiff.robot import load_robot
from cdprstiff.run.sweep import run_sweep
from cdprstiff.views import drawing, plot

DPI = 40  # small PNGs: the tests look at content, not at detail
CLASSES = ("spatial_point8", "spatial_differential", "planar_rigid5", "spatial_rigid8")


def phi_sweep_robot():
    """planar_rigid5 swept over its orientation: fields (nphi, ny, nx), totals (ny, nx)."""
    data = yaml.safe_load((CONFIGS / "planar_rigid5.yaml").read_text(encoding="utf-8"))
    del data["orientation"]
    data["name"] = "planar_rigid5_phi"
    data["grid"] = {"x": [-1.6, 1.6], "y": [-1.2, 1.2], "phi": [-0.3, 0.3], "nphi": 3, "n": 13}
    return robot_from(data)


@pytest.fixture(scope="module")
def swept(sweep_result) -> dict[str, Path]:
    """Small sweeps of every class, an orientation sweep, and Case 1 with the LP and full model."""
    out = {}
    for name in CLASSES:
        robot = load_robot(CONFIGS / f"{name}.yaml")
        out[name] = sweep_result(robot.with_grid(n=7 if robot.dim == 3 else 15)).path
    out["phi"] = sweep_result(phi_sweep_robot()).path
    out["lp"] = sweep_result(case("case1").with_grid(n=13), wfw_method="lp").path
    out["full"] = sweep_result(case("case1").with_grid(n=13), model="full").path
    return out


def panels(fig) -> list:
    """The visible data axes of a figure (not colour bars)."""
    return [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != "<colorbar>"]


def legend_labels(fig) -> list[str]:
    return [t.get_text().replace("\n", " ").replace("   ", " ") for t in fig.legends[0].get_texts()]


def colour_bar(fig):
    bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    assert len(bars) == 1
    return bars[0]


# ---------------------------------------------------------------- every class, every field


@pytest.mark.parametrize("name", [*CLASSES, "phi"])
def test_every_field_of_every_class_draws(swept, name):
    path = swept[name]
    robot_class = "planar_rigid" if name == "phi" else load_robot(CONFIGS / f"{name}.yaml").robot_class
    names = list(field_specs(robot_class)) + (list(plot.TOTALS) if name == "phi" else [])
    lead = "z" if robot_class.startswith("spatial") else "phi" if name == "phi" else None
    for field in names:
        where = None if lead is None or field in plot.TOTALS else f"{lead}=0.6" if lead == "z" else "phi=0"
        fig = plot.result_figure(path, field, where=where, dpi=DPI)
        (ax,) = panels(fig)
        spec = field_specs(robot_class).get(field)
        title = fig.get_suptitle().replace("\n", " ")
        if spec is not None:  # the description is the kernels' spec, the units on the colour bar
            assert spec.long_name in title, (field, title)
            if spec.units not in ("", "1"):
                assert f"[{spec.units}]" in colour_bar(fig).get_ylabel(), field
        images = [a for a in ax.get_children() if isinstance(a, AxesImage)]
        assert images, field


def test_rotational_stiffness_is_in_n_m_per_rad(swept):
    for path, field in ((swept["planar_rigid5"], "rot"), (swept["spatial_rigid8"], "rot_max")):
        fig = plot.result_figure(path, field, where="z=1" if "spatial" in path.name else None, dpi=DPI)
        assert colour_bar(fig).get_ylabel().endswith("[N m/rad]")


@pytest.mark.parametrize("name", [*CLASSES, "phi", "lp", "full"])
def test_every_grid_kind_writes_a_png(swept, tmp_path, name):
    field = {"lp": "wfw_alpha", "full": "tension", "phi": "wfw"}.get(name, "lambda_min")
    out = tmp_path / f"{name}.png"
    result = ok("plot", swept[name], "--field", field, "-o", out, "--dpi", DPI)
    assert result.output.strip() == str(out)
    width, height = assert_png(out)
    if name in ("planar_rigid5", "lp"):  # one panel
        assert (width, height) == (round(plot.SIZE[0] * DPI), round(plot.SIZE[1] * DPI))
    else:  # panels of slices or cables, side by side
        assert width > round(2 * plot.PANEL_WIDTH * DPI)


# ---------------------------------------------------------------- 3-D results: z-slices


def test_a_spatial_result_is_a_panel_of_z_slices(swept):
    fig = plot.result_figure(swept["spatial_point8"], "lambda_mid", dpi=DPI)
    axes = panels(fig)
    zs = np.linspace(0.2, 2.8, 7)
    assert len(axes) == plot.MAX_PANELS  # 7 slices: 6 of them, both ends
    titles = [ax.get_title().splitlines()[0] for ax in axes]
    assert titles[0] == f"z = {zs[0]:.4g} m"
    assert titles[-1] == f"z = {zs[-1]:.4g} m"
    # the robot is drawn in every slice at that slice's z: the pose is in each panel's title
    assert all(f"{z:.3g}) m" in ax.get_title() for ax, z in zip(axes, [0.2, 0.633, 1.07, 1.93, 2.37, 2.8], strict=True))
    assert "lambda_mid" in fig.get_suptitle()
    assert "[N/m]" in colour_bar(fig).get_ylabel()
    # one colour scale for every panel
    norms = {id(a.norm) for ax in axes for a in ax.get_children() if isinstance(a, AxesImage)}
    assert len(norms) == 1


def test_slice_picks_the_nearest_grid_value(swept):
    zs = np.linspace(0.3, 1.7, 7)  # spatial_rigid8 at n = 7
    fig = plot.result_figure(swept["spatial_rigid8"], "wfw", where="z=0.8", dpi=DPI)
    (ax,) = panels(fig)
    nearest = zs[np.argmin(abs(zs - 0.8))]
    assert f"at z = {nearest:.4g} m (the grid value nearest 0.8 m)" in fig.get_suptitle()
    region = next(a for a in ax.get_children() if isinstance(a, AxesImage)).get_array()
    from cdprstiff.run.store import read_fields

    data = read_fields(swept["spatial_rigid8"], ("wcw", "wfw"))
    k = int(np.argmin(abs(zs - 0.8)))
    inside = region[..., 3] > 0  # drawn where the slice's WCW or WFW is
    assert np.array_equal(inside, (data["wcw"][k] | data["wfw"][k]).astype(bool))
    # an exact grid value needs no note
    fig = plot.result_figure(swept["spatial_rigid8"], "wfw", where=f"z={float(zs[2])!r}", dpi=DPI)
    assert "nearest" not in fig.get_suptitle()


def test_slice_by_the_cli_and_its_errors(swept, tmp_path):
    out = tmp_path / "slice.png"
    ok("plot", swept["spatial_point8"], "--field", "wcw", "--slice", "z=1.5", "-o", out, "--dpi", DPI)
    assert_png(out)
    cases = {
        ("z=5",): "outside the grid's z range [0.2, 2.8] m",
        ("z=0.1",): "outside",
        ("x=0",): "has no axis 'x' to slice; its slices are along z",
        ("z",): "give AXIS=VALUE",
        ("z=foo",): "--slice",
    }
    for (where,), message in cases.items():
        result = invoke("plot", swept["spatial_point8"], "--slice", where, "-o", tmp_path / "x.png")
        assert_one_error_line(result)
        assert message in result.output, result.output
    result = invoke("plot", swept["planar_rigid5"], "--slice", "z=0", "-o", tmp_path / "x.png")
    assert_one_error_line(result)
    assert "planar grid" in result.output
    assert not (tmp_path / "x.png").exists()


def test_default_output_names_the_slice_and_cable(tmp_path):
    assert plot.default_output(Path("r/a.h5"), "wfw", where="z=0.8") == Path("r/a_wfw_z0.8.png")
    assert plot.default_output(Path("r/a.h5"), "tension", cable=2) == Path("r/a_tension_cable2.png")


def test_the_robot_is_projected_onto_the_xy_plane(swept):
    robot = load_robot(CONFIGS / "spatial_rigid8.yaml")
    fig = plot.result_figure(swept["spatial_rigid8"], "lambda_min", where="z=1", pose=(0.2, -0.1), dpi=DPI)
    (ax,) = panels(fig)
    # the platform is the convex hull of its body points, projected, at (0.2, -0.1, z of the slice)
    hull = [p for p in ax.patches if isinstance(p, Polygon) and p.get_zorder() == 4.5]
    assert len(hull) == 1
    b1 = robot.platform["B1"]  # (0.1, -0.1, 0.1): a corner of the projected cube
    assert np.isclose(hull[0].get_xy()[:-1], [0.2 + b1[0], -0.1 + b1[1]]).all(axis=1).any()
    # ground points one above the other share a label
    labels = {t.get_text() for t in ax.texts}
    assert {"A1/A5", "A2/A6", "A3/A7", "A4/A8", "F1"} <= labels
    assert any("platform at (0.2, -0.1, 1) m" in t for t in legend_labels(fig))


# ---------------------------------------------------------------- orientation sweeps


def test_an_orientation_sweep_is_a_panel_over_phi(swept):
    fig = plot.result_figure(swept["phi"], "lambda_min", dpi=DPI)
    axes = panels(fig)
    assert len(axes) == 3
    assert [ax.get_title().splitlines()[0] for ax in axes] == [
        "phi = -0.3 rad (-17.2 deg)",
        "phi = 0 rad (0 deg)",
        "phi = 0.3 rad (17.2 deg)",
    ]
    # the platform is drawn at each panel's phi
    for ax, phi in zip(axes, (-0.3, 0.0, 0.3), strict=True):
        assert f"phi {math.degrees(phi):.3g} deg" in ax.get_title()
    fig = plot.result_figure(swept["phi"], "wfw", where="phi=deg(15)", dpi=DPI)
    assert "at phi = 0.3 rad (17.2 deg) (the grid value nearest 0.2618 rad)" in fig.get_suptitle()


def test_total_orientation_workspaces(swept, tmp_path):
    fig = plot.result_figure(swept["phi"], "wfw_total", dpi=DPI)
    assert len(panels(fig)) == 1
    labels = legend_labels(fig)
    assert any(t.startswith("WCW for every phi: ") for t in labels)
    assert any(t.startswith("WFW for every phi: ") for t in labels)
    assert "every sampled phi" in fig.get_suptitle().replace("\n", " ")
    result = invoke("plot", swept["phi"], "--field", "wcw_total", "--slice", "phi=0", "-o", tmp_path / "x.png")
    assert_one_error_line(result)
    assert "holds every phi at once" in result.output
    result = invoke("plot", swept["planar_rigid5"], "--field", "wcw_total", "-o", tmp_path / "x.png")
    assert_one_error_line(result)
    assert "orientation sweeps (grid.phi) have it" in result.output


# ---------------------------------------------------------------- rigid platforms


def test_planar_rigid_platform_and_differential_route(swept):
    robot = load_robot(CONFIGS / "planar_rigid5.yaml")
    fig = plot.result_figure(swept["planar_rigid5"], "wfw", pose=(0.1, 0.2), dpi=DPI)
    (ax,) = panels(fig)
    hull = [p for p in ax.patches if isinstance(p, Polygon) and p.get_zorder() == 4.5]
    assert len(hull) == 1
    want = np.array([(0.1 + b[0], 0.2 + b[1]) for b in robot.platform.values()])
    got = hull[0].get_xy()[:-1]
    assert sorted(map(tuple, got.round(12))) == sorted(map(tuple, want.round(12)))
    # a ring at the platform pulley B2 of cable 1 (A1-B2-F1-B1), in the cable's colour
    rings = [
        line
        for line in ax.get_lines()
        if line.get_marker() == "o" and mcolors.same_color(line.get_markerfacecolor(), "none")
    ]
    assert len(rings) == 1
    assert np.allclose(rings[0].get_xydata(), [[0.3, 0.35]])
    assert mcolors.same_color(rings[0].get_markeredgecolor(), drawing.CABLE_COLOURS[0])
    assert "platform pulley" in legend_labels(fig)
    # the route's four segments: A1-B2 active, B2-F1 active, F1-B1 active
    orange = [
        line
        for line in ax.get_lines()
        if mcolors.same_color(line.get_color(), drawing.CABLE_COLOURS[0]) and line.get_marker() == "None"
    ]
    assert len(orange) == 3
    assert any("platform at (0.1, 0.2) m, phi 0 deg" in t for t in legend_labels(fig))


def test_show_plot_every_class(tmp_path):
    for name in (*CLASSES, "case1"):
        out = tmp_path / f"{name}.png"
        result = ok("show", name, "--plot", out, "--dpi", DPI)
        assert f"drawn: {out}" in result.output
        assert_png(out, inked=0.03)  # lines on white


def test_show_plot_of_a_spatial_robot_is_3d():
    from mpl_toolkits.mplot3d import Axes3D

    robot = load_robot(CONFIGS / "spatial_rigid8.yaml")
    pose = drawing.Pose((0.1, 0.0, 1.0), (0.0, 0.0, math.radians(30)))
    fig = plot.robot_figure(robot, pose, dpi=DPI)
    (ax,) = panels(fig)
    assert isinstance(ax, Axes3D)
    lines = ax.get_lines()
    # the frame's and the grid's 12 edges each, and every segment of every route
    segments = sum(len(c.segments()) for c in robot.cables)
    assert len(lines) == 12 + 12 + segments
    # a cable's active segment ends at its attachment point at the pose: position + R b
    at = drawing.world_points(robot, pose)
    rot = np.array([[math.cos(math.pi / 6), -0.5, 0], [0.5, math.cos(math.pi / 6), 0], [0, 0, 1]])
    assert np.allclose(at["B3"], [0.1, 0.0, 1.0] + rot @ np.array(robot.platform["B3"]))
    green = [line for line in lines if mcolors.same_color(line.get_color(), drawing.CABLE_COLOURS[1])]
    (segment,) = green
    xs, ys, zs = segment.get_data_3d()
    assert np.allclose([xs[1], ys[1], zs[1]], at["B2"])
    labels = legend_labels(fig)
    assert any(t.startswith("platform at (0.1, 0, 1) m, roll 0, pitch 0, yaw 30 deg") for t in labels)


def test_show_plot_passive_segments_are_dashed():
    robot = load_robot(CONFIGS / "spatial_differential.yaml")
    fig = plot.robot_figure(robot, drawing.Pose((0.0, 0.0, 0.8)), dpi=DPI)
    (ax,) = panels(fig)
    orange = [line for line in ax.get_lines() if mcolors.same_color(line.get_color(), drawing.CABLE_COLOURS[0])]
    styles = [line.get_linestyle() for line in orange]
    assert styles.count("-") == 3  # B1-P, P-E1, M1-P: active
    assert styles.count("--") == 1  # E1-M1: passive


def test_show_pose_options(tmp_path):
    out = tmp_path / "a.png"
    ok("show", "planar_rigid5", "--plot", out, "--pose", "-0.3,0.2", "--phi", "deg(20)", "--dpi", DPI)
    ok("show", "spatial_rigid8", "--plot", out, "--pose", "0 0 1", "--orientation", "0", "0", "deg(10)", "--dpi", DPI)
    ok("show", "spatial_point8", "--plot", out, "--pose", "0.1,0.2,1.5", "--dpi", DPI)
    errors = {
        ("case1", "--plot", out, "--phi", "0.1"): "--phi is for planar rigid bodies; case1 is a planar point",
        ("case1", "--plot", out, "--pose", "0,0,1"): "planar: give X,Y",
        ("spatial_point8", "--plot", out, "--pose", "0,0"): "spatial: give X,Y,Z",
        ("spatial_rigid8", "--plot", out, "--phi", "0.1"): "--phi is for planar rigid bodies",
        ("planar_rigid5", "--plot", out, "--orientation", "0", "0", "1"): "--orientation is for spatial rigid",
        ("planar_rigid5", "--pose", "0,0"): "give --plot FILE too",
        ("planar_rigid5", "--plot", out, "--phi", "nope"): "--phi",
        ("planar_rigid5", "--plot", out, "--pose", "0,x"): "--pose",
        ("planar_rigid5", "--plot", out, "--pose", "1"): "give X,Y or X,Y,Z",
    }
    for args, message in errors.items():
        result = invoke("show", *args)
        assert_one_error_line(result)
        assert message in result.output, (args, result.output)


@pytest.mark.parametrize("name", [*CLASSES, "case1", "case4"])
def test_the_sample_pose_is_in_the_wcw(name):
    robot = load_robot(CONFIGS / f"{name}.yaml")
    pose = drawing.robot_pose(robot)
    assert "WCW" in pose.how
    poses = {k: np.array([v]) for k, v in zip("xyz", pose.position, strict=False)}
    fields = evaluate_points(geometry_from_robot(robot), poses)
    assert fields["wcw"][0] == 1
    g = robot.grid
    assert g.x[0] <= pose.position[0] <= g.x[1]
    assert g.y[0] <= pose.position[1] <= g.y[1]


def test_the_sample_pose_of_an_empty_wcw_is_the_centre():
    xs = ys = np.array([-1.0, 0.0, 1.0])
    wcw = np.zeros((3, 3), dtype=np.uint8)
    assert drawing.sample_position(xs, ys, wcw, (0.0, 0.0)) is None
    wcw[2, 1] = 1
    assert drawing.sample_position(xs, ys, wcw, (0.0, 0.0)) == (0.0, 1.0)
    robot = robot_from({"name": "two", "points": {"A": [-1, 0], "B": [1, 0]}, "cables": [["A", "P"], ["B", "P"]]})
    pose = drawing.robot_pose(robot)
    assert pose.position == (0.0, 0.0)
    assert "no sample point is in the WCW" in pose.how


# ---------------------------------------------------------------- the options' fields


def test_tension_per_cable(swept, tmp_path):
    fig = plot.result_figure(swept["full"], "tension", dpi=DPI)
    axes = panels(fig)
    assert [ax.get_title().splitlines()[0] for ax in axes] == [
        "cable 1: B1-P-E1-M1-P",
        "cable 2: B2-P-E2-M2-P",
        "cable 3: B3-P-E3-M3-P",
    ]
    fig = plot.result_figure(swept["full"], "tension", cable=2, dpi=DPI)
    (ax,) = panels(fig)
    assert "tension, cable 2" in fig.get_suptitle()
    assert colour_bar(fig).get_ylabel() == "tension [N]"
    shown = next(a for a in ax.get_children() if isinstance(a, AxesImage)).get_array()
    from cdprstiff.run.store import read_fields

    t = read_fields(swept["full"], ("tension",))["tension"][..., 1]
    assert np.array_equal(shown.filled(np.nan), t, equal_nan=True)
    out = tmp_path / "t.png"
    ok("plot", swept["full"], "--field", "tension", "--cable", "3", "-o", out, "--dpi", DPI)
    assert_png(out)
    for cable, message in (("4", "has cables 1 ... 3, not 4"), ("0", "not 0")):
        result = invoke("plot", swept["full"], "--field", "tension", "--cable", cable, "-o", tmp_path / "x.png")
        assert_one_error_line(result)
        assert message in result.output
    result = invoke("plot", swept["full"], "--field", "wcw", "--cable", "1", "-o", tmp_path / "x.png")
    assert_one_error_line(result)
    assert "per-cable fields" in result.output


@pytest.mark.parametrize("field", ["wfw_alpha", "unsolved", "tension_feasible"])
def test_option_fields_have_units_and_descriptions(swept, field):
    from cdprstiff.kernels.fields import OPTION_SPECS

    fig = plot.result_figure(swept["lp" if field != "tension_feasible" else "full"], field, dpi=DPI)
    assert OPTION_SPECS[field].long_name[:60] in fig.get_suptitle().replace("\n", " ")


def test_the_lp_boundary_is_drawn(swept):
    fig = plot.result_figure(swept["lp"], "wfw_alpha", dpi=DPI)
    labels = legend_labels(fig)
    assert "WFW boundary of the LP (alpha = 1)" in labels
    assert "LP infeasible (alpha = -inf)" in labels
    bar = colour_bar(fig)
    assert bar.get_ylabel().endswith(">= 1 in the WFW")
    # white at alpha = 1: a diverging scale about it
    (ax,) = panels(fig)
    image = next(a for a in ax.get_children() if isinstance(a, AxesImage) and a.get_array().ndim == 2)
    assert image.norm(1.0) == pytest.approx(0.5)
    fig = plot.result_figure(swept["lp"], "wfw", dpi=DPI)
    assert "WFW boundary of the LP (alpha = 1)" in legend_labels(fig)


# ---------------------------------------------------------------- colour scales


def test_the_margin_colour_bar_has_ticks_on_both_sides(swept):
    fig = plot.result_figure(swept["spatial_rigid8"], "wfw_margin", where="z=1", dpi=DPI)
    ticks = colour_bar(fig).get_yticks()
    lo, hi = colour_bar(fig).get_ylim()
    ticks = ticks[(ticks >= lo) & (ticks <= hi)]
    assert (ticks < 0).sum() >= 2, ticks
    assert (ticks > 0).sum() >= 2, ticks
    assert 0 in ticks


def test_vmin_vmax_and_log(swept, tmp_path):
    path = swept["planar_rigid5"]
    fig = plot.result_figure(path, "lambda_min", vmin=1e5, vmax=2e6, dpi=DPI)
    (ax,) = panels(fig)
    image = next(a for a in ax.get_children() if isinstance(a, AxesImage))
    assert (image.norm.vmin, image.norm.vmax) == (1e5, 2e6)
    fig = plot.result_figure(path, "lambda_min", log=True, dpi=DPI)
    image = next(a for a in panels(fig)[0].get_children() if isinstance(a, AxesImage))
    assert isinstance(image.norm, mcolors.LogNorm)
    out = tmp_path / "log.png"
    ok("plot", path, "--field", "wfw_margin", "--log", "--vmin", "0.01", "-o", out, "--dpi", DPI)
    assert_png(out)
    errors = {
        ("--field", "wfw_margin", "--log"): "--log: wfw_margin has values <= 0",
        ("--field", "wcw", "--log"): "is a 0/1 region field",
        ("--field", "wfw", "--vmin", "0"): "is a 0/1 region field",
        ("--vmin", "2", "--vmax", "1"): "--vmin 2 must be below --vmax 1",
    }
    for args, message in errors.items():
        result = invoke("plot", path, *args, "-o", tmp_path / "x.png")
        assert_one_error_line(result)
        assert message in result.output, result.output
    assert not (tmp_path / "x.png").exists()


def test_dpi_sets_the_png_size(swept, tmp_path):
    for dpi in (30, 60):
        out = tmp_path / f"{dpi}.png"
        ok("plot", swept["planar_rigid5"], "-o", out, "--dpi", dpi)
        with Image.open(out) as im:
            assert im.size == (round(plot.SIZE[0] * dpi), round(plot.SIZE[1] * dpi))
    result = invoke("plot", swept["planar_rigid5"], "-o", tmp_path / "x.png", "--dpi", "5")
    assert_one_error_line(result)


def test_plot_pose_option(swept, tmp_path):
    fig = plot.result_figure(swept["planar_rigid5"], "wcw", pose=(-0.5, 0.25), dpi=DPI)
    assert "platform at (-0.5, 0.25) m, phi 0 deg" in legend_labels(fig)
    fig = plot.result_figure(swept["spatial_point8"], "wcw", where="z=1.5", pose=(0.1, 0.2, 2.0), dpi=DPI)
    assert "P = (0.1, 0.2, 2) m" in legend_labels(fig)
    fig = plot.result_figure(swept["planar_rigid5"], "wcw", dpi=DPI)
    assert any(t.endswith("the grid point in the WCW nearest the grid centre") for t in legend_labels(fig))
    for args, message in (
        (("--pose", "0,0,1"), "planar: give X,Y"),
        (("--pose", "1e7,0"), "finite"),
        (("--pose", "a b"), "--pose"),
    ):
        result = invoke("plot", swept["planar_rigid5"], *args, "-o", tmp_path / "x.png")
        assert_one_error_line(result)
        assert message in result.output, result.output


def test_the_empty_wcw_note_is_above_the_robot(tmp_path):
    robot = robot_from(
        {"name": "two", "points": {"A": [-1, 0], "B": [1, 0]}, "cables": [["A", "P"], ["B", "P"]], "grid": {"n": 11}}
    )
    run_sweep(robot, tmp_path / "two.h5", workers=1)
    fig = plot.result_figure(tmp_path / "two.h5", "ratio", dpi=DPI)
    (ax,) = panels(fig)
    (note,) = [t for t in ax.texts if t.get_text() == "no grid point is in the WCW"]
    assert note.get_bbox_patch() is not None  # on a white box
    top = max(a.get_zorder() for a in [*ax.get_lines(), *ax.patches, *ax.texts] if a is not note)
    assert note.get_zorder() > top


# ---------------------------------------------------------------- drawing helpers


def test_convex_hull():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [1, 0]], dtype=float)
    hull = drawing.convex_hull(square)
    assert sorted(map(tuple, hull)) == [(0, 0), (0, 1), (1, 0), (1, 1)]
    area = 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(hull, np.roll(hull, -1, axis=0), strict=True))
    assert area == pytest.approx(1.0)  # counter-clockwise
    assert len(drawing.convex_hull(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]))) == 2


def test_frame_is_the_circle_through_the_ground_points_or_their_hull(case1):
    circle = drawing.frame_patch(case1)
    assert isinstance(circle, Circle)
    assert circle.radius == pytest.approx(1.0, rel=1e-12)
    frame = drawing.frame_patch(load_robot(CONFIGS / "planar_rigid5.yaml"))
    assert isinstance(frame, Polygon)
    assert sorted(map(tuple, frame.get_xy()[:-1])) == [(-2, -1.5), (-2, 1.5), (2, -1.5), (2, 1.5)]
    # a spatial robot's ground points on a circle about the centre still make a box's hull
    assert isinstance(drawing.frame_patch(load_robot(CONFIGS / "spatial_point8.yaml")), Polygon)


def test_readme_figures_are_committed_small_pngs():
    root = ROOT
    readme = (root / "README.md").read_text(encoding="utf-8")
    import re

    names = re.findall(r"\(docs/figures/([\w.-]+\.png)\)", readme)
    assert {"figure3.png", "figure4.png", "figure5.png", "figure6.png"} <= set(names)
    for name in names:
        path = root / "docs" / "figures" / name
        assert path.is_file(), path
        assert path.stat().st_size < 250_000, path  # small enough for the repository
        assert_png(path, inked=0.03)  # the robots drawn are lines on white
