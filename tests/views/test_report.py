"""views.report through the CLI: every number format of every table column and of the summary
line, on known results, a grid with nx != ny, and an LP sweep through every reader.

Known results: Case 3 at n = 101 has 3204 WCW points (31.41 % of 10201) and 87 WCW ties (the
column x = 0.5 of its tie segment; counted in tests/kernels/test_ties.py), and its WCW is the
triangle of its anchors, 3 sqrt(3)/16 of the square [-1, 1]^2 (the boundary-accurate area is
within 5e-4 of it at n = 101, tests/kernels/test_ties.py).
"""

from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path

import h5py
import pytest
from helpers import CONFIGS, ok, strict_json

CASE3_WCW = 3 * math.sqrt(3) / 16
TABLE3_FORMATS = {"min (N/m)": "mean_lambda_min", "max (N/m)": "mean_lambda_max", "ratio": "mean_ratio"}
TABLE4_FORMATS = {
    "WCW (%)": "wcw_coverage",
    "WFW (%)": "wfw_coverage",
    "WCW ties": "n_wcw_boundary",
    "WFW ties": "n_wfw_boundary",
    "WCW area (%)": "wcw_area",
    "WFW area (%)": "wfw_area",
}


def summary_of(path) -> dict:
    """The file's summary group, read with h5py (not through cdprstiff)."""
    with h5py.File(path, "r") as f:
        return {k: v.item() if hasattr(v, "item") else v for k, v in f["summary"].attrs.items()}


def formatted(key: str, value) -> str:
    """The documented format of a column: percentages of coverage with 2 decimals, the
    boundary-accurate areas with 3 (a digit more: their error is the grid's h^2), counts as
    integers, the means with 4 significant digits."""
    if key.endswith("_coverage"):
        return f"{100 * value:.2f}"
    if key.endswith("_area"):
        return f"{100 * value:.3f}"
    if key.startswith("n_"):
        return str(int(value))
    return f"{value:.4g}"


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Case 3 at n = 101; Case 1 on a 13 x 7 grid (nx != ny); Case 1 with the LP WFW (an 8-gon)."""
    d = tmp_path_factory.mktemp("report")
    text = (CONFIGS / "case1.yaml").read_text()
    (d / "wide.yaml").write_text(re.sub(r"(?m)^grid:.*$", "grid: {nx: 13, ny: 7}", text))
    runs = {
        "case3": ok("sweep", "case3", "--n", 101, "-o", d / "case3.h5", "-w", 1),
        "wide": ok("sweep", d / "wide.yaml", "-o", d / "wide.h5", "-w", 1),
        "lp": ok("sweep", "case1", "--n", 11, "--wfw-method", "lp", "--polygon", 8, "-o", d / "lp.h5", "-w", 1),
    }
    return d, runs


def text_tables(out: str) -> tuple[dict, dict]:
    """{robot label: {column: cell}} of Table 3 and of Table 4 of ``table``'s text."""
    tables = []
    for block in out.split("\n\n")[:2]:
        lines = block.splitlines()
        header = re.split(r"\s{2,}", lines[1].strip())
        assert set(lines[2]) <= {"-", " "}
        rows = {}
        for line in lines[3:]:
            cells = re.split(r"\s{2,}", line.strip())
            assert len(cells) == len(header), line
            rows[f"{cells[0]}|{Path(cells[1]).name}"] = dict(zip(header, cells, strict=True))
        tables.append(rows)
    return tables[0], tables[1]


def test_every_column_of_the_text_tables_has_its_format(results):
    d, _ = results
    files = [d / "case3.h5", d / "wide.h5", d / "lp.h5"]
    out = ok("table", *files).stdout
    t3, t4 = text_tables(out)
    labels = {"case3|case3.h5": files[0], "case1|wide.h5": files[1], "case1 (lp 8-gon)|lp.h5": files[2]}
    assert set(t3) == set(t4) == set(labels)
    for label, path in labels.items():
        s = summary_of(path)
        for table, formats in ((t3, TABLE3_FORMATS), (t4, TABLE4_FORMATS)):
            row = table[label]
            assert row["points"] == str(s["n_points"])
            for column, key in formats.items():
                assert row[column] == formatted(key, s[key]), (label, column)
        assert re.fullmatch(r"\d+\.\d{3}", t4[label]["WCW area (%)"]), t4[label]
        assert re.fullmatch(r"\d+\.\d{3}", t4[label]["WFW area (%)"]), t4[label]
        assert re.fullmatch(r"\d+\.\d{2}", t4[label]["WCW (%)"]), t4[label]
    # the known result: Case 3's counts and its triangle
    c3 = t4["case3|case3.h5"]
    assert (c3["WCW (%)"], c3["WCW ties"], c3["grid"]) == ("31.41", "87", "101 x 101")
    assert abs(float(c3["WCW area (%)"]) - 100 * CASE3_WCW) < 0.05
    # the grid column: x first (13 points along x, 7 along y), as the robot file says
    assert t3["case1|wide.h5"]["grid"] == t4["case1|wide.h5"]["grid"] == "13 x 7"
    assert t4["case1|wide.h5"]["points"] == "91"
    # the LP sweep's note: the exact WFW beside it, a coverage with 2 decimals
    exact = summary_of(files[2])["wfw_exact_coverage"]
    assert f"case1 (lp 8-gon): WFW LP not solved at 0 points (exact WFW {100 * exact:.2f} %)" in out


