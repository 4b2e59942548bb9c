"""The command line: parse, call the API (``cdprstiff.api``), print, exit code.

No numerics here and nothing below the API: every command is a call of ``api``; the help
display and the one-line usage errors are ``cli_help``'s.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import typer

from . import __version__, api
from .cli_help import App, in_range, no_command
from .errors import CdprError
from .options import (
    DEFAULT_POLYGON,
    MAX_WORKERS_PER_CORE,
    Compression,
    Executor,
    Model,
    StudyFormat,
    SweepOptions,
    TableFormat,
    WfwMethod,
)

_Progress = api.Progress

app = App(
    name="cdprstiff",
    help="Stiffness and workspace sweeps of cable-driven parallel robots (planar and spatial, point masses and "
    "rigid platforms) with pulley differentials.",
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode="rich",
    context_settings={"help_option_names": ["-h", "--help"]},
)

# ---------------------------------------------------------------- the options several commands share

RobotArg = Annotated[
    str, typer.Argument(help="Robot file (YAML), or the name of a bundled robot such as case1.", metavar="ROBOT")
]
Workers = Annotated[
    int | None,
    typer.Option(
        "--workers",
        "-w",
        metavar="W",
        callback=in_range(1),
        help=f"Worker processes (default: all cores; 1 runs in-process; at most {MAX_WORKERS_PER_CORE} per core, "
        "and no more than there is work for).",
    ),
]
Quiet = Annotated[bool, typer.Option("--quiet", "-q", help="No progress display and no summary.")]
Phi = Annotated[
    str | None,
    typer.Option(
        "--phi", metavar="PHI", help="Orientation of a planar rigid body \\[rad]; expressions such as deg(10) work."
    ),
]
Orientation = Annotated[
    tuple[str, str, str] | None,
    typer.Option(
        "--orientation",
        metavar="ROLL PITCH YAW",
        help="Roll, pitch and yaw of a spatial rigid body \\[rad], R = Rz(yaw) Ry(pitch) Rx(roll).",
    ),
]


def _n(what: str):
    return typer.Option(
        "--n", metavar="N", callback=in_range(2), help=f"Grid points per axis (at least 2), overriding {what}."
    )


def _fail(exc: CdprError) -> typer.Exit:
    typer.echo(f"error: {exc}", err=True)
    return typer.Exit(exc.exit_code)


def _note(message: str) -> None:
    typer.echo(f"note: {message}", err=True)


def _deprecated(old: str, new: str) -> None:
    typer.echo(f"note: {old} is deprecated; use {new}", err=True)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"cdprstiff {__version__}")
        raise typer.Exit()


@app.callback(invoke_without_command=True)
def main(
    ctx: typer.Context,
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """Sweep a robot's workspace (sweep) and tabulate the results (table)."""
    if ctx.invoked_subcommand is None:
        no_command(ctx)


def _unraisable(info) -> None:
    # Python drops a KeyboardInterrupt raised while a weakref callback or __del__ runs; the
    # signal is not lost (interrupt.check at the next chunk): do not print it as a traceback
    if not issubclass(info.exc_type, KeyboardInterrupt):
        sys.__unraisablehook__(info)


@contextmanager
def _written(*paths) -> Iterator[None]:
    """Around what a command prints once it has written ``paths``: if that output cannot be
    written (stdout closed, a full disk), the error line says the files are complete
    (console.main prints it, from the exception's ``kept``)."""
    try:
        yield
    except OSError as exc:
        exc.kept = ", ".join(str(p) for p in paths if p is not None)
        raise


def _stopped(exc: KeyboardInterrupt, show, then: str = "") -> typer.Exit:
    """An interrupt (``interrupt.Interrupted`` says what is kept) as one line and its exit code."""
    if show:
        show.close()
    typer.echo(f"interrupted: {getattr(exc, 'note', '') or 'nothing was written'}{then}", err=True)
    return typer.Exit(getattr(exc, "exit_code", 130))


