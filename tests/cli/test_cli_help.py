"""cli_help: the help texts show METAVARs and choices (no typer type names), -h works as --help,
and a wrong choice is still one ``error:`` line."""

from __future__ import annotations

import pytest
from helpers import assert_one_error_line, invoke
from typer.testing import CliRunner

from cdprstiff import cli

COMMANDS = ("sweep", "table", "paper", "plot", "show", "point", "study")


def _help(*args):
    result = CliRunner().invoke(cli.app, [*args], env={"COLUMNS": "200", "TERM": "dumb"})
    assert result.exit_code == 0, result.output
    return result.output


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_help_shows_no_typer_types_and_h_works(command):
    args = [command] if command else []
    text = _help(*args, "--help")
    assert _help(*args, "-h") == text
    for leak in ("<bool>", "<str>", "<int", "<float", "<path>", "<list[", "range>", "[x>=", "{robot}", "{"):
        assert leak not in text, (leak, text)


def test_help_shows_the_choices_and_the_partial_files_name():
    sweep_help = _help("sweep", "-h")
    for choices in ("[local|dask]", "[exact|lp]", "[elastic|full]", "[lzf|gzip]"):
        assert choices in sweep_help
    assert "OUT.h5.partial" in sweep_help
    assert "ROBOT" in sweep_help
    assert "[text|markdown|csv|json|latex]" in _help("table", "-h")
    assert "[text|markdown|csv|json]" in _help("study", "-h")
    assert "[elastic|full]" in _help("point", "-h")


def test_a_wrong_choice_is_still_one_line():
    for args, message in (
        (["sweep", "case1", "--executor", "ray"], "--executor: unknown executor 'ray'; choose one of local, dask"),
        (["sweep", "case1", "--compress", "zip"], "--compress: unknown compression 'zip'; choose one of lzf, gzip"),
        (["table", "--format", "xml"], "--format: unknown format 'xml'"),
        (["study", "study_paper_family", "--format", "xml"], "--format: unknown format 'xml'"),
    ):
        result = invoke(*args)
        assert_one_error_line(result)
        assert message in result.output
