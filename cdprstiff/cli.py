"""The command line: parse, call, print, exit code. No numerics here."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from glob import glob
from pathlib import Path
from typing import Annotated

import typer
from typer.core import TyperArgument, TyperCommand, TyperGroup, TyperOption

try:  # typer >= 0.20 carries its own click
    from typer._click.exceptions import ClickException, NoArgsIsHelpError, UsageError
except ImportError:  # pragma: no cover
    from click.exceptions import ClickException, NoArgsIsHelpError, UsageError

from . import __version__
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
from .progress import Progress as _Progress
from .run import interrupt
from .views.paper import DEFAULT_N as PAPER_N

# ---------------------------------------------------------------- help without typer's type names


class _HelpOption(TyperOption):
    """An option whose help shows its METAVAR, or its choices ``[a|b]``, or nothing for a
    flag: not typer's ``<int range> [x>=2]``, ``<str>`` or ``<bool>``."""

    def display_type_rich(self, ctx):
        if self.metavar is not None:
            return self.metavar
        if self.is_flag or self.count:
            return None
        desc = self.type_descriptor
        if desc.is_choice and desc.choices:
            return "[" + "|".join(str(getattr(c, "value", c)) for c in desc.choices) + "]"
        return (self.name or "value").upper()

    def _get_number_range_help_str(self):
        return None  # the help text says the bounds in words


class _HelpArgument(TyperArgument):
    """An argument shown by its name in capitals (``ROBOT``, ``[FILES]...``), without its type."""

    @property
    def display_name_raw(self) -> str:
        return self.metavar or (self.name or "arg").upper()

    def _shown(self) -> str:
        return self.display_name_raw

    def display_type_rich(self, ctx):
        return None

    def _rich_display_name(self) -> str:
        return self._shown() + ("..." if self.nargs != 1 and not self.metavar else "")

    def _usage_display_name(self) -> str:
        name = self._shown() if self.required else f"[{self._shown()}]"
        return name + ("..." if self.nargs != 1 else "")


def _plain_param(param) -> None:
    if type(param) is TyperOption:
        param.__class__ = _HelpOption
    elif type(param) is TyperArgument:
        param.__class__ = _HelpArgument


class _HelpCommand(TyperCommand):
    """A command whose parameters, and help option, have the help display above."""

    def get_help_option(self, ctx):
        option = super().get_help_option(ctx)
        _plain_param(option)
        return option


def _plain_help(command) -> None:
    """Give ``command`` and its parameters the help display above."""
    if type(command) is TyperCommand:
        command.__class__ = _HelpCommand
    for param in getattr(command, "params", ()):
        _plain_param(param)


class _Stopped(Exception):
    """A KeyboardInterrupt (``interrupt.Interrupted``) that came while click parsed the command
    line, carried past typer (which turns it into a silent exit code 130)."""

    def __init__(self, interrupt: KeyboardInterrupt):
        super().__init__(str(interrupt))
        self.interrupt = interrupt


class _OneLineErrors(TyperGroup):
    """Usage errors (a value out of range, an unknown option) as one ``error:`` line with
    exit code 2, like every other error, instead of click's boxed panel; and help texts that
    show METAVARs and choices, not typer's type names (``-h`` works too)."""

    def get_command(self, ctx, cmd_name):
        command = super().get_command(ctx, cmd_name)
        _plain_help(command)
        return command

    def get_help_option(self, ctx):
        option = super().get_help_option(ctx)
        _plain_param(option)
        return option

    def get_params(self, ctx):
        _plain_help(self)
        return super().get_params(ctx)

    def make_context(self, *args, **kwargs):
        try:
            return super().make_context(*args, **kwargs)
        except KeyboardInterrupt as exc:  # typer would make it a silent exit code 130
            raise _Stopped(exc) from None

    def main(self, *args, standalone_mode: bool = True, **kwargs):
        try:
            code = super().main(*args, standalone_mode=False, **kwargs)
        except _Stopped as exc:  # a Ctrl-C or SIGTERM while the command line was parsed
            typer.echo("interrupted: nothing was written", err=True)
            code = getattr(exc.interrupt, "exit_code", 130)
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
        except typer.Abort as exc:
            stop = exc.__cause__ or exc.__context__  # click turns a Ctrl-C or SIGTERM into Abort
            if not isinstance(stop, KeyboardInterrupt):
                code = 1
            else:  # it came while the command line was parsed: nothing was written
                typer.echo(f"interrupted: {getattr(stop, 'note', '') or 'nothing was written'}", err=True)
                code = getattr(stop, "exit_code", 130)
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