@app.command()
def sweep(
    robot: RobotArg,
    output: Annotated[
        Path | None,
        typer.Option("--output", "-o", metavar="OUT.h5", help="Result file (HDF5). Default: results/<name>.h5."),
    ] = None,
    n: Annotated[int | None, _n("the robot file's grid")] = None,
    workers: Workers = None,
    chunk_size: Annotated[
        int | None,
        typer.Option(
            "--chunk-size",
            metavar="C",
            callback=in_range(1),
            help="Grid points per parallel task, rounded to whole rows (default: chosen from the work per point "
            "and the workers, at most 65536; 2048 where each point solves an LP or QP).",
        ),
    ] = None,
    executor: Annotated[
        str,
        typer.Option(
            "--executor",
            metavar=Executor.metavar(),
            help="local (a pool of forked processes) or dask (a local dask.distributed cluster).",
        ),
    ] = "local",
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            metavar="ADDRESS",
            help="Run the chunks on the dask.distributed cluster at this address (tcp://host:port).",
        ),
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue an interrupted sweep from OUT.h5.partial.")
    ] = False,
    force: Annotated[
        bool,
        typer.Option(
            "--force",
            help="Start over although OUT.h5.partial holds an interrupted sweep, replace an OUT.h5 made from "
            "another robot, grid, model or WFW method, and go on although the result may not fit on the disk.",
        ),
    ] = False,
    wfw_method: Annotated[
        str,
        typer.Option(
            "--wfw-method",
            metavar=WfwMethod.metavar(),
            help="exact (capacity margin) or lp (one LP per point against a polygon about the force disk).",
        ),
    ] = "exact",
    polygon: Annotated[
        int,
        typer.Option("--polygon", metavar="M", help="Vertices of the polygon about the force disk (lp; 3 to 1024)."),
    ] = DEFAULT_POLYGON,
    solver: Annotated[
        str | None,
        typer.Option(
            "--solver",
            metavar="NAME",
            help="Solve the LP (lp) through cvxpy with this installed solver (HIGHS, SCS, ...; default: "
            "clarabel's native API, the fastest).",
        ),
    ] = None,
    stiffness_model: Annotated[
        str,
        typer.Option(
            "--model",
            metavar=Model.metavar(),
            help="elastic (K = J^T D J, as in the paper) or full (plus the tension term, Eq. 12).",
        ),
    ] = "elastic",
    compress: Annotated[
        str | None,
        typer.Option(
            "--compress",
            metavar=Compression.metavar(),
            help="Store the fields compressed: lzf or gzip (smaller, slower; default: off).",
        ),
    ] = None,
    quiet: Quiet = False,
) -> None:
    """Sweep a robot's grid: stiffness eigenvalues, WCW, WFW and capacity margin, to HDF5."""
    show = None
    try:
        options = SweepOptions(
            model=stiffness_model,
            wfw_method=wfw_method,
            polygon=polygon,
            solver=solver,
            executor=executor,
            scheduler=scheduler,
            workers=workers,
            chunk_size=chunk_size,
            compress=compress,
        )
        model = api.load_robot(robot)
        out = output if output is not None else Path("results") / f"{model.name}.h5"
        show = _Progress(f"sweep {model.name}", quiet)
        summary = api.sweep_file(model, out, options, n=n, resume=resume, force=force, progress=show, note=_note)
    except KeyboardInterrupt as exc:
        then = "; run the same command with --resume to continue" if getattr(exc, "resumable", False) else ""
        raise _stopped(exc, show, then) from None
    except CdprError as exc:  # exit code 1: failed while running, the message says what is kept
        if show:
            show.close()
        raise _fail(exc) from None
    show.close()
    if not quiet:
        with _written(out):
            typer.echo(f"{out}: {api.summary_text(summary)}")


@app.command()
def table(
    files: Annotated[
        list[Path] | None,
        typer.Argument(help="Result files (default: results/*.h5, then results/paper/*.h5).", metavar="FILES"),
    ] = None,
    fmt: Annotated[
        str, typer.Option("--format", "-f", metavar=TableFormat.metavar(), help="The table's format.")
    ] = "text",
) -> None:
    """Print the paper's Table 3 (mean min, max, ratio over the WCW) and Table 4 (coverage)."""
    try:
        fmt = TableFormat.parse(fmt, "--format")
        text = api.table(list(files) if files else api.result_files(), fmt)
    except CdprError as exc:
        raise _fail(exc) from None
    typer.echo(text)


