"""``aeroguide stability`` as the user types it."""

from __future__ import annotations

import csv
import json

import pytest
from typer.testing import CliRunner

from aeroguide.cli import app

AXES = ["--axis", "human.b_h=20,40", "--axis", "robot.b_a=[60, 150]"]
FAST = ["--set", "controller.law=gamma_h", "--set", "sim.duration=4"]


def run(*args):
    return CliRunner().invoke(app, ["stability", *map(str, args)])


def test_writes_map_files_and_refuses_to_overwrite(tmp_path):
    r = run(*AXES, *FAST, "--sim-points", "1", "--out", tmp_path / "m")
    assert r.exit_code == 0, r.stderr
    assert "gamma_h: exactly stable 4/4" in r.stdout
    assert "paper's conditions hold at 3/4" in r.stdout  # 150 > 4·20 (B_H − B_A/4 ≻ 0)
    rows = list(csv.DictReader(open(tmp_path / "m" / "map.csv")))
    assert len(rows) == 4 and {r["law"] for r in rows} == {"gamma_h"}
    assert [r["sim_status"] for r in rows] == ["ok", "", "", ""]  # stride 2 × 2
    d = json.loads((tmp_path / "m" / "map.json").read_text())
    assert d["format"] == "aeroguide.stability_map/1" and d["sim_stride"] == [2, 2]
    assert (tmp_path / "m" / "map.png").stat().st_size > 10_000
    again = run(*AXES, *FAST, "--out", tmp_path / "m")
    assert again.exit_code == 2 and "--force" in again.stderr
    assert run(*AXES, *FAST, "--sim-points", "0", "--out", tmp_path / "m", "--force").exit_code == 0


def test_json_both_laws():
    r = run(*AXES, *FAST, "--law", "both", "--sim-points", "0", "--json")
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["laws"] == ["gamma", "gamma_h"] and d["sim_runs"] == 0
    assert d["maps"]["gamma"]["paper_stable"] == [[True, True], [True, True]]
    assert d["maps"]["gamma_h"]["paper_stable"] == [[True, False], [True, True]]


def test_bad_input_exits_2_without_traceback():
    for args, words in [
        (["--axis", "robot.b_a=1,2"], "two axes"),
        (["--axis", "robot.b_a=1,2", "--axis", "realism.estimator.window=5,7"], "--realistic"),
        ([*AXES, "--law", "pid"], "--law"),
        ([*AXES, "--sim-points", "-1"], "--sim-points"),
        (["--axis", "robot.b_a=1,2", "--axis", "human.b_h=-1,2"], "human.b_h"),
    ]:
        r = run(*args, "--sim-points", "0") if "--sim-points" not in args else run(*args)
        assert r.exit_code == 2, (args, r.stdout)
        assert words in r.stderr and "Traceback" not in r.stderr


REALISTIC = ["--realistic", "--set", "sim.dt=0.00125", "--set", "sim.control_dt=0.01"]


def test_realistic_subject_and_realism_axes():
    # issue #12 item 5: realism and subject keys as axes; a reactive subject's m_H and b_H
    # are the linear model's human (here b_H = γ_max / v̄ · its trait: speed matters)
    from aeroguide import Scenario
    from aeroguide.analysis.linear_report import linear_report
    from aeroguide.realism.settings import RealismSettings

    r = run(
        *REALISTIC,
        "--set",
        "sim.duration=4",
        "--set",
        "realism.subject.kind=reactive",
        "--axis",
        "realism.subject.speed=0.1,0.3",
        "--axis",
        "robot.b_a=20,60",
        "--sim-points",
        "2",
        "--json",
    )
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["sim_runs"] == 4 and d["summary"]["gamma"]["simulated"] == 4
    spec = d["maps"]["gamma"]["spectral"]
    base = Scenario().with_updates({"sim.dt": 0.00125, "sim.control_dt": 0.01})
    for i, speed in enumerate((0.1, 0.3)):
        rs = RealismSettings(subject={"kind": "reactive", "speed": speed})
        sub = rs.subject.build(base)
        for j, b_a in enumerate((20.0, 60.0)):
            s = base.with_updates({"robot.b_a": b_a, "human.m_h": sub.m_h, "human.b_h": sub.b_h})
            assert spec[i][j] == pytest.approx(linear_report(s, rs.realism()).spectral_radius)
    assert spec[0] != spec[1]
    # a latency axis: one delay structure per value, the same as analyze's linear report
    r = run(
        *REALISTIC,
        "--axis",
        "realism.sensing.force.latency=0.0025,0.02",
        "--axis",
        "robot.b_a=5,25",
        "--sim-points",
        "0",
        "--json",
    )
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["maps"]["gamma"]["exact_stable"] == [[False, True], [False, True]]


def test_realistic_bad_axis_names_the_key():
    for ax, words in [
        ("realism.tracking.k_v=5,20", "realism.tracking.k_v: value 5: not a setting"),
        ("realism.subject.index=0,2", "realism.subject.index: value 0"),
    ]:
        r = run(*REALISTIC, "--axis", ax, "--axis", "robot.b_a=5,60", "--sim-points", "0")
        assert r.exit_code == 2 and words in r.stderr and "Traceback" not in r.stderr
