"""Tables from stored results: the paper's Table 3 (stiffness means) and Table 4 (coverage)."""

from __future__ import annotations

import csv
import io
import json
import math
from typing import Any

FORMATS = ("text", "markdown", "csv", "json", "latex")
# The first keys of a JSON object or CSV row, in this order; every other root attribute and
# summary key of the file follows (the robot file's text stays out).
JSON_KEYS = (
    "name",
    "file",
    "robot_class",
    "grid",
    "model",
    "wfw_method",
    "polygon",
    "n_points",
    "mean_lambda_min",
    "mean_lambda_max",
    "mean_ratio",
    "wcw_coverage",
    "wfw_coverage",
)
_SKIP = {"robot_yaml", "format", "axes", "complete"}
TABLE3 = (
    ("mean_lambda_min", "min (N/m)"),
    ("mean_lambda_mid", "mid (N/m)"),
    ("mean_lambda_max", "max (N/m)"),
    ("mean_ratio", "ratio"),
    ("mean_rot", "rot (N m/rad)"),
    ("mean_rot_min", "rot min (N m/rad)"),
    ("mean_rot_max", "rot max (N m/rad)"),
)
TABLE4 = (
    ("wcw_coverage", "WCW (%)"),
    ("wfw_coverage", "WFW (%)"),
    ("wcw_total_coverage", "WCW all phi (%)"),
    ("wfw_total_coverage", "WFW all phi (%)"),
    ("n_wcw_boundary", "WCW ties"),
    ("n_wfw_boundary", "WFW ties"),
    ("wcw_area", "WCW area (%)"),
    ("wfw_area", "WFW area (%)"),
)


def counted(n: Any, noun: str, plural: str | None = None) -> str:
    """``1 design``, ``2 designs``: a count and its noun, singular for one."""
    return f"{n} {noun if n == 1 else plural or noun + 's'}"


def _number(value: Any) -> float | None:
    return None if value is None or (isinstance(value, float) and math.isnan(value)) else value


def _cell(key: str, value: Any) -> str:
    value = _number(value)
    if value is None:
        return "n/a"
    if key.endswith("coverage"):
        return f"{100 * value:.2f}"
    if key.endswith("_area"):  # boundary-accurate: to the grid's h^2, a digit more
        return f"{100 * value:.3f}"
    if key.startswith("n_"):
        return str(int(value))
    return f"{value:.4g}"


def _label(row: dict[str, Any]) -> str:
    tags = []
    if row.get("model", "elastic") != "elastic":
        tags.append(row["model"])
    if row.get("wfw_method", "exact") != "exact":
        tags.append(f"{row['wfw_method']} {row.get('polygon', '?')}-gon")
    return f"{row['name']} ({', '.join(tags)})" if tags else row["name"]


def grid_text(row: dict[str, Any]) -> str:
    """``401 x 401``: the grid's points per axis, x first (``grid`` is slowest first)."""
    grid = row.get("grid")
    return " x ".join(str(n) for n in reversed(grid)) if grid else "?"


_LINE = (
    ("mean_lambda_min", "mean min", "N/m"),
    ("mean_lambda_mid", "mean mid", "N/m"),
    ("mean_lambda_max", "mean max", "N/m"),
    ("mean_ratio", "mean ratio", ""),
    ("mean_rot", "mean rot", "N m/rad"),
    ("mean_rot_min", "mean rot min", "N m/rad"),
    ("mean_rot_max", "mean rot max", "N m/rad"),
)


def summary_line(summary: dict[str, Any]) -> str:
    """A sweep's summary on one line: points, coverages, the means it has (n/a for an empty WCW)."""
    parts = [
        f"{summary['n_points']} points",
        f"WCW {_cell('wcw_coverage', summary['wcw_coverage'])} %",
        f"WFW {_cell('wfw_coverage', summary['wfw_coverage'])} %",
    ]
    for key, label in (("wcw_total_coverage", "WCW for every phi"), ("wfw_total_coverage", "WFW for every phi")):
        if key in summary:
            parts.append(f"{label} {_cell(key, summary[key])} %")
    ties = [f"{summary[f'n_{w}_boundary']} {w.upper()}" for w in ("wcw", "wfw") if summary.get(f"n_{w}_boundary")]
    if ties:
        parts.append("on the boundary (ties, in neither): " + " and ".join(ties))
    areas = [
        f"{w.upper()} {_cell(f'{w}_area', summary[f'{w}_area'])} %" for w in ("wcw", "wfw") if f"{w}_area" in summary
    ]
    if areas:
        parts.append("boundary-accurate areas " + ", ".join(areas))
    for key, label, unit in _LINE:
        if key in summary:
            value = _cell(key, summary[key])
            parts.append(f"{label} {value}" + (f" {unit}" if unit and value != "n/a" else ""))
    return ", ".join(parts)


