"""Fixed-step simulation of one scenario or a batch of scenarios.

Both refuse a scenario that fails a required stability condition of the paper or whose step
is too coarse for its fastest modes (:mod:`aeroguide.sim.gating`: :class:`~aeroguide.sim.
gating.UnstableScenarioError`, :class:`~aeroguide.sim.gating.CoarseStepError`), unless
``allow_unstable=True`` / ``allow_coarse_step=True``.

A walking subject (:class:`~aeroguide.realism.Subject`: speed keeping, gait, reactions) is
not a mass–damper, so it is not in the ideal loop (whose single run and SIMD lanes stay the
paper's linear human): ``simulate(scenario, subject=...)`` runs the paper's ideal model with
that subject, the realistic loop with :meth:`Realism.ideal() <aeroguide.realism.Realism.ideal>`
(true-state sensing, measured v_H, the robot on the node's set-point), and returns its
:class:`~aeroguide.sim.realistic_result.RealisticResult`. For a passive subject that loop
gives the ideal simulator's metrics to ~1e-3 (the node holds u_A and the force over a control
period: ``tests/sim/test_realistic.py``). A scenario with ``controller.adaptation`` runs in the
same loop (the estimator lives in the guidance node: :mod:`aeroguide.sim.ideal_adaptive`); one
with ``human.b_h_steps`` alone in the ideal kernel, piecewise (:mod:`aeroguide.sim.piecewise`,
exact joins). :func:`simulate_batch` refuses both.

Examples
--------
>>> from aeroguide import Scenario
>>> res = simulate(Scenario().with_updates({"sim.duration": 1.0}))
>>> float(res.t[-1]), res.x.shape  # a sample every sim.record_dt = 0.01 s
(1.0, (101, 12))
>>> from aeroguide.realism import Subject
>>> walker = Subject(v_target=0.1, gait_ratio=0.2)
>>> res = simulate(Scenario().with_updates({"sim.duration": 1.0}), subject=walker)
>>> float(res.t[-1]), res.realism.sensing.is_ideal, res.subject == walker
(1.0, True, True)
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from aeroguide.params import Scenario, dotted_grid
from aeroguide.sim import kernel as K
from aeroguide.sim import lanes
from aeroguide.sim.gating import gate
from aeroguide.sim.halves import halves_from_sums
from aeroguide.sim.integrator import tableau
from aeroguide.sim.packing import scenario_arrays
from aeroguide.sim.recording import record_plan
from aeroguide.sim.result import BatchResult, SimResult, metrics_from_sums

if TYPE_CHECKING:
    from aeroguide.realism.subject import Subject
    from aeroguide.sim.realistic_result import RealisticResult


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
        """The ``grid`` tuple of ``kernel.run_block`` and ``lanes.run_batch``."""
        rk_a, rk_b = tableau(self.method)
        return self.dt, self.substeps, self.n_ctrl, rk_a, rk_b, self.continuous


def simulate(
    scenario: Scenario,
    x0: np.ndarray | None = None,
    *,
    subject: Subject | None = None,
    allow_unstable: bool = False,
    allow_coarse_step: bool = False,
    trajectory: bool = True,
) -> SimResult | RealisticResult:
    """Simulate one scenario with the compiled fixed-step loop.

    Parameters
    ----------
    scenario : Scenario
    x0 : numpy.ndarray, shape (12,), optional
        Initial state; default ``scenario.initial_state()``.
    subject : Subject, optional
        A walking subject instead of the scenario's human: the run is the realistic loop with
        ideal realism (module notes), ``x0`` is not available, the result a
        :class:`~aeroguide.sim.realistic_result.RealisticResult`.
    allow_unstable : bool
        Simulate even if a required stability condition of the paper fails.
    allow_coarse_step : bool
        Simulate even if ``sim.dt`` / ``sim.control_dt`` is too coarse for the scenario's
        fastest modes (:mod:`aeroguide.analysis.step_size`).
    trajectory : bool
        Record the trajectory, a sample every ``sim.record_dt`` (default 0.01 s) and the
        final one; false: only the samples of the metrics window that the convergence check
        reads, at most :data:`aeroguide.sim.recording.CHECK_SAMPLES` of them (memory
        independent of the duration). The metrics use every physics step either way. A run
        with a ``subject``: as :func:`aeroguide.sim.realistic.simulate_realistic_batch`.

    Returns
    -------
    SimResult or RealisticResult
        Samples as ``trajectory`` says (:func:`aeroguide.sim.recording.record_plan`).

    Raises
    ------
    aeroguide.sim.UnstableScenarioError
        A required stability condition fails (:func:`aeroguide.analysis.stability.
        unstable_reasons`) and ``allow_unstable`` is false.
    aeroguide.sim.CoarseStepError
        The step is too coarse (:func:`aeroguide.analysis.step_size.coarse_step_reasons`)
        and ``allow_coarse_step`` is false.
    ValueError
        An invalid ``x0``, or ``x0`` with a ``subject`` or ``controller.adaptation``; a time of
        ``human.b_h_steps`` off the control grid.
    """
    if subject is not None:
        if x0 is not None:
            raise ValueError("x0 is not available with a subject (it starts at the scenario's)")
        from aeroguide.realism import Realism
        from aeroguide.sim.realistic import simulate_realistic

        return simulate_realistic(
            scenario, subject, Realism.ideal(), record_every=scenario.sim.record_every,
            trajectory=trajectory, allow_unstable=allow_unstable,
            allow_coarse_step=allow_coarse_step,
        )  # fmt: skip
    if not isinstance(scenario, Scenario):
        gate([scenario])  # its TypeError names what was given
    if scenario.controller.adaptation != "none":
        from aeroguide.sim.ideal_adaptive import simulate_adaptive  # lazy: realistic loop

        return simulate_adaptive(
            scenario, x0, trajectory=trajectory, allow_unstable=allow_unstable,
            allow_coarse_step=allow_coarse_step,
        )  # fmt: skip
    from aeroguide.sim.adaptation_result import gated_scenarios

    if x0 is not None:
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (12,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"x0 must be a finite state of shape (12,), got {x0!r}")
    gate(
        gated_scenarios(scenario), allow_unstable=allow_unstable,
        allow_coarse_step=allow_coarse_step, warn=False,
    )  # fmt: skip
    grid = Grid.of(scenario)
    if scenario.human.b_h_steps:
        from aeroguide.sim.piecewise import simulate_piecewise

        packed = scenario_arrays([scenario], [x0])
        return simulate_piecewise(scenario, packed, grid.run_args(), trajectory=trajectory)
    every, first, n_rec = record_plan(scenario.sim, trajectory=trajectory)
    try:
        rec = np.empty((1, n_rec, K.N_REC))
        rec_goal = np.empty((1, n_rec), dtype=np.int64)
    except ValueError:  # more samples than numpy can index (found by fuzzing: duration 1e300)
        raise MemoryError(f"{n_rec} samples cannot be allocated") from None
    acc = np.zeros((1, K.N_ACC))
    x_final = np.empty((1, 12))
    packed = scenario_arrays([scenario], [x0])
    K.run_block(0, 1, packed, grid.run_args(), every, first, x_final, acc, rec, rec_goal)
    return SimResult.from_record(scenario, rec[0], rec_goal[0], x_final[0], acc[0])


def simulate_batch(
    scenarios: Sequence[Scenario], *, allow_unstable: bool = False, allow_coarse_step: bool = False
) -> BatchResult:
    """Simulate many scenarios in parallel threads; keep final states and metrics only.

    Scenarios that share a time grid (``dt``, control period, duration, method, control
    mode) run together, :data:`aeroguide.sim.lanes.LANES` at a time in the vector lanes of
    one thread (``numba.set_num_threads`` sets the threads). Each result equals that of
    :func:`simulate` for the same scenario bitwise.

    Parameters
    ----------
    scenarios : sequence of Scenario
        Any mix of parameters, laws, goals and time grids.
    allow_unstable, allow_coarse_step : bool
        As :func:`simulate`, for every member.

    Returns
    -------
    BatchResult
        In the order of ``scenarios``.

    Raises
    ------
    aeroguide.sim.UnstableScenarioError, aeroguide.sim.CoarseStepError
        As :func:`simulate`, if any member is refused (the message lists the first five).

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
    from aeroguide.sim.adaptation_result import refuse_in_ideal

    refuse_in_ideal(scenarios)
    gate(scenarios, allow_unstable=allow_unstable, allow_coarse_step=allow_coarse_step, warn=False)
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
        lanes.run_batch(scenario_arrays(members), grid.run_args(), xf, ac)
        x_final[idx] = xf
        acc[idx] = ac
    return BatchResult(
        scenarios=scenarios,
        final_state=x_final,
        metrics=metrics_from_sums(acc),
        convergence=halves_from_sums(acc, [s.sim.window for s in scenarios]),
    )


def scenario_grid(base: Scenario, axes: Mapping[str, Sequence[object]]) -> list[Scenario]:
    """All combinations of dotted-path values over a base scenario (last axis fastest).

    Each member equals ``base.with_updates(combination)``; distinct section values are
    validated once (:func:`aeroguide.params.dotted_grid`).

    Examples
    --------
    >>> grid = scenario_grid(Scenario(), {"human.b_h": [15.0, 30.0], "controller.law":
    ...     ["gamma", "gamma_h"]})
    >>> [(s.human.b_h, s.controller.law) for s in grid][:2]
    [(15.0, 'gamma'), (15.0, 'gamma_h')]
    """
    return dotted_grid(base, axes)
