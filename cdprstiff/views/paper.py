"""Reproducing the paper, as tables: its published Tables 3 and 4, the comparison with
tolerances, both stiffness models, the grid-convergence study and the converged statistics
(``run.paper`` computes them)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from ..run.paper import CASES, CONVERGE_NS, CONVERGED_RTOL
from ..run.paper import DEFAULT_N as DEFAULT_N  # the paper's grid, as scripts/figures.py reads it

STIFFNESS_RTOL = 0.07  # relative, beyond the printed rounding: two digits and the paper's grid
COVERAGE_ATOL = 1.0  # percentage points

# (summary key, published key, table, factor from the summary's unit to the printed one)
STATS = (
    ("mean_lambda_min", "min", "table3", 1.0),
    ("mean_lambda_max", "max", "table3", 1.0),
    ("mean_ratio", "ratio", "table3", 1.0),
    ("wcw_coverage", "wcw", "table4", 100.0),
    ("wfw_coverage", "wfw", "table4", 100.0),
)
LABELS = {
    "mean_lambda_min": "min (N/m)",
    "mean_lambda_max": "max (N/m)",
    "mean_ratio": "ratio",
    "wcw_coverage": "WCW (%)",
    "wfw_coverage": "WFW (%)",
}

NOTES = """\
Known differences from the paper:
- Coverage is the fraction of the grid points of the square [-1, 1]^2 (the paper's Table 4
  caption names the circles, but only the square reproduces it: the classic triangle of
  Cases 3 and 6 covers exactly 3*sqrt(3)/4 = 1.299 m^2, 32.48 % of the square, 41.3 % of
  the disk; the paper prints 32.4 %).
- The max column converges slowly because k = EA/l grows without bound near the anchors: a
  fine grid gives about 0.0092 (Cases 2 and 5) and 0.0031 (Cases 3 and 6) where the paper
  prints 0.0086 and 0.0029, 5 to 7 % lower. The mean is sensitive to grid points that fall
  very near an anchor (n = 1001 puts one 25 um from B1 of Cases 1 to 3 and raises the
  Case 2 and 3 max by 8 %). The min and ratio columns agree to the printed digits. Run
  `cdprstiff paper --converge` to see which digits are settled.
- Tables 3 and 4 use K = J^T D J with k_i = E A / (whole cable length), as the paper does;
  the table of both models shows the tension term it leaves out.
Tolerances of --check: stiffness within 7 % of the printed value beyond its rounding (half a
unit in the last printed digit); coverage within 1 percentage point."""


@dataclass(frozen=True)
class Published:
    """A value as printed in the paper: its text, its value and half a unit of its last digit."""

    text: str
    value: float
    half_unit: float


def _published_from_text(text: str) -> Published:
    decimals = len(text.split(".")[1]) if "." in text else 0
    return Published(text=text, value=float(text), half_unit=0.5 * 10.0**-decimals)


def published() -> dict[str, dict[str, Published]]:
    """The paper's Tables 3 and 4: {case: {summary key: Published}} in printed units."""
    import yaml

    raw = yaml.safe_load(resources.files("cdprstiff").joinpath("data/paper_tables.yaml").read_text())
    return {
        case: {key: _published_from_text(str(raw[table][case][short])) for key, short, table, _ in STATS}
        for case in CASES
    }


@dataclass(frozen=True)
class Cell:
    """One published value against the computed one."""

    case: str
    key: str
    computed: float  # printed units (N/m, -, %)
    published: Published
    diff: float  # computed - published, printed units
    allowed: float  # largest |diff| that passes
    ok: bool

    @property
    def relative(self) -> float:
        """diff / published."""
        return self.diff / self.published.value


def compare(summaries: dict[str, dict]) -> list[Cell]:
    """Every cell of Tables 3 and 4 for the cases in ``summaries`` ({case: summary})."""
    table = published()
    cells = []
    for case, summary in summaries.items():
        for key, _, tab, factor in STATS:
            pub = table[case][key]
            computed = float(summary[key]) * factor
            diff = computed - pub.value
            if tab == "table3":
                allowed = STIFFNESS_RTOL * abs(pub.value) + pub.half_unit
            else:
                allowed = COVERAGE_ATOL
            ok = math.isfinite(diff) and abs(diff) <= allowed
            cells.append(Cell(case, key, computed, pub, diff, allowed, ok))
    return cells


