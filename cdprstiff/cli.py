"""The command line: parse, call, print, exit code. No numerics here."""

from __future__ import annotations

import sys
import time
from glob import glob
from pathlib import Path
from typing import Annotated

import typer
from typer.core import TyperGroup

try:  # typer >= 0.20 carries its own click
    from typer._click.exceptions import ClickException, NoArgsIsHelpError, UsageError
except ImportError:  # pragma: no cover
    from click.exceptions import ClickException, NoArgsIsHelpError, UsageError

from . import __version__
from .errors import CdprError
from .run import interrupt
from .views.paper import DEFAULT_N as PAPER_N


class _OneLineErrors(TyperGroup):
    """Usage errors (a value out of range, an unknown option) as one ``error:`` line with
    exit code 2, like every other error, instead of click's boxed panel."""

    def main(self, *args, standalone_mode: bool = True, **kwargs):
        try:
            code = super().main(*args, standalone_mode=False, **kwargs)
        except NoArgsIsHelpError as exc:
            text = exc.ctx.get_help() if exc.ctx is not None else ""  # rich prints it and returns ""
            if text:
                typer.echo(text)
            code = exc.exit_code
        except UsageError as exc:
            where = f" (see {exc.ctx.command_path} --help)" if exc.ctx is not None else ""
            typer.echo(f"error: {exc.format_message()}{where}", err=True)
            code = exc.exit_code
        except ClickException as exc:
            typer.echo(f"error: {exc.format_message()}", err=True)
            code = exc.exit_code
        except typer.Abort:
            code = 1
        if not standalone_mode:
            return code
        sys.exit(code if isinstance(code, int) else 0)

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt as exc:  # one the command did not handle itself
            typer.echo(f"interrupted: {getattr(exc, 'note', '') or 'stopped'}", err=True)
            raise typer.Exit(getattr(exc, "exit_code", 130)) from None
        except RuntimeError as exc:
            # Python 3.11 wraps an exception raised while a class body is set up (a Ctrl-C
            # during an import) in a RuntimeError: it is still an interrupt
            cause = exc.__cause__
            if not isinstance(cause, KeyboardInterrupt):
                raise
            typer.echo(f"interrupted: {getattr(cause, 'note', '') or 'stopped'}", err=True)
            raise typer.Exit(getattr(cause, "exit_code", 130)) from None


app = typer.Typer(
    name="cdprstiff",
    help="Stiffness and workspace sweeps of planar cable-driven parallel robots with pulley differentials.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    cls=_OneLineErrors,
)


def _fail(exc: CdprError) -> typer.Exit:
    typer.echo(f"error: {exc}", err=True)
    return typer.Exit(exc.exit_code)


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


def _rate(per_second: float) -> str:
    """12.3 M points/s, or 9.3 k points/s for the solver paths."""
    if per_second >= 1e6:
        return f"{per_second / 1e6:.2f} M points/s"
    return f"{per_second / 1e3:.1f} k points/s"


def _unraisable(info) -> None:
    # Python drops a KeyboardInterrupt raised while a weakref callback or __del__ runs; the
    # signal is not lost (interrupt.check at the next chunk): do not print it as a traceback
    if not issubclass(info.exc_type, KeyboardInterrupt):
        sys.__unraisablehook__(info)


def _note(message: str) -> None:
    typer.echo(f"note: {message}", err=True)


