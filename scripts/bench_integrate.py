"""Timing and honesty of `cdprstiff integrate`: the classic triangle's area, the six cases at
rtol 1e-3, the error bars of random robots against a 10 times tighter tolerance, and the bundled
robots of the other classes.

    python scripts/bench_integrate.py                 # the cases (about 10 s)
    python scripts/bench_integrate.py --random 40     # also 40 random robots (minutes)
    python scripts/bench_integrate.py --classes       # also the spatial and rigid robots (minutes)
    python scripts/bench_integrate.py --classes --tighter   # and their bars against rtol / 10

Prints the load average with every timing: the machine is shared.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from helpers import CASES, CONFIGS, case
from test_analysis_integrate import random_robot

from cdprstiff.analysis import STATS, integrate_robot
from cdprstiff.analysis.report import box_text, plus_minus
from cdprstiff.robot import load_robot

CLASSES = ("spatial_point8", "spatial_differential", "planar_rigid5", "spatial_rigid8")


def load() -> str:
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def worst_ratio(loose, tight) -> float:
    """max over statistics of |tight - loose| / loose's error bar (<= 1: honest)."""
    out = 0.0
    for key in loose.stats:
        a, b = loose.stats[key], tight.stats[key]
        if math.isnan(a.value):
            continue
        gap = abs(b.value - a.value)
        out = max(out, gap / a.error if a.error > 0 else (0.0 if gap == 0 else math.inf))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--random", type=int, default=0, help="random robots to check (seeds 0 ... N-1)")
    parser.add_argument("--rtol", type=float, default=1e-3)
    parser.add_argument("--classes", action="store_true", help="also the bundled spatial and rigid robots")
    parser.add_argument("--tighter", action="store_true", help="with --classes: their bars against rtol / 10")
    args = parser.parse_args()

    print(load())
    triangle = 3 * math.sqrt(3) / 16
    t0 = time.perf_counter()
    res = integrate_robot(case("case3"), args.rtol)
    e = res.stats["wcw_coverage"]
    print(
        f"case3 WCW area: {plus_minus(e, 100)} % of the square (exact {100 * triangle:.5f} %), "
        f"error bar {e.error:.1e} of the square, |value - exact| {abs(e.value - triangle):.1e}, "
        f"{res.points} points, {time.perf_counter() - t0:.2f} s; {load()}"
    )
    for name in CASES:
        res = integrate_robot(case(name), args.rtol)
        cells = ", ".join(f"{k} {plus_minus(res.stats[k], 100 if k.endswith('coverage') else 1)}" for k in STATS)
        print(f"{name}: {cells}; {res.points} points, {res.seconds:.2f} s")
    print(load())
    if args.random:
        fails = 0
        for seed in range(args.random):
            r = random_robot(seed)
            loose, tight = integrate_robot(r, args.rtol), integrate_robot(r, args.rtol / 10)
            ratio = worst_ratio(loose, tight)
            fails += ratio > 1
            print(
                f"r{seed}: worst |tighter - value| / error = {ratio:.2f}{'  FAIL' if ratio > 1 else ''}; "
                f"{loose.points} + {tight.points} points, {loose.seconds + tight.seconds:.1f} s",
                flush=True,
            )
        print(f"{fails} of {args.random} random robots with an error bar that misses the tighter value; {load()}")
    if args.classes:
        for name in CLASSES:
            robot = load_robot(CONFIGS / f"{name}.yaml")
            res = integrate_robot(robot, args.rtol)
            cells = ", ".join(
                f"{k} {plus_minus(e, 100 if k.endswith('coverage') else 1)}" for k, e in res.stats.items()
            )
            print(f"{name} ({box_text(res)}): {cells}; {res.points} points, {res.seconds:.2f} s; {load()}", flush=True)
            if args.tighter:
                tight = integrate_robot(robot, args.rtol / 10)
                ratio = worst_ratio(res, tight)
                print(
                    f"  worst |tighter - value| / error = {ratio:.2f}{'  FAIL' if ratio > 1 else ''}; "
                    f"{tight.points} points, {tight.seconds:.1f} s; {load()}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
