"""Messages in the user's language: option and key names the user can type, the closest
valid key for a misspelt one, never raw library text; ``reproduce --show-config``."""

from __future__ import annotations

import tomllib

import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

from aeroguide.cli import app
from aeroguide.experiments.reproduce import ReproduceConfig

RAW = ("Extra inputs are not permitted", "Input should be", "Value error", "pydantic")


def run(*args: str):
    return CliRunner().invoke(app, list(args))


def assert_plain(res, *needles: str):
    assert_bad_input(res, *needles)
    for raw in RAW:
        assert raw not in res.stderr, res.stderr


@pytest.mark.parametrize(
    ("item", "line"),
    [
        ("human.b_h=20", "human.b_h: value=20: unknown key; did you mean scenario.human.b_h?"),
        ("duraton=90", "duraton: value=90: unknown key; did you mean duration?"),
        ("realism.tracking.mod=ideal", "did you mean realism.tracking.mode?"),
        ("realism.tracking.mode=x", "realism.tracking.mode: value='x': must be one of"),
        ("population.tau_keep=-1", "population.tau_keep: value=-1: must be > 0"),
        ("scenario.human.b_h=soft", "scenario.human.b_h: value='soft': must be a number"),
        ("speeds=[0.1]", "b_a_gamma_h: value=[180,100,60]: must have one entry per speed"),
        ("duration", "--set 'duration': expected KEY=VALUE (e.g. --set "),
    ],
)
def test_reproduce_set_faults_name_the_key_and_the_closest_valid_one(item, line):
    assert_plain(run("reproduce", "--set", item), line, "--show-config")


def test_reproduce_show_config_is_toml_of_the_settings_with_set_applied():
    res = run("reproduce", "--show-config", "--set", "duration=90", "--seed", "7")
    assert res.exit_code == 0, res.stderr
    data = tomllib.loads(res.stdout)
    expected = ReproduceConfig().with_updates({"duration": 90.0, "seed": 7})
    assert ReproduceConfig.model_validate(data) == expected
    assert data["scenario"]["human"]["m_h"] == 70.0
    # every settable key is listed, each after its description
    line = "# run length [s] (assumption: the subjects' pace settles before the window)"
    assert f"{line}\nduration = 90.0" in res.stdout


@pytest.mark.parametrize(
    ("item", "line"),
    [
        ("timeouts.wrench", "--node-set 'timeouts.wrench': expected KEY=VALUE "
                            "(e.g. --node-set timeouts.wrench=0.1)"),
        ("timeouts.wrenc=0.1", "timeouts.wrenc: value=0.1: unknown key; did you mean "
                               "timeouts.wrench?"),
        ("wrench=0.1", "wrench: value=0.1: unknown key; did you mean timeouts.wrench?"),
        ("rate_hz=-3", "rate_hz: value=-3: must be > 0"),
        ("timeouts=3", "timeouts: value=3: must be a table"),
        ("estimator.order=20", "estimator.order: value=20: must be < window = 15"),
        ("velocity_source=kalman", "velocity_source: value='kalman': was replaced: use "
                                   "estimator.method = 'kalman'"),
        ("estimator.method=fd", "estimator.method: value='fd': was renamed: use method = "
                                "'finite_difference'"),
        ("estimator.tau=0.1", "estimator.tau: value=0.1: unknown key for method = 'savgol' "
                              "(its keys: window, order, gap_tol)"),
    ],
)  # fmt: skip
def test_node_set_faults_talk_about_node_keys(item, line):
    res = run("node", "--node-set", item)
    assert_plain(res, "invalid node settings (--node-set, --rate)", line)
    assert "human." not in res.stderr


def test_scenario_keys_get_the_closest_valid_key():
    assert_plain(
        run("simulate", "--set", "human.b_hh=3", "--set", "durationn=3"),
        "human.b_hh: value=3: unknown key; did you mean human.b_h?",
        "durationn: value=3: unknown key; did you mean sim.duration?",
    )


def test_plant_options_are_named_as_typed():
    assert_plain(run("plant", "--tracking", "foo"), "--tracking = 'foo'")
    assert_plain(run("plant", "--wrench-rate", "333"), "must divide --wrench-rate = 333")


def test_a_value_after_a_flag_gets_a_hint():
    assert_plain(run("simulate", "--json", "true"), "true: no such file", "take no value")
