"""How the typer app of the CLI shows its help and its errors.

Help texts show METAVARs and choices (every option of ``cli.py`` names its METAVAR), not
typer's type names (``<int>``, ``<bool>``, ``{ROBOT}``); ``-h`` works as ``--help``. A usage
error (a value out of range, an unknown option) is one ``error:`` line with exit code 2, like
every other error, not click's boxed panel. A Ctrl-C or SIGTERM while click parses the command
line is one ``interrupted:`` line.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

import typer
from typer.core import TyperArgument, TyperCommand, TyperGroup

try:  # typer >= 0.20 carries its own click, whose exceptions are typer.TyperException's
    ClickError: type[Exception] = typer.TyperException
except AttributeError:  # pragma: no cover (older typer raises click's own)
    from click.exceptions import ClickException as ClickError


def in_range(least: int, most: int | None = None) -> Callable[[int | None], int | None]:
    """A callback that refuses a number outside [least, most] with typer's own message, as its
    ``min=`` and ``max=`` do (whose ``[x>=2]`` the help does not show: it says the bounds in words)."""

    def check(value: int | None) -> int | None:
        if value is not None and value < least:
            raise typer.BadParameter(f"Input should be greater than or equal to {least}")
        if value is not None and most is not None and value > most:
            raise typer.BadParameter(f"Input should be less than or equal to {most}")
        return value

    return check


class _Argument(TyperArgument):
    """An argument shown by its METAVAR (``ROBOT``, ``[FILES]...``), without its type."""

    def display_type_rich(self, ctx):
        return None

    def get_usage_pieces(self, ctx) -> list[str]:
        name = self.display_name_raw if self.required else f"[{self.display_name_raw}]"
        return [name + ("..." if self.nargs != 1 else "")]


def _plain(params: list) -> list:
    """``params`` shown without typer's type names: flags (``--quiet``, ``--help``) with no
    METAVAR, arguments by theirs."""
    for param in params:
        if type(param) is TyperArgument:
            param.__class__ = _Argument
        elif getattr(param, "is_flag", False) and param.metavar is None:
            param.metavar = ""
    return params


class Command(TyperCommand):
    """A command whose parameters have the help display above."""

    def get_params(self, ctx):
        return _plain(super().get_params(ctx))


class _Stopped(Exception):
    """A KeyboardInterrupt (``interrupt.Interrupted``) that came while click parsed the command
    line, carried past typer (which turns it into a silent exit code 130)."""

    def __init__(self, interrupt: KeyboardInterrupt):
        super().__init__(str(interrupt))
        self.interrupt = interrupt


def _interrupted(exc: BaseException, default: str) -> int:
    typer.echo(f"interrupted: {getattr(exc, 'note', '') or default}", err=True)
    return getattr(exc, "exit_code", 130)


class Group(TyperGroup):
    """The app: one-line usage errors, interrupts as one line, and the help display above."""

    def get_params(self, ctx):
        return _plain(super().get_params(ctx))

    def make_context(self, *args, **kwargs):
        try:
            return super().make_context(*args, **kwargs)
        except KeyboardInterrupt as exc:  # typer would make it a silent exit code 130
            raise _Stopped(exc) from None

    def main(self, *args, standalone_mode: bool = True, **kwargs):
        try:
            code = super().main(*args, standalone_mode=False, **kwargs)
        except _Stopped as exc:  # a Ctrl-C or SIGTERM while the command line was parsed
            code = _interrupted(exc.interrupt, "nothing was written")
        except ClickError as exc:
            ctx = getattr(exc, "ctx", None)  # a usage error knows its command
            where = f" (see {ctx.command_path} --help)" if ctx is not None else ""
            typer.echo(f"error: {exc.format_message()}{where}", err=True)
            code = exc.exit_code
        except typer.Abort as exc:
            stop = exc.__cause__ or exc.__context__  # click turns a Ctrl-C or SIGTERM into Abort
            if not isinstance(stop, KeyboardInterrupt):
                code = 1
            else:  # it came while the command line was parsed: nothing was written
                code = _interrupted(stop, "nothing was written")
        if not standalone_mode:
            return code
        sys.exit(code if isinstance(code, int) else 0)

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt as exc:  # one the command did not handle itself
            raise typer.Exit(_interrupted(exc, "stopped")) from None
        except RuntimeError as exc:
            # Python 3.11 wraps an exception raised while a class body is set up (a Ctrl-C
            # during an import) in a RuntimeError: it is still an interrupt
            cause = exc.__cause__
            if not isinstance(cause, KeyboardInterrupt):
                raise
            raise typer.Exit(_interrupted(cause, "stopped")) from None


class App(typer.Typer):
    """A typer app of ``Group`` whose commands are ``Command``s."""

    def __init__(self, **kwargs):
        super().__init__(cls=Group, **kwargs)

    def command(self, *args, **kwargs):
        kwargs.setdefault("cls", Command)
        return super().command(*args, **kwargs)


def no_command(ctx: typer.Context) -> None:
    """``cdprstiff`` without a command: the help, and exit code 2 (as click's no_args_is_help)."""
    text = ctx.get_help()  # rich prints it and returns ""
    if text:
        typer.echo(text)
    raise typer.Exit(2)