class _Progress:
    """Progress of a sweep on stderr: a rich bar (points per second, ETA) on a terminal, one
    plain line every few seconds otherwise, nothing with ``quiet``. Called after every chunk,
    it is also where a Ctrl-C that Python dropped is raised. The bar (a thread) starts at
    the first call, once the workers have forked."""

    PLAIN_EVERY = 5.0  # s

    def __init__(self, label: str, quiet: bool = False) -> None:
        self.label = label
        self.quiet = quiet
        self.t0 = time.perf_counter()
        self.last = self.t0
        self.start_done: int | None = None
        self.bar = None
        if sys.stderr.isatty() and not quiet:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeRemainingColumn

            self.bar = Progress(
                TextColumn("{task.description}"),
                BarColumn(),
                TaskProgressColumn(),
                TextColumn("{task.fields[rate]}"),
                TimeRemainingColumn(),
                console=Console(stderr=True),
            )
            self.task = self.bar.add_task(label, total=None, rate="")
        self.started = False

    def __call__(self, done: int, total: int) -> None:
        interrupt.check()
        if self.quiet:
            return
        if self.bar is not None and not self.started:
            self.started = True
            self.bar.start()
        now = time.perf_counter()
        if self.start_done is None:  # points already done by a resumed run do not count
            # the clock starts here, not at creation: loading or compiling the kernels is no progress
            self.start_done, self.t0, self.last = done, now, now
        rate = (done - self.start_done) / max(now - self.t0, 1e-9)
        if self.bar is not None:
            self.bar.update(self.task, completed=done, total=total, rate=_rate(rate))
            if done >= total:
                self.close()
        elif now - self.last >= self.PLAIN_EVERY and done < total:
            self.last = now
            eta = (total - done) / rate if rate > 0 else float("nan")
            sys.stderr.write(
                f"{self.label}: {100 * done / total:.1f} % ({done} of {total} points), {_rate(rate)}, ETA {eta:.0f} s\n"
            )
            sys.stderr.flush()

    def close(self) -> None:
        if self.bar is not None:
            if self.started:
                self.bar.stop()
            self.bar = None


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
    executor: Annotated[
        str, typer.Option("--executor", help="local (process pool) or dask (a local dask.distributed cluster).")
    ] = "local",
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler", help="Run the chunks on the dask.distributed cluster at this address (tcp://host:port)."
        ),
    ] = None,
    resume: Annotated[bool, typer.Option("--resume", help="Continue an interrupted sweep from OUT.partial.")] = False,
    wfw_method: Annotated[
        str,
        typer.Option(
            "--wfw-method",
            help="exact (capacity margin) or lp (one LP per point against a polygon about the force disk; clarabel).",
        ),
    ] = "exact",
    polygon: Annotated[
        int, typer.Option("--polygon", help="Vertices of the polygon circumscribed about the force disk (lp, >= 3).")
    ] = 32,
    stiffness_model: Annotated[
        str,
        typer.Option("--model", help="elastic (K = J^T D J, as in the paper) or full (plus the tension term, Eq. 12)."),
    ] = "elastic",
    compress: Annotated[
        str | None,
        typer.Option("--compress", help="Store the fields compressed: lzf or gzip (smaller, slower; default: off)."),
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display and no summary.")] = False,
) -> None:
    """Sweep a robot's grid: stiffness eigenvalues, WCW, WFW and capacity margin, to HDF5."""
    from .robot.bundled import resolve
    from .robot.schema import load_robot
    from .run.executors import EXECUTORS
    from .run.files import check_output, partial_path
    from .run.sweep import default_workers, run_sweep
    from .views.report import solver_note, summary_line  # now: nothing is imported once workers run

    show = None
    out: Path | None = None
    try:
        if executor not in EXECUTORS:
            raise CdprError(f"--executor: unknown executor {executor!r}; choose one of {', '.join(EXECUTORS)}")
        model = load_robot(resolve(robot))
        if n is not None:
            model = model.with_grid(n=n)
        out = output if output is not None else Path("results") / f"{model.name}.h5"
        check_output(out)
        if resume and not partial_path(out).exists():
            typer.echo(f"note: no {partial_path(out)} to resume; starting from the beginning", err=True)
            resume = False
        show = _Progress(f"sweep {model.name}", quiet)
        summary = run_sweep(
            model,
            out,
            workers=workers or default_workers(),
            chunk_size=chunk_size,
            progress=show,
            executor=executor,
            scheduler=scheduler,
            resume=resume,
            wfw_method=wfw_method,
            polygon=polygon,
            model=stiffness_model,
            compress=compress,
            note=_note,
        )
    except KeyboardInterrupt as exc:  # interrupt.Interrupted says what is kept
        if show:
            show.close()
        then = "; run the same command with --resume to continue" if getattr(exc, "resumable", False) else ""
        typer.echo(f"interrupted: {getattr(exc, 'note', '') or 'nothing was written'}{then}", err=True)
        raise typer.Exit(getattr(exc, "exit_code", 130)) from None
    except CdprError as exc:  # exit code 1: failed while running, the message says what is kept
        if show:
            show.close()
        raise _fail(exc) from None
    if show:
        show.close()
    if interrupt.received():  # too late to stop anything: the result is complete
        _note(f"{interrupt.signal_name()} came as the sweep finished; the result is complete in {out}")
    if not quiet:
        typer.echo(f"{out}: {summary_line(summary)}")
        if "n_mean" in summary:
            typer.echo(solver_note(summary))


