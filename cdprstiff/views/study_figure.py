"""The figure of a design study (``cdprstiff study --plot``): mean lambda_min against the WCW
and the WFW coverage of every design, the Pareto front and the reference cases, from a study
file read by ``run.store.read_study``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import CdprError
from .report import case_placements

FRONT_LABEL = "Pareto front (4 objectives)"
CASE = "#d62728"  # the reference cases' colour


def plot_study(data: dict[str, Any], out: Path) -> Path:
    """Mean lambda_min against WCW and against WFW coverage: every design, the front (coloured
    by mean ratio) and the reference cases; written to ``out`` (.png, .pdf or .svg)."""
    from matplotlib.figure import Figure

    out = Path(out)
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in ("png", "pdf", "svg"):
        raise CdprError(f"{out}: unknown image format {out.suffix or '(no suffix)'!r}; use .png, .pdf or .svg")
    if out.is_dir():
        raise CdprError(f"{out}: is a directory; give a file name")
    d, attrs = data["designs"], data["attrs"]
    stiff = d["mean_lambda_min"]
    front = d["pareto"].astype(bool)
    fig = Figure(figsize=(12.0, 5.4), dpi=150, layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    # congruent cases (the paper's 2 and 5, 3 and 6) fall on one spot: one marker, one label
    labels: dict[int, list[str]] = {}
    congruent = d["congruent"] if "congruent" in d else np.arange(len(stiff))
    first_of = {}
    for p in case_placements(data):
        if p["design"] is not None:
            i = first_of.setdefault(int(congruent[p["design"]]), p["design"])
            labels.setdefault(i, []).append(p["case"])
    for ax, cov, label in zip(axes, ("wcw_coverage", "wfw_coverage"), ("WCW", "WFW"), strict=True):
        x = 100 * d[cov]
        ax.scatter(x[~front], stiff[~front], s=9, c="#b0b0b0", label="dominated design", linewidths=0)
        ratio = d["mean_ratio"][front]
        sc = ax.scatter(x[front], stiff[front], s=26, c=ratio, edgecolors="k", linewidths=0.4, label=FRONT_LABEL)
        for i, names in labels.items():
            ax.scatter([x[i]], [stiff[i]], marker="*", s=160, facecolors="none", edgecolors=CASE, linewidths=1.2)
            where = (x[i], stiff[i])
            ax.annotate(", ".join(names), where, xytext=(6, 4), textcoords="offset points", fontsize=8, color=CASE)
        ax.set_xlabel(f"{label} coverage of the grid (%)")
        ax.grid(alpha=0.3)
    axes[0].scatter([], [], marker="*", s=160, facecolors="none", edgecolors=CASE, label="reference case")
    axes[0].set_ylabel(r"mean $\lambda_{\min}$ over the WCW (N/m)")
    axes[0].legend(loc="best", fontsize=8)
    fig.colorbar(sc, ax=axes, label=r"mean ratio $\lambda_{\min} / \lambda_{\max}$", shrink=0.9)
    fig.suptitle(
        f"{attrs['name']}: {attrs['n_designs']} designs, {attrs['n_front']} on the front "
        f"({attrs['nx']} x {attrs['ny']} grid)",
        fontsize=11,
    )
    from .plot import save_figure

    return save_figure(fig, out, fmt, dpi=150)