def solver_note(row: dict[str, Any]) -> str:
    """One line on a sweep with options: what the means are over and the points whose LP or
    QP did not solve (they are outside the WFW, or have no stiffness, and are not hidden)."""
    parts = []
    if "n_tension_feasible" in row:
        parts.append(f"means over the {counted(row.get('n_mean'), 'WCW point')} with feasible tensions")
    if "n_lp_unsolved" in row:
        exact = row.get("wfw_exact_coverage")
        at = counted(row["n_lp_unsolved"], "point")
        parts.append(f"WFW LP not solved at {at} (exact WFW {_cell('wfw_coverage', exact)} %)")
    if "n_qp_unsolved" in row:
        parts.append(f"tension QP not solved at {counted(row['n_qp_unsolved'], 'point')}")
    text = "; ".join(parts)
    return f"{_label(row)}: {text}" if "name" in row else text


def _columns(rows: list[dict[str, Any]], columns) -> list[tuple[str, str]]:
    """The columns some row has a value for (Table 3's first three always)."""
    always = {"mean_lambda_min", "mean_lambda_max", "mean_ratio", "wcw_coverage", "wfw_coverage"}
    return [(k, title) for k, title in columns if k in always or any(k in r for r in rows)]


def _grid(rows: list[dict[str, Any]], columns) -> tuple[list[str], list[list[str]]]:
    columns = _columns(rows, columns)
    header = ["robot", "file", "grid", "points"] + [title for _, title in columns]
    body = [
        [_label(r), str(r.get("file", "")), grid_text(r), str(r["n_points"])] + [_cell(k, r.get(k)) for k, _ in columns]
        for r in rows
    ]
    return header, body


def _text(title: str, header: list[str], body: list[list[str]]) -> str:
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(header)]
    left = {0, 1}  # robot and file

    def line(cells):
        return "  ".join(
            c.ljust(w) if i in left else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths, strict=True))
        )

    rule = "  ".join("-" * w for w in widths)
    return "\n".join([title, line(header), rule, *(line(b) for b in body)])


def _markdown(title: str, header: list[str], body: list[list[str]]) -> str:
    out = [
        f"**{title}**",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "|".join(["---"] + ["---:"] * (len(header) - 1)) + "|",
    ]
    out += ["| " + " | ".join(b) + " |" for b in body]
    return "\n".join(out)


def _latex(title: str, header: list[str], body: list[list[str]]) -> str:
    def esc(s: str) -> str:
        return s.replace("\\", r"\textbackslash{}").replace("_", r"\_").replace("%", r"\%").replace("&", r"\&")

    out = [r"\begin{table}", r"\centering", r"\begin{tabular}{l" + "r" * (len(header) - 1) + "}", r"\hline"]
    out.append(" & ".join(esc(h) for h in header) + r" \\")
    out.append(r"\hline")
    out += [" & ".join(esc(c) for c in b) + r" \\" for b in body]
    out += [r"\hline", r"\end{tabular}", rf"\caption{{{esc(title)}}}", r"\end{table}"]
    return "\n".join(out)


TITLE3 = "Table 3: means over the WCW of the minimum and maximum stiffness and of their ratio"
TITLE4 = "Table 4: WCW and WFW coverage of the grid (% of all grid points)"


def record(row: dict[str, Any]) -> dict[str, Any]:
    """Every root attribute and summary key of a result (as read by ``store.read_summary``),
    JSON_KEYS first, the defaults of older files filled in (``wfw_method`` exact); NaN as None."""
    row = {"wfw_method": "exact", **row}
    keys = [k for k in JSON_KEYS if k in row] + [k for k in row if k not in JSON_KEYS and k not in _SKIP]
    return {k: _number(row[k]) for k in keys}