def test_markdown_and_latex_cells_are_the_text_cells(results):
    d, _ = results
    files = [d / "case3.h5", d / "wide.h5"]
    t3, t4 = text_tables(ok("table", *files).stdout)
    md = [ln for ln in ok("table", *files, "-f", "markdown").stdout.splitlines() if ln.startswith("| case")]
    tex = [ln for ln in ok("table", *files, "-f", "latex").stdout.splitlines() if ln.startswith("case")]
    want = [list(r.values()) for r in (*t3.values(), *t4.values())]
    assert [[c.strip() for c in ln.strip("| ").split(" | ")] for ln in md] == want
    assert [ln.removesuffix(r" \\").split(" & ") for ln in tex] == want


def test_the_summary_line_of_a_sweep(results):
    d, runs = results
    for name in ("case3", "wide", "lp"):
        s = summary_of(d / f"{name}.h5")
        line = runs[name].stdout.strip().splitlines()[0]
        assert line.startswith(f"{d / name}.h5: {s['n_points']} points, ")
        wcw, wfw = formatted("wcw_coverage", s["wcw_coverage"]), formatted("wfw_coverage", s["wfw_coverage"])
        assert f", WCW {wcw} %, WFW {wfw} %, " in line
        areas = f"boundary-accurate areas WCW {100 * s['wcw_area']:.3f} %, WFW {100 * s['wfw_area']:.3f} %"
        assert areas in line, line
        assert re.search(r"boundary-accurate areas WCW \d+\.\d{3} %, WFW \d+\.\d{3} %", line)
        assert f"mean min {s['mean_lambda_min']:.4g} N/m, mean max {s['mean_lambda_max']:.4g} N/m" in line
        assert line.endswith(f"mean ratio {s['mean_ratio']:.4g}")
    c3 = runs["case3"].stdout
    assert "10201 points, WCW 31.41 %" in c3
    assert "on the boundary (ties, in neither): 87 WCW, " in c3
    area = float(re.search(r"areas WCW (\d+\.\d{3}) %", c3).group(1))
    assert abs(area - 100 * CASE3_WCW) < 0.05


def test_json_and_csv_read_back_the_grid_and_the_wfw_method(results):
    d, _ = results
    files = [d / "wide.h5", d / "lp.h5", d / "case3.h5"]
    rows = strict_json(ok("table", *files, "-f", "json").stdout)
    wide, lp, c3 = rows
    assert wide["grid"] == [7, 13]  # slowest axis first: 7 values of y, 13 of x
    assert wide["n_points"] == 91
    assert c3["grid"] == [101, 101]
    assert (lp["wfw_method"], lp["polygon"]) == ("lp", 8)
    assert list(lp)[:8] == ["name", "file", "robot_class", "grid", "model", "wfw_method", "polygon", "n_points"]
    assert wide["wfw_method"] == c3["wfw_method"] == "exact"
    assert "polygon" not in wide  # an exact sweep has no polygon
    assert lp["wfw_exact_coverage"] == summary_of(files[1])["wfw_exact_coverage"]
    assert lp["n_lp_unsolved"] == 0
    table = list(csv.DictReader(io.StringIO(ok("table", *files, "-f", "csv").stdout)))
    assert [r["grid"] for r in table] == ["7 13", "11 11", "101 101"]
    assert [r["wfw_method"] for r in table] == ["exact", "lp", "exact"]
    assert [r["polygon"] for r in table] == ["", "8", ""]
    assert [int(r["n_points"]) for r in table] == [91, 121, 10201]
    for r, path in zip(table, files, strict=True):  # the areas at full precision
        s = summary_of(path)
        assert float(r["wcw_area"]) == s["wcw_area"]
        assert float(r["wfw_area"]) == s["wfw_area"]


