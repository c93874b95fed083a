"""The guidance node of a realistic run: its :class:`~aeroguide.runtime.NodeConfig` and arrays.

The realistic simulator (:mod:`aeroguide.sim.realistic`) has no controller of its own; it runs
the runtime's compiled node (:mod:`aeroguide.sim.realistic_kernel`). :func:`node_config_for`
is the one mapping from a :class:`~aeroguide.realism.Realism` to the node's settings, so that
a :class:`~aeroguide.runtime.GuidanceNode` built with the same scenario and config reproduces
the simulator's set-points bit for bit:

- ``rate_hz`` = 1 / ``sim.control_dt`` (the control ticks);
- the velocity estimate: ``realism.estimator`` itself (the one spec,
  :mod:`aeroguide.estimation.spec`), with the Kalman ``r`` made explicit (the handle sensor's
  noise variance, at least 1e-10 m², when not set); ``"measured"`` is the true handle
  velocity, which the simulator feeds at every control tick;
  ``handle_rate_hz`` = the handle sensor's rate (every physics step with ideal sensing);
- timeouts: the node's defaults (50 ms wrench, 100 ms others), raised for slow or late sensors
  to ``2 (period + latency)`` (every sensor of the list; one the realism does not model, the
  handle velocity, comes every control period): a sample is at most ``period + latency`` old
  at a tick in a nominal run, so a stream goes stale only after it missed a sample;
- output limits: ``max_speed`` and ``max_accel`` are the vehicle's (``realism.tracking``
  ``v_max``, ``a_max``: the set-point never asks for more than the tracking model can do);
  ``max_force`` = max(100 N, |f_z| + γ_max + ‖B_A‖ v_max), above any u_A of a law that reads
  a v_H the vehicle could follow. Limits that act are counted (``RealisticResult.node``);
- input limits: the node's force and speed bounds, and the workspace box of the scenario's
  initial positions and goals widened on every axis by ``10 m + v_max · duration`` (the
  farthest the robot can get), so a nominal run never leaves it;
- with ``controller.adaptation``: ``b_a_limits``, the exact limits of b_A of the node's
  sampled loop with this realism at :data:`B_A_TABLE_POINTS` values of b_H log-spaced over
  ``adaptive.b_h_range`` (:func:`b_a_limit_table`), and ``max_force`` computed with the
  largest b_A the schedule can reach.

Examples
--------
>>> from aeroguide import Scenario
>>> from aeroguide.realism import Realism
>>> s = Scenario().with_updates({"sim.dt": 0.00125, "sim.control_dt": 0.01})
>>> c = node_config_for(s, Realism(estimator={"method": "finite_difference", "tau": 0.02}))
>>> c.rate_hz, c.estimator.method, c.estimator.tau, c.limits.max_speed
(100.0, 'finite_difference', 0.02, 1.5)
"""

from __future__ import annotations

import functools

import numpy as np

from aeroguide.params import Scenario
from aeroguide.realism import Realism
from aeroguide.runtime import arrays
from aeroguide.runtime.config import NodeConfig, OutputLimits
from aeroguide.sensor_table import SENSORS

__all__ = [
    "B_A_TABLE_POINTS",
    "NODE_COUNTERS",
    "b_a_limit_table",
    "node_batch",
    "node_config_for",
    "node_counters",
]

B_A_TABLE_POINTS = 4
"""Values of b_H of the node's table of exact b_A limits (:func:`b_a_limit_table`)."""


@functools.lru_cache(maxsize=32)
def b_a_limit_table(scenario: Scenario, realism: Realism) -> tuple[tuple, ...]:
    """``(b_H, max stable b_A, min stable b_A)`` [kg/s] of the node's sampled loop with
    ``realism`` (:func:`aeroguide.analysis.linear_report.linear_report`, exact for the
    linearised loop; ``None`` where still stable at the search bound) at
    :data:`B_A_TABLE_POINTS` values of b_H log-spaced over ``adaptive.b_h_range``: the
    ``NodeConfig.b_a_limits`` of :mod:`aeroguide.runtime.adaptation` (a b_H without an
    operating point has no row). Takes ~1.5 s per point (cached per scenario and realism).
    """
    from aeroguide.analysis.linear_report import linear_report

    lo, hi = scenario.adaptive.b_h_range
    rows = []
    for b in np.geomspace(lo, hi, B_A_TABLE_POINTS):
        try:
            rep = linear_report(
                scenario.with_updates({"human.b_h": float(b), "human.b_h_steps": []}), realism
            )
        except ValueError:  # no operating point (e.g. a slack steady cable): no row
            continue
        rows.append((float(b), rep.max_stable_b_a, rep.min_stable_b_a))
    return tuple(rows)


def _sensor_timing(dt: float, control: float, realism: Realism) -> dict[str, tuple[float, float]]:
    """(period, latency) [s] of every sensor of the list as simulated (a sensor the realism
    does not model: the exact value at every control tick)."""
    sen = realism.sensing
    out = {}
    for spec in SENSORS:
        if spec.model is None:
            out[spec.name] = (control, 0.0)
        elif sen.is_ideal:
            out[spec.name] = (dt, 0.0)
        else:
            model = getattr(sen, spec.model)
            out[spec.name] = (1.0 / model.rate, model.latency)
    return out