@app.command()
def table(
    files: Annotated[list[Path] | None, typer.Argument(help="Result files (default: results/*.h5).")] = None,
    fmt: Annotated[str, typer.Option("--format", "-f", help="text, markdown, csv, json or latex.")] = "text",
) -> None:
    """Print the paper's Table 3 (mean min, max, ratio over the WCW) and Table 4 (coverage)."""
    from .run.store import read_summary
    from .views.report import FORMATS, render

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
    figures: Annotated[
        bool, typer.Option("--figures", help="Also write the paper's Figures 3 to 6 (PNG) into --out.")
    ] = False,
    workers: Annotated[
        int | None, typer.Option("--workers", "-w", help="Worker processes (default: all cores).", min=1)
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
) -> None:
    """Reproduce the paper: sweep Cases 1 to 6; Tables 3 and 4 beside the published values."""
    from .robot.bundled import resolve
    from .robot.schema import load_robot
    from .run.sweep import default_workers, run_sweep
    from .views import paper as reproduce

    nworkers = workers or default_workers()
    try:
        robots = {case: load_robot(resolve(case)) for case in reproduce.CASES}
        summaries = {}
        for case, robot in robots.items():
            show = _Progress(f"sweep {case}", quiet)
            summaries[case] = run_sweep(robot.with_grid(n=n), out / f"{case}.h5", workers=nworkers, progress=show)
        full = {}
        for case, robot in robots.items():
            show = _Progress(f"sweep {case} (full model)", quiet)
            full[case] = run_sweep(
                robot.with_grid(n=n), out / f"{case}_full.h5", workers=nworkers, progress=show, model="full"
            )
    except CdprError as exc:
        raise _fail(exc) from None
    cells = reproduce.compare(summaries)
    typer.echo(reproduce.render_comparison(cells, n, check=check))
    typer.echo("")
    typer.echo(reproduce.render_models(summaries, full, n))
    typer.echo("")
    typer.echo(reproduce.NOTES)
    if converge:
        typer.echo("")
        typer.echo(reproduce.render_convergence(reproduce.convergence(robots, nworkers)))
    if figures:
        from .views.plot import paper_figures

        try:
            paths = paper_figures(out, out)
        except CdprError as exc:
            raise _fail(exc) from None
        typer.echo("")
        typer.echo("Figures: " + ", ".join(str(p) for p in paths))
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


@app.command()
def plot(
    result: Annotated[Path, typer.Argument(help="Result file (HDF5) of `cdprstiff sweep`.")],
    field: Annotated[
        str,
        typer.Option(
            "--field",
            "-f",
            help="A field of the file: lambda_min, lambda_max, ratio, wcw, wfw, wfw_margin; lambda_mid, rot, "
            "rot_min, rot_max, wcw_total, wfw_total, tension, wfw_alpha, ... where the file has them.",
        ),
    ] = "lambda_min",
    output: Annotated[
        Path | None,
        typer.Option("--output", "-o", help="Image file, .png, .pdf or .svg. Default: RESULT_FIELD.png beside it."),
    ] = None,
    robot: Annotated[bool, typer.Option("--robot/--no-robot", help="Draw the robot on top.")] = True,
    where: Annotated[
        str | None,
        typer.Option(
            "--slice",
            help="One slice, AXIS=VALUE: z=0.8 of a spatial grid, phi=deg(10) of an orientation sweep (the nearest "
            "grid value). Default: up to 6 slices side by side.",
        ),
    ] = None,
    cable: Annotated[
        int | None, typer.Option("--cable", help="Cable I (1 ... n) of a per-cable field (tension).")
    ] = None,
    vmin: Annotated[float | None, typer.Option("--vmin", help="Lower end of the colour scale.")] = None,
    vmax: Annotated[float | None, typer.Option("--vmax", help="Upper end of the colour scale.")] = None,
    log: Annotated[bool, typer.Option("--log", help="A logarithmic colour scale (positive values only).")] = False,
    dpi: Annotated[
        int, typer.Option("--dpi", help="PNG pixels per inch (PDF and SVG are vector).", min=20, max=1200)
    ] = 150,
    pose: Annotated[
        str | None,
        typer.Option(
            "--pose",
            help="Draw the robot at X,Y (a spatial robot at each slice's z) or X,Y,Z [m]. Default: the WCW grid "
            "point nearest each view's centre.",
        ),
    ] = None,
) -> None:
    """Draw a field of a result: stiffness over the WCW, or the workspaces, with the robot (z-slices of a 3-D grid)."""
    from .views import plot as figures

    try:
        at = figures.parse_pose(pose) if pose is not None else None
        out = figures.plot_result(
            result,
            field,
            output,
            robot=robot,
            where=where,
            cable=cable,
            vmin=vmin,
            vmax=vmax,
            log=log,
            dpi=dpi,
            pose=at,
        )
    except CdprError as exc:
        raise _fail(exc) from None
    typer.echo(str(out))