@app.command()
def paper(
    n: Annotated[
        int,
        typer.Option(
            "--n", metavar="N", callback=in_range(2), help="Grid points per axis for the six sweeps (at least 2)."
        ),
    ] = api.PAPER_N,
    output: Annotated[
        Path,
        typer.Option(
            "--output",
            "-o",
            metavar="DIR",
            help="Directory for the result files case1.h5 ... case6.h5, case1_full.h5 ... case6_full.h5 "
            "(and the figures).",
        ),
    ] = api.PAPER_DIR,
    out: Annotated[Path | None, typer.Option("--out", metavar="DIR", hidden=True)] = None,
    check: Annotated[
        bool, typer.Option("--check", help="Exit with code 1 if any value leaves its tolerance of the published one.")
    ] = False,
    converge: Annotated[
        bool, typer.Option("--converge", help="Also print every statistic at n = 101 ... 1601 and extrapolated.")
    ] = False,
    figures: Annotated[
        bool, typer.Option("--figures", help="Also write the paper's Figures 3 to 6 (PNG) into DIR.")
    ] = False,
    workers: Workers = None,
    force: Annotated[
        bool,
        typer.Option(
            "--force",
            help="Replace result files in DIR made from other robots, grids or models, and go on although they "
            "may not fit on the disk.",
        ),
    ] = False,
    converged: Annotated[
        bool,
        typer.Option(
            "--converged/--no-converged",
            help="Also print every statistic converged to 1e-3 with its error bar (cdprstiff integrate; about 5 s).",
        ),
    ] = True,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
) -> None:
    """Reproduce the paper: sweep Cases 1 to 6; Tables 3 and 4 beside the published values."""
    if out is not None:
        _deprecated("--out", "-o/--output")
        if output != api.PAPER_DIR:
            raise _fail(CdprError("give -o/--output once (--out is its old name)"))
        output = out
    try:
        with _written(output / "case*.h5"):  # the twelve result files
            result = api.paper(
                n,
                output,
                check=check,
                converge=converge,
                converged=converged,
                figures=figures,
                workers=workers,
                force=force,
                progress=lambda label: _Progress(label, quiet),
                note=_note,
                echo=typer.echo,
            )
    except CdprError as exc:
        raise _fail(exc) from None
    if check and result.failed:  # the verdict is on stdout, with the tables
        raise typer.Exit(1)


@app.command()
def plot(
    result: Annotated[Path, typer.Argument(help="Result file (HDF5) of `cdprstiff sweep`.", metavar="RESULT")],
    field: Annotated[
        str,
        typer.Option(
            "--field",
            metavar="FIELD",
            help="A field of the file (of every robot class): lambda_min, lambda_max, ratio, wcw, wfw, wfw_margin, "
            "wcw_margin; lambda_mid, rot, rot_min, rot_max, wcw_total, wfw_total where the class and grid have them; "
            "wfw_alpha (--wfw-method lp), tension, tension_feasible (--model full), unsolved. An unknown field's "
            "error lists the file's.",
        ),
    ] = "lambda_min",
    field_f: Annotated[str | None, typer.Option("-f", metavar="FIELD", hidden=True)] = None,
    output: Annotated[
        Path | None,
        typer.Option(
            "--output",
            "-o",
            metavar="FILE",
            help="Image file, .png, .pdf or .svg. Default: RESULT_FIELD.png beside it.",
        ),
    ] = None,
    robot: Annotated[bool, typer.Option("--robot/--no-robot", help="Draw the robot on top.")] = True,
    where: Annotated[
        str | None,
        typer.Option(
            "--slice",
            metavar="AXIS=VALUE",
            help="One slice: z=0.8 of a spatial grid, phi=deg(10) of an orientation sweep (the nearest grid "
            "value). Default: up to 6 slices side by side.",
        ),
    ] = None,
    cable: Annotated[
        int | None,
        typer.Option(
            "--cable",
            metavar="I",
            help="Cable I (1 ... n) of a per-cable field (tension), over the slices of a spatial grid. Default: one "
            "panel per cable, of a planar grid or of the one --slice of a spatial grid (give --cable or --slice).",
        ),
    ] = None,
    vmin: Annotated[float | None, typer.Option("--vmin", metavar="V", help="Lower end of the colour scale.")] = None,
    vmax: Annotated[float | None, typer.Option("--vmax", metavar="V", help="Upper end of the colour scale.")] = None,
    log: Annotated[bool, typer.Option("--log", help="A logarithmic colour scale (positive values only).")] = False,
    dpi: Annotated[
        int,
        typer.Option(
            "--dpi", metavar="DPI", callback=in_range(20, 1200), help="PNG pixels per inch (PDF and SVG are vector)."
        ),
    ] = 150,
    pose: Annotated[
        str | None,
        typer.Option(
            "--pose",
            metavar="X,Y[,Z]",
            help="Draw the robot at X,Y (a spatial robot at each slice's z) or X,Y,Z \\[m]. Default: the WCW grid "
            "point nearest each view's centre.",
        ),
    ] = None,
) -> None:
    """Draw a field of a result: stiffness over the WCW, or the workspaces, with the robot (z-slices of a 3-D grid)."""
    if field_f is not None:  # -f is --format in table and study
        _deprecated("plot -f", "--field")
        if field != "lambda_min":
            raise _fail(CdprError("give --field once (-f is its old short name)"))
        field = field_f
    kwargs = {"robot": robot, "where": where, "cable": cable, "vmin": vmin, "vmax": vmax, "log": log, "dpi": dpi}
    try:
        out = api.plot(result, field, output, pose=pose, **kwargs)
    except CdprError as exc:
        raise _fail(exc) from None
    with _written(out):
        typer.echo(str(out))


