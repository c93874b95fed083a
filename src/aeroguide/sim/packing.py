"""The one packer from scenarios to the compiled simulators' arguments.

:func:`scenario_arrays` turns scenarios into :class:`ScenarioArrays`, the per-scenario
arrays stacked along a leading axis that the single-run loop
(:func:`aeroguide.sim.kernel.run_block`), the batch kernel (:mod:`aeroguide.sim.lanes`), the
reference solver (:class:`aeroguide.sim.events.LoopArgs`) and the SIL plant
(:class:`aeroguide.sim.plant.SimulatedPlant`) read. The plant vector comes from
:func:`aeroguide.model.system.pack_plants` (it holds the only copy of B_A), the controller's
from :func:`aeroguide.control.guidance.pack_controllers` (real parameters, and the law as an
integer code).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from aeroguide.control.guidance import pack_controllers
from aeroguide.control.waypoints import goals_array
from aeroguide.model.system import pack_plants
from aeroguide.params import Scenario
from aeroguide.sim.recording import window_start

__all__ = ["ScenarioArrays", "scenario_arrays"]


class ScenarioArrays(NamedTuple):
    """Per-scenario arrays, leading axis m (a numba namedtuple inside the kernels)."""

    x0: np.ndarray
    """Initial states, (m, 12)."""
    theta: np.ndarray
    """Plant parameters, (m, N_THETA) (:data:`aeroguide.model.layout.THETA`)."""
    ctheta: np.ndarray
    """Controller parameters, (m, N_CTHETA) (:data:`aeroguide.control.guidance.CTHETA`)."""
    law: np.ndarray
    """Law codes, (m,) int64 (:data:`aeroguide.control.guidance.LAW_CODES`)."""
    goals: np.ndarray
    """Goals, (m, g, 3); ``n_goals[j]`` rows are valid."""
    n_goals: np.ndarray
    """(m,) int64."""
    radius: np.ndarray
    """Arrival radius [m], (m,)."""
    u_h: np.ndarray
    """Constant human intent force [N], (m, 3)."""
    delta: np.ndarray
    """Robot model error [N], (m, 3)."""
    win_start: np.ndarray
    """First sample index of each metrics window, (m,) int64."""
    half_start: np.ndarray
    """First sample index of the window's second half (``ACC_H_*`` sums), (m,) int64."""


def scenario_arrays(
    scenarios: Sequence[Scenario], x0s: Sequence[np.ndarray | None] | None = None
) -> ScenarioArrays:
    """Pack scenarios for the compiled simulators.

    ``x0s[j]`` (default: all None) replaces ``scenarios[j].initial_state()``. The window's
    samples ``win_start..n_steps`` are split in two halves, the second one the longer by one
    sample if their number is odd.

    Examples
    --------
    >>> a = scenario_arrays([Scenario()])
    >>> a.theta.shape, a.ctheta.shape, a.law.tolist(), a.win_start.tolist()
    ((1, 32), (1, 3), [0], [30000])
    """
    if x0s is None:
        x0s = [None] * len(scenarios)
    g_max = max(len(s.reference.goals) for s in scenarios)
    m = len(scenarios)
    goals = np.zeros((m, g_max, 3))
    for j, s in enumerate(scenarios):
        gj = goals_array(s.reference.goals)
        goals[j, : gj.shape[0]] = gj
    win = [window_start(s.sim) for s in scenarios]
    half = [w + (s.sim.n_steps - w + 1) // 2 for s, w in zip(scenarios, win, strict=True)]
    ctheta, law = pack_controllers(scenarios)
    return ScenarioArrays(
        x0=np.array(
            [s.initial_state() if x0 is None else x0 for s, x0 in zip(scenarios, x0s, strict=True)]
        ),
        theta=pack_plants(scenarios),
        ctheta=ctheta,
        law=law,
        goals=goals,
        n_goals=np.array([len(s.reference.goals) for s in scenarios], dtype=np.int64),
        radius=np.array([s.reference.arrival_radius for s in scenarios]),
        u_h=np.array([s.human.u_h for s in scenarios], dtype=float),
        delta=np.array([s.robot.delta for s in scenarios], dtype=float),
        win_start=np.array(win, dtype=np.int64),
        half_start=np.array(half, dtype=np.int64),
    )