def verdict(cells: list[Cell]) -> str:
    """The line of ``paper --check``: passed, or the values outside their tolerance."""
    failed = [c for c in cells if not c.ok]
    if not failed:
        return f"check passed: all {len(cells)} values within their tolerance"
    names = ", ".join(f"{c.case} {LABELS[c.key]}" for c in failed)
    return f"check failed: {len(failed)} of {len(cells)} values outside their tolerance: {names}"


@dataclass
class PaperResult:
    """What ``cdprstiff paper`` computed and printed (``api.paper``).

    n : int
        Grid points per axis of the sweeps.
    output : Path
        The directory of the result files (``case1.h5`` ... ``case6_full.h5``).
    summaries, full : dict
        {case: summary} of the sweeps with the elastic and the full model.
    cells : list of Cell
        Every value of Tables 3 and 4 against the published one; ``failed`` those outside
        their tolerance.
    figures : list of Path
        The figures written (``figures=True``).
    text : str
        Everything printed (the tables, the notes, and the check's line with ``check=True``).
    """

    n: int
    output: Path
    summaries: dict[str, dict]
    full: dict[str, dict]
    cells: list[Cell]
    figures: list[Path] = field(default_factory=list)
    text: str = ""

    @property
    def failed(self) -> list[Cell]:
        return [c for c in self.cells if not c.ok]


def _fmt(key: str, value: float) -> str:
    if not math.isfinite(value):
        return "n/a"
    return f"{value:.2f}" if key.endswith("coverage") else f"{value:.4g}"


def _table(title: str, header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]

    def line(cells: list[str]) -> str:
        return "  ".join(
            c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths, strict=True))
        )

    return "\n".join([title, line(header), "  ".join("-" * w for w in widths), *(line(r) for r in rows)])


def render_comparison(cells: list[Cell], n: int, check: bool = False) -> str:
    """Tables 3 and 4, computed beside published, with the differences (and pass/fail)."""
    by_case: dict[str, dict[str, Cell]] = {}
    for cell in cells:
        by_case.setdefault(cell.case, {})[cell.key] = cell
    out = []
    for title, keys in (
        (f"Table 3 (grid {n} x {n}): means over the WCW; computed / paper / difference", STATS[:3]),
        (f"Table 4 (grid {n} x {n}): coverage of the square; computed / paper / difference", STATS[3:]),
    ):
        header = ["case"]
        for key, *_ in keys:
            header += [LABELS[key], "paper", "diff"]
        if check:
            header.append("check")
        rows = []
        for case, row in by_case.items():
            line = [case]
            for key, *_ in keys:
                c = row[key]
                diff = f"{100 * c.relative:+.1f}%" if not key.endswith("coverage") else f"{c.diff:+.2f}"
                line += [_fmt(key, c.computed), c.published.text, diff if math.isfinite(c.diff) else "n/a"]
            if check:
                bad = [LABELS[k] for k, *_ in keys if not row[k].ok]
                line.append("ok" if not bad else "FAIL " + ", ".join(bad))
            rows.append(line)
        out.append(_table(title, header, rows))
    return "\n\n".join(out)


def render_models(elastic: dict[str, dict], full: dict[str, dict], n: int) -> str:
    """Table 3 for both stiffness models side by side: K = J^T D J (the paper's) and the full
    K with the tension term (means over the WCW points with feasible tensions)."""
    header = ["case"]
    for key, *_ in STATS[:3]:
        header += [f"{LABELS[key]} elastic", "full"]
    header.append("full/elastic min")
    rows = []
    for case, e in elastic.items():
        f = full[case]
        line = [case]
        for key, *_ in STATS[:3]:
            line += [_fmt(key, float(e[key])), _fmt(key, float(f[key]))]
        ratio = float(f["mean_lambda_min"]) / float(e["mean_lambda_min"])
        line.append(f"{ratio:.0f}x" if math.isfinite(ratio) else "n/a")
        rows.append(line)
    title = (
        f"Table 3 for both models (grid {n} x {n}): elastic K = J^T D J, as in the paper, and the full\n"
        "K = J^T D J + sum_i t_i sum_s (I - u_s u_s^T)/l_s at the minimum-norm tension distribution"
    )
    note = (
        "In the paper's normalised units (E = 1 Pa, A = 0.001 m^2, tensions 0.1 to 1 N) the tension\n"
        "term it leaves out is about t/l ~ 0.1 to 1 N/m, hundreds of times the elastic term; for a steel\n"
        "cable (E A ~ 1e5 N) the elastic term dominates instead."
    )
    return "\n".join([_table(title, header, rows), note])


