"""``gate_stops``: walk → stop switches of the reactive subject's stop/go gate, summed in the
realistic loop (aeroguide.realism.subject_model.gate_stop), against the recorded gate."""

from __future__ import annotations

import numpy as np

from aeroguide import Scenario
from aeroguide.realism import Realism, Subject
from aeroguide.sim.realistic import simulate_realistic

# Γ at Table I's 0.2 m/s (b_H = ‖γ‖ / v̄ = 15 kg/s) and b_A = 13 kg/s: the steady felt force
# γ − b_A v̄ = 0.4 N is barely above the stop threshold, so the subject's gate switches
SCENARIO = Scenario().with_updates(
    {"sim.duration": 30.0, "sim.dt": 0.00125, "sim.control_dt": 0.01, "robot.b_a": 13.0,
     "human.b_h": 15.0, "sim.metrics_window": 20.0}
)  # fmt: skip


def test_gate_stops_count_the_recorded_gate_switches_in_the_window():
    sub = Subject(m_h=75.0, b_h=15.0, v_target=0.2, f_perceive=0.5, f_follow=1.0)
    r = simulate_realistic(SCENARIO, sub, Realism.ideal(), record_every=1)
    g = r.cue_gate
    win = r.t >= r.t[-1] - SCENARIO.sim.window - 1e-9
    k = np.flatnonzero(win)
    prev = g[k - 1]  # the gate of the step before each window sample
    expected = int(np.sum((prev > 0.5) & (g[k] < 0.5)))
    assert expected >= 2  # the case is a stop-and-go one
    assert r.metrics["gate_stops"] == expected


def test_a_passive_human_never_stops_at_a_gate():
    # its perception runs (the recorded gate opens: it is pulled by more than f_follow), but
    # no gate acts on its body: 0 gate stops
    r = simulate_realistic(SCENARIO, None, Realism.ideal(), record_every=1)
    assert r.cue_gate.max() == 1.0 and r.metrics["gate_stops"] == 0
