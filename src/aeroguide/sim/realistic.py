"""Simulation with realistic sensing, estimation, vehicle tracking and human subjects.

:func:`simulate_realistic` runs one scenario (:class:`~aeroguide.params.Scenario`: cable, robot
admittance, controller, goal, time grid) with a subject (:mod:`aeroguide.realism.subject`) and
a :class:`~aeroguide.realism.Realism` (sensors, estimator, tracking) in the compiled loop of
:mod:`aeroguide.sim.realistic_kernel`; :func:`simulate_realistic_batch` runs many in parallel
threads. The ideal simulator (:func:`aeroguide.sim.simulate`) is untouched.

**The controller is the guidance node.** The loop runs the compiled functions of
:class:`~aeroguide.runtime.GuidanceNode` (:mod:`aeroguide.runtime.streams`,
:mod:`aeroguide.runtime.step`), configured by
:func:`~aeroguide.sim.realistic_node.node_config_for` (``SimResult.node_config``) and
started at t = 0, with the node's hold semantics: the force and u_A are sampled at each
set-point (``sim.control_dt``) and held, the admittance reference is integrated with them
and the output limits apply. That is the right semantics for a flight, because it is what
the onboard computer does: it acts at its ticks on the newest measurement it holds and may not
ask the vehicle for more than it can do (``docs/conventions.md``, "One controller"). The
node is IDLE until every stream has delivered (the first samples arrive after their
latency), then guides; ``SimResult.node`` counts the limits that acted.

Randomness: the sensor noise of a run comes from one generator per modelled sensor of the
sensor list (:data:`aeroguide.sensor_table.SENSORS`: force, handle, pose), spawned in list
order from ``numpy.random.SeedSequence(scenario.sim.seed)``, so a run is a deterministic
function of its inputs; threads do not change it, nor does a sensor added to the list (a new
child of the seed). It is drawn as the loop goes, one segment of
:func:`~aeroguide.sim.realistic_noise.segment_steps` steps at a time
(:mod:`aeroguide.sim.realistic_noise`: the same numbers as drawn at once), so without a
trajectory (``trajectory=False``) and without ``keep_samples`` the memory of a run does not
grow with its duration.

Gating: as :func:`aeroguide.sim.simulate`, a run is refused (:mod:`aeroguide.sim.gating`)
when its scenario, with the subject's m_H and b_H (and every b_H of ``human.b_h_steps``; with
``controller.adaptation`` at its fallback b_A), fails a required stability condition, or
when ``sim.dt`` / ``sim.control_dt`` is too coarse for the ideal loop's fastest modes plus
those of the tracking model (:mod:`aeroguide.analysis.step_size`), unless
``allow_unstable=True`` / ``allow_coarse_step=True``.

Time grid: ``sim.dt`` is the physics step; every sensor period and latency must be a whole
number of steps (checked); the node steps every ``sim.control_dt``; the subject's
reaction delay is rounded to the nearest step (reported in ``SimResult.effective``).

Examples
--------
>>> from aeroguide import Scenario
>>> from aeroguide.realism import Realism, Subject
>>> s = Scenario().with_updates({"sim.duration": 2.0, "sim.dt": 0.00125, "sim.control_dt": 0.01})
>>> res = simulate_realistic(s, Subject.passive(30.0), Realism())
>>> res.t.shape, res.f_meas.shape, sorted(res.metrics)[:2]
((1601,), (1601, 3), ['cable_force_planar_mean', 'force_error_mean'])
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from aeroguide.analysis.metric_sums import SUMS, finalise, sums_of
from aeroguide.analysis.metrics import stop_and_go_cycles
from aeroguide.model.system import pack_plant
from aeroguide.params import Scenario
from aeroguide.realism import Realism, Subject
from aeroguide.realism.sensing import MODELLED, noise_model
from aeroguide.realism.subject_model import pack_subject, subject_reaction_steps
from aeroguide.runtime.compile_ahead import prepare_node
from aeroguide.sensor_table import MAX_VALUE, SENSORS, truth_indices
from aeroguide.sim import kernel as K
from aeroguide.sim import realistic_kernel as RK
from aeroguide.sim import realistic_layout as RL
from aeroguide.sim.adaptation_result import (
    adaptation_metrics,
    adaptation_signals,
    b_h_signal,
    b_h_step_fields,
    gated_scenarios,
)
from aeroguide.sim.gating import gate
from aeroguide.sim.realistic_node import node_batch, node_config_for, node_counters
from aeroguide.sim.realistic_noise import SegmentNoise, segment_steps, segments
from aeroguide.sim.realistic_result import REALISTIC_METRIC_NAMES, RealisticRun, SensorSamples
from aeroguide.sim.recording import CHECK_SAMPLES, window_start
from aeroguide.sim.response import SimResult, signals

__all__ = ["gate_runs", "simulate_realistic", "simulate_realistic_batch"]

F_NEAR_DEFAULT = 0.3
"""Default threshold of "near-zero" felt planar force [N]: one tenth of ‖γ_xy‖ = 3 N."""


def _steps(path: str, value: float, what: str, seconds: float, dt: float, minimum: int) -> int:
    """``seconds`` (``what``, set by the setting ``path`` = ``value``) as a whole number of
    physics steps."""
    n = seconds / dt
    if abs(n - round(n)) > 1e-6 * max(1.0, n) or round(n) < minimum:
        raise ValueError(
            f"{path}: value={value!r}: {what} = {seconds:.6g} s must be a whole number "
            f"(>= {minimum}) of physics steps sim.dt = {dt!r} s, not {n:.6g} steps (the paper's "
            "800 Hz and 100 Hz sensors need e.g. sim.dt = 0.00125)"
        )
    return round(n)


def _pack_run(run: RealisticRun, f_near: float) -> dict:
    s, rz = run.scenario, run.realism
    sub = run.subject or Subject.passive(float(s.human.B_H[0, 0]), s.human.m_h, tuple(s.human.u_h))
    if run.subject is None and not np.allclose(s.human.B_H, s.human.B_H[0, 0] * np.eye(3)):
        raise ValueError("human.b_h must be a scalar for the realistic simulator (passive subject)")
    node_config = node_config_for(s, rz)
    s = s.with_updates(sub.human_updates())
    dt = s.sim.dt
    sen = rz.sensing
    n = s.sim.n_steps
    fed = set(node_config.required_streams)
    per, lat, noise = [], [], []
    ss = np.random.SeedSequence(s.sim.seed).spawn(len(MODELLED))  # one generator per sensor
    for spec in SENSORS:
        if spec.model is None:  # the exact truth at every control tick, no latency
            per.append(s.sim.substeps)
            lat.append(0)
            noise.append(None)  # no noise
            continue
        model = getattr(sen, spec.model)
        if sen.is_ideal:
            per.append(1)
            lat.append(0)
        else:
            name = f"realism.sensing.{spec.model}"
            per.append(_steps(f"{name}.rate", model.rate, "1/rate", 1.0 / model.rate, dt, 1))
            lat.append(_steps(f"{name}.latency", model.latency, "latency", model.latency, dt, 0))
        # drawn segment by segment (realistic_noise.SegmentNoise): (seed, bias, std, period,
        # dim)
        seed = None if sen.is_ideal else ss[sum(x is not None for x in noise)]  # None: zeros
        noise.append((seed, *noise_model(model, spec), per[-1], spec.dim))
        fed.add(spec.name)  # a modelled sensor always feeds the node
    counts = [n // p + 1 for p in per]
    dims = [spec.dim for spec in SENSORS]
    est = rz.estimator
    steps = {spec.name: (p, q) for spec, p, q in zip(SENSORS, per, lat, strict=True)}
    dt_m = steps["handle_pose"][0] * dt
    r_var = rz.kalman_r_default
    trk = rz.tracking
    react = subject_reaction_steps(sub, dt)
    rip = RL.RIPAR.pack(
        {
            "per": per,
            "lat": lat,
            "fed": [spec.name in fed for spec in SENSORS],
            "smp0": _offsets([c * d for c, d in zip(counts, dims, strict=True)]),
            "trk_ideal": trk.is_ideal,
            "n_b_h_steps": len(s.human.b_h_steps),
        }
    )
    rp = RL.RPAR.pack(
        {
            "kp": trk.k_p,
            "kv": trk.k_v,
            "amax": trk.a_max,
            "vmax": trk.v_max,
            "subject": pack_subject(sub, dt),
            "fnear": f_near,
            **b_h_step_fields(s.human.b_h_steps),
        }
    )
    effective: dict = {}
    for spec in MODELLED:
        effective[f"{spec.model}_period_steps"], effective[f"{spec.model}_latency_steps"] = steps[
            spec.name
        ]
    effective.update(
        {
            "reaction_delay": react * dt,
            "estimator_delay": _estimator_delay(est, dt_m, r_var),
            "handle_latency": steps["handle_pose"][1] * dt,
        }
    )
    return {
        "scenario": s,
        "subject": sub,
        "node_config": node_config,
        "rp": rp,
        "rip": rip,
        "noise": noise,  # per sensor of the list (None: not modelled)
        "react": react,
        "ring": sum(q // p + 1 for p, q in zip(per, lat, strict=True)),
        "steps": steps,
        "sample_size": sum(c * d for c, d in zip(counts, dims, strict=True)),
        "effective": effective,
    }


@functools.lru_cache(maxsize=64)
def _estimator_delay(est, dt: float, r_var: float) -> float:
    """``est.delay(dt, r_var)`` (a few ms of filter design; the same for every run of a
    population)."""
    return est.delay(dt, r_var)


def _window_plan(packed: list[dict], every: int) -> tuple[int, int]:
    """``(every', first)`` of a batch without a trajectory: the samples the trajectory would
    hold (every ``every`` steps) from the earliest metrics window on, thinned as
    :func:`aeroguide.sim.recording.record_plan` thins (every ``n · every`` steps, the smallest
    ``n`` that keeps at most :data:`~aeroguide.sim.recording.CHECK_SAMPLES`): the metrics and
    the convergence check see the same samples as with the trajectory unless thinned."""
    n = packed[0]["scenario"].sim.n_steps
    first = min(window_start(p["scenario"].sim) for p in packed)
    first -= first % every
    return every * max(1, math.ceil(((n - first) // every + 1) / CHECK_SAMPLES)), first


def _offsets(sizes: list[int]) -> list[int]:
    """Start of each block of a flat array of blocks of ``sizes``."""
    return [int(v) for v in np.cumsum([0, *sizes[:-1]])]


def _grid_key(s: Scenario) -> tuple:
    return (s.sim.dt, s.sim.substeps, s.sim.n_steps, s.sim.method)


def _effective(run: RealisticRun) -> Scenario:
    """The run's scenario with the subject's mass and damping, and its damping steps (what the
    loop simulates)."""
    if run.subject is None:
        return run.scenario
    return run.scenario.with_updates(run.subject.human_updates())


def gate_runs(
    runs: Sequence[RealisticRun],
    *,
    allow_unstable: bool = False,
    allow_coarse_step: bool = False,
    warn: bool = True,
) -> list[str]:
    """:func:`aeroguide.sim.gating.gate` for realistic runs (module notes); the warnings."""
    groups: dict[tuple | None, list[Scenario]] = {}
    for r in runs:
        trk = r.realism.tracking
        key = None if trk.is_ideal else (trk.k_p, trk.k_v)
        groups.setdefault(key, []).extend(gated_scenarios(_effective(r)))
    warnings: list[str] = []
    for tracking, scenarios in groups.items():
        warnings += gate(
            scenarios,
            allow_unstable=allow_unstable,
            allow_coarse_step=allow_coarse_step,
            tracking=tracking,
            warn=warn,
        )
    return warnings


def simulate_realistic_batch(
    runs: Sequence[RealisticRun],
    *,
    record_every: int = 1,
    f_near: float = F_NEAR_DEFAULT,
    keep_samples: bool = False,
    trajectory: bool = True,
    allow_unstable: bool = False,
    allow_coarse_step: bool = False,
) -> list[SimResult]:
    """Simulate runs sharing one time grid in parallel threads (``numba.set_num_threads``).

    Parameters
    ----------
    runs : sequence of RealisticRun
        Same ``sim.dt``, control period, duration and method (checked).
    record_every : int
        Store every n-th physics step (and the last); metrics use every step.
    f_near : float
        Threshold of ``near_zero_force_fraction`` [N], > 0.
    keep_samples : bool
        Also keep every sensor sample and control tick at their own rates
        (``SimResult.samples``, e.g. for ROS 2 bags at the sensors' rates), with their
        times: ``8 · (4 f_force + 4 f_handle + 7 f_pose + 24 f_control)`` bytes per second of
        run (rates in Hz; ``+ 4 f_control`` with the estimator ``"ideal"``, the true v_H fed
        to the node), 4.3 MB for 80 s at the paper's 800 Hz force, 100 Hz handle and pose
        and 100 Hz control.
    trajectory : bool
        Record the whole run (default); ``False``: only the samples of the metrics window
        the convergence check and ``stop_and_go_cycles`` read, thinned as
        :func:`aeroguide.sim.recording.record_plan` thins (at most
        :data:`~aeroguide.sim.recording.CHECK_SAMPLES` + 1), so the memory does not grow with
        the duration; the metrics are those of the trajectory's samples unless thinned
        (every metric but the cycle count is summed at every physics step anyway).
    allow_unstable, allow_coarse_step : bool
        As :func:`aeroguide.sim.simulate` (module notes, "Gating").

    Returns
    -------
    list of SimResult
        In the order of ``runs``.

    Raises
    ------
    aeroguide.sim.UnstableScenarioError, aeroguide.sim.CoarseStepError
        A run is refused (module notes).
    """
    runs = list(runs)
    if not runs:
        raise ValueError("simulate_realistic_batch needs at least one run")
    if not (isinstance(record_every, int) and record_every >= 1):
        raise ValueError(f"record_every must be an integer >= 1, got {record_every!r}")
    if not (math.isfinite(f_near) and f_near > 0):
        raise ValueError(f"f_near must be finite and > 0 [N], got {f_near!r}")
    keys = {_grid_key(r.scenario) for r in runs}
    if len(keys) != 1:
        raise ValueError(f"runs must share one time grid (dt, substeps, steps, method); got {keys}")
    gate_runs(runs, allow_unstable=allow_unstable, allow_coarse_step=allow_coarse_step, warn=False)
    packed = [_pack_run(r, f_near) for r in runs]
    m = len(runs)
    s0 = packed[0]["scenario"]
    n_steps, dt = s0.sim.n_steps, s0.sim.dt
    node = node_batch([r.scenario for r in runs], [p["node_config"] for p in packed])

    record_every, first = (record_every, 0) if trajectory else _window_plan(packed, record_every)
    span = n_steps - first
    n_rec = span // record_every + 1 + (1 if span % record_every else 0)
    rec = np.zeros((m, n_rec, RL.N_RR))
    acc = np.zeros((m, RL.N_RA))
    s_final = np.empty((m, RL.N_S))
    rk_a, rk_b = K.tableau(s0.sim.method)
    smp = _sample_buffers(packed, keep_samples)
    win = np.array([max(n_steps - round(p["scenario"].sim.window / dt), 0) for p in packed])
    x0 = np.array([p["scenario"].initial_state() for p in packed])
    theta = np.array([pack_plant(p["scenario"]) for p in packed])  # the loop changes b_H in it
    delta = np.array([p["scenario"].robot.delta for p in packed], dtype=float)
    rp, rip = np.array([p["rp"] for p in packed]), np.array([p["rip"] for p in packed])
    # what a segment carries to the next (realistic_kernel.run_realistic)
    work = (
        np.zeros((m, RL.N_CR)),
        np.zeros((m, RL.N_CI), dtype=np.int64),
        np.zeros((m, RL.N_SENSORS, 5), dtype=np.int64),
        np.zeros((m, max(p["ring"] for p in packed), MAX_VALUE)),
        np.zeros((m, RL.N_SENSORS, MAX_VALUE)),
        np.zeros((m, max(p["react"] for p in packed) + 1, 2)),
    )
    sensors = [p["noise"] for p in packed]
    segment = segment_steps(sensors)
    prepare_node()  # a first run compiles the node's two entry points on two cores
    with SegmentNoise(sensors, n_steps, segment) as draws:
        for k0, k1 in segments(n_steps, segment):
            noise, noff = draws.fill(k0, k1)
            RK.run_realistic(
                k0, k1, x0, theta, node["ctheta"], node["theta"], node["ipar"], node["goals"],
                delta, rp, rip, node["par"], node["est_par"], node["est_state"],
                node["streams"], node["ns"], node["out"], noise, noff, win.astype(np.int64),
                dt, s0.sim.substeps, n_steps, rk_a, rk_b, record_every, first, *work,
                s_final, acc, rec, *smp,
            )  # fmt: skip
    for p, streams, ns in zip(packed, node["streams"], node["ns"], strict=True):
        p["node"] = node_counters(streams, ns)
    return [
        _result(runs[j], packed[j], rec[j], s_final[j], acc[j], smp if keep_samples else None, j)
        for j in range(m)
    ]


def _sample_buffers(packed: list[dict], keep: bool) -> tuple[np.ndarray, ...]:
    """Output arrays of the sensor samples (flat per run) and control ticks (zero runs: keep
    none)."""
    m = len(packed) if keep else 0
    n, sub = packed[0]["scenario"].sim.n_steps, packed[0]["scenario"].sim.substeps
    return (
        np.zeros((m, max(p["sample_size"] for p in packed))),
        np.zeros((m, n // sub + 1, RL.N_SC)),
    )


def _sensor_samples(p: dict, rip: np.ndarray, smp: np.ndarray) -> dict[str, tuple]:
    """``{stream: (t, values, latency)}`` of every sensor of the list, from a run's flat
    sample row ``smp`` (:func:`_sample_buffers`) and its ``riparams``."""
    dt, n = p["scenario"].sim.dt, p["scenario"].sim.n_steps
    out = {}
    for q, spec in enumerate(SENSORS):
        per, lat = p["steps"][spec.name]
        count, start = n // per + 1, rip[RL.RI_SMP0 + q]
        values = smp[start : start + count * spec.dim].reshape(count, spec.dim)
        out[spec.name] = (np.arange(count) * per * dt, values, lat * dt)
    return out


def _samples(p: dict, smp: tuple[np.ndarray, ...], j: int) -> SensorSamples:
    s = p["scenario"]
    dt, n = s.sim.dt, s.sim.n_steps
    flat, sc = smp
    by = _sensor_samples(p, p["rip"], flat[j])
    t_f, force, lat_f = by["wrench"]
    t_m, handle, lat_m = by["handle_pose"]
    t_p, pose, lat_p = by["odometry"]
    t_v, v_h, _ = by["handle_velocity"]
    t_c = np.arange(n // s.sim.substeps + 1) * s.sim.substeps * dt
    c = sc[j, : t_c.size]
    measured = p["node_config"].estimator.method == "measured"
    out = SensorSamples(
        t_force=t_f,
        force=force,
        force_latency=lat_f,
        t_handle=t_m,
        handle=handle,
        handle_latency=lat_m,
        t_pose=t_p,
        pose_position=pose[:, :3],
        pose_velocity=pose[:, 3:],
        pose_latency=lat_p,
        t_control=t_c,
        gamma=c[:, RL.SC_G : RL.SC_G + 3],
        u_a=c[:, RL.SC_UA : RL.SC_UA + 3],
        v_h_est=c[:, RL.SC_VE : RL.SC_VE + 3],
        p_ref=c[:, RL.SC_PREF : RL.SC_PREF + 3],
        v_ref=c[:, RL.SC_VREF : RL.SC_VREF + 3],
        a_ref=c[:, RL.SC_AREF : RL.SC_AREF + 3],
        f_meas=c[:, RL.SC_FM : RL.SC_FM + 3],
        goal_index=c[:, RL.SC_GOAL].astype(np.int64),
        node_state=c[:, RL.SC_STATE].astype(np.int64),
        t_handle_velocity=t_v if measured else t_v[:0],
        handle_velocity=v_h if measured else v_h[:0],
        streams={k: v for k, v in by.items() if k != "handle_velocity" or measured},
        adaptation=None if s.controller.adaptation == "none" else c[:, RL.SC_AD : RL.SC_AD_END],
    )
    for v in [*vars(out).values(), *(a for t, x, _ in by.values() for a in (t, x))]:
        if isinstance(v, np.ndarray):
            v.flags.writeable = False
    return out


def simulate_realistic(
    scenario: Scenario,
    subject: Subject | None = None,
    realism: Realism | None = None,
    *,
    record_every: int = 1,
    f_near: float = F_NEAR_DEFAULT,
    keep_samples: bool = False,
    trajectory: bool = True,
    allow_unstable: bool = False,
    allow_coarse_step: bool = False,
) -> SimResult:
    """Simulate one scenario with a subject and a realism model (module docstring).

    ``subject=None`` uses the scenario's human as a passive mass–damper; ``realism=None`` the
    default :class:`~aeroguide.realism.Realism` (the paper's sensor rates, SG estimator,
    tracking model); ``keep_samples``, ``trajectory`` as in :func:`simulate_realistic_batch`.
    Refuses what :func:`simulate_realistic_batch` refuses.
    """
    run = RealisticRun(scenario, subject, realism if realism is not None else Realism())
    return simulate_realistic_batch(
        [run],
        record_every=record_every,
        f_near=f_near,
        keep_samples=keep_samples,
        trajectory=trajectory,
        allow_unstable=allow_unstable,
        allow_coarse_step=allow_coarse_step,
    )[0]


REALISTIC_SUMS = {
    f: getattr(RL, "RA_" + f.upper())
    for f in (*(f for f, _ in SUMS.fields), "near", "track", "verr2", "nve", "gstop")
}
"""Offsets of the realistic kernel's running sums (``realistic_layout.RA_*``) by the names of
the metrics table: its ``SUMS`` first, in order, then the realistic ones."""


def _measurements(rec: np.ndarray) -> dict[str, np.ndarray]:
    """The recorded sensor values as available, by signal name (:attr:`aeroguide.
    sensor_table.Part.signal`)."""
    out = {}
    for q, spec in enumerate(SENSORS):
        c = RL.RR_MEAS0 + RL.MEAS_OFFSET[q]
        if RL.MEAS_OFFSET[q] < 0:
            continue
        for part in spec.parts:
            w = len(truth_indices(part))
            out[part.signal] = rec[:, c : c + w] if w > 1 else rec[:, c]
            c += w
    return out


def _result(run: RealisticRun, p: dict, rec: np.ndarray, s_final, acc, smp, j) -> SimResult:
    s = p["scenario"]  # with the subject's m_H, b_H: what the loop simulated
    rec.flags.writeable = False

    def cols(c, w=3):
        return rec[:, c : c + w] if w > 1 else rec[:, c]

    t = cols(RL.RR_T, 1)
    v_h = cols(RL.RR_VH)
    sel = t >= t[-1] - s.sim.window - 1e-9
    cycles = stop_and_go_cycles(t[sel], np.hypot(v_h[sel, 0], v_h[sel, 1])) if sel.sum() else 0
    table = finalise(sums_of(acc, REALISTIC_SUMS))  # every metric but the event count
    metrics = {
        k: int(cycles) if k == "stop_and_go_cycles" else table[k] for k in REALISTIC_METRIC_NAMES
    }
    metrics.update(adaptation_metrics(s, rec))
    s_final.flags.writeable = False
    return SimResult(
        scenario=run.scenario,
        t=t,
        states=signals(
            t,
            p_h=cols(RL.RR_PH),
            v_h=v_h,
            p_v=cols(RL.RR_PV),
            v_v=cols(RL.RR_VV),
            p_ref=cols(RL.RR_PREF),
            v_ref=cols(RL.RR_VREF),
            extra_damping=cols(RL.RR_DB, 1),
            target_speed=cols(RL.RR_VT, 1),
            cue_gate=cols(RL.RR_GATE, 1),
            force_rms=cols(RL.RR_OSC, 1),
            **b_h_signal(s, rec),
        ),
        inputs=signals(t, u_a=cols(RL.RR_UA), gamma=cols(RL.RR_G), u_h=cols(RL.RR_UH)),
        outputs=signals(
            t,
            f_c=cols(RL.RR_F),
            tension=cols(RL.RR_TEN, 1),
            goal_index=cols(RL.RR_GOAL, 1).astype(np.int64),
            node_state=cols(RL.RR_STATE, 1).astype(np.int64),
        ),
        measurements=signals(t, **_measurements(rec)),
        estimates=signals(
            t,
            v_h_est=cols(RL.RR_VE),
            est_status=cols(RL.RR_EST, 1).astype(np.int64),
            **adaptation_signals(s, rec),
        ),
        final_state=s_final,
        metrics=metrics,
        seed=s.sim.seed,
        simulated_scenario=s,
        subject=p["subject"],
        realism=run.realism,
        node_config=p["node_config"],
        effective=p["effective"],
        node=p["node"],
        samples=None if smp is None else _samples(p, smp, j),
    )
