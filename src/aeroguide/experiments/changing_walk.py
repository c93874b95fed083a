"""The walk whose instructed speed changes (issue #11 item 5): fixed Γ_H gains against adaptation.

The reproduction's subjects (the same traits, :func:`aeroguide.realism.draw_traits` with
``SeedSequence([seed, 0])``) walk one segment of ``changing_segment`` seconds at each speed of
``ReproduceConfig.changing_speeds`` (default 0.075 → 0.2 → 0.1 m/s): the subject's own speed
schedule, :attr:`aeroguide.realism.Subject.speed_steps`, with its damping stepping to
``‖γ_xy‖ / v̄_H`` times the subject's factor at each change (``Subject.b_h_steps``,
:func:`aeroguide.realism.make_subject`). Three arms of Γ_H (:data:`WALK_ARMS`):

- ``slow_tuned``: the fixed b_A the paper tuned for its slowest speed (``b_a_gamma_h`` at the
  smallest of ``speeds``: 180 kg/s);
- ``fast_tuned``: the fixed b_A tuned for its fastest speed (60 kg/s);
- ``adaptive``: ``controller.adaptation = ReproduceConfig.adaptation`` with ``robot.b_a =
  adaptive_b_a`` (:mod:`aeroguide.runtime.adaptation`).

The arms of a subject share the sensor noise (``SeedSequence([seed, 3, subject])``: common
random numbers) and each run draws its gait phase (``SeedSequence([seed, 4, subject, arm])``).

Per segment (:func:`segment_rows`), on the last ``changing_window`` seconds of the segment
(the steady part): the mean and std of the force error ``‖γ_xy − f_c,xy‖``, the felt planar
force, the human speed and the mean b_A in use; over the whole segment: the slack share, the
subject's gate stops (walk → stop switches of the recorded cue, sampled every
``record_every`` steps), the stop-and-go cycles of the body speed
(:func:`aeroguide.analysis.metrics.stop_and_go_cycles`), the verdict of the stability map's
simulation check (:func:`aeroguide.experiments.stability_map.sim_status`: ``ok``,
``oscillating``, ``growing`` or ``diverged``, from the felt force's oscillation envelope, the
slack share and the state at the segment's end), ``force_error_peak``, the largest 3 s
running mean of the force error (the transient after a change) and, after a change, the
convergence times: ``speed_settling_s``, until the 3 s running mean of the speed stays within
:data:`SPEED_BAND` of the new instructed speed (NaN: not within the segment), and, for the
adaptive arm, ``b_h_reconverge_s``, the time until b̂_H is back within 10 % of the
subject's b_H (:mod:`aeroguide.sim.adaptation_result`; NaN: not within 10 % at the
segment's end).
"""

from __future__ import annotations

import math

import numpy as np

from aeroguide.analysis.metrics import stop_and_go_cycles
from aeroguide.experiments.stability_map import force_envelope, sim_status
from aeroguide.realism import Subject, draw_traits, make_subject
from aeroguide.sim.realistic import gate_runs, simulate_realistic_batch
from aeroguide.sim.realistic_result import RealisticRun
from aeroguide.sim.response import SimResult

__all__ = [
    "RUNNING_MEAN_S",
    "SPEED_BAND",
    "WALK_ARMS",
    "changing_runs",
    "run_changing_walk",
    "segment_rows",
]

WALK_ARMS = ("slow_tuned", "fast_tuned", "adaptive")
"""The arms of the changing walk (module notes)."""
SPEED_BAND = 0.1
"""Relative band about the instructed speed within which the running speed counts as settled."""
RUNNING_MEAN_S = 3.0
"""Length of the running means of the settling times [s] (longer than a stride at these
speeds, 1.4–2.3 s, so the gait ripple averages out)."""


def _schedule(config) -> tuple[float, tuple[tuple[float, float], ...]]:
    v = config.changing_speeds
    return v[0], tuple((i * config.changing_segment, float(x)) for i, x in enumerate(v) if i)


def _fixed_b_a(config) -> dict[str, float]:
    speeds = list(config.speeds)
    return {
        "slow_tuned": float(config.b_a_gamma_h[speeds.index(min(speeds))]),
        "fast_tuned": float(config.b_a_gamma_h[speeds.index(max(speeds))]),
    }


def changing_runs(config) -> tuple[list[dict], list[RealisticRun]]:
    """The run descriptions (``arm``, ``subject``, ``b_a``, ``seed``) and the runs of the
    changing walk of ``config`` (a :class:`~aeroguide.experiments.reproduce.ReproduceConfig`),
    in order subject → arm."""
    v0, steps = _schedule(config)
    duration = config.changing_segment * len(config.changing_speeds)
    base = config.with_updates(
        {"duration": duration, "window": config.changing_window}
    ).base_scenario()
    base = base.with_updates({"controller.law": "gamma_h"})
    traits = draw_traits(
        config.population,
        config.n_subjects,
        np.random.default_rng(np.random.SeedSequence([config.seed, 0])),
    )
    fixed = _fixed_b_a(config)
    info, runs = [], []
    for k, tr in enumerate(traits):
        if config.subjects == "passive":
            g = config.gamma_xy
            sub = Subject.passive(g / v0, m_h=base.human.m_h).model_copy(
                update={"b_h_steps": tuple((t, g / v) for t, v in steps)}
            )
        else:
            sub = make_subject(tr, config.population, v0, config.gamma_xy, steps)
        seed = int(np.random.SeedSequence([config.seed, 3, k]).generate_state(1)[0])
        for j, arm in enumerate(WALK_ARMS):
            rng = np.random.default_rng(np.random.SeedSequence([config.seed, 4, k, j]))
            phase = float(rng.uniform(0.0, 2.0 * math.pi))
            s_arm = sub.model_copy(update={"gait_phase": phase}) if sub.is_reactive else sub
            upd = {"name": f"walk-{arm}-s{k + 1}", "sim.seed": seed}
            if arm == "adaptive":
                upd["controller.adaptation"] = config.adaptation
                upd["robot.b_a"] = config.adaptive_b_a
            else:
                upd["robot.b_a"] = fixed[arm]
            info.append({"arm": arm, "subject": k + 1, "b_a": upd["robot.b_a"], "seed": seed})
            runs.append(RealisticRun(base.with_updates(upd), s_arm, config.realism))
    return info, runs


