"""Redraw the README's figures in docs/figures/ (``make figures``).

    python scripts/figures.py [--out docs/figures] [--workers W]

The paper's Figures 3 to 6 exactly as ``cdprstiff paper --figures`` draws them (Cases 1 and 4
on its 801 x 801 grid), and one figure of each robot class beyond the paper's: the drawings of
``show --plot`` and the fields of ``plot``. PNG at a modest dpi, so that the repository stays
small; the same code gives the same bytes (no dates in the files), so a rerun changes only the
figures whose drawing changed. The sweeps go into a temporary directory.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from cdprstiff.robot import load_robot
from cdprstiff.robot.bundled import resolve
from cdprstiff.run.sweep import default_workers, run_sweep
from cdprstiff.views import plot
from cdprstiff.views.paper import DEFAULT_N

DPI = 100  # 640 x 600 px a panel: readable in the README, 60 to 200 kB a figure
# (robot, grid points per axis (None: the robot file's), field, slice) of `plot`
FIELDS = (
    ("planar_rigid5", None, "rot", None),
    ("spatial_point8", 41, "lambda_min", None),
    ("spatial_rigid8", 41, "wfw_margin", "z=1"),
)
SHOWN = ("planar_rigid5", "spatial_differential", "spatial_rigid8")  # `show --plot`


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/figures"), help="where the PNG files go")
    parser.add_argument("--workers", type=int, default=None, help="sweep workers (default: all cores)")
    args = parser.parse_args()
    workers = args.workers or default_workers()
    t0 = time.perf_counter()
    written = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for case in sorted({c for c, _ in plot.PAPER_FIGURES.values()}):
            run_sweep(load_robot(resolve(case)).with_grid(n=DEFAULT_N), folder / f"{case}.h5", workers=workers)
        written += plot.paper_figures(folder, args.out, dpi=DPI)
        for name, n, field, where in FIELDS:
            robot = load_robot(resolve(name))
            robot = robot.with_grid(n=n) if n else robot
            result = folder / f"{name}.h5"
            run_sweep(robot, result, workers=workers)
            out = args.out / f"plot_{name}_{field}.png"
            written.append(plot.plot_result(result, field, out, where=where, dpi=DPI))
    for name in SHOWN:
        written.append(plot.plot_robot(load_robot(resolve(name)), args.out / f"show_{name}.png", dpi=DPI))
    for path in written:
        print(f"{path}  {path.stat().st_size / 1000:.0f} kB")
    print(f"{len(written)} figures in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
