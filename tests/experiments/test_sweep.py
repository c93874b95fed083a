"""Parameter sweeps: members equal their single runs, predictions equal the theorems (and match
the simulation where the input is saturated), the stability gate, and the output files."""

import csv
import io
import json
import math

import numpy as np
import pytest
from pydantic import ValidationError

from aeroguide import Scenario
from aeroguide.analysis.stability import unstable_reasons
from aeroguide.analysis.theory import saturated_steady_state
from aeroguide.experiments import sweep as SW
from aeroguide.params import dotted_grid
from aeroguide.sim import METRIC_NAMES, simulate, simulate_batch

BASE = Scenario().with_updates({"sim.duration": 80.0, "reference.p_h": (30.0, 0.0, 0.0)})
AXES = {
    "human.b_h": [20.0, 40.0],
    "robot.b_a": [13.0, 40.0],
    "controller.law": ["gamma", "gamma_h"],
}


@pytest.fixture(scope="module")
def sweep():
    return SW.run_sweep(BASE, AXES)


def test_members_are_the_grid_and_their_metrics_the_batch(sweep):
    grid = dotted_grid(BASE, AXES)
    assert list(sweep.scenarios) == grid and len(sweep) == 8
    batch = simulate_batch(grid)
    for m in METRIC_NAMES:
        np.testing.assert_array_equal(sweep.metrics[m], batch.metrics[m])
    one = simulate(grid[5])
    assert sweep.rows()[5]["force_error_mean"] == one.metrics["force_error_mean"]


def test_predictions_are_the_theorems_and_match_the_saturated_runs(sweep):
    # Theorems 2 and 5 (eqn:cableForce_posCtrlSat, eqn:cableForce_posCtrlHVelSat): the
    # goal is 30 m away, so every member is saturated through its window.
    assert sweep.saturated_at_end.all()
    for j, s in enumerate(sweep.scenarios):
        ss = saturated_steady_state(s)
        assert sweep.theorem[j] == ss.theorem
        for metric, attr in SW.PREDICTED.items():
            assert sweep.predicted[metric][j] == getattr(ss, attr)
        felt = sweep.metrics["cable_force_planar_mean"][j]
        assert felt == pytest.approx(ss.felt_force_planar, rel=0.01)
        speed = sweep.metrics["human_speed_mean"][j]
        assert speed == pytest.approx(ss.human_speed, rel=0.01)
    law = np.array([s.controller.law for s in sweep.scenarios])
    felt = sweep.metrics["cable_force_planar_mean"]
    assert felt[law == "gamma"].max() < 2.5 < 2.95 < felt[law == "gamma_h"].min()  # shortfall
    # Within 1 % of the theorems, but Γ_H at b_A = 40 kg/s (τ ∝ b_A) still drifts by more
    # than 1 % over its window: unsettled, as its single run's drift test says.
    slow = [s.controller.law == "gamma_h" and s.robot.b_a == 40.0 for s in sweep.scenarios]
    assert [not r["settled"] for r in sweep.rows()] == slow
    assert [not simulate(s).convergence.converged for s in sweep.scenarios] == slow


def test_a_member_that_reached_its_goal_is_flagged():
    sw = SW.run_sweep(
        Scenario().with_updates({"sim.duration": 30.0, "reference.p_h": (0.5, 0.0, 0.0)}),
        {"controller.law": ["gamma"]},
    )
    assert not sw.saturated_at_end[0] and sw.rows()[0]["saturated_at_end"] is False


def test_unstable_members_are_refused_unless_allowed():
    axes = {"controller.law": ["gamma_h"], "robot.b_a": [13.0, 150.0]}  # 150 > 4 b_H = 120
    base = BASE.with_updates({"sim.duration": 5.0})
    refused = r"(?s)1 of 2 members.*member 1 .*robot\.b_a=150"
    with pytest.raises(SW.UnstableSweepError, match=refused):
        SW.run_sweep(base, axes)
    sw = SW.run_sweep(base, axes, allow_unstable=True)
    assert [r["stable"] for r in sw.rows()] == [True, False]


def test_bad_sweeps_are_rejected(monkeypatch):
    with pytest.raises(ValueError, match=r"axis 'human\.b_h' has no values"):
        SW.run_sweep(BASE, {"human.b_h": []})
    with pytest.raises(ValidationError, match=r"human\.b_h"):
        SW.run_sweep(BASE, {"human.b_h": [10.0, -1.0]})
    monkeypatch.setattr(SW, "MAX_MEMBERS", 3)
    with pytest.raises(ValueError, match="4 members; at most 3"):
        SW.run_sweep(BASE, {"human.b_h": [10.0, 20.0], "robot.b_a": [10.0, 20.0]})


