"""Fixed-step simulation of one scenario or a batch of scenarios.

Examples
--------
>>> from aeroguide import Scenario
>>> res = simulate(Scenario().with_updates({"sim.duration": 1.0}))
>>> res.t[-1], res.x.shape
(1.0, (1001, 12))
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from aeroguide.control.guidance import pack_controller
from aeroguide.control.waypoints import goals_array
from aeroguide.model.system import pack_plant
from aeroguide.params import Scenario
from aeroguide.sim import kernel as K
from aeroguide.sim.result import METRIC_NAMES, BatchResult, SimResult, metrics_from_sums


@dataclass(frozen=True)
class KernelArgs:
    """A scenario turned into the compiled loop's arguments (see ``kernel.run_loop``)."""

    x0: np.ndarray
    theta: np.ndarray
    ctheta: np.ndarray
    goals: np.ndarray
    radius: float
    u_h: np.ndarray
    delta: np.ndarray
    dt: float
    substeps: int
    n_ctrl: int
    method: int
    continuous: bool
    win_start: int

    @classmethod
    def from_scenario(cls, s: Scenario, x0: np.ndarray | None = None) -> KernelArgs:
        sim = s.sim
        n_steps = sim.n_steps
        return cls(
            x0=s.initial_state() if x0 is None else np.asarray(x0, dtype=float),
            theta=pack_plant(s),
            ctheta=pack_controller(s),
            goals=goals_array(s.reference.goals),
            radius=s.reference.arrival_radius,
            u_h=np.asarray(s.human.u_h, dtype=float),
            delta=np.asarray(s.robot.delta, dtype=float),
            dt=sim.dt,
            substeps=sim.substeps,
            n_ctrl=n_steps // sim.substeps,
            method=K.METHOD_CODES[sim.method],
            continuous=sim.control_mode == "continuous",
            win_start=max(n_steps - round(sim.window / sim.dt), 0),
        )

    @property
    def n_steps(self) -> int:
        return self.n_ctrl * self.substeps


def simulate(scenario: Scenario, x0: np.ndarray | None = None) -> SimResult:
    """Simulate one scenario with the compiled fixed-step loop.

    Parameters
    ----------
    scenario : Scenario
    x0 : numpy.ndarray, shape (12,), optional
        Initial state; default ``scenario.initial_state()``.

    Returns
    -------
    SimResult
        Samples every ``sim.record_every`` physics steps and the final one.
    """
    a = KernelArgs.from_scenario(scenario, x0)
    every = scenario.sim.record_every
    n_rec = a.n_steps // every + 1 + (1 if a.n_steps % every else 0)
    rec = np.empty((n_rec, K.N_REC))
    acc = np.zeros(K.N_ACC)
    x_final = K.run_loop(
        a.x0, a.theta, a.ctheta, a.goals, a.radius, a.u_h, a.delta, a.dt, a.substeps,
        a.n_ctrl, a.method, a.continuous, every, a.win_start, rec, acc,
    )
    return SimResult.from_record(scenario, rec, x_final, acc)


def simulate_batch(scenarios: Sequence[Scenario]) -> BatchResult:
    """Simulate many scenarios in parallel threads; keep final states and metrics only.

    Parameters
    ----------
    scenarios : sequence of Scenario
        Any mix of parameters, laws, goals and time grids.

    Returns
    -------
    BatchResult

    Examples
    --------
    >>> base = Scenario().with_updates({"sim.duration": 2.0})
    >>> out = simulate_batch(scenario_grid(base, {"human.b_h": [15.0, 30.0]}))
    >>> out.final_state.shape, sorted(out.metrics)[0]
    ((2, 12), 'cable_force_planar_mean')
    """
    scenarios = tuple(scenarios)
    if not scenarios:
        raise ValueError("simulate_batch needs at least one scenario")
    args = [KernelArgs.from_scenario(s) for s in scenarios]
    m = len(args)
    g_max = max(a.goals.shape[0] for a in args)
    goals = np.zeros((m, g_max, 3))
    for j, a in enumerate(args):
        goals[j, : a.goals.shape[0]] = a.goals

    def col(name, dtype=float):
        return np.ascontiguousarray(np.array([getattr(a, name) for a in args], dtype=dtype))

    x_final = np.empty((m, 12))
    acc = np.zeros((m, K.N_ACC))
    K.run_batch(
        col("x0"), col("theta"), col("ctheta"), goals,
        np.array([a.goals.shape[0] for a in args], dtype=np.int64), col("radius"),
        col("u_h"), col("delta"), col("dt"), col("substeps", np.int64),
        col("n_ctrl", np.int64), col("method", np.int64), col("continuous", np.bool_),
        col("win_start", np.int64), x_final, acc,
    )
    per_run = [metrics_from_sums(acc[j]) for j in range(m)]
    metrics = {k: np.array([r[k] for r in per_run]) for k in METRIC_NAMES}
    return BatchResult(scenarios=scenarios, final_state=x_final, metrics=metrics)


def scenario_grid(base: Scenario, axes: Mapping[str, Sequence[object]]) -> list[Scenario]:
    """All combinations of dotted-path values over a base scenario (last axis fastest).

    Examples
    --------
    >>> grid = scenario_grid(Scenario(), {"human.b_h": [15.0, 30.0], "controller.law":
    ...     ["gamma", "gamma_h"]})
    >>> [(s.human.b_h, s.controller.law) for s in grid][:2]
    [(15.0, 'gamma'), (15.0, 'gamma_h')]
    """
    keys = list(axes)
    return [
        base.with_updates(dict(zip(keys, values, strict=True)))
        for values in itertools.product(*(axes[k] for k in keys))
    ]
