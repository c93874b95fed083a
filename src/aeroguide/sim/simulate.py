"""Fixed-step simulation of one scenario or a batch of scenarios.

Examples
--------
>>> from aeroguide import Scenario
>>> res = simulate(Scenario().with_updates({"sim.duration": 1.0}))
>>> float(res.t[-1]), res.x.shape
(1.0, (1001, 12))
"""

from __future__ import annotations

import itertools
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numba
import numpy as np

from aeroguide.control.guidance import pack_controller
from aeroguide.control.waypoints import goals_array
from aeroguide.model.system import pack_plants
from aeroguide.params import Scenario
from aeroguide.sim import kernel as K
from aeroguide.sim.result import BatchResult, SimResult, metrics_from_sums


@dataclass(frozen=True)
class Grid:
    """The time grid and integrator of a scenario; scenarios with equal grids run together."""

    dt: float
    substeps: int
    n_ctrl: int
    method: str
    continuous: bool

    @classmethod
    def of(cls, s: Scenario) -> Grid:
        sim = s.sim
        return cls(
            sim.dt,
            sim.substeps,
            sim.n_steps // sim.substeps,
            sim.method,
            sim.control_mode == "continuous",
        )

    @property
    def n_steps(self) -> int:
        return self.n_ctrl * self.substeps

    def run_args(self) -> tuple:
        """The grid arguments of ``kernel.run_block`` / ``kernel.run_batch``, in order."""
        rk_a, rk_b = K.tableau(self.method)
        return self.dt, self.substeps, self.n_ctrl, rk_a, rk_b, self.continuous


def _scenario_arrays(scenarios: Sequence[Scenario], x0s) -> tuple:
    """The per-scenario arguments of the kernels, stacked along a leading axis, in order."""
    g_max = max(len(s.reference.goals) for s in scenarios)
    m = len(scenarios)
    goals = np.zeros((m, g_max, 3))
    for j, s in enumerate(scenarios):
        gj = goals_array(s.reference.goals)
        goals[j, : gj.shape[0]] = gj
    win = [max(s.sim.n_steps - round(s.sim.window / s.sim.dt), 0) for s in scenarios]
    return (
        np.array(
            [s.initial_state() if x0 is None else x0 for s, x0 in zip(scenarios, x0s, strict=True)]
        ),
        pack_plants(scenarios),
        np.array([pack_controller(s) for s in scenarios]),
        goals,
        np.array([len(s.reference.goals) for s in scenarios], dtype=np.int64),
        np.array([s.reference.arrival_radius for s in scenarios]),
        np.array([s.human.u_h for s in scenarios], dtype=float),
        np.array([s.robot.delta for s in scenarios], dtype=float),
        np.array(win, dtype=np.int64),
    )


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
    if x0 is not None:
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (12,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"x0 must be a finite state of shape (12,), got {x0!r}")
    grid = Grid.of(scenario)
    every = scenario.sim.record_every
    n_rec = grid.n_steps // every + 1 + (1 if grid.n_steps % every else 0)
    rec = np.empty((1, n_rec, K.N_REC))
    acc = np.zeros((1, K.N_ACC))
    x_final = np.empty((1, 12))
    K.run_block(
        0, 1, *_scenario_arrays([scenario], [x0]), *grid.run_args(), every, x_final, acc, rec
    )
    return SimResult.from_record(scenario, rec[0], x_final[0], acc[0])


def simulate_batch(scenarios: Sequence[Scenario], block: int = 64) -> BatchResult:
    """Simulate many scenarios in parallel threads; keep final states and metrics only.

    Scenarios that share a time grid (``dt``, control period, duration, method, control
    mode) run together, in blocks of ``block`` scenarios advanced in lock-step, one block
    per thread at a time (``numba.set_num_threads`` sets the threads).

    Parameters
    ----------
    scenarios : sequence of Scenario
        Any mix of parameters, laws, goals and time grids.
    block : int
        Scenarios per lock-step block.

    Returns
    -------
    BatchResult
        In the order of ``scenarios``.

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
    if block < 1:
        raise ValueError(f"block must be a positive integer, got {block}")
    m = len(scenarios)
    x_final = np.empty((m, 12))
    acc = np.zeros((m, K.N_ACC))
    groups: dict[Grid, list[int]] = defaultdict(list)
    for j, s in enumerate(scenarios):
        groups[Grid.of(s)].append(j)
    for grid, idx in groups.items():
        members = [scenarios[j] for j in idx]
        xf = np.empty((len(idx), 12))
        ac = np.zeros((len(idx), K.N_ACC))
        # Keep at least one block per thread when the group is small.
        size = max(1, min(block, -(-len(idx) // numba.get_num_threads())))
        K.run_batch(*_scenario_arrays(members, [None] * len(idx)), *grid.run_args(), size, xf, ac)
        x_final[idx] = xf
        acc[idx] = ac
    return BatchResult(scenarios=scenarios, final_state=x_final, metrics=metrics_from_sums(acc))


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