def test_files_hold_the_rows(sweep, tmp_path):
    paths = SW.write_sweep(sweep, tmp_path / "out")
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["sweep.csv", "sweep.json"]
    table = list(csv.DictReader(io.StringIO(paths["csv"].read_text())))
    rows = sweep.rows()
    assert len(table) == len(rows)
    for got, want in zip(table, rows, strict=True):
        assert float(got["cable_force_planar_mean"]) == want["cable_force_planar_mean"]
        assert got["controller.law"] == want["controller.law"]
    doc = json.loads(paths["json"].read_text())
    assert doc["format"] == SW.FORMAT and doc["members"] == 8 and doc["axes"] == AXES
    assert doc["rows"][3]["force_error_mean"] == rows[3]["force_error_mean"]
    assert [g["settled"] for g in table] == [str(r["settled"]) for r in rows]
    assert doc["unsettled_members"] == 2 and doc["rows"][3]["settled"] is False


def test_an_unsettled_member_is_marked_in_its_row(tmp_path):
    # Γ_H at b_A = 100 kg/s is still approaching Theorem 5's 3 N at 60 s (issue #8)
    base = Scenario().with_updates({"controller.law": "gamma_h", "reference.p_h": (100, 0, 0)})
    sw = SW.run_sweep(base, {"robot.b_a": [13.0, 100.0]})
    assert [r["settled"] for r in sw.rows()] == [True, False]
    paths = SW.write_sweep(sw, tmp_path)
    assert [r["settled"] for r in csv.DictReader(paths["csv"].open())] == ["True", "False"]
    doc = json.loads(paths["json"].read_text())
    assert doc["unsettled_members"] == 1 and doc["rows"][1]["settled"] is False


def test_unpredictable_and_list_valued_cells(tmp_path):
    # A goal equal to the start has no saturated steady state: NaN in the arrays, an empty
    # CSV cell and null in JSON; a list-valued axis is one JSON cell.
    base = Scenario().with_updates({"sim.duration": 1.0})
    sw = SW.run_sweep(base, {"reference.p_h": [[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]]})
    assert math.isnan(sw.predicted["human_speed_mean"][0]) and sw.theorem[0] == ""
    paths = SW.write_sweep(sw, tmp_path)
    first = next(csv.DictReader(io.StringIO(paths["csv"].read_text())))
    assert first["predicted_human_speed_mean"] == "" and json.loads(first["reference.p_h"]) == [
        0.0,
        0.0,
        0.0,
    ]
    assert json.loads(paths["json"].read_text())["rows"][0]["predicted_human_speed_mean"] is None


def test_shared_results_follow_every_section_they_depend_on():
    # The stability verdicts and the predictions are computed once per distinct set of the
    # sections they read; a grid over the other sections must still give each member its own.
    base = BASE.with_updates({"sim.duration": 2.0, "controller.law": "gamma_h"})
    axes = {
        "cable.k_c": [300.0, 900.0],
        "reference.p_h": [[30.0, 0.0, 0.0], [0.0, -20.0, 0.0]],
        "initial.p_h": [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]],
        "robot.b_a": [13.0, 150.0],
        "sim.duration": [1.0, 2.0],
    }
    sw = SW.run_sweep(base, axes, allow_unstable=True)
    for j, s in enumerate(sw.scenarios):
        assert sw.unstable[j] == tuple(unstable_reasons(s))
        ss = saturated_steady_state(s)
        assert sw.predicted["cable_force_planar_mean"][j] == ss.felt_force_planar
        np.testing.assert_array_equal([sw.predicted["human_speed_mean"][j]], [ss.human_speed])


def test_predictions_across_members_are_the_theorem_of_each_member():
    # SW._predictions computes saturated_steady_state across members: full damping matrices,
    # intent forces, a goal at the start (no default direction: no prediction) and Γ_H past
    # its bound all give exactly the per-member values.
    full = [[20.0, 3.0, 1.0], [3.0, 20.0, 0.0], [1.0, 0.0, 20.0]]
    grid = dotted_grid(
        Scenario(),
        {
            "controller.law": ["gamma", "gamma_h"],
            "reference.p_h": [[0.0, 0.0, 0.0], [3.0, -4.0, 0.0]],
            "human.u_h": [[0.0, 0.0, 0.0], [0.5, -1.0, 2.0]],
            "robot.b_a": [13.0, full, 200.0],
        },
    )
    predicted, theorem = SW._predictions(grid)
    for j, s in enumerate(grid):
        ss = SW._prediction(s)
        assert theorem[j] == ("" if ss is None else ss.theorem)
        for metric, attr in SW.PREDICTED.items():
            expected = math.nan if ss is None else getattr(ss, attr)
            np.testing.assert_array_equal(predicted[metric][j], expected)
    assert any(t == "" for t in theorem) and any(theorem)
