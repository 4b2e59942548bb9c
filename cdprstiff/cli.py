"""The command line: parse, call, print, exit code. No numerics here."""

from __future__ import annotations

import sys
import time
from glob import glob
from pathlib import Path
from typing import Annotated

import typer

from . import __version__
from .errors import CdprError
from .paper import DEFAULT_N as PAPER_N

app = typer.Typer(
    name="cdprstiff",
    help="Stiffness and workspace sweeps of planar cable-driven parallel robots with pulley differentials.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _fail(exc: CdprError) -> typer.Exit:
    typer.echo(f"error: {exc}", err=True)
    return typer.Exit(2)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"cdprstiff {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """Sweep a robot's workspace (sweep) and tabulate the results (table)."""


class _Progress:
    """One self-overwriting line on stderr: percentage, points per second, ETA."""

    def __init__(self) -> None:
        self.t0 = time.perf_counter()
        self.last = 0.0

    def __call__(self, done: int, total: int) -> None:
        now = time.perf_counter()
        if done < total and now - self.last < 0.2:
            return
        self.last = now
        rate = done / max(now - self.t0, 1e-9)
        eta = (total - done) / rate if rate else 0.0
        sys.stderr.write(f"\r{100 * done / total:5.1f}%  {done}/{total} points  {rate / 1e6:.2f} M/s  ETA {eta:.0f} s ")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


@app.command()
def sweep(
    robot: Annotated[str, typer.Argument(help="Robot file (YAML), or the name of a bundled robot such as case1.")],
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="Result file (HDF5). Default: results/<name>.h5.")
    ] = None,
    n: Annotated[
        int | None, typer.Option("--n", help="Grid points per axis, overriding the robot file's grid.", min=2)
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option("--workers", "-w", help="Worker processes (default: all cores; 1 runs in-process).", min=1),
    ] = None,
    chunk_size: Annotated[
        int, typer.Option("--chunk-size", help="Grid points per parallel task (rounded to whole rows).", min=1)
    ] = 65536,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display and no summary.")] = False,
) -> None:
    """Sweep a robot's grid: stiffness eigenvalues, WCW, WFW and capacity margin, to HDF5."""
    from .bundled import resolve
    from .robot import load_robot
    from .sweep import default_workers, run_sweep

    try:
        model = load_robot(resolve(robot))
        if n is not None:
            model = model.with_grid(n=n)
        out = output if output is not None else Path("results") / f"{model.name}.h5"
        if out.is_dir():
            raise CdprError(f"{out}: is a directory; give a file name with -o")
        show = None if quiet or not sys.stderr.isatty() else _Progress()
        summary = run_sweep(model, out, workers=workers or default_workers(), chunk_size=chunk_size, progress=show)
    except CdprError as exc:
        raise _fail(exc) from None
    if not quiet:
        typer.echo(
            f"{out}: {summary['n_points']} points, WCW {100 * summary['wcw_coverage']:.2f} %, "
            f"WFW {100 * summary['wfw_coverage']:.2f} %, mean min {summary['mean_lambda_min']:.4g} N/m, "
            f"mean max {summary['mean_lambda_max']:.4g} N/m, mean ratio {summary['mean_ratio']:.4g}"
        )


@app.command()
def table(
    files: Annotated[list[Path] | None, typer.Argument(help="Result files (default: results/*.h5).")] = None,
    fmt: Annotated[str, typer.Option("--format", "-f", help="text, markdown, csv, json or latex.")] = "text",
) -> None:
    """Print the paper's Table 3 (mean min, max, ratio over the WCW) and Table 4 (coverage)."""
    from .report import FORMATS, render
    from .store import read_summary

    try:
        if fmt not in FORMATS:
            raise CdprError(f"--format: unknown format {fmt!r}; choose one of {', '.join(FORMATS)}")
        paths = list(files) if files else [Path(p) for p in sorted(glob("results/*.h5"))]
        if not paths:
            raise CdprError("no result files given and results/*.h5 matches nothing; run `cdprstiff sweep` first")
        rows = [read_summary(p) for p in paths]
    except CdprError as exc:
        raise _fail(exc) from None
    typer.echo(render(rows, fmt))


@app.command()
def paper(
    n: Annotated[int, typer.Option("--n", help="Grid points per axis for the six sweeps.", min=2)] = PAPER_N,
    out: Annotated[Path, typer.Option("--out", help="Directory for the result files case1.h5 ... case6.h5.")] = Path(
        "results"
    ),
    check: Annotated[
        bool, typer.Option("--check", help="Exit with code 1 if any value leaves its tolerance of the published one.")
    ] = False,
    converge: Annotated[
        bool, typer.Option("--converge", help="Also print every statistic at n = 101 ... 1601 and extrapolated.")
    ] = False,
    workers: Annotated[
        int | None, typer.Option("--workers", "-w", help="Worker processes (default: all cores).", min=1)
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
) -> None:
    """Reproduce the paper: sweep Cases 1 to 6, print Tables 3 and 4 beside the published values."""
    from . import paper as reproduce
    from .bundled import resolve
    from .robot import load_robot
    from .sweep import default_workers, run_sweep

    nworkers = workers or default_workers()
    try:
        robots = {case: load_robot(resolve(case)) for case in reproduce.CASES}
        summaries = {}
        for case, robot in robots.items():
            show = None if quiet or not sys.stderr.isatty() else _Progress()
            if show:
                sys.stderr.write(f"{case}:\n")
            summaries[case] = run_sweep(robot.with_grid(n=n), out / f"{case}.h5", workers=nworkers, progress=show)
    except CdprError as exc:
        raise _fail(exc) from None
    cells = reproduce.compare(summaries)
    typer.echo(reproduce.render_comparison(cells, n, check=check))
    typer.echo("")
    typer.echo(reproduce.NOTES)
    if converge:
        typer.echo("")
        typer.echo(reproduce.render_convergence(reproduce.convergence(robots, nworkers)))
    if check:
        failed = [c for c in cells if not c.ok]
        if failed:
            typer.echo(
                f"check failed: {len(failed)} of {len(cells)} values outside their tolerance: "
                + ", ".join(f"{c.case} {reproduce.LABELS[c.key]}" for c in failed),
                err=True,
            )
            raise typer.Exit(1)
        typer.echo(f"check passed: all {len(cells)} values within their tolerance", err=True)


def run() -> None:
    """Console-script entry point."""
    app()
