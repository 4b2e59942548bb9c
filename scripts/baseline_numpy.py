"""A straightforward numpy baseline for `cdprstiff sweep`: the whole grid at once.

    python scripts/baseline_numpy.py ROBOT.yaml N [--pieces P] [--check RESULT.h5]

It evaluates the same fields as cdprstiff (K = J^T D J and its eigenvalues, WCW membership,
WFW membership and capacity margin) the textbook way, on (points, n, 2) arrays:

* J by ``einsum`` of the segment multiplicities with the anchor-to-P unit vectors,
  K by ``einsum`` over cables, eigenvalues by ``np.linalg.eigvalsh``;
* wrench closure by the angular-gap test: atan2 of the columns of W = -J^T, sorted, the
  largest gap (wrapping round) below pi;
* wrench feasibility by hyperplane shifting with a Python loop over the facet normals
  c_j = perp(w_j) / |w_j| (both signs), each step vectorised over all points.

The robot file is read with ``cdprstiff.robot.load_robot`` (the same parser, so the model is
the same); everything after that is independent of cdprstiff. It prints a JSON summary on
stdout (the statistics of the paper's Tables 3 and 4, and its own compute time).

``--pieces P`` splits the grid into P row blocks (default 1: the whole grid at once), for
grids too large for memory. ``--check RESULT.h5`` compares the result with a cdprstiff
result file of the same robot and grid, point by point and summary by summary, and exits 1 if
they disagree (this imports h5py, so leave it off when timing).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from cdprstiff.robot import END_EFFECTOR, load_robot

SINGULAR_RTOL = 1e-9  # as cdprstiff: P this close (relative to the robot's size) to an anchor
ZERO_COLUMN = 1e-12  # a column of W shorter than this has no direction


def compile_robot(robot):
    """Anchors (g, 2), multiplicities (n, g), passive lengths, EA, tension limits, tolerance."""
    names: list[str] = []
    counts = []
    passive = []
    for cable in robot.cables:
        row: dict[str, int] = {}
        fixed = 0.0
        for a, b in zip(cable.route[:-1], cable.route[1:], strict=True):
            if END_EFFECTOR in (a, b):
                ground = b if a == END_EFFECTOR else a
                row[ground] = row.get(ground, 0) + 1
                if ground not in names:
                    names.append(ground)
            else:
                fixed += math.dist(robot.points[a], robot.points[b])
        counts.append(row)
        passive.append(fixed)
    mult = np.array([[r.get(nm, 0) for nm in names] for r in counts], dtype=float)
    anchors = np.array([robot.points[nm] for nm in names], dtype=float)
    g = robot.grid
    scale = max(1.0, *(abs(v) for xy in robot.points.values() for v in xy), *map(abs, g.x + g.y))
    return {
        "anchors": anchors,
        "mult": mult,
        "passive": np.array(passive),
        "ea": np.array([c.E * c.A for c in robot.cables]),
        "tmin": np.array([c.tmin for c in robot.cables]),
        "tmax": np.array([c.tmax for c in robot.cables]),
        "center": np.array(robot.force_center, dtype=float),
        "radius": float(robot.force_radius),
        "tol": SINGULAR_RTOL * scale,
    }


def evaluate_points(m, p):
    """All fields at the points p, shape (N, 2); returns a dict of (N,) arrays."""
    with np.errstate(divide="ignore", invalid="ignore"):
        d = p[:, None, :] - m["anchors"][None, :, :]  # (N, g, 2)
        seg = np.hypot(d[:, :, 0], d[:, :, 1])  # (N, g)
        u = d / seg[:, :, None]
        sing = (seg < m["tol"]).any(axis=1)
        jac = np.einsum("ng,pgk->pnk", m["mult"], u)  # (N, n, 2): rows of J
        active = np.einsum("ng,pg->pn", m["mult"], seg)  # (N, n)
        k = m["ea"] / (active + m["passive"])  # (N, n)

        kmat = np.einsum("pn,pni,pnj->pij", k, jac, jac)  # (N, 2, 2)
        kmat[sing] = 0.0
        eig = np.linalg.eigvalsh(kmat)  # ascending
        lmin, lmax = eig[:, 0], eig[:, 1]
        ratio = lmin / lmax

        w = -jac  # columns of W, (N, n, 2)
        norm = np.hypot(w[:, :, 0], w[:, :, 1])  # (N, n)
        nonzero = norm > ZERO_COLUMN

        # WCW: the largest angular gap between consecutive column directions is below pi.
        ang = np.arctan2(w[:, :, 1], w[:, :, 0])
        # a zero column has no direction: give it the direction of the longest column
        longest = np.take_along_axis(ang, norm.argmax(axis=1)[:, None], axis=1)
        ang = np.sort(np.where(nonzero, ang, longest), axis=1)
        gaps = np.diff(ang, axis=1, append=ang[:, :1] + 2 * np.pi)
        max_gap = gaps.max(axis=1)
        wcw = (max_gap < np.pi) & nonzero.any(axis=1) & ~sing

        # WFW: hyperplane shifting, a loop over the facet normals +/- perp(w_j) / |w_j|.
        tmin, tmax, c0 = m["tmin"], m["tmax"], m["center"]
        margin = np.full(p.shape[0], np.inf)
        for j in range(w.shape[1]):
            c = np.stack([-w[:, j, 1], w[:, j, 0]], axis=1) / norm[:, j, None]  # (N, 2)
            cw = np.einsum("pk,pnk->pn", c, w)  # c . w_i, (N, n)
            cc0 = c @ c0
            h_plus = np.maximum(cw * tmin, cw * tmax).sum(axis=1)
            h_minus = np.maximum(-cw * tmin, -cw * tmax).sum(axis=1)
            facet = np.minimum(h_plus - cc0, h_minus + cc0)
            margin = np.fmin(margin, np.where(nonzero[:, j], facet, np.nan))
        margin = margin - m["radius"]
        wfw = (margin >= 0) & ~sing

    for arr in (lmin, lmax, ratio, margin):
        arr[sing] = np.nan
    return {
        "lambda_min": lmin,
        "lambda_max": lmax,
        "ratio": ratio,
        "wcw": wcw,
        "wfw": wfw,
        "wfw_margin": margin,
        "max_gap": max_gap,  # diagnostic only: the largest angular gap [rad]
    }


def sweep(robot, pieces: int = 1):
    """Every field on the robot's grid, shape (ny, nx), in ``pieces`` row blocks."""
    m = compile_robot(robot)
    xs, ys = robot.grid.xs, robot.grid.ys
    out = {}
    for rows in np.array_split(np.arange(ys.size), pieces):
        gx, gy = np.meshgrid(xs, ys[rows])
        block = evaluate_points(m, np.stack([gx.ravel(), gy.ravel()], axis=1))
        for name, v in block.items():
            out.setdefault(name, []).append(v.reshape(rows.size, xs.size))
    return {name: np.concatenate(v, axis=0) for name, v in out.items()}