@app.command()
def show(
    robot: Annotated[str, typer.Argument(help="Robot file (YAML), or the name of a bundled robot such as case1.")],
    plot_file: Annotated[
        Path | None,
        typer.Option(
            "--plot", help="Also draw the robot into this image file (.png, .pdf, .svg); spatial robots in 3-D."
        ),
    ] = None,
    pose: Annotated[
        str | None,
        typer.Option(
            "--pose", help="Draw P (the platform origin) at X,Y or X,Y,Z [m]. Default: a WCW pose near the grid centre."
        ),
    ] = None,
    phi: Annotated[
        str | None,
        typer.Option("--phi", help="Orientation of a planar rigid body [rad]; expressions such as deg(10) work."),
    ] = None,
    orientation: Annotated[
        tuple[str, str, str] | None,
        typer.Option(
            "--orientation", help="Roll, pitch and yaw of a spatial rigid body [rad], R = Rz(yaw) Ry(pitch) Rx(roll)."
        ),
    ] = None,
    dpi: Annotated[int, typer.Option("--dpi", help="PNG pixels per inch.", min=20, max=1200)] = 150,
) -> None:
    """Validate a robot file and print it: points, cable routes, material and tension data, grid."""
    from .robot.bundled import resolve
    from .robot.expr import ExpressionError, evaluate
    from .robot.schema import load_robot
    from .views.probe import describe_robot, format_robot

    try:
        model = load_robot(resolve(robot))
        if plot_file is None and (pose, phi, orientation) != (None, None, None):
            raise CdprError("--pose, --phi and --orientation place the robot in its drawing: give --plot FILE too")
        if plot_file is not None:
            from .views import plot as figures

            if phi is not None and orientation is not None:
                raise CdprError("give --phi (planar rigid body) or --orientation (spatial), not both")
            try:
                angle = None if phi is None else evaluate(phi)
                angles = None if orientation is None else tuple(evaluate(v) for v in orientation)
            except ExpressionError as exc:
                raise CdprError(f"{'--phi' if phi is not None else '--orientation'}: {exc}") from None
            at = figures.parse_pose(pose) if pose is not None else None
            figures.plot_robot(
                model, plot_file, figures.robot_pose_at(model, at, phi=angle, orientation=angles), dpi=dpi
            )
    except CdprError as exc:
        raise _fail(exc) from None
    typer.echo(format_robot(describe_robot(model)))
    if plot_file is not None:
        typer.echo(f"drawn: {plot_file}")


# ignore_unknown_options: lets X and Y be negative (-0.5) without a `--` before them
@app.command(context_settings={"ignore_unknown_options": True})
def point(
    robot: Annotated[str, typer.Argument(help="Robot file (YAML), or the name of a bundled robot such as case1.")],
    x: Annotated[float, typer.Argument(help="x of P (of the platform origin for a rigid body) [m].")],
    y: Annotated[float, typer.Argument(help="y [m].")],
    z: Annotated[float | None, typer.Argument(help="z [m], spatial robots only.")] = None,
    phi: Annotated[
        str | None,
        typer.Option("--phi", help="Orientation of a planar rigid body [rad]; expressions such as deg(10) work."),
    ] = None,
    orientation: Annotated[
        tuple[str, str, str] | None,
        typer.Option(
            "--orientation", help="Roll, pitch and yaw of a spatial rigid body [rad], R = Rz(yaw) Ry(pitch) Rx(roll)."
        ),
    ] = None,
    model: Annotated[
        str, typer.Option("--model", help="Stiffness model: elastic (K = J^T D J) or full (plus the tension term).")
    ] = "elastic",
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object (nan as null).")] = False,
) -> None:
    """Everything at one pose: lengths, J, W, D, K, stiffness values and directions, WCW, WFW, margin."""
    from .robot.bundled import resolve
    from .robot.expr import ExpressionError, evaluate
    from .robot.schema import load_robot
    from .views.probe import format_point, point_report, to_json

    try:
        try:
            angle = None if phi is None else evaluate(phi)
            angles = None if orientation is None else tuple(evaluate(v) for v in orientation)
        except ExpressionError as exc:
            raise CdprError(f"{'--phi' if phi is not None else '--orientation'}: {exc}") from None
        report = point_report(load_robot(resolve(robot)), x, y, model, z=z, phi=angle, orientation=angles)
    except CdprError as exc:
        raise _fail(exc) from None
    typer.echo(to_json(report) if as_json else format_point(report))


