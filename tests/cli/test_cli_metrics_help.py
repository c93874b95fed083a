"""`--help` lists the metrics a command reports, with the units of the metrics table."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from aeroguide.cli import app
from aeroguide.metrics_table import METRICS, STEADY


@pytest.mark.parametrize(
    ("command", "names"),
    [("simulate", tuple(METRICS)), ("evaluate", (*STEADY, "stop_and_go_cycles"))],
)
def test_help_lists_each_metric_with_its_unit(command, names):
    res = CliRunner().invoke(app, [command, "-h"], env={"COLUMNS": "200"})
    assert res.exit_code == 0
    text = " ".join(res.stdout.split())
    for name in names:
        m = METRICS[name]
        assert f"{name} ({m.unit}) {m.short}" in text, name
    if command == "evaluate":
        assert "tracking_error_mean" not in text  # not a bag metric
