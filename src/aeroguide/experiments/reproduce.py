"""The paper's experimental validation (``sec:experimental_validation``) in simulation.

Three subjects × three instructed average walking speeds (0.075, 0.1, 0.2 m/s) × the two laws
Γ (``eqn:controller``) and Γ_H (``eqn:controllerVelFeedback``), with the paper's settings:
‖γ_xy‖ = 3 N, M_A = 5 kg, b_A = 13 kg/s for Γ and 180 / 100 / 60 kg/s for Γ_H
(Table ``tab:damping_summary``), rest length 1.5 m. The goal is far ahead (100 m) so that the
guidance stays saturated, the regime of Theorems ``thm:stability:posCtrlSat`` and
``thm:stability:posCtrlSat:Hvel``. Each run lasts 160 s; the metrics are over the last 80 s
(the *steady-state window*), after an 80 s warm-up: the subjects start from standing, and
their oral pace feedback (an integral action on the speed, :mod:`aeroguide.realism.subject`)
brings the average speed to the instructed one with time constants of about 15–35 s against the
robot (longer under the force oscillation of Γ_H at 0.2 m/s). Each run's metrics carry the
drift test of :mod:`aeroguide.analysis.convergence` (``converged``, ``unsettled``); with the
defaults every run passes (seeds 0–5). The robot starts at the steady-state cable angle
(``start``, see :meth:`ReproduceConfig.base_scenario`).

Issue #11 adds the arm ``gamma_h_adaptive``: Γ_H with ``controller.adaptation`` (RLS by
default, ``adaptation``) and one ``robot.b_a`` (``adaptive_b_a``) at every speed, no hand
tuning; and a walk whose instructed speed changes (0.075 → 0.2 → 0.1 m/s) under the fixed
gains tuned for the slow and the fast speed and under adaptation
(:mod:`aeroguide.experiments.changing_walk`).

Randomness: the subjects' traits come from ``SeedSequence([seed, 0])``; the sensor noise of a
run from ``SeedSequence([seed, 1, speed index, subject index])`` — the same noise for both laws,
so the laws are compared on common random numbers; the gait phase of a trial (where in the
stride the walk starts) from ``SeedSequence([seed, 2, speed index, subject index, law index])``,
one per run, as separate trials have. Runs go to parallel threads of the compiled
loop (:func:`aeroguide.sim.realistic.simulate_realistic_batch`); results do not depend on the
number of threads.

Examples
--------
>>> cfg = ReproduceConfig().with_updates(
...     {"duration": 4.0, "window": 2.0, "speeds": [0.2], "b_a_gamma_h": [60.0], "n_subjects": 1,
...      "changing_segment": 2.0, "changing_window": 1.0}
... )
>>> rep = run_reproduction(cfg)
>>> [(r["controller"], r["speed"], r["subject"]) for r in rep.runs]
[('gamma', 0.2, 1), ('gamma_h', 0.2, 1), ('gamma_h_adaptive', 0.2, 1)]
>>> [(w["arm"], w["segment"], w["speed"]) for w in rep.walk][:3]
[('slow_tuned', 0, 0.075), ('slow_tuned', 1, 0.2), ('slow_tuned', 2, 0.1)]
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from aeroguide.analysis.theory import damping_from_speed
from aeroguide.params import Positive, Scenario, with_dotted_updates
from aeroguide.realism import Realism, Subject, SubjectPopulation, draw_traits, make_subject
from aeroguide.realism.population import PopulationModel
from aeroguide.sim.realistic import gate_runs, simulate_realistic_batch
from aeroguide.sim.realistic_result import RealisticRun
from aeroguide.sim.response import SimResult

__all__ = [
    "ARMS",
    "LAWS",
    "ReproduceConfig",
    "Reproduction",
    "WindowSeries",
    "arm_run",
    "build_runs",
    "run_reproduction",
]

LAWS = ("gamma", "gamma_h")
"""Guidance laws compared: Γ (``eqn:controller``) and Γ_H (``eqn:controllerVelFeedback``)."""
ARMS = (*LAWS, "gamma_h_adaptive")
"""The arms of the reproduction: the laws, and Γ_H with ``controller.adaptation``
(``ReproduceConfig.adaptation``, issue #11: no hand tuning of b_A)."""


class ReproduceConfig(BaseModel):
    """Settings of the reproduction (defaults: the paper's, or documented assumptions)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    speeds: tuple[Positive, ...] = Field(
        (0.075, 0.1, 0.2), description="instructed average walking speeds v̄_H [m/s] (paper)"
    )
    b_a_gamma: Positive = Field(13.0, description="b_A for Γ [kg/s] (paper)")
    b_a_gamma_h: tuple[Positive, ...] = Field(
        (180.0, 100.0, 60.0), description="b_A for Γ_H per speed [kg/s] (tab:damping_summary)"
    )
    gamma_xy: Positive = Field(3.0, description="‖γ_xy‖ [N] (paper)")
    M_a: Positive = Field(5.0, description="admittance inertia M_A [kg] (paper)")
    l_c: Positive = Field(1.5, description="cable rest length [m] (paper)")
    n_subjects: Annotated[int, Field(ge=1)] = Field(3, description="subjects (paper: 3)")
    subjects: Literal["reactive", "passive"] = Field(
        "reactive",
        description='"reactive": realism.subject model; "passive": mass–damper b_H = ‖γ‖/v̄',
    )
    duration: Positive = Field(
        160.0,
        description="run length [s] (assumption: the subjects' pace settles before the window)",
    )
    window: Positive = Field(80.0, description="steady-state window at the end [s]")
    dt: Positive = Field(0.00125, description="physics step [s] (= 1/800 s, the force rate)")
    control_dt: Positive = Field(0.01, description="guidance-law period [s] (100 Hz)")
    goal_distance: Positive = Field(100.0, description="distance to the goal along x [m]")
    seed: Annotated[int, Field(ge=0)] = Field(0, description="master seed")
    f_near: Positive = Field(0.3, description="near-zero felt planar force threshold [N]")
    start: Literal["steady_angle", "rest"] = Field(
        "steady_angle",
        description='initial cable: "steady_angle", robot where the taut cable gives f_c = γ; '
        '"rest", robot straight above the standing human (as aeroguide simulate)',
    )
    record_every: Annotated[int, Field(ge=1)] = Field(8, description="record every n steps")
    realism: Realism = Field(default_factory=Realism)
    population: SubjectPopulation = Field(default_factory=SubjectPopulation)
    population_model: PopulationModel = Field(
        default_factory=PopulationModel,
        description="spread of each trait between subjects of a population study "
        "(reproduce --subjects N; aeroguide.realism.population)",
    )
    scenario: Scenario = Field(
        default_factory=Scenario, description="base scenario (cable k_c, m_h, k_h, f_z, ...)"
    )
    adaptation: Literal["rls", "kalman", "none"] = Field(
        "rls",
        description="estimator of the arm gamma_h_adaptive and of the changing walk's adaptive "
        'arm (controller.adaptation, settings scenario.adaptive); "none": neither is run',
    )
    adaptive_b_a: Positive = Field(
        32.0,
        description="robot.b_a of the adaptive arms [kg/s], the same at every speed: the "
        "vertical B_A (adaptation sets the planar one) and the cap of the fallback; default "
        "the certified fallback ratio·4·b_h_range[0] = 0.8·4·10 kg/s of [adaptive]",
    )
    changing_speeds: tuple[Positive, ...] = Field(
        (0.075, 0.2, 0.1),
        description="instructed speeds of the changing walk [m/s], one segment each "
        "(realism.Subject.speed_steps; issue #11); empty: no changing walk",
    )
    changing_segment: Positive = Field(
        60.0, description="length of each segment of the changing walk [s]"
    )
    changing_window: Positive = Field(
        30.0, description="steady-state window at the end of each segment of the walk [s]"
    )

    @model_validator(mode="after")
    def _consistent(self):
        if len(self.b_a_gamma_h) != len(self.speeds):
            raise ValueError(
                f"b_a_gamma_h = {_compact(self.b_a_gamma_h)} must have one entry per speed "
                f"(speeds = {_compact(self.speeds)})"
            )
        if self.window > self.duration:
            raise ValueError(f"window = {self.window} must not exceed duration = {self.duration}")
        if self.changing_window > self.changing_segment:
            raise ValueError(
                f"changing_window = {self.changing_window} must not exceed changing_segment = "
                f"{self.changing_segment}"
            )
        return self

    @property
    def arms(self) -> tuple[str, ...]:
        """The arms run at every speed: :data:`LAWS`, and ``gamma_h_adaptive`` unless
        ``adaptation = "none"``."""
        return LAWS if self.adaptation == "none" else ARMS

    def with_updates(self, updates: dict[str, Any]) -> ReproduceConfig:
        """A new validated config with dotted-path updates.

        Examples
        --------
        >>> ReproduceConfig().with_updates({"realism.tracking.mode": "ideal"}).realism.tracking.mode
        'ideal'
        """
        return with_dotted_updates(self, updates)

    def base_scenario(self) -> Scenario:
        """The scenario shared by all runs (law, b_A and seed are set per run).

        Initial state: the human stands at the origin and the robot is placed where the taut
        cable gives the human the desired force, ``f_c = γ = [‖γ_xy‖, 0, f_z]``
        (``eqn:cableForce_posCtrlHVelSat``), the same for both laws. Starting straight above
        the human instead makes the start-up of Γ_H very slow: with a near-vertical cable the
        planar restoring stiffness is only ``t_c / ‖l_c‖`` ≈ 3.5 N/m, and against b_A = 180 kg/s
        the cable inclines with a time constant of about 50 s
        (:mod:`aeroguide.analysis.settling`). ``start = "rest"`` starts that way.
        """
        s = self.scenario.with_updates(
            {
                "cable.l_c": self.l_c,
                "robot.M_a": self.M_a,
                "controller.gamma_max": self.gamma_xy,
                "reference.p_h": (self.goal_distance, 0.0, 0.0),
                "reference.waypoints": (),
                "sim.duration": self.duration,
                "sim.metrics_window": self.window,
                "sim.dt": self.dt,
                "sim.control_dt": self.control_dt,
                "initial.p_h": (0.0, 0.0, 0.0),
                "initial.v_h": (0.0, 0.0, 0.0),
                "initial.v_r": (0.0, 0.0, 0.0),
            }
        )
        if self.start == "rest":
            return s.with_updates({"initial.p_r": None})
        f = np.array([self.gamma_xy, 0.0, s.controller.f_z])
        length = s.cable.l_c + float(np.linalg.norm(f)) / s.cable.k_c
        p_r = f / np.linalg.norm(f) * length
        return s.with_updates({"initial.p_r": tuple(float(v) for v in p_r)})


def _compact(values) -> str:
    return "[" + ",".join(f"{v:g}" for v in values) + "]"


def _run_seed(seed: int, i_speed: int, i_subject: int) -> int:
    return int(np.random.SeedSequence([seed, 1, i_speed, i_subject]).generate_state(1)[0])


def _trial_phase(seed: int, i_speed: int, i_subject: int, i_law: int) -> float:
    """Gait phase [rad] of one trial: a walk starts at a random point of the stride, so the
    phase is drawn per run, not kept per subject (a shared phase phase-locks the subject mean
    and makes the ripple of Γ and Γ_H coincide)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 2, i_speed, i_subject, i_law]))
    return float(rng.uniform(0.0, 2.0 * np.pi))