def test_the_full_model_and_its_options_through_every_reader(tmp_path):
    out = tmp_path / "full.h5"
    ok("sweep", "case1", "--n", 11, "--model", "full", "-o", out, "-w", 1, "-q")
    s = summary_of(out)
    t3, t4 = text_tables(ok("table", out).stdout)
    assert list(t3) == list(t4) == ["case1 (full)|full.h5"]
    for column, key in TABLE3_FORMATS.items():
        assert t3["case1 (full)|full.h5"][column] == formatted(key, s[key]), column
    (row,) = strict_json(ok("table", out, "-f", "json").stdout)
    assert (row["model"], row["wfw_method"], row["grid"]) == ("full", "exact", [11, 11])
    (line,) = list(csv.DictReader(io.StringIO(ok("table", out, "-f", "csv").stdout)))
    assert (line["model"], line["wfw_method"], line["grid"]) == ("full", "exact", "11 11")
    assert int(line["n_mean"]) == row["n_mean"]
    note = f"case1 (full): means over the {row['n_mean']} WCW points with feasible tensions"
    assert note in ok("table", out).stdout


def test_the_columns_of_the_other_classes(tmp_path):
    # lambda_mid (spatial), the rotational stiffness (rigid bodies) and the coverage for every
    # phi of an orientation sweep: each column with its format, on small grids of every class
    text = (CONFIGS / "planar_rigid5.yaml").read_text()
    text = re.sub(r"(?m)^orientation:.*$", "", text)
    text = re.sub(r"(?m)^grid:.*$", "grid: {x: [-1.6, 1.6], y: [-1.2, 1.2], n: 5, phi: [-0.2, 0.2], nphi: 3}", text)
    (tmp_path / "phi.yaml").write_text(text)
    runs = {"phi.h5": (tmp_path / "phi.yaml",), "sp.h5": ("spatial_point8", "--n", 3),
            "sr.h5": ("spatial_rigid8", "--n", 3)}  # fmt: skip
    for name, args in runs.items():
        ok("sweep", *args, "-o", tmp_path / name, "-w", 1, "-q")
    files = [tmp_path / name for name in runs]
    t3, t4 = text_tables(ok("table", *files).stdout)
    columns3 = {**TABLE3_FORMATS, "mid (N/m)": "mean_lambda_mid", "rot (N m/rad)": "mean_rot",
                "rot min (N m/rad)": "mean_rot_min", "rot max (N m/rad)": "mean_rot_max"}  # fmt: skip
    columns4 = {**TABLE4_FORMATS, "WCW all phi (%)": "wcw_total_coverage", "WFW all phi (%)": "wfw_total_coverage"}
    seen = set()
    for path in files:
        s = summary_of(path)
        label = next(k for k in t3 if k.endswith(f"|{path.name}"))
        for table, columns in ((t3, columns3), (t4, columns4)):
            for column, key in columns.items():
                cell = table[label][column]
                if key in s:
                    assert cell == formatted(key, s[key]), (path.name, column)
                    seen.add(column)
                else:
                    assert cell == "n/a", (path.name, column)
    assert seen == set(columns3) | set(columns4)  # every column met a value
    assert t4[next(k for k in t4 if k.endswith("|phi.h5"))]["grid"] == "5 x 5 x 3"  # x, y, phi: x first
    line = ok("sweep", tmp_path / "phi.yaml", "-o", tmp_path / "phi2.h5", "-w", 1).stdout
    s = summary_of(tmp_path / "phi2.h5")
    assert f"WCW for every phi {100 * s['wcw_total_coverage']:.2f} %" in line
    assert f"mean rot {s['mean_rot']:.4g} N m/rad" in line


@pytest.mark.parametrize(("n", "points"), [(0, "0 points"), (1, "1 point"), (2, "2 points")])
def test_a_solver_note_counts_one_point_in_the_singular(n, points):
    from cdprstiff.views.report import solver_note

    row = {"name": "case1", "model": "full", "n_tension_feasible": n, "n_mean": n, "n_qp_unsolved": n}
    row |= {"wfw_method": "lp", "polygon": 8, "n_lp_unsolved": n, "wfw_exact_coverage": 0.25}
    wcw = points.replace("point", "WCW point")
    assert solver_note(row) == (
        f"case1 (full, lp 8-gon): means over the {wcw} with feasible tensions; "
        f"WFW LP not solved at {points} (exact WFW 25.00 %); tension QP not solved at {points}"
    )