@app.command()
def show(
    robot: RobotArg,
    plot_file: Annotated[
        Path | None,
        typer.Option(
            "--plot",
            metavar="FILE",
            help="Also draw the robot into this image file (.png, .pdf, .svg); spatial robots in 3-D.",
        ),
    ] = None,
    pose: Annotated[
        str | None,
        typer.Option(
            "--pose",
            metavar="X,Y[,Z]",
            help="Draw P (the platform origin) at X,Y or X,Y,Z \\[m]. Default: a WCW pose near the grid centre.",
        ),
    ] = None,
    phi: Phi = None,
    orientation: Orientation = None,
    dpi: Annotated[
        int, typer.Option("--dpi", metavar="DPI", callback=in_range(20, 1200), help="PNG pixels per inch.")
    ] = 150,
) -> None:
    """Validate a robot file and print it: points, cable routes, material and tension data, grid."""
    try:
        text = api.show(robot, plot_file, pose=pose, phi=phi, orientation=orientation, dpi=dpi)
    except CdprError as exc:
        raise _fail(exc) from None
    with _written(plot_file):
        typer.echo(text)
        if plot_file is not None:
            typer.echo(f"drawn: {plot_file}")


# ignore_unknown_options: lets X and Y be negative (-0.5) without a `--` before them
@app.command(context_settings={"ignore_unknown_options": True})
def point(
    robot: RobotArg,
    x: Annotated[
        str,
        typer.Argument(
            help="x of P (of the platform origin for a rigid body) \\[m]; expressions such as 0.1*2 or cos(pi/4) work.",
            metavar="X",
        ),
    ],
    y: Annotated[str, typer.Argument(help="y \\[m].", metavar="Y")],
    z: Annotated[str | None, typer.Argument(help="z \\[m], spatial robots only.", metavar="Z")] = None,
    phi: Phi = None,
    orientation: Orientation = None,
    model: Annotated[
        str,
        typer.Option(
            "--model",
            metavar=Model.metavar(),
            help="Stiffness model: elastic (K = J^T D J) or full (plus the tension term).",
        ),
    ] = "elastic",
    as_json: Annotated[
        bool, typer.Option("--json", help="Print one JSON object (nan as null; eigenvectors as rows).")
    ] = False,
) -> None:
    """Everything at one pose: lengths, J, W, D, K, stiffness values and directions, WCW, WFW, margin."""

    def value(text: str | None, option: str) -> float | None:
        if text is None:
            return None
        try:
            return float(text)  # a number as typed (nan and inf too: refused as not finite)
        except ValueError:
            return api.expression(text, option)

    try:
        px, py, pz = value(x, "X"), value(y, "Y"), value(z, "Z")
        angle = value(phi, "--phi")
        angles = None if orientation is None else tuple(value(v, "--orientation") for v in orientation)
        result = api.point(robot, px, py, pz, phi=angle, orientation=angles, model=model)
    except CdprError as exc:
        raise _fail(exc) from None
    typer.echo(result.to_json() if as_json else result.to_text())


def _study_line(report: Path, result: dict) -> list[str]:
    """What a study that ran prints: its designs, its front and where the reference cases are."""
    places = [
        f"{name} not in the family ({why})"
        if found is None
        else f"{name} = design {found}, " + ("on the front" if front else f"dominated by design {by}")
        for name, found, front, by, why in result["cases"]
    ]
    lines = [
        f"{report}: {result['n_designs']} designs on {' x '.join(map(str, reversed(result['shape'])))} points, "
        f"{result['n_front']} on the Pareto front" + "".join(f"; {p}" for p in places)
    ]
    if "front_changes" in result:
        changed = result["front_changes"]
        listed = ", ".join(map(str, changed[:12])) + (" ..." if len(changed) > 12 else "")
        lines.append(
            f"converged statistics (rtol {result['converged_rtol']:g}): {result['n_front_converged']} on the "
            f"Pareto front; {len(changed)} front membership{'s' if len(changed) != 1 else ''} changed against "
            "the grid ranking" + (f" (designs {listed})" if changed else "")
        )
    lines.append(f"print the front with: cdprstiff study --report {report}")
    return lines


