"""``aeroguide stability`` as the user types it."""

from __future__ import annotations

import csv
import json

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
