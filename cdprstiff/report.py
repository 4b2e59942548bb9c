"""Tables from stored results: the paper's Table 3 (stiffness means) and Table 4 (coverage)."""

from __future__ import annotations

import csv
import io
import json
import math
from typing import Any

FORMATS = ("text", "markdown", "csv", "json", "latex")
JSON_KEYS = (
    "name",
    "file",
    "model",
    "n_points",
    "mean_lambda_min",
    "mean_lambda_max",
    "mean_ratio",
    "wcw_coverage",
    "wfw_coverage",
)
TABLE3 = (("mean_lambda_min", "min (N/m)"), ("mean_lambda_max", "max (N/m)"), ("mean_ratio", "ratio"))
TABLE4 = (("wcw_coverage", "WCW (%)"), ("wfw_coverage", "WFW (%)"))


def _number(value: Any) -> float | None:
    return None if value is None or (isinstance(value, float) and math.isnan(value)) else value


def _cell(key: str, value: Any) -> str:
    value = _number(value)
    if value is None:
        return "n/a"
    if key.endswith("coverage"):
        return f"{100 * value:.2f}"
    return f"{value:.4g}"


def _label(row: dict[str, Any]) -> str:
    model = row.get("model", "elastic")
    return row["name"] if model == "elastic" else f"{row['name']} ({model})"


def _grid(rows: list[dict[str, Any]], columns) -> tuple[list[str], list[list[str]]]:
    header = ["robot", "points"] + [title for _, title in columns]
    body = [[_label(r), str(r["n_points"])] + [_cell(k, r.get(k)) for k, _ in columns] for r in rows]
    return header, body


def _text(title: str, header: list[str], body: list[list[str]]) -> str:
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(header)]

    def line(cells):
        return "  ".join(
            c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths, strict=True))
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


def render(rows: list[dict[str, Any]], fmt: str = "text") -> str:
    """Tables 3 and 4 for the summaries ``rows`` (as read by ``store.read_summary``)."""
    if fmt == "json":
        return json.dumps([{k: _number(r.get(k)) for k in JSON_KEYS} for r in rows], indent=2)
    if fmt == "csv":
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(JSON_KEYS)
        for r in rows:
            writer.writerow(["" if _number(r.get(k)) is None else r.get(k) for k in JSON_KEYS])
        return buf.getvalue().rstrip("\n")
    draw = {"text": _text, "markdown": _markdown, "latex": _latex}[fmt]
    return "\n\n".join(draw(title, *_grid(rows, cols)) for title, cols in ((TITLE3, TABLE3), (TITLE4, TABLE4)))
