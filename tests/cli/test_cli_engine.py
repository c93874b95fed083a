"""--engine, --scheduler, --workers, --chunk: bad values and combinations exit 2 naming the
option and the rule, before any work."""

from __future__ import annotations

import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

from aeroguide.cli import app

SWEEP = ["sweep", "--axis", "human.b_h=10,20"]


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        ([*SWEEP, "--engine", "ray"], ("--engine='ray'", "local, dask")),
        ([*SWEEP, "--scheduler", "tcp://h:1"], ("--scheduler", "only with --engine dask")),
        ([*SWEEP, "--workers", "2"], ("--workers", "only with --engine dask")),
        ([*SWEEP, "--engine", "dask", "--workers", "0"], ("--workers=0", "positive integer")),
        ([*SWEEP, "--chunk", "0"], ("--chunk=0", "positive integer")),
        (
            [*SWEEP, "--engine", "dask", "--scheduler", "tcp://h:1", "--workers", "2"],
            ("--workers=2", "--scheduler"),
        ),
        (["reproduce", "--engine", "dask"], ("only with --subjects",)),
    ],
)
def test_bad_engine_options_exit_2(args, needles):
    res = CliRunner().invoke(app, args)
    assert_bad_input(res, *needles)