def summarise(f):
    wcw = f["wcw"]
    n_points = wcw.size
    n_wcw = int(np.count_nonzero(wcw))
    s = {f"mean_{k}": float(f[k][wcw].mean()) if n_wcw else math.nan for k in ("lambda_min", "lambda_max", "ratio")}
    s.update(
        wcw_coverage=n_wcw / n_points,
        wfw_coverage=int(np.count_nonzero(f["wfw"])) / n_points,
        n_points=n_points,
        n_wcw=n_wcw,
        n_wfw=int(np.count_nonzero(f["wfw"])),
    )
    return s


def check(fields, summary, path) -> tuple[list[str], dict[str, int]]:
    """Differences from a cdprstiff result file (empty when they agree) and tie counts.

    WCW and WFW membership may differ only at ties, points where the test is decided by
    rounding: a largest angular gap within 1e-9 rad of pi (e.g. a grid line lying exactly on
    an edge of the classic triangle, x = 0.5, where atan2 loses the last bit that cdprstiff's
    cross products keep), or a capacity margin within 1e-9 N of 0. The mean stiffnesses are
    compared over cdprstiff's WCW points, so ties do not enter them.
    """
    from cdprstiff.run.store import read_fields, read_summary

    ref = read_summary(path)
    theirs = read_fields(path)
    if theirs["wcw"].shape != fields["wcw"].shape:
        return [f"grid shapes differ: {theirs['wcw'].shape} vs {fields['wcw'].shape}"], {}
    problems = []
    ties = {}
    tie_masks = {
        "wcw": np.abs(fields["max_gap"] - np.pi) < 1e-9,
        "wfw": (np.abs(fields["wfw_margin"]) < 1e-9) | (np.abs(theirs["wfw_margin"]) < 1e-9),
    }
    for name, tie in tie_masks.items():
        diff = theirs[name].astype(bool) != fields[name]
        ties[name] = int(np.count_nonzero(diff & tie))
        bad = int(np.count_nonzero(diff & ~tie))
        if bad:
            problems.append(f"{name}: {bad} points differ that are not ties")
    for name in ("lambda_min", "lambda_max", "ratio", "wfw_margin"):
        a, b = fields[name], theirs[name]
        if not np.array_equal(np.isnan(a), np.isnan(b)):
            problems.append(f"{name}: nan at different points")
        elif not np.allclose(a, b, rtol=1e-9, atol=1e-12, equal_nan=True):
            problems.append(f"{name}: max |diff| {np.nanmax(np.abs(a - b)):.3g}")
    mask = theirs["wcw"].astype(bool)
    for name in ("lambda_min", "lambda_max", "ratio"):
        ours, refm = float(fields[name][mask].mean()), ref[f"mean_{name}"]
        if not math.isclose(ours, refm, rel_tol=1e-9):
            problems.append(f"mean_{name} over cdprstiff's WCW: {ours!r} vs cdprstiff {refm!r}")
    for name in ("wcw", "wfw"):
        ours, refc = summary[f"{name}_coverage"], ref[f"{name}_coverage"]
        if abs(ours - refc) * summary["n_points"] > ties[name] + 0.5:
            problems.append(f"{name}_coverage: {ours!r} vs cdprstiff {refc!r}")
    return problems, ties


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("robot", help="robot YAML file")
    ap.add_argument("n", type=int, help="grid points per axis")
    ap.add_argument("--pieces", type=int, default=1, help="row blocks (default 1: the whole grid at once)")
    ap.add_argument("--check", metavar="RESULT.h5", help="compare with a cdprstiff result of the same grid")
    args = ap.parse_args(argv)

    robot = load_robot(args.robot).with_grid(n=args.n)
    t0 = time.perf_counter()
    fields = sweep(robot, args.pieces)
    summary = summarise(fields)
    summary.update(name=robot.name, compute_s=time.perf_counter() - t0, pieces=args.pieces)
    if args.check:
        problems, ties = check(fields, summary, args.check)
        summary["check"] = problems or "agrees"
        summary["ties"] = ties
    print(json.dumps(summary))
    if args.check and problems:
        print("baseline disagrees with cdprstiff:\n  " + "\n  ".join(problems), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