def extrapolate(values: list[float]) -> tuple[float, float | None]:
    """Richardson extrapolation of a statistic on grids whose spacing halves each time.

    Uses the last three values: order p = log2((s2 - s1) / (s3 - s2)) and limit
    s3 + (s3 - s2) / (2^p - 1). Returns (limit, p); p is None (and the limit the last
    value) where the differences do not shrink monotonically, i.e. the digits are not
    settled by a power law.
    """
    s1, s2, s3 = values[-3:]
    d1, d2 = s2 - s1, s3 - s2
    if d2 == 0:
        return s3, math.inf if d1 else None
    ratio = d1 / d2
    if not math.isfinite(ratio) or ratio <= 1.0:
        return s3, None
    p = math.log2(ratio)
    return s3 + d2 / (2.0**p - 1.0), p


def render_convergence(series: dict, ns: tuple[int, ...] = CONVERGE_NS) -> str:
    """One table per statistic: the value at each n, the extrapolated limit and the paper's."""
    table = published()
    blocks = []
    for key, _, _, factor in STATS:
        header = ["case", *(f"n={n}" for n in ns), "extrapolated", "order", "paper"]
        rows = []
        for case, stats in series.items():
            vals = [v * factor for v in stats[key]]
            limit, p = extrapolate(vals)
            order = "-" if p is None else ("exact" if p == math.inf else f"{p:.1f}")
            rows.append([case, *(_fmt(key, v) for v in vals), _fmt(key, limit), order, table[case][key].text])
        blocks.append(_table(f"Convergence of {LABELS[key]}", header, rows))
    note = (
        "order: observed convergence order from the three finest grids (spacing halves each time);\n"
        "'-' where the differences do not shrink steadily, so the last digits are grid noise."
    )
    return "\n\n".join([*blocks, note])


def _distance(pub: float, est) -> str:
    """The published value's distance from the converged one, in error bars."""
    if not (math.isfinite(est.value) and est.error > 0):
        return "n/a"
    return f"{(pub - est.value) / est.error:+.1f}"


def render_converged(summaries: dict[str, dict], results: dict, n: int) -> str:
    """Per case and statistic: the grid value (n x n), the converged value +- its error bar,
    the paper's value, its distance from the converged one in error bars and the paper's own
    rounding (half a unit of its last digit) in error bars."""
    table = published()
    rtol = next(iter(results.values())).rtol if results else CONVERGED_RTOL
    header = ["case", "statistic", f"grid {n}", "converged", "paper", "bars", "rounding", "work"]
    rows = []
    for case, res in results.items():
        for j, (key, _, _, factor) in enumerate(STATS):
            est = res.stats[key]
            scaled = type(est)(est.value * factor, est.error * factor)
            digits = max(0, 1 - math.floor(math.log10(scaled.error))) if scaled.error > 0 else 6
            pub = table[case][key]
            rounding = f"{pub.half_unit / scaled.error:.1f}" if scaled.error > 0 else "n/a"
            work = f"{res.points} points, {res.seconds:.1f} s" if j == 0 else ""
            rows.append(
                [
                    case if j == 0 else "",
                    LABELS[key],
                    _fmt(key, float(summaries[case][key]) * factor),
                    f"{scaled.value:.{digits}f} +- {scaled.error:.2g}",
                    pub.text,
                    _distance(pub.value, scaled),
                    rounding,
                    work,
                ]
            )
    title = f"Converged statistics (cdprstiff integrate --rtol {rtol:g}) beside the grid's and the paper's"
    note = (
        "bars: (paper - converged) / error bar; rounding: half a unit of the paper's last printed digit in error\n"
        "bars (a distance below it is within the paper's printing). The grid values are what the paper's tables\n"
        "are (counts and averages over grid points); the converged values are the robot's (areas of the box and\n"
        "means over the WCW's area), each error bar containing the value at a 10 times tighter tolerance."
    )
    return "\n".join([_table(title, header, rows), note])