def build_runs(config: ReproduceConfig) -> tuple[list[dict], list[RealisticRun]]:
    """The run descriptions (controller, speed, subject, gains) and the runs, in order
    speed → subject → law."""
    base = config.base_scenario()
    traits = draw_traits(
        config.population,
        config.n_subjects,
        np.random.default_rng(np.random.SeedSequence([config.seed, 0])),
    )
    info, runs = [], []
    for i, v in enumerate(config.speeds):
        b_h_nominal = float(damping_from_speed(config.gamma_xy, v))
        for k, tr in enumerate(traits):
            if config.subjects == "passive":
                sub = Subject.passive(b_h_nominal, m_h=base.human.m_h)
            else:
                sub = make_subject(tr, config.population, v, config.gamma_xy)
            for j in range(len(config.arms)):
                phase = _trial_phase(config.seed, i, k, j)
                d, run = arm_run(
                    config, base, j, i, k + 1, sub, _run_seed(config.seed, i, k), phase
                )
                info.append(d)
                runs.append(run)
    return info, runs


def arm_run(
    config: ReproduceConfig,
    base: Scenario,
    i_law: int,
    i_speed: int,
    subject_no: int,
    subject: Subject,
    seed: int,
    phase: float,
) -> tuple[dict, RealisticRun]:
    """One run of the experiment: arm ``ARMS[i_law]`` at ``config.speeds[i_speed]`` for
    subject number ``subject_no`` (1-based) with its sensor-noise ``seed`` and trial gait
    ``phase`` [rad] (set on a reactive subject); its description and the run. The adaptive
    arm is Γ_H with ``controller.adaptation = config.adaptation`` and ``robot.b_a =
    config.adaptive_b_a`` at every speed."""
    arm, v = ARMS[i_law], config.speeds[i_speed]
    law = "gamma" if arm == "gamma" else "gamma_h"
    b_a = {"gamma": config.b_a_gamma, "gamma_h": config.b_a_gamma_h[i_speed]}.get(
        arm, config.adaptive_b_a
    )
    if subject.is_reactive:
        subject = subject.model_copy(update={"gait_phase": phase})
    updates = {"name": f"{arm}-v{v:g}-s{subject_no}", "controller.law": law, "robot.b_a": b_a}
    if arm == "gamma_h_adaptive":
        updates["controller.adaptation"] = config.adaptation
    s = base.with_updates({**updates, "sim.seed": seed})
    info = {
        "controller": arm,
        "speed": float(v),
        "subject": subject_no,
        "b_a": float(b_a),
        "b_h_nominal": float(damping_from_speed(config.gamma_xy, v)),
        "b_h_subject": float(subject.b_h),
        "seed": s.sim.seed,
    }
    return info, RealisticRun(s, subject, config.realism)