@functools.lru_cache(maxsize=64)
def _timing_config(realism: Realism, dt: float, control: float) -> NodeConfig:
    """The part of the mapping that depends on the realism and the time grid only (validated
    once: the validation builds the estimator, e.g. a Savitzky–Golay table)."""
    timing = _sensor_timing(dt, control, realism)
    base = NodeConfig()
    timeouts = {
        name: max(getattr(base.timeouts, name), 2.0 * (per + lat))
        for name, (per, lat) in timing.items()
    }
    return NodeConfig.model_validate(
        {
            "rate_hz": 1.0 / control,
            "timeouts": timeouts,
            "handle_rate_hz": 1.0 / timing["handle_pose"][0],
            "estimator": realism.estimator.resolved(realism.kalman_r_default),
        }
    )


def node_config_for(scenario: Scenario, realism: Realism) -> NodeConfig:
    """The node configuration a realistic run of ``scenario`` with ``realism`` flies with
    (the mapping in the module docstring)."""
    config = _timing_config(realism, scenario.sim.dt, scenario.sim.control_period)
    trk, c = realism.tracking, scenario.controller
    b_a = float(np.linalg.norm(scenario.robot.B_A, 2))
    table: tuple = ()
    if c.adaptation != "none":  # the schedule's b_A is at most ratio · 4 · b_h_range[1]
        a = scenario.adaptive
        b_a = max(b_a, a.fallback_b_a or 0.0, a.ratio * 4.0 * a.b_h_range[1])
        # the table does not depend on b_H, its steps or the adaptation method: one per rest
        key = {"controller.adaptation": "none", "human.b_h": 30.0, "human.b_h_steps": []}
        table = b_a_limit_table(scenario.with_updates(key), realism)
    max_force = max(config.limits.max_force, abs(c.f_z) + c.gamma_max + b_a * trk.v_max)
    x0 = scenario.initial_state()
    points = np.array([x0[0:3], x0[6:9], *(list(g) for g in scenario.reference.goals)])
    margin = 10.0 + trk.v_max * scenario.sim.duration
    limits = OutputLimits(max_force=max_force, max_speed=trk.v_max, max_accel=trk.a_max)
    inputs = config.input_limits.model_copy(
        update={
            "workspace_min": tuple(float(v) for v in points.min(axis=0) - margin),
            "workspace_max": tuple(float(v) for v in points.max(axis=0) + margin),
        }
    )
    # the sections are validated models and the rest was validated once: copy, do not redo
    update = {"limits": limits, "input_limits": inputs}
    if table:
        update["b_a_limits"] = table
    return config.model_copy(update=update)


def node_batch(scenarios: list[Scenario], configs: list[NodeConfig]) -> dict[str, np.ndarray]:
    """The node arrays of every run, stacked (rows zero-padded), each node armed at t = 0:
    the node's arguments ``ctheta``, ``theta`` (its ``ntheta``), ``goals``, ``par``, ``ipar``,
    ``est_par``, ``est_state``, ``streams``, ``ns``, ``out`` of
    :func:`aeroguide.sim.realistic_kernel.run_realistic`."""
    m = len(scenarios)
    tables: dict = {}  # one estimator table per distinct estimator (a batch shares one)
    packed = []
    for s, c in zip(scenarios, configs, strict=True):
        key = c.estimator
        packed.append(arrays.pack(s, c, tables.get(key)))
        tables[key] = packed[-1].est_par
    pairs = zip(configs, packed, strict=True)
    states = [arrays.fresh_state(c.estimator.method, p.est_par) for c, p in pairs]

    def stack(rows: list[np.ndarray]) -> np.ndarray:
        shape = tuple(max(r.shape[d] for r in rows) for d in range(rows[0].ndim))
        out = np.zeros((m, *shape), dtype=rows[0].dtype)
        for j, r in enumerate(rows):
            out[(j, *(slice(0, n) for n in r.shape))] = r
        return out

    out = {
        "ctheta": stack([p.ctheta for p in packed]),
        "theta": stack([p.theta for p in packed]),
        "goals": stack([p.goals for p in packed]),
        "par": stack([p.par for p in packed]),
        "ipar": stack([p.ipar for p in packed]),
        "est_par": stack([p.est_par for p in packed]),
        "est_state": stack([st[2] for st in states]),
        "streams": stack([st[0] for st in states]),
        "ns": stack([st[1] for st in states]),
        "out": stack([st[3] for st in states]),
    }
    for ns in out["ns"]:
        arrays.arm(ns, 0.0)
    return out


NODE_COUNTERS = (
    "u_a_limited",
    "speed_limited",
    "accel_limited",
    "deadline_misses",
    "stale_events",
    "rejected",
    "gap_resets",
)
"""Counters of the node after a run (``RealisticResult.node``): steps at which an output limit
acted, skipped set-points, fresh → stale transitions of any stream, messages not accepted
(non-finite, out of range, future, out of order, duplicate) and estimator restarts."""


def node_counters(streams: np.ndarray, ns: np.ndarray) -> dict[str, int]:
    """:data:`NODE_COUNTERS` from a node's final stream table and state."""
    from aeroguide.runtime import layout as L

    rejected = streams[:, [L.SC_NONFINITE, L.SC_RANGE, L.SC_OLD, L.SC_DUPLICATE, L.SC_FUTURE]]
    return {
        "u_a_limited": int(ns[L.NS_LIM_U]),
        "speed_limited": int(ns[L.NS_LIM_SPEED]),
        "accel_limited": int(ns[L.NS_LIM_ACCEL]),
        "deadline_misses": int(ns[L.NS_MISSES]),
        "stale_events": int(streams[:, L.SC_STALE_EVENTS].sum()),
        "rejected": int(rejected.sum()),
        "gap_resets": int(ns[L.NS_GAP_RESETS]),
    }
