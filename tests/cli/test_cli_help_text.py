"""Help and usage texts as a new user reads them (80 columns)."""

from __future__ import annotations

import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

from aeroguide.cli import app


def run(*args: str):
    return CliRunner().invoke(app, list(args), env={"COLUMNS": "80"})


def test_simulate_help_names_the_extra_and_keeps_the_unit():
    text = " ".join(run("simulate", "-h").stdout.replace("│", " ").split())
    assert "--until-settled may use, in seconds (default 600)" in text
    assert "(.mp4 too with the video extra)" in text and "imageio-ffmpeg" not in text


def test_required_argument_shows_bare_in_the_usage_line():
    usage = next(ln for ln in run("evaluate", "-h").stdout.splitlines() if "Usage:" in ln)
    assert usage.split() == ["Usage:", "aeroguide", "evaluate", "[OPTIONS]", "BAG"]


@pytest.mark.parametrize("args", [["--json", "true"], ["--no-animation", "yes"]])
def test_a_value_after_a_flag_of_reproduce_gets_the_hint(args):
    res = run("reproduce", *args)
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert "(flags such as --json take no value)" in " ".join(res.stderr.split())


def test_an_extra_argument_that_is_no_flag_value_gets_no_hint():
    res = run("reproduce", "--seed", "1", "2")
    assert res.exit_code == 2 and "take no value" not in res.stderr


def test_simulate_gives_the_same_hint():
    assert_bad_input(run("simulate", "--json", "true"), "(flags such as --json take no value)")
