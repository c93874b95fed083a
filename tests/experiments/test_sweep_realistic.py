"""Realistic sweeps (:mod:`aeroguide.experiments.sweep_realistic`): the members do not depend
on how they are cut into chunks or batched, and each has its own realism."""

from __future__ import annotations

import numpy as np

from aeroguide import Scenario
from aeroguide.experiments.engine import Engine
from aeroguide.experiments.sweep_realistic import run_realistic_sweep, spawned_seeds
from aeroguide.realism.settings import RealismSettings

BASE = Scenario().with_updates(
    {"sim.duration": 3.0, "sim.dt": 0.00125, "sim.control_dt": 0.01, "robot.b_a": 25.0}
)
AXES = {
    "realism.sensing.force.latency": [0.0, 0.02],
    "sim.metrics_window": [1.0, 2.0],  # two windows: two batches per chunk
    "realism.subject.kind": ["passive", "reactive"],
}


def test_chunks_of_one_give_the_batch_csv():
    whole = run_realistic_sweep(BASE, RealismSettings(), AXES, seeds=2)
    apart = run_realistic_sweep(BASE, RealismSettings(), AXES, seeds=2, engine=Engine(chunk=1))
    assert apart.to_csv() == whole.to_csv()  # byte for byte
    assert len(whole) == 16 and whole.seeds == 2


def test_each_member_has_its_own_realism_and_seed():
    sw = run_realistic_sweep(BASE, RealismSettings(), AXES, seeds=2)
    lat = [r.sensing.force.latency for r in sw.realisms]
    assert lat == [0.0] * 8 + [0.02] * 8
    assert {s.sim.seed for s in sw.scenarios} == set(spawned_seeds(0, 2))
    # a reactive subject keeps its own speed (another one than the passive human's) and has no
    # predicted steady state (the theorems are about the paper's mass–damper)
    rows = sw.rows()
    for kind, predicted in (("passive", False), ("reactive", True)):
        nan = [
            np.isnan(r["predicted_human_speed_mean"])
            for r in rows
            if r["realism.subject.kind"] == kind
        ]
        assert nan == [predicted] * 8
    speed = {r["realism.subject.kind"]: r["human_speed_mean"] for r in rows[:4]}
    assert speed["passive"] != speed["reactive"]


def test_the_loop_unstable_as_it_flies_is_the_one_that_oscillates_in_simulation():
    # a force sensor 15 ms late makes b_A = 10 kg/s exactly unstable in the node's sampled
    # loop (the paper's conditions still hold); simulated, only that member's cable goes slack
    # (the oscillation criterion of aeroguide stability: slack over 1 % of the window)
    base = BASE.with_updates({"sim.duration": 8.0})
    axes = {"realism.sensing.force.latency": [0.0, 0.015], "robot.b_a": [10.0, 20.0]}
    rows = run_realistic_sweep(base, RealismSettings(), axes, allow_unstable=True).rows()
    assert [r["stable"] for r in rows] == [True, True, False, True]
    assert [r["slack_fraction"] > 0.01 for r in rows] == [False, False, True, False]
    assert all(r["theorem"] for r in rows)  # the paper's theorem applies to all four
