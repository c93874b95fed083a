"""``aeroguide sweep``: the table and JSON of a grid, its files, and bad input."""

from __future__ import annotations

import json

import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

from aeroguide.cli import app
from aeroguide.experiments.sweep import FORMAT

SHORT = ["--set", "sim.duration=3"]


def run(*args: str):
    return CliRunner().invoke(app, ["sweep", *args])


def test_json_has_one_row_per_member_in_grid_order():
    res = run(*SHORT, "--axis", "human.b_h=20:40:3", "-a", "controller.law=gamma,gamma_h", "--json")
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["format"] == FORMAT and doc["members"] == 6 and doc["unstable_members"] == 0
    keys = [(r["human.b_h"], r["controller.law"]) for r in doc["rows"]]
    assert keys == [(b, law) for b in (20.0, 30.0, 40.0) for law in ("gamma", "gamma_h")]
    assert doc["base_scenario"]["sim"]["duration"] == 3.0
    assert doc["outputs"] == {}


def test_table_and_files(tmp_path):
    out = tmp_path / "sw"
    res = run(*SHORT, "-a", "robot.b_a=[13, 20]", "--out", str(out))
    assert res.exit_code == 0, res.stderr
    assert "2 members (0 not certified stable)" in res.stdout
    assert "results written to" in res.stdout
    assert (out / "sweep.csv").read_text().count("\n") == 3  # header + 2 rows
    assert json.loads((out / "sweep.json").read_text())["axes"] == {"robot.b_a": [13, 20]}


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        ((), ["--axis"]),  # the option is required
        (("-a", "human.b_h"), ["--axis 'human.b_h': expected KEY=VALUE"]),
        (("-a", "human.b_h=1:2:0"), ["COUNT must be in 1..1000000"]),
        (("-a", "human.b_h=1,2", "-a", "human.b_h=3"), ["human.b_h is already an axis"]),
        (("-a", "human.b_h=[20, -1]"), ["invalid sweep member", "human.b_h"]),
        (("-a", "humn.b_h=1"), ["invalid sweep member", "humn"]),
        (
            ("-a", "controller.law=gamma_h", "-a", "robot.b_a=[13, 150]"),
            ["1 of 2 members fail", "robot.b_a=150", "--allow-unstable"],
        ),
        (("--set", "human.m_h=-1", "-a", "human.b_h=1"), ["human.m_h"]),
    ],
)
def test_bad_input_exits_2_naming_the_fault(args, needles):
    assert_bad_input(run(*SHORT, *args), *needles)


def test_plot_is_written_with_the_other_files(tmp_path):
    out = tmp_path / "sw"
    res = run(*SHORT, "-a", "robot.b_a=[13, 20]", "--out", str(out), "--plot", "human_speed_mean")
    assert res.exit_code == 0, res.stderr
    assert sorted(p.name for p in out.iterdir()) == ["sweep.csv", "sweep.json", "sweep.png"]
    assert (out / "sweep.png").read_bytes()[:4] == b"\x89PNG"


def test_a_plot_that_cannot_be_drawn_writes_nothing(tmp_path):
    out = tmp_path / "sw"
    law = ["-a", "controller.law=gamma,gamma_h", "--out", str(out)]  # no numeric axis
    bad = run(*SHORT, *law, "--plot", "slack_fraction")
    assert_bad_input(bad, "--plot slack_fraction", "needs one or two numeric axes")
    assert not out.exists() or not list(out.iterdir())
    assert_bad_input(run(*SHORT, "-a", "human.b_h=20", "--plot", "slack_fraction"), "needs --out")


UNSETTLED = ["-a", "robot.b_a=[13, 100]", "--set", "controller.law=gamma_h",
             "--set", "reference.p_h=[100, 0, 0]"]  # fmt: skip


def test_an_unsettled_member_is_marked_and_warned_about():
    # issue #8: at b_A = 100 kg/s the Γ_H run ends mid-transient (2.45 N against 3 N)
    res = run(*UNSETTLED)
    assert res.exit_code == 0, res.stderr
    lines = res.stdout.splitlines()
    settled = next(line for line in lines if line.startswith("│ 13.0"))
    drifting = next(line for line in lines if line.startswith("│ 100.0"))
    assert "*" not in settled and "2.449* / 3" in drifting
    assert "* still drifting in the window" in res.stdout
    warned = [w for w in res.stderr.splitlines() if w.startswith("aeroguide: warning: unsettled:")]
    assert len(warned) == 1 and "1 of 2 members" in warned[0]
    assert "member 1 (robot.b_a=100.0): cable_force_planar_mean" in warned[0]
    doc = json.loads(run(*UNSETTLED, "--json").stdout)
    assert [w.split(" members")[0] for w in doc["warnings"]] == ["unsettled: 1 of 2"]
    assert [r["settled"] for r in doc["rows"]] == [True, False] and doc["unsettled_members"] == 1


@pytest.mark.parametrize(
    ("metric", "hint"),
    [("theorem", ""), ("cable_force_planar", "did you mean cable_force_planar_mean?")],
)
def test_plot_metric_is_checked_before_the_work(tmp_path, monkeypatch, metric, hint):
    """`--plot theorem` (a text column) is refused before anything is simulated."""
    import aeroguide.experiments.sweep as sweep_module

    def never(*args, **kwargs):
        raise AssertionError("simulated before checking --plot")

    monkeypatch.setattr(sweep_module, "run_sweep", never)
    out = tmp_path / "sw"
    res = run(*SHORT, "-a", "human.b_h=10,20", "--out", str(out), "--plot", metric)
    listed = "(metrics: human_speed_mean, human_speed_std, cable_force_planar_mean"
    assert_bad_input(res, f"--plot {metric}: not a metric of the sweep", hint, listed)
    assert "could not convert" not in res.stderr and not out.exists()


def test_unstable_members_run_when_allowed():
    res = run(
        *SHORT, "-a", "controller.law=gamma_h", "-a", "robot.b_a=[13, 150]", "--allow-unstable",
        "--json",
    )  # fmt: skip
    assert res.exit_code == 0, res.stderr
    assert [r["stable"] for r in json.loads(res.stdout)["rows"]] == [True, False]
    table = run(*SHORT, "-a", "controller.law=gamma_h", "-a", "robot.b_a=[13, 150]",
                "--allow-unstable")  # fmt: skip
    rows = [line for line in table.stdout.splitlines() if line.startswith("│")]
    cells = [r.split("│")[-2].strip() for r in rows]
    assert [c for c in cells if c] == ["yes", "no"], table.stdout
    assert "stable: no = not certified stable" in table.stdout


def test_an_unwritable_output_is_an_error_and_leaves_no_file(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    res = run(*SHORT, "-a", "human.b_h=20", "--out", str(blocker))
    assert_bad_input(res, f"{blocker} is a file")
    assert blocker.read_text() == "x"


@pytest.mark.parametrize("values", ["10:60", "10:60:6:2", "10:60:2.5"])
def test_a_broken_range_names_the_axis_forms(values):
    res = run("--axis", f"human.b_h={values}")
    assert_bad_input(res, f"--axis 'human.b_h={values}': a range is KEY=START:STOP:COUNT",
                     "a TOML array KEY=[v1, v2] and a comma list KEY=v1,v2")  # fmt: skip
    assert "must be a number" not in res.stderr