WORKERS_HELP = (
    f"Worker processes (default: all cores; 1 runs in-process; at most {MAX_WORKERS_PER_CORE} per core, and no more "
    "than the chunks to compute)."
)

app = typer.Typer(
    name="cdprstiff",
    help="Stiffness and workspace sweeps of cable-driven parallel robots (planar and spatial, point masses and "
    "rigid platforms) with pulley differentials.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    cls=_OneLineErrors,
    context_settings={"help_option_names": ["-h", "--help"]},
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


def _note(message: str) -> None:
    typer.echo(f"note: {message}", err=True)


_CHOICES = {"wfw": WfwMethod.metavar(), "model": Model.metavar()}


@app.command()
def sweep(
    robot: Annotated[
        str, typer.Argument(help="Robot file (YAML), or the name of a bundled robot such as case1.", metavar="ROBOT")
    ],
    output: Annotated[
        Path | None,
        typer.Option("--output", "-o", metavar="OUT.h5", help="Result file (HDF5). Default: results/<name>.h5."),
    ] = None,
    n: Annotated[
        int | None,
        typer.Option(
            "--n", metavar="N", help="Grid points per axis (at least 2), overriding the robot file's grid.", min=2
        ),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(
            "--workers",
            "-w",
            metavar="W",
            help=WORKERS_HELP,
            min=1,
        ),
    ] = None,
    chunk_size: Annotated[
        int | None,
        typer.Option(
            "--chunk-size",
            metavar="C",
            help="Grid points per parallel task, rounded to whole rows (default: chosen from the work per point "
            "and the workers, at most 65536; 2048 where each point solves an LP or QP).",
            min=1,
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
            metavar=_CHOICES["wfw"],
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
            metavar=_CHOICES["model"],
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
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display and no summary.")] = False,
) -> None:
    """Sweep a robot's grid: stiffness eigenvalues, WCW, WFW and capacity margin, to HDF5."""
    from . import api
    from .views.report import solver_note, summary_line  # now: nothing is imported once workers run

    show = None
    out: Path | None = None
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
        with _written(out):
            typer.echo(f"{out}: {summary_line(summary)}")
            if "n_mean" in summary:
                typer.echo(solver_note(summary))


@app.command()
def table(
    files: Annotated[
        list[Path] | None, typer.Argument(help="Result files (default: results/*.h5).", metavar="FILES")
    ] = None,
    fmt: Annotated[
        str, typer.Option("--format", "-f", metavar=TableFormat.metavar(), help="The table's format.")
    ] = "text",
) -> None:
    """Print the paper's Table 3 (mean min, max, ratio over the WCW) and Table 4 (coverage)."""
    from . import api

    try:
        fmt = TableFormat.parse(fmt, "--format")
        paths = list(files) if files else [Path(p) for p in sorted(glob("results/*.h5"))]
        if not paths:
            raise CdprError("no result files given and results/*.h5 matches nothing; run `cdprstiff sweep` first")
        text = api.table(paths, fmt)
    except CdprError as exc:
        raise _fail(exc) from None
    typer.echo(text)


PAPER_DIR = Path("results") / "paper"


@app.command()
def paper(
    n: Annotated[
        int, typer.Option("--n", metavar="N", help="Grid points per axis for the six sweeps (at least 2).", min=2)
    ] = PAPER_N,
    out: Annotated[
        Path,
        typer.Option(
            "--out",
            metavar="DIR",
            help="Directory for the result files case1.h5 ... case6.h5, case1_full.h5 ... case6_full.h5 "
            "(and the figures).",
        ),
    ] = PAPER_DIR,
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
        int | None,
        typer.Option(
            "--workers",
            "-w",
            metavar="W",
            help=f"Worker processes (default: all cores; at most {MAX_WORKERS_PER_CORE} per core).",
            min=1,
        ),
    ] = None,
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
    from . import api
    from .run.sweep import default_workers
    from .views import paper as reproduce

    nworkers = workers or default_workers()
    hint = "give another directory with --out"
    try:
        if out.exists() and not out.is_dir():
            raise CdprError(f"{out}: --out names the directory for the result files, and this is not one; {hint}")
        robots = {case: api.load_robot(case) for case in reproduce.CASES}
        summaries, full = {}, {}
        runs = ((summaries, "", "", Model.ELASTIC), (full, " (full model)", "_full", Model.FULL))
        for models, label, suffix, model in runs:
            options = SweepOptions(model=model, workers=nworkers)
            for case, robot in robots.items():
                show = _Progress(f"sweep {case}{label}", quiet)
                try:
                    models[case] = api.sweep_file(
                        robot,
                        out / f"{case}{suffix}.h5",
                        options,
                        n=n,
                        force=force,
                        progress=show,
                        note=_note,
                        output_hint=hint,
                    )
                finally:
                    show.close()
    except CdprError as exc:
        raise _fail(exc) from None
    cells = reproduce.compare(summaries)
    with _written(out / "case*.h5"):  # the twelve result files
        typer.echo(reproduce.render_comparison(cells, n, check=check))
        typer.echo("")
        typer.echo(reproduce.render_models(summaries, full, n))
        typer.echo("")
        typer.echo(reproduce.NOTES)
        if converged:
            typer.echo("")
            typer.echo(reproduce.render_converged(summaries, reproduce.converged(robots), n))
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
            # on stdout, with the tables: `make paper-check` saves both in results/paper-tables.txt
            failed = [c for c in cells if not c.ok]
            typer.echo("")
            if failed:
                typer.echo(
                    f"check failed: {len(failed)} of {len(cells)} values outside their tolerance: "
                    + ", ".join(f"{c.case} {reproduce.LABELS[c.key]}" for c in failed)
                )
                raise typer.Exit(1)
            typer.echo(f"check passed: all {len(cells)} values within their tolerance")


@app.command()
def plot(
    result: Annotated[Path, typer.Argument(help="Result file (HDF5) of `cdprstiff sweep`.")],
    field: Annotated[
        str,
        typer.Option(
            "--field",
            "-f",
            help="A field of the file (of every robot class): lambda_min, lambda_max, ratio, wcw, wfw, wfw_margin, "
            "wcw_margin; lambda_mid, rot, rot_min, rot_max, wcw_total, wfw_total where the class and grid have them; "
            "wfw_alpha (--wfw-method lp), tension, tension_feasible (--model full), unsolved. An unknown field's "
            "error lists the file's.",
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
        int | None,
        typer.Option(
            "--cable",
            help="Cable I (1 ... n) of a per-cable field (tension), over the slices of a spatial grid. Default: one "
            "panel per cable, of a planar grid or of the one --slice of a spatial grid (give --cable or --slice).",
        ),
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
    with _written(out):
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
    with _written(plot_file):
        typer.echo(format_robot(describe_robot(model)))
        if plot_file is not None:
            typer.echo(f"drawn: {plot_file}")


# ignore_unknown_options: lets X and Y be negative (-0.5) without a `--` before them
@app.command(context_settings={"ignore_unknown_options": True})
def point(
    robot: Annotated[
        str, typer.Argument(help="Robot file (YAML), or the name of a bundled robot such as case1.", metavar="ROBOT")
    ],
    x: Annotated[
        str,
        typer.Argument(
            help="x of P (of the platform origin for a rigid body) [m]; expressions such as 0.1*2 or cos(pi/4) work.",
            metavar="X",
        ),
    ],
    y: Annotated[str, typer.Argument(help="y [m].", metavar="Y")],
    z: Annotated[str | None, typer.Argument(help="z [m], spatial robots only.", metavar="Z")] = None,
    phi: Annotated[
        str | None,
        typer.Option(
            "--phi", metavar="PHI", help="Orientation of a planar rigid body [rad]; expressions such as deg(10) work."
        ),
    ] = None,
    orientation: Annotated[
        tuple[str, str, str] | None,
        typer.Option(
            "--orientation",
            metavar="ROLL PITCH YAW",
            help="Roll, pitch and yaw of a spatial rigid body [rad], R = Rz(yaw) Ry(pitch) Rx(roll).",
        ),
    ] = None,
    model: Annotated[
        str,
        typer.Option(
            "--model",
            metavar=_CHOICES["model"],
            help="Stiffness model: elastic (K = J^T D J) or full (plus the tension term).",
        ),
    ] = "elastic",
    as_json: Annotated[
        bool, typer.Option("--json", help="Print one JSON object (nan as null; eigenvectors as rows).")
    ] = False,
) -> None:
    """Everything at one pose: lengths, J, W, D, K, stiffness values and directions, WCW, WFW, margin."""
    from . import api
    from .robot.expr import ExpressionError, evaluate

    def value(text: str | None, name: str) -> float | None:
        if text is None:
            return None
        try:
            return float(text)  # a number as typed (nan and inf too: refused below as not finite)
        except ValueError:
            pass
        try:
            return evaluate(text)
        except ExpressionError as exc:
            raise CdprError(f"{name}: {exc}") from None

    try:
        px, py, pz = value(x, "X"), value(y, "Y"), value(z, "Z")
        angle = value(phi, "--phi")
        angles = None if orientation is None else tuple(value(v, "--orientation") for v in orientation)
        result = api.point(robot, px, py, pz, phi=angle, orientation=angles, model=model)
    except CdprError as exc:
        raise _fail(exc) from None
    typer.echo(result.to_json() if as_json else result.to_text())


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
    n: Annotated[
        int | None,
        typer.Option(
            "--n", metavar="N", help="Grid points per axis (at least 2), overriding the study file's grid.", min=2
        ),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(
            "--workers",
            "-w",
            metavar="W",
            help=WORKERS_HELP,
            min=1,
        ),
    ] = None,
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
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display and no summary.")] = False,
) -> None:
    """Sweep every distinct design of a family; the Pareto front of stiffness against workspace."""
    from .run.store import read_study
    from .views.report import render_study

    show = None
    try:
        fmt = StudyFormat.parse(fmt, "--format")
        if (study_file is None) == (report is None):
            raise CdprError("give a study file to run, or --report OUT.h5 to print a finished study (not both)")
        if report is not None and ((output, n, workers, scheduler) != (None, None, None, None) or converged):
            raise CdprError("-o, --n, --workers, --scheduler and --converged are for running a study, not for --report")
        if converged and scheduler:
            raise CdprError("--converged runs on the local workers, not on --scheduler")
        result = None
        if study_file is not None:
            from . import api

            spec = api.load_study(study_file)
            report = output if output is not None else Path("results") / "studies" / f"{spec.name}.h5"
            show = _Progress(f"study {spec.name}", quiet)
            conv = rtol if converged else None
            result = api.study_file(
                spec, report, n=n, workers=workers, scheduler=scheduler, progress=show, converged=conv
            )
            show.close()
        data = read_study(report) if result is None or plot_file is not None else None
        if plot_file is not None:
            from .views.study_figure import plot_study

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
    with _written(report if result is not None else None, plot_file):
        if result is None:
            typer.echo(render_study(data, str(fmt)))
        elif not quiet:
            places = [
                f"{name} not in the family ({why})"
                if found is None
                else f"{name} = design {found}, " + ("on the front" if front else f"dominated by design {by}")
                for name, found, front, by, why in result["cases"]
            ]
            typer.echo(
                f"{report}: {result['n_designs']} designs on {' x '.join(map(str, reversed(result['shape'])))} points, "
                f"{result['n_front']} on the Pareto front" + "".join(f"; {p}" for p in places)
            )
            if "front_changes" in result:
                changed = result["front_changes"]
                listed = ", ".join(map(str, changed[:12])) + (" ..." if len(changed) > 12 else "")
                typer.echo(
                    f"converged statistics (rtol {result['converged_rtol']:g}): {result['n_front_converged']} on the "
                    f"Pareto front; {len(changed)} front membership{'s' if len(changed) != 1 else ''} changed against "
                    "the grid ranking" + (f" (designs {listed})" if changed else "")
                )
            typer.echo(f"print the front with: cdprstiff study --report {report}")
        if plot_file is not None and not quiet:
            typer.echo(f"drawn: {plot_file}")


def run() -> None:
    """Console-script entry point: Ctrl-C and SIGTERM stop a sweep in order (exit codes 130
    and 143, the finished chunks kept)."""
    interrupt.install()
    sys.unraisablehook = _unraisable
    try:
        app()
    except KeyboardInterrupt as exc:  # while typer builds the command, before click runs it
        sys.stderr.write("interrupted: nothing was written\n")
        sys.exit(getattr(exc, "exit_code", 130))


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
