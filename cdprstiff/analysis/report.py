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
    "mean_lambda_mid": "mean lambda_mid over the WCW (N/m)",
    "mean_rot": "mean rot over the WCW (N m/rad)",
    "mean_rot_min": "mean rot_min over the WCW (N m/rad)",
    "mean_rot_max": "mean rot_max over the WCW (N m/rad)",
}
UNITS = {"phi": "rad"}  # of the box's axes; the others are positions [m]


def _axes(result: Integration) -> tuple[str, ...]:
    return result.axes or ("x", "y", "z")[: len(result.box)]


def box_text(result: Integration) -> str:
    """'x [-1, 1] m, y [-1, 1] m' (and z, or phi in rad), then the orientation held fixed."""
    parts = [f"{a} [{lo:g}, {hi:g}] {UNITS.get(a, 'm')}" for a, (lo, hi) in zip(_axes(result), result.box, strict=True)]
    text = ", ".join(parts)
    if result.fixed:
        names = ", ".join(name for name, _ in result.fixed)
        values = ", ".join(f"{v:g}" for _, v in result.fixed)
        text += f" at {names} = {values} rad" if len(result.fixed) == 1 else f" at ({names}) = ({values}) rad"
    return text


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
    head = f"{name}: converged statistics over the box {box_text(result)} (rtol {result.rtol:g})"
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
        "axes": list(_axes(result)),
        **({"fixed": dict(result.fixed)} if result.fixed else {}),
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
