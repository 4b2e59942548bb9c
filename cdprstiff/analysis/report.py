"""Converged statistics as text and as JSON: value +- error and the work it took."""

from __future__ import annotations

import json
import math

from .adaptive import Estimate, Integration

LABELS = {
    "wcw_coverage": "WCW coverage (% of the box)",
    "wfw_coverage": "WFW coverage (% of the box)",
    "mean_lambda_min": "mean lambda_min over the WCW (N/m)",
    "mean_lambda_max": "mean lambda_max over the WCW (N/m)",
    "mean_ratio": "mean ratio over the WCW",
}


def plus_minus(e: Estimate, factor: float = 1.0) -> str:
    """'0.32476 +- 0.000044': the error to two significant digits, the value to the same place."""
    value, error = e.value * factor, e.error * factor
    if not math.isfinite(value):
        return "n/a (empty WCW)"
    if error <= 0 or not math.isfinite(error):
        return f"{value:.10g} +- {error:g}"
    place = 1 - math.floor(math.log10(error))  # decimals that show 2 digits of the error
    if place <= 0:
        return f"{value:.0f} +- {error:.0f}"
    return f"{value:.{place}f} +- {error:.{place}f}"


def format_integration(name: str, result: Integration) -> str:
    """Lines for the terminal: one statistic a line, then the work."""
    (x0, x1), (y0, y1) = result.box[:2]
    box = f"x [{x0:g}, {x1:g}] m, y [{y0:g}, {y1:g}] m"
    head = f"{name}: converged statistics over the box {box} (rtol {result.rtol:g})"
    width = max(len(LABELS.get(k, k)) for k in result.stats)
    lines = [head]
    for key, e in result.stats.items():
        factor = 100.0 if key.endswith("_coverage") else 1.0
        rel = f"  ({e.error / abs(e.value):.1e} relative)" if e.value and math.isfinite(e.value) else ""
        lines.append(f"  {LABELS.get(key, key):<{width}}  {plus_minus(e, factor)}{rel}")
    base = " x ".join(str(n) for n in result.base)
    lines.append(
        f"work: {result.points} points evaluated, {result.levels} levels below a {base} base grid, "
        f"{result.iterations} refinements, {result.families} cells at the end, {result.seconds:.2f} s"
    )
    if not result.converged:
        lines.append("note: not converged: the point budget or the finest level ran out; the errors are as printed")
    return "\n".join(lines)


def integration_dict(name: str, result: Integration) -> dict:
    """The result as plain data (fractions, not %; None for NaN)."""

    def num(v: float):
        return v if math.isfinite(v) else None

    return {
        "name": name,
        "rtol": result.rtol,
        "converged": result.converged,
        "box": [list(b) for b in result.box],
        "stats": {k: {"value": num(e.value), "error": num(e.error)} for k, e in result.stats.items()},
        "work": {
            "points": result.points,
            "levels": result.levels,
            "iterations": result.iterations,
            "cells": result.families,
            "base": list(result.base),
            "seconds": result.seconds,
        },
    }


def integration_json(name: str, result: Integration) -> str:
    return json.dumps(integration_dict(name, result), indent=2, allow_nan=False)