def render(rows: list[dict[str, Any]], fmt: str = "text") -> str:
    """Tables 3 and 4 for the summaries ``rows`` (as read by ``store.read_summary``).

    text, markdown, latex: one row per file with its file name and grid, the stiffness
    columns some row has (lambda_mid of spatial classes, the rotational stiffness of rigid
    bodies), the coverages (and the total-orientation ones of phi sweeps). json: an array of
    ``record`` objects, every key of every file; csv: their union of keys as columns.
    """
    if fmt == "json":
        return json.dumps([record(r) for r in rows], indent=2)
    if fmt == "csv":
        records = [record(r) for r in rows]
        keys = list(dict.fromkeys(k for r in records for k in r))
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(keys)
        for r in records:
            writer.writerow(
                [
                    "" if r.get(k) is None else (" ".join(map(str, r[k])) if isinstance(r[k], list) else r[k])
                    for k in keys
                ]
            )
        return buf.getvalue().rstrip("\n")
    draw = {"text": _text, "markdown": _markdown, "latex": _latex}[fmt]
    out = "\n\n".join(draw(title, *_grid(rows, cols)) for title, cols in ((TITLE3, TABLE3), (TITLE4, TABLE4)))
    notes = [solver_note(r) for r in rows if "n_mean" in r]
    if notes:
        prefix = "% " if fmt == "latex" else ""
        out += "\n\n" + "\n".join(prefix + note for note in notes)
    return out


# ---------------------------------------------------------------- design studies

# The statistics of a design a study report may show: Table 3's and Table 4's coverages, with their
# titles; a report shows those its designs have, as ``table`` does (``mean_lambda_mid`` of a
# spatial family).
STUDY_STATS = (*TABLE3, *TABLE4[:2])
STUDY_FORMATS = ("text", "markdown", "csv", "json")


def study_stats(data: dict[str, Any]) -> list[tuple[str, str]]:
    """The statistics (key, title) of a study's report: those of STUDY_STATS its designs have,
    Table 3's first three and the coverages always (``table``'s ``_columns``)."""
    return _columns([data["designs"]], STUDY_STATS)


def robot_class(attrs: dict[str, Any]) -> str:
    """The class of a study's designs; of a file before the attribute, from its grid."""
    return attrs.get("robot_class") or ("spatial_point" if "nz" in attrs else "planar_point")


def case_placements(data: dict[str, Any]) -> list[dict[str, Any]]:
    """Where each reference case of a study (as read by ``store.read_study``) sits: its design
    number (None when the family does not contain it, with the reason in ``note``), whether it
    is on the front, the front design that dominates it, and its statistics."""
    d, cases = data["designs"], data["cases"]
    stats = study_stats(data)
    out = []
    for j in range(len(cases["name"])):
        i = int(cases["design"][j])
        row: dict[str, Any] = {"case": str(cases["name"][j]), "design": None if i < 0 else i}
        row["note"] = str(cases["note"][j])
        if i >= 0:
            row["on_front"] = bool(d["pareto"][i])
            row["dominated_by"] = None if row["on_front"] else int(d["dominated_by"][i])
            row.update({k: _number(d[k][i].item()) for k, _ in stats})
        out.append(row)
    return out


def _front_rows(data: dict[str, Any]) -> list[dict[str, Any]]:
    d = data["designs"]
    stats = study_stats(data)
    rows = []
    for i in data["front"].tolist():
        row = {"design": i, "shape": str(d["shape"][i]), "routes": [str(r) for r in d["routes"][i]]}
        row.update({k: _number(d[k][i].item()) for k, _ in stats})
        row["case"] = str(d["case"][i])
        row["congruent"] = int(d["congruent"][i]) if "congruent" in d else i
        rows.append(row)
    return rows


def _by_congruence(front: list[dict[str, Any]]) -> list[tuple[dict[str, Any], list[dict[str, Any]]]]:
    """Front rows with their congruent copies folded into the first (stiffest) of them."""
    groups: dict[int, tuple[dict[str, Any], list[dict[str, Any]]]] = {}
    for r in front:
        if r["congruent"] in groups:
            groups[r["congruent"]][1].append(r)
        else:
            groups[r["congruent"]] = (r, [])
    return list(groups.values())