@app.command()
def study(
    study_file: Annotated[
        str | None,
        typer.Argument(
            help="Study file (YAML) naming a family of designs, or a bundled study: study_paper_family.",
            metavar="STUDY",
        ),
    ] = None,
    output: Annotated[
        Path | None,
        typer.Option(
            "--output", "-o", metavar="OUT.h5", help="Study result (HDF5). Default: results/studies/<name>.h5."
        ),
    ] = None,
    n: Annotated[int | None, _n("the study file's grid")] = None,
    workers: Workers = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler", metavar="ADDRESS", help="Sweep the designs on the dask.distributed cluster at this address."
        ),
    ] = None,
    report: Annotated[
        Path | None,
        typer.Option(
            "--report", metavar="OUT.h5", help="Print the Pareto front of this study result instead of running."
        ),
    ] = None,
    plot_file: Annotated[
        Path | None,
        typer.Option(
            "--plot", metavar="FILE", help="Also draw stiffness against coverage, front and cases (.png, .pdf, .svg)."
        ),
    ] = None,
    fmt: Annotated[
        str, typer.Option("--format", "-f", metavar=StudyFormat.metavar(), help="Format of the --report.")
    ] = "text",
    converged: Annotated[
        bool,
        typer.Option(
            "--converged",
            help="Also rank the designs by their converged statistics (cdprstiff integrate; planar families).",
        ),
    ] = False,
    rtol: Annotated[
        float, typer.Option("--rtol", metavar="R", help="Relative tolerance of --converged (in (0, 1)).")
    ] = 1e-3,
    quiet: Quiet = False,
) -> None:
    """Sweep every distinct design of a family; the Pareto front of stiffness against workspace."""
    show = None
    try:
        fmt = StudyFormat.parse(fmt, "--format")
        if (study_file is None) == (report is None):
            raise CdprError("give a study file to run, or --report OUT.h5 to print a finished study (not both)")
        if report is not None and ((output, n, workers, scheduler) != (None, None, None, None) or converged):
            raise CdprError("-o, --n, --workers, --scheduler and --converged are for running a study, not for --report")
        if converged and scheduler:
            raise CdprError("--converged runs on the local workers, not on --scheduler")
        result = text = None
        if study_file is None:
            text = api.study_report(report, str(fmt), plot=plot_file)
        else:
            spec = api.load_study(study_file)
            report = output if output is not None else Path("results") / "studies" / f"{spec.name}.h5"
            show = _Progress(f"study {spec.name}", quiet)
            conv = rtol if converged else None
            result = api.study_file(
                spec, report, n=n, workers=workers, scheduler=scheduler, progress=show, converged=conv
            )
            show.close()
            if plot_file is not None:
                api.study_report(report, plot=plot_file)
    except KeyboardInterrupt as exc:
        if show:
            show.close()
        typer.echo("interrupted: no study file was written", err=True)
        raise typer.Exit(getattr(exc, "exit_code", 130)) from None
    except CdprError as exc:
        if show:
            show.close()
        raise _fail(exc) from None
    with _written(report if result is not None else None, plot_file):
        if text is not None:
            typer.echo(text)
        elif not quiet:
            for line in _study_line(report, result):
                typer.echo(line)
        if plot_file is not None and not quiet:
            typer.echo(f"drawn: {plot_file}")


@app.command()
def integrate(
    robot: Annotated[
        str,
        typer.Argument(help="Robot file (YAML), or the name of a bundled robot such as case3.", metavar="ROBOT"),
    ],
    rtol: Annotated[
        float,
        typer.Option(
            "--rtol", metavar="RTOL", help="Relative tolerance of every statistic (error bar below rtol x value)."
        ),
    ] = 1e-3,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object (fractions, nan as null).")] = False,
    workers: Workers = None,
) -> None:
    """Converged statistics of Tables 3 and 4 over the grid's box, each as value +- error."""
    try:
        model = api.load_robot(robot)
        result = api.integrate(model, rtol, workers=workers)
    except CdprError as exc:
        raise _fail(exc) from None
    typer.echo(api.integration_text(model.name, result, as_json=as_json))


def run() -> None:
    """Console-script entry point: Ctrl-C and SIGTERM stop a sweep in order (exit codes 130
    and 143, the finished chunks kept)."""
    api.install_signal_handlers()
    sys.unraisablehook = _unraisable
    try:
        app()
    except KeyboardInterrupt as exc:  # while typer builds the command, before click runs it
        sys.stderr.write("interrupted: nothing was written\n")
        sys.exit(getattr(exc, "exit_code", 130))