@dataclass(frozen=True, eq=False)
class WindowSeries:
    """One run's signals over its steady-state window ``t ≥ T − window``, each shape (n,).

    Attributes
    ----------
    t : time from the window start [s]
    force_error : ‖γ_xy − f_c,xy‖ [N]
    speed : ‖v_H,xy‖ [m/s]
    felt_force : ‖f_c,xy‖ [N]
    tension : cable tension [N]
    """

    t: np.ndarray
    force_error: np.ndarray
    speed: np.ndarray
    felt_force: np.ndarray
    tension: np.ndarray

    @classmethod
    def of(cls, res: SimResult) -> WindowSeries:
        """The window of a result (its recorded samples)."""
        sel = res.t >= res.t[-1] - res.window - 1e-9
        f_c = res.outputs["f_c"][sel]
        return cls(
            t=res.t[sel] - res.t[sel][0],
            force_error=res.force_error[sel],
            speed=res.speed[sel],
            felt_force=np.hypot(f_c[:, 0], f_c[:, 1]),
            tension=res.outputs["tension"][sel],
        )


@dataclass(frozen=True, eq=False)
class Reproduction:
    """Outcome of :func:`run_reproduction`.

    Attributes
    ----------
    config : ReproduceConfig
    runs : list of dict
        One per run: ``controller``, ``speed``, ``subject``, gains, the metrics of
        :data:`aeroguide.sim.realistic_result.REALISTIC_METRIC_NAMES`, ``converged`` (bool)
        and ``unsettled`` (the metrics that fail the drift test of
        :mod:`aeroguide.analysis.convergence`).
    series : list of WindowSeries
        Per run, its signals over the steady-state window.
    estimator_delay : float
        Group delay at 0 Hz of the velocity estimator plus the handle latency [s].
    elapsed : float
        Wall time of the simulations [s].
    results : list of aeroguide.sim.response.SimResult
        The recorded runs, in the order of ``runs`` (e.g. for ROS 2 bags).
    walk : list of dict
        The changing walk, one row per arm, subject and segment
        (:func:`aeroguide.experiments.changing_walk.segment_rows`; empty without it).
    walk_elapsed : float
        Wall time of the changing walk's simulations [s].
    """

    config: ReproduceConfig
    runs: list[dict]
    series: list[WindowSeries] = field(repr=False)
    estimator_delay: float
    elapsed: float
    results: list[SimResult] = field(default_factory=list, repr=False)
    walk: list[dict] = field(default_factory=list)
    walk_elapsed: float = 0.0


