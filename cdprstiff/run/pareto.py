"""The Pareto front of a family's designs: the designs nothing beats on OBJECTIVES (mean
lambda_min, mean ratio, WCW coverage, WFW coverage; all maximised, nan the worst value), and
for each design off the front the nearest front design that beats it."""

from __future__ import annotations

import numpy as np

OBJECTIVES = ("mean_lambda_min", "mean_ratio", "wcw_coverage", "wfw_coverage")  # all maximised


def objective_matrix(summaries: list[dict]) -> np.ndarray:
    """(N, 4) array of the OBJECTIVES of each design (nan where the WCW is empty)."""
    return np.array([[s[k] for k in OBJECTIVES] for s in summaries], dtype=float).reshape(-1, len(OBJECTIVES))


def dominates(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a dominates b: no worse in every objective and better in one (maximising; nan is worst).

    a, b broadcast against each other over their leading axes; the last axis is the objectives.
    """
    a = np.where(np.isnan(a), -np.inf, a)
    b = np.where(np.isnan(b), -np.inf, b)
    return np.all(a >= b, axis=-1) & np.any(a > b, axis=-1)


def pareto_front(values: np.ndarray) -> np.ndarray:
    """Mask of the rows of ``values`` (N, d) that no other row dominates (every column
    maximised, nan counted as the worst value). Equal rows do not dominate each other."""
    values = np.asarray(values, dtype=float)
    front = np.ones(len(values), dtype=bool)
    for i in range(len(values)):
        front[i] = not dominates(values, values[i]).any()
    return front


def dominated_by(values: np.ndarray, front: np.ndarray) -> np.ndarray:
    """For each design off the front, the front design that dominates it and is nearest in
    objectives scaled to [0, 1] over the family (nan as -1); -1 for the front designs."""
    values = np.asarray(values, dtype=float)
    finite = ~np.isnan(values)
    lo = np.min(values, axis=0, initial=np.inf, where=finite)
    hi = np.max(values, axis=0, initial=-np.inf, where=finite)
    lo = np.where(np.isfinite(lo), lo, 0.0)
    span = np.where(hi > lo, hi - lo, 1.0)
    scaled = np.where(finite, (values - lo) / span, -1.0)
    front_idx = np.flatnonzero(front)
    out = np.full(len(values), -1, dtype=np.int64)
    for i in np.flatnonzero(~front):
        cand = front_idx[dominates(values[front_idx], values[i])]
        dist = np.hypot.reduce(scaled[cand] - scaled[i], axis=1) if cand.size else np.array([])
        out[i] = cand[int(np.argmin(dist))] if cand.size else -1
    return out
