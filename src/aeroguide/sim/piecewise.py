"""The ideal simulator with a human who changes: ``human.b_h_steps`` by exact joins.

The compiled ideal loop (:func:`aeroguide.sim.kernel.run_block`) has a constant b_H, so a run
with ``human.b_h_steps = [[t0, b0], [t1, b1], ...]`` is integrated piecewise: the kernel runs
each stretch of constant b_H with its own plant parameters (planar ``B_H[0, 0]`` and
``B_H[1, 1]`` set to ``b_i``, as in the realistic loop), started from the exact final state
of the stretch before. The join is exact (``tests/sim/test_piecewise.py``: a run whose steps keep
b_H equals the run without steps bit for bit, in every sample, the final state and every
metric), because

- every step time is on the control grid (``t_i`` a whole number of ``sim.control_dt``,
  checked: :func:`step_indices`), where the loop samples the law anew anyway, so no held
  input is lost;
- a stretch starts at the goal tracked at its first sample; where the human is then already
  inside the arrival radius of that goal (the loop would advance twice at one tick), the
  first control period runs on that goal alone (one advance per tick, as in one run);
- each sample keeps the one run's time ``k·dt`` (global ``k``);
- the metric sums are formed in the loop's order, one sequential sum over every physics step
  of the window: the window runs in stretches of at most :data:`CHUNK` steps recorded at every
  step, whose terms (:func:`aeroguide.analysis.metric_sums.sample_terms`, the same IEEE
  operations in numpy) continue the running sums with ``numpy.cumsum`` (sequential), so the
  memory stays bounded by the chunk, not the window.

One rounding is the kernel's, not the join's: a stretch starts with the law's input u_A
and γ as computed, where one run holds them by the branch-free blend ``u + 1·(u_A − u)``;
that rounds to u_A exactly unless u_A changes by more than a factor 2 at the join's tick
(Sterbenz), so only then (a goal switch or a sign change at that very tick) the two differ,
by an ulp.

The trajectory holds the samples of :func:`aeroguide.sim.recording.record_plan` and gains the
true planar ``b_h`` [kg/s] in ``states``.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np

from aeroguide.control.waypoints import advance_goal
from aeroguide.model.layout import TH_B_H0
from aeroguide.params import Scenario
from aeroguide.sim import kernel as K
from aeroguide.sim.packing import ScenarioArrays
from aeroguide.sim.recording import record_plan, window_start
from aeroguide.sim.response import SimResult, signals
from aeroguide.state import I_PH, I_VH

__all__ = ["CHUNK", "simulate_piecewise", "step_indices"]

CHUNK = 1 << 16
"""Most physics steps of one stretch of the metrics window (recorded at every step: 12 MB)."""


def step_indices(scenario: Scenario) -> list[int]:
    """The physics-step index ``k_i = t_i / dt`` of each entry of ``human.b_h_steps``.

    Raises
    ------
    ValueError
        A step time off the control grid, naming the entry, its value and the rule.

    Examples
    --------
    >>> s = Scenario().with_updates({"sim.control_dt": 0.01, "human.b_h_steps": [[8.0, 15.0]]})
    >>> step_indices(s)
    [8000]
    """
    sim = scenario.sim
    out = []
    for i, (t, _) in enumerate(scenario.human.b_h_steps):
        n = t / sim.control_period
        if abs(n - round(n)) > 1e-9 * max(1.0, n):
            raise ValueError(
                f"human.b_h_steps[{i}][0] = {t!r} s must be a whole number of control periods "
                f"sim.control_dt = {sim.control_period!r} s in the ideal simulator (it is "
                f"{n:.6g}; the stretches of constant b_H join at control ticks)"
            )
        out.append(round(n) * sim.substeps)
    return out


def _pieces(scenario: Scenario, steps: list[int]) -> list[tuple[int, int, float, bool]]:
    """``(k0, k1, b_h, full_rate)`` of each stretch: cut at every step of b_H and, from the
    control tick at or before the window start on, every :data:`CHUNK` steps (recorded at
    every physics step for the metric sums)."""
    sim = scenario.sim
    n, sub = sim.n_steps, sim.substeps
    w0 = (window_start(sim) // sub) * sub
    chunk = max(1, CHUNK // sub) * sub
    cuts = {0, n, w0, *(k for k in steps if k < n), *range(w0, n, chunk)}
    values = [(k, b) for k, (_, b) in zip(steps, scenario.human.b_h_steps, strict=True)]
    b0 = float(scenario.human.B_H[0, 0])
    bounds = sorted(cuts)
    out = []
    for k0, k1 in itertools.pairwise(bounds):
        b = next((v for k, v in reversed(values) if k <= k0), b0)
        out.append((k0, k1, float(b), k0 >= w0))
    return out


def _local_plan(k0: int, k1: int, every: int, first: int) -> tuple[int, np.ndarray]:
    """``(first_l, ks)``: the kernel's local first sample for the global plan
    ``first + i·every`` and the local indices it records on ``[0, k1 − k0]``."""
    n = k1 - k0
    first_l = first - k0 if k0 <= first else (first - k0) % every
    ks = np.arange(first_l, n + 1, every) if first_l <= n else np.empty(0, dtype=np.int64)
    if ks.size == 0 or ks[-1] != n:
        ks = np.append(ks, n)
    return first_l, ks


def _terms(rows: np.ndarray) -> dict[str, np.ndarray]:
    """The per-sample terms of the kernel's sums (``kernel.ACC``; the operations of
    :func:`aeroguide.analysis.metric_sums.sample_terms` in its order) from sample rows."""
    vx, vy = rows[:, K.REC_X0 + I_VH], rows[:, K.REC_X0 + I_VH + 1]
    fx, fy = rows[:, K.REC_F0], rows[:, K.REC_F0 + 1]
    gx, gy = rows[:, K.REC_G0], rows[:, K.REC_G0 + 1]
    speed2 = vx * vx + vy * vy
    ex, ey = gx - fx, gy - fy
    err2 = ex * ex + ey * ey
    return {
        "n": np.ones(rows.shape[0]),
        "speed": np.sqrt(speed2),
        "speed2": speed2,
        "force": np.sqrt(fx * fx + fy * fy),
        "err": np.sqrt(err2),
        "err2": err2,
        "slack": (rows[:, K.REC_TENSION] == 0.0).astype(float),
        "gamma": np.sqrt(gx * gx + gy * gy),
    }


def _continue(acc: np.ndarray, prefix: str, terms: dict[str, np.ndarray], sel) -> None:
    """Add the selected terms to the running sums in ``acc``, one after another."""
    if not np.any(sel):
        return
    for name, v in terms.items():
        if prefix and name == "gamma":
            continue  # the halves have no γ sum
        o = K.ACC.offset(prefix + name)
        acc[o] = np.cumsum(np.concatenate(([acc[o]], v[sel])))[-1]


def simulate_piecewise(
    scenario: Scenario,
    packed: ScenarioArrays,
    grid_args: tuple,
    *,
    trajectory: bool,
) -> SimResult:
    """Run ``scenario`` (with ``human.b_h_steps``) in stretches of constant b_H (module notes).

    ``packed`` is :func:`aeroguide.sim.packing.scenario_arrays` of the scenario (its x0 the
    run's), ``grid_args`` :meth:`aeroguide.sim.simulate.Grid.run_args`; the run is gated by the
    caller. Raises ValueError for a step time off the control grid (:func:`step_indices`).
    """
    steps = step_indices(scenario)
    sim = scenario.sim
    dt, sub, _, rk_a, rk_b, continuous = grid_args
    every, first, _ = record_plan(sim, trajectory=trajectory)
    win, n = window_start(sim), sim.n_steps
    half = int(packed.half_start[0])
    goals, last = packed.goals[0, : packed.n_goals[0]], int(packed.n_goals[0]) - 1
    radius = float(packed.radius[0])
    acc = np.zeros(K.N_ACC)
    rows, goal_rows, b_rows = [], [], []
    x, gi, advanced = np.ascontiguousarray(packed.x0), 0, False
    for k0, k1, b_h, full in _pieces(scenario, steps):
        theta = packed.theta.copy()
        theta[0, TH_B_H0] = theta[0, TH_B_H0 + 4] = b_h
        while k0 < k1:
            # The stretch before took this tick's goal check (``advanced``) unless it ran on
            # one goal; if a second check would advance, one control period runs on the
            # current goal alone (one check per tick, as in one run).
            gx, gy = goals[gi, 0], goals[gi, 1]
            twice = advanced and advance_goal.py_func(x[0, I_PH], x[0, I_PH + 1], gx, gy, gi,
                                                      last, radius) != gi  # fmt: skip
            advanced = not twice
            end = k0 + sub if twice else k1
            g = goals[gi : gi + 1] if twice else goals[gi:]
            part = packed._replace(
                x0=x, theta=theta, goals=np.ascontiguousarray(g[None]),
                n_goals=np.array([g.shape[0]], dtype=np.int64),
            )  # fmt: skip
            step, start = (1, 0) if full else (every, first)  # the window: every step
            first_l, ks = _local_plan(k0, end, step, start)
            rec = np.empty((1, ks.size, K.N_REC))
            rec_goal = np.empty((1, ks.size), dtype=np.int64)
            x_next = np.empty((1, 12))
            grid = (dt, sub, (end - k0) // sub, rk_a, rk_b, continuous)
            K.run_block(0, 1, part, grid, step, first_l, x_next, np.zeros((1, K.N_ACC)), rec,
                        rec_goal)  # fmt: skip
            k = k0 + ks
            rec[0, :, K.REC_T] = k * dt  # the one run's sample times
            keep = (k < end) | (k == n)  # the end sample is the next stretch's first
            if full:
                terms = _terms(rec[0])
                _continue(acc, "", terms, keep & (k >= win))
                _continue(acc, "h_", terms, keep & (k >= half))
                keep &= (k >= first) & (((k - first) % every == 0) | (k == n))
            rows.append(rec[0, keep])
            goal_rows.append(rec_goal[0, keep] + gi)
            b_rows.append(np.full(int(keep.sum()), b_h))
            gi += int(rec_goal[0, -1])
            x, k0 = x_next, end
    rec = np.concatenate(rows)
    res = SimResult.from_record(scenario, rec, np.concatenate(goal_rows), x[0], acc)
    return replace(res, states=signals(res.t, **dict(res.states), b_h=np.concatenate(b_rows)))