def run_reproduction(
    config: ReproduceConfig | None = None,
    progress: Callable[[int, int], None] | None = None,
    chunk: int | None = None,
    *,
    keep_samples: bool = False,
    allow_coarse_step: bool = False,
) -> Reproduction:
    """Run the whole reproduction.

    Then the changing walk (:mod:`aeroguide.experiments.changing_walk`) unless
    ``changing_speeds`` is empty or ``adaptation = "none"``.

    The paper's Γ_H gain at the slowest speed, b_A = 180 kg/s against b_H ≈ 40 kg/s, exceeds
    the sufficient bound b_A < 4 b_H (Theorem ``thm:stability:velFeedback:diagonalDamping``);
    the paper ran it, and so does the reproduction (``allow_unstable=True``; the report says
    so). A too coarse ``dt`` / ``control_dt`` is refused (:class:`aeroguide.sim.
    CoarseStepError`) unless ``allow_coarse_step``.

    Parameters
    ----------
    config : ReproduceConfig, optional
    progress : callable ``(done, total)``, optional
        Called after each chunk of runs.
    chunk : int, optional
        Runs per parallel call (default: all at once without ``progress``, else the number of
        numba threads); results do not depend on it.
    keep_samples : bool
        Keep every sensor sample and control tick of each run (``SimResult.samples``,
        needed for ROS 2 bags at the sensors' rates; 8.0 MB per 160 s run).
    allow_coarse_step : bool
        Run even if the step is too coarse (:mod:`aeroguide.analysis.step_size`).
    """
    import numba

    config = config or ReproduceConfig()
    info, runs = build_runs(config)
    gate_runs(runs, allow_unstable=True, allow_coarse_step=allow_coarse_step)  # before any run
    size = len(runs) if chunk is None and progress is None else (chunk or numba.get_num_threads())
    results = []
    t0 = time.perf_counter()
    for a in range(0, len(runs), size):
        results += simulate_realistic_batch(
            runs[a : a + size],
            record_every=config.record_every,
            f_near=config.f_near,
            keep_samples=keep_samples,
            allow_unstable=True,  # the paper's b_A = 180 arm; gated above
            allow_coarse_step=True,
        )
        if progress is not None:
            progress(len(results), len(runs))
    elapsed = time.perf_counter() - t0
    out, series = [], []
    for d, res in zip(info, results, strict=True):
        conv = res.convergence
        unsettled = [k for k, ok in conv.flags.items() if not ok]
        out.append({**d, **res.metrics, "converged": not unsettled, "unsettled": unsettled})
        series.append(WindowSeries.of(res))
    delay = results[0].effective["estimator_delay"] + results[0].effective["handle_latency"]
    walk, t1 = [], time.perf_counter()
    if config.changing_speeds and config.adaptation != "none":
        from aeroguide.experiments.changing_walk import run_changing_walk

        walk = run_changing_walk(config, allow_coarse_step=allow_coarse_step)[0]
    walk_elapsed = time.perf_counter() - t1
    return Reproduction(
        config, out, series, float(delay), float(elapsed), results, walk, float(walk_elapsed)
    )