@app.command()
def study(
    study_file: Annotated[
        str | None,
        typer.Argument(help="Study file (YAML) naming a family of designs, or a bundled study: study_paper_family."),
    ] = None,
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="Study result (HDF5). Default: results/studies/<name>.h5.")
    ] = None,
    n: Annotated[
        int | None, typer.Option("--n", help="Grid points per axis, overriding the study file's grid.", min=2)
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option("--workers", "-w", help="Worker processes (default: all cores; 1 runs in-process).", min=1),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option("--scheduler", help="Sweep the designs on the dask.distributed cluster at this address."),
    ] = None,
    report: Annotated[
        Path | None, typer.Option("--report", help="Print the Pareto front of this study result instead of running.")
    ] = None,
    plot_file: Annotated[
        Path | None,
        typer.Option("--plot", help="Also draw stiffness against coverage, front and cases (.png, .pdf, .svg)."),
    ] = None,
    fmt: Annotated[str, typer.Option("--format", "-f", help="Report format: text, markdown, csv or json.")] = "text",
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display and no summary.")] = False,
) -> None:
    """Sweep every distinct design of a family; the Pareto front of stiffness against workspace."""
    from .run.store import read_study
    from .views.report import STUDY_FORMATS, render_study

    show = None
    try:
        if fmt not in STUDY_FORMATS:
            raise CdprError(f"--format: unknown format {fmt!r}; choose one of {', '.join(STUDY_FORMATS)}")
        if (study_file is None) == (report is None):
            raise CdprError("give a study file to run, or --report OUT.h5 to print a finished study (not both)")
        if report is not None and (output, n, workers, scheduler) != (None, None, None, None):
            raise CdprError("-o, --n, --workers and --scheduler are for running a study, not for --report")
        result = None
        if study_file is not None:
            from .run.study import load_study, resolve_study, run_study
            from .run.sweep import default_workers

            spec = load_study(resolve_study(study_file))
            if n is not None:
                spec = spec.with_grid(n)
            report = output if output is not None else Path("results") / "studies" / f"{spec.name}.h5"
            if report.is_dir():
                raise CdprError(f"{report}: is a directory; give a file name with -o")
            show = _Progress(f"study {spec.name}", quiet)
            result = run_study(spec, report, workers=workers or default_workers(), progress=show, scheduler=scheduler)
            if show:
                show.close()
        data = read_study(report) if result is None or plot_file is not None else None
        if plot_file is not None:
            from .run.study import plot_study

            plot_study(data, plot_file)
    except KeyboardInterrupt as exc:
        if show:
            show.close()
        typer.echo("interrupted: no study file was written", err=True)
        raise typer.Exit(getattr(exc, "exit_code", 130)) from None
    except CdprError as exc:
        if show:
            show.close()
        raise _fail(exc) from None
    if result is None:
        typer.echo(render_study(data, fmt))
    elif not quiet:
        places = [
            f"{name} not in the family ({why})"
            if found is None
            else f"{name} = design {found}, " + ("on the front" if front else f"dominated by design {by}")
            for name, found, front, by, why in result["cases"]
        ]
        typer.echo(
            f"{report}: {result['n_designs']} designs on {' x '.join(map(str, reversed(spec.grid.shape)))} points, "
            f"{result['n_front']} on the Pareto front" + "".join(f"; {p}" for p in places)
        )
        typer.echo(f"print the front with: cdprstiff study --report {report}")
    if plot_file is not None and not quiet:
        typer.echo(f"drawn: {plot_file}")


def run() -> None:
    """Console-script entry point: Ctrl-C and SIGTERM stop a sweep in order (exit codes 130
    and 143, the finished chunks kept)."""
    interrupt.install()
    sys.unraisablehook = _unraisable
    app()


@app.command()
def integrate(
    robot: Annotated[str, typer.Argument(help="Robot file (YAML), or the name of a bundled robot such as case3.")],
    rtol: Annotated[
        float, typer.Option("--rtol", help="Relative tolerance of every statistic (error bar below rtol x value).")
    ] = 1e-3,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object (fractions, nan as null).")] = False,
    workers: Annotated[
        int, typer.Option("--workers", "-w", help="Processes sharing the evaluations (1: in-process).", min=1)
    ] = 1,
) -> None:
    """Converged statistics of Tables 3 and 4 over the grid's box, each as value +- error."""
    from .analysis.report import format_integration, integration_json
    from .analysis.robots import integrate_robot
    from .robot.bundled import resolve
    from .robot.schema import load_robot

    try:
        model = load_robot(resolve(robot))
        result = integrate_robot(model, rtol, workers=workers)
    except CdprError as exc:
        raise _fail(exc) from None
    typer.echo(integration_json(model.name, result) if as_json else format_integration(model.name, result))
