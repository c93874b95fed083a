"""``aeroguide sweep --realistic``: realism and subject keys as axes, spawned seeds, the same
numbers as single ``simulate --realistic`` runs, the files, and bad input (issue #12 item 5)."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

from aeroguide.cli import app
from aeroguide.sim.realistic_result import REALISTIC_METRIC_NAMES

REALISTIC = ["--realistic", "--set", "sim.duration=3"]  # the reproduction's 800 Hz / 100 Hz grid


def run(*args: str):
    return CliRunner().invoke(app, ["sweep", *args])


def test_rows_are_the_single_runs_of_simulate_realistic():
    axes = ["-a", "realism.sensing.force.latency=0.0025,0.02", "-a",
            "realism.subject.kind=passive,reactive", "-a", "robot.b_a=20,25"]  # fmt: skip
    res = run(*REALISTIC, *axes, "--seeds", "2", "--json")
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["realistic"] is True and doc["seeds"] == 2 and doc["members"] == 16
    assert doc["realism"]["subject"]["kind"] == "passive"  # the base [realism]
    rows = doc["rows"]
    # grid order, last axis fastest; the seeds a last axis spawned from sim.seed = 0
    seeds = [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(0).spawn(2)]
    keys = [
        (r["realism.sensing.force.latency"], r["realism.subject.kind"], r["robot.b_a"],
         r["sim.seed"]) for r in rows
    ]  # fmt: skip
    assert keys == [
        (lat, kind, b_a, seed)
        for lat in (0.0025, 0.02)
        for kind in ("passive", "reactive")
        for b_a in (20.0, 25.0)
        for seed in seeds
    ]
    # each member is bit for bit the run simulate --realistic makes of it alone
    for j in (5, 14):  # a reactive subject at 2.5 ms, a passive human at 20 ms
        r = rows[j]
        sets = [
            f"realism.sensing.force.latency={r['realism.sensing.force.latency']}",
            f"realism.subject.kind={r['realism.subject.kind']}",
            f"robot.b_a={r['robot.b_a']}",
            f"sim.seed={r['sim.seed']}",
        ]
        one = CliRunner().invoke(
            app, ["simulate", *REALISTIC, *(x for s in sets for x in ("--set", s)), "--json"]
        )
        assert one.exit_code == 0, one.stderr
        single = json.loads(one.stdout)
        assert {k: r[k] for k in REALISTIC_METRIC_NAMES} == single["metrics"]
        assert r["settled"] == single["convergence"]["all_converged"]
    # another seed, other noise; the same grid point otherwise
    assert rows[0]["force_error_std"] != rows[1]["force_error_std"]
    # the theorem's prediction for the passive human (as the ideal sweep gives it), none
    # for a reactive subject
    ideal = json.loads(run("--set", "sim.duration=3", "-a", "robot.b_a=20,25", "--json").stdout)
    for r in rows:
        if r["realism.subject.kind"] == "passive":
            want = ideal["rows"][0 if r["robot.b_a"] == 20.0 else 1]
            assert r["predicted_human_speed_mean"] == want["predicted_human_speed_mean"]
            assert r["theorem"] == want["theorem"] != ""
        else:
            assert r["predicted_human_speed_mean"] is None and r["theorem"] == ""


def test_out_writes_only_its_files_with_one_column_per_axis(tmp_path):
    out = tmp_path / "sw"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    args = [*REALISTIC, "-a", "realism.estimator.method=savgol,kalman", "-a", "human.b_h=25,35"]
    res = run(*args, "--out", str(out))
    assert res.exit_code == 0, res.stderr
    assert "4 members (0 not certified stable)" in res.stdout and "realistic runs" in res.stdout
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "sweep.csv", "sweep.json"]
    assert (out / "notes.txt").read_text() == "mine"
    table = list(csv.DictReader(io.StringIO((out / "sweep.csv").read_text())))
    assert list(table[0])[:3] == ["realism.estimator.method", "human.b_h", "stable"]
    assert {"node_rejected", "velocity_estimate_rmse", "settled"} <= set(table[0])
    assert [(r["realism.estimator.method"], r["human.b_h"]) for r in table] == [
        ("savgol", "25.0"), ("savgol", "35.0"), ("kalman", "25.0"), ("kalman", "35.0")
    ]  # fmt: skip
    again = run(*args, "--out", str(out))  # the files are there: refused, nothing touched
    assert_bad_input(again, "sweep.csv", "--force")
    assert (out / "notes.txt").read_text() == "mine"


def test_the_subjects_damping_gates_the_members():
    # Γ_H at b_A = 60 kg/s needs b_H > 15 kg/s (thm:stability:velFeedback): the scenario's
    # human (30) passes, a reactive subject at 0.3 m/s has b_H ≈ γ_max / v̄ ≈ 9.8 and fails
    gate = [*REALISTIC, "--set", "controller.law=gamma_h", "--set", "robot.b_a=60", "--set",
            "realism.subject.kind=reactive", "-a", "realism.subject.speed=0.1,0.3"]  # fmt: skip
    assert_bad_input(
        run(*gate),
        "1 of 2 members are not certified stable (the paper's conditions with the subject's",
        "member 1 (realism.subject.speed=0.3)",
        "--allow-unstable",
    )
    res = run(*gate, "--allow-unstable", "--json")
    assert res.exit_code == 0, res.stderr
    assert [r["stable"] for r in json.loads(res.stdout)["rows"]] == [True, False]


def test_a_subject_axis_that_changes_nothing_is_warned_about():
    res = run(*REALISTIC, "-a", "realism.subject.speed=0.1,0.2", "--json")
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert "realism.subject.speed: changes nothing, every member's subject is passive" in (
        " ".join(doc["warnings"])
    )
    a, b = doc["rows"]
    assert a["human_speed_mean"] == b["human_speed_mean"]  # indeed the same run twice
    reactive = run(*REALISTIC, "--set", "realism.subject.kind=reactive", "-a",
                   "realism.subject.speed=0.1,0.2", "--json")  # fmt: skip
    assert "changes nothing" not in reactive.stdout


def test_a_loop_unstable_as_it_flies_is_refused_as_simulate_realistic_refuses_it():
    # at b_A = 5 kg/s the node's sampled loop (sensor latency, estimator, tracking) is
    # exactly unstable though the paper's conditions hold: the single run is refused too
    one = CliRunner().invoke(app, ["simulate", *REALISTIC, "--set", "robot.b_a=5", "--json"])
    assert one.exit_code == 2
    radius = one.stderr.split("spectral radius ")[1].split(" ")[0]
    res = run(*REALISTIC, "-a", "robot.b_a=5,13", "--seeds", "2")
    assert_bad_input(res, "2 of 4 members are not certified stable", "member 0 (robot.b_a=5,",
                     "member 1 (robot.b_a=5,", f"spectral radius {radius} > 1")  # fmt: skip
    allowed = run(*REALISTIC, "-a", "robot.b_a=5,13", "--allow-unstable", "--json")
    assert allowed.exit_code == 0, allowed.stderr
    assert [r["stable"] for r in json.loads(allowed.stdout)["rows"]] == [False, True]


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (("--set", "sim.duration=3", "-a", "realism.subject.kind=passive,reactive"),
         ["--axis realism.subject.kind: value 'passive': a realism key needs --realistic"]),
        ((*REALISTIC, "-a", "realism.tracking.k_v=5,20"),
         ["--axis realism.tracking.k_v: value 5: not a setting"]),
        ((*REALISTIC, "-a", "realism.subject.kind=lazy"),
         ["--axis realism.subject.kind: value 'lazy':", "'passive' or 'reactive'"]),
        ((*REALISTIC, "-a", "realism.subject.index=0,1"),
         ["--axis realism.subject.index: value 0:", "greater than or equal to 1"]),
        ((*REALISTIC, "-a", "humn.b_h=1"), ["invalid sweep member", "humn.b_h"]),
        ((*REALISTIC, "-a", "realism.sensing.force.latency=0.001"),
         ["realism.sensing.force.latency: value=0.001: latency = 0.001 s must be a whole",
          "sim.dt = 0.00125"]),
        (("--seeds", "2", "-a", "robot.b_a=13"), ["--seeds 2: only with --realistic"]),
        ((*REALISTIC, "--seeds", "0", "-a", "robot.b_a=13"), ["--seeds 0: must be >= 1"]),
        ((*REALISTIC, "--seeds", "2", "-a", "robot.b_a=13", "--out", "x", "--plot",
          "slack_fraction"), ["--plot slack_fraction: not with --seeds"]),
        ((*REALISTIC, "--seeds", "2", "-a", "sim.seed=1,2"),
         ["--seeds 2: sim.seed is already an axis"]),
    ],
)  # fmt: skip
def test_bad_input_exits_2_naming_the_field_value_and_rule(args, needles):
    assert_bad_input(run(*args), *needles)