def _cases_of(row: dict[str, Any], also: list[dict[str, Any]]) -> str:
    names = [row["case"]] if row["case"] else []
    return ", ".join(names + [f"{a['case']} ({a['design']})" for a in also if a["case"]])


def _aligned(header: list[str], body: list[list[str]], left: set[int]) -> list[str]:
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(header)]

    def line(cells):
        return "  ".join(
            c.ljust(w) if i in left else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths, strict=True))
        ).rstrip()

    return [line(header), "  ".join("-" * w for w in widths), *(line(b) for b in body)]


def _study_title(attrs: dict[str, Any]) -> str:
    symmetry = attrs["symmetry"]
    tied = f"{360 / symmetry:g}-degree symmetry" if symmetry > 1 else "no symmetry"
    mirror = ", mirror images identified" if attrs.get("mirror") else ""
    designs, front = counted(attrs["n_designs"], "design"), counted(attrs["n_front"], "design")
    return (
        f"Study {attrs['name']}: {designs} of {counted(attrs['n_cables'], 'cable')} "
        f"({', '.join(attrs['shapes'])}; {tied}{mirror}), grid {attrs['nx']} x {attrs['ny']}"
        + (f" x {attrs['nz']}" if "nz" in attrs else "")
        + ".\n"
        f"Pareto front: {front} that no other design beats on mean lambda_min, mean ratio, "
        "WCW and WFW coverage (all maximised), stiffest first; means over the WCW, coverage of all grid points.\n"
        "Designs congruent to a row's (the same cables after a rotation or reflection of the anchors: another "
        "design, whose statistics differ only by the grid) are listed in its last column."
    )


def render_study(data: dict[str, Any], fmt: str = "text") -> str:
    """The Pareto front of a study (as read by ``store.read_study``) and where each
    reference case sits: on the front, dominated (and by which front design), or outside the
    family."""
    front, cases, stats = _front_rows(data), case_placements(data), study_stats(data)
    if fmt == "json":
        attrs = data["attrs"]
        keep = ("name", "n_designs", "n_cables", "shapes", "symmetry", "mirror", "nx", "ny", "nz", "n_front")
        study = {k: attrs.get(k) for k in keep if k != "nz" or "nz" in attrs}  # nz: a spatial family's
        study.update(robot_class=robot_class(attrs), objectives=attrs.get("objectives"))
        return json.dumps({"study": study, "front": front, "cases": cases}, indent=2)
    if fmt == "csv":
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(["design", "shape", "routes", *(k for k, _ in stats), "case"])
        for r in front:
            cells = ["" if r[k] is None else r[k] for k, _ in stats]
            writer.writerow([r["design"], r["shape"], "; ".join(r["routes"]), *cells, r["case"]])
        return buf.getvalue().rstrip("\n")
    header = ["design", "shape", *(t for _, t in stats), "case", "routes", "congruent"]
    body = [
        [
            str(r["design"]),
            r["shape"],
            *(_cell(k, r[k]) for k, _ in stats),
            _cases_of(r, also),
            "; ".join(r["routes"]),
            ", ".join(str(a["design"]) for a in also),
        ]
        for r, also in _by_congruence(front)
    ]
    case_header = ["case", "design", "place", *(t for _, t in stats)]
    case_body = []
    for c in cases:
        if c["design"] is None:
            place, cells = f"not in the family: {c['note']}", [""] * len(stats)
        else:
            place = "on the front" if c["on_front"] else f"dominated by design {c['dominated_by']}"
            cells = [_cell(k, c[k]) for k, _ in stats]
        case_body.append([c["case"], "" if c["design"] is None else str(c["design"]), place, *cells])
    title = _study_title(data["attrs"])
    if fmt == "markdown":
        tables = [_markdown("Pareto front", header, body)]
        if cases:
            tables.append(_markdown("Reference cases", case_header, case_body))
        return title + "\n\n" + "\n\n".join(tables)
    left = {1, *range(len(stats) + 2, len(header))}  # shape, and case, routes, congruent
    out = [title, "", *_aligned(header, body, left)]
    if cases:
        out += ["", "Reference cases:", *_aligned(case_header, case_body, {0, 2})]
    return "\n".join(out)