def _running_mean(x: np.ndarray, n: int) -> np.ndarray:
    c = np.cumsum(np.concatenate([[0.0], x]))
    return (c[n:] - c[:-n]) / n


def _settled_after(t: np.ndarray, ok: np.ndarray) -> float:
    """Time from ``t[0]`` after which ``ok`` holds to the end (NaN if not at the end)."""
    if ok.size == 0 or not ok[-1]:
        return math.nan
    bad = np.flatnonzero(~ok)
    return 0.0 if bad.size == 0 else float(t[bad[-1] + 1] - t[0])


def segment_rows(config, info: list[dict], results: list[SimResult]) -> list[dict]:
    """One row per run and segment (module notes)."""
    seg, win = config.changing_segment, config.changing_window
    rows = []
    for d, res in zip(info, results, strict=True):
        t, fe, sp = res.t, res.force_error, res.speed
        fc = res.outputs["f_c"]
        felt = np.hypot(fc[:, 0], fc[:, 1])
        tension = res.outputs["tension"].ravel()
        gate = res.states["cue_gate"].ravel()
        b_a = res.estimates["b_a"] if "b_a" in res.estimates else np.full(t.size, d["b_a"])
        b_h = res.states["b_h"].ravel() if "b_h" in res.states else np.full(t.size, math.nan)
        h = float(t[1] - t[0])
        n_mean = max(1, round(RUNNING_MEAN_S / h))
        for i, v in enumerate(config.changing_speeds):
            t0, t1 = i * seg, (i + 1) * seg
            last = i == len(config.changing_speeds) - 1
            whole = (t >= t0 - 1e-9) & ((t < t1 - 1e-9) | last)
            steady = whole & (t >= t1 - win - 1e-9)
            ts = t[whole]
            end = np.flatnonzero(whole)[-1]
            x_end = np.concatenate([res.states[k][end] for k in ("p_h", "v_h", "p_v", "v_v")])
            env = force_envelope(t[steady], felt[steady][None, :])
            slack = float(np.mean(tension[whole] <= 0.0))
            status = sim_status(
                x_end[None, :],
                {"slack_fraction": np.array([slack]),
                 "node_rejected": np.array([res.metrics.get("node_rejected", 0.0)])},
                [res.scenario],
                env,
            )[0]  # fmt: skip
            g = gate[whole]
            row = {
                **d,
                "segment": i,
                "speed": float(v),
                "b_h": float(b_h[steady].mean()),
                "b_a_mean": float(b_a[steady].mean()),
                "force_error_mean": float(fe[steady].mean()),
                "force_error_std": float(fe[steady].std()),
                "cable_force_planar_mean": float(felt[steady].mean()),
                "human_speed_mean": float(sp[steady].mean()),
                "slack_fraction": slack,
                "gate_stops": int(np.sum((g[:-1] > 0.5) & (g[1:] < 0.5))),
                "stop_and_go_cycles": int(stop_and_go_cycles(ts, sp[whole])),
                "status": str(status),
                "force_error_peak": math.nan,
                "speed_settling_s": math.nan,
                "b_h_reconverge_s": math.nan,
            }
            if ts.size > n_mean:
                row["force_error_peak"] = float(_running_mean(fe[whole], n_mean).max())
            if i > 0 and ts.size > n_mean:
                vm = _running_mean(sp[whole], n_mean)
                tm = ts[n_mean - 1 :]
                settled = _settled_after(tm, np.abs(vm - v) <= SPEED_BAND * v)
                row["speed_settling_s"] = float(settled + (tm[0] - ts[0]))
                row["b_h_reconverge_s"] = float(
                    res.metrics.get(f"b_h_reconverge_time_{i - 1}", math.nan)
                )
            rows.append(row)
    return rows


def run_changing_walk(
    config, *, allow_coarse_step: bool = False
) -> tuple[list[dict], list[SimResult]]:
    """Run the changing walk of ``config``; its :func:`segment_rows` and the results (the
    slow-tuned arm exceeds Theorem 5's sufficient bound once the human speeds up; it runs,
    ``allow_unstable=True``, as the paper's gains do)."""
    info, runs = changing_runs(config)
    gate_runs(runs, allow_unstable=True, allow_coarse_step=allow_coarse_step, warn=False)
    results = simulate_realistic_batch(
        runs,
        record_every=config.record_every,
        f_near=config.f_near,
        allow_unstable=True,
        allow_coarse_step=True,
    )
    return segment_rows(config, info, results), results
