"""Human subjects: the paper's mass–damper plus gait, speed keeping and reactions.

Built from what the paper reports (section EXPERIMENTAL VALIDATION) and from physics; every
number that the paper does not give is an assumption named as such.

Body (``eqn:humanModel``): ``m_H a_B = f_c,xy − b_H v_B + u_H`` on the ground, with
``b_H ≈ ‖γ_xy‖ / v̄_H`` from the instructed average speed (Table ``tab:damping_summary``).

Handle and gait: the cable is held at the handle ``p_H = p_B + d``; the handle velocity is a
*biased sinusoid* around the body velocity (the gait model the paper cites, ``vyas2021``)::

    ḋ = α sin(2π f_step t + φ) v_B − d / τ_leak

so that ``v_H = v_B + ḋ ≈ v_B (1 + α sin(...))``: a ripple of relative amplitude α at the step
frequency, only while walking (the leak keeps the offset bounded when v_B changes).

Intent (``u_H``): the subjects were told to follow the force (``u_H ≈ 0``) but were also given
oral feedback to keep the average speed v̄_H. Speed keeping is modelled as a force along the
*perceived* planar force direction ``ê`` that drives the speed towards the target, ``k_keep (v_t
− ‖v_B‖) ê`` with ``k_keep = m_H / τ_keep``. The oral feedback ("increase, decrease or maintain
the current speed") acts on the subject's own pace: the commanded speed is ``v̄_H + c`` with ``ċ
= k_oral (v̄_H − ‖v_B‖)`` (``|c| ≤ v̄_H``), an integral action that makes the *average* speed
the instructed one, as the experiment ensured; without it a proportional speed keeper settles
below v̄_H wherever the felt force brakes it. The gain ``k_oral = (1 + b_H / k_keep) / τ_oral``
(:attr:`Subject.oral_gain`) makes ``τ_oral`` the time constant of the pace correction of a
subject walking alone: a change ``δc`` of the commanded speed moves the speed only by ``k_keep
/ (b_H + k_keep) · δc`` (the speed keeper works against the damping), so ``ċ = (v̄_H − ‖v_B‖) /
τ_oral`` would close a speed error with ``τ_oral (1 + b_H / k_keep)`` ≈ 13–19 s at τ_oral =
10 s. Against the robot (b_A under Γ, the stiffening below) it is still slower: ≈ 15–35 s in
the reproduction. The guidance cue is the delayed (reaction delay)
felt planar force ``f̃``. Stopping is a discrete decision (the paper: "the cable can become
slack, effectively making the human stop and wait for a non-zero guiding force"): a walking
subject stops when ``‖f̃‖ < f_perceive`` and walks again when ``‖f̃‖ > f_follow`` (hysteresis;
``g = 1`` walking, ``g = 0`` stopped). Stopped, it brakes actively, ``−(1 − g) k_stop v_B`` with
``k_stop = m_H / τ_stop``. The subject stands at t = 0. When the felt force oscillates (RMS
``σ_f`` of ``‖f̃‖`` about its running mean, time constant ``τ_osc``; the mean starts at the force
felt at t = 0, ``σ_f`` at zero, as if the subject had stood still before) the subject stiffens and
slows down (the paper: "the human instinctively increases their internal damping and slows down
when the system starts to become unstable"): ``Δb = stiffening · b_H · o`` and ``v_t = (v̄_H +
c)(1 − slowing · o)`` with ``o = min(1, σ_f / osc_ref)``. In total::

    u_H = u_intent + g k_keep (v_t − ‖v_B‖) ê − (1 − g) k_stop v_B − Δb v_B

A walk whose instructed speed changes (``speed_steps``, e.g. 0.075 → 0.2 → 0.1 m/s, issue
#11): the oral feedback's target ``v̄_H`` is piecewise constant in time, from the first
physics step ``t_k ≥ t_i`` on (the oral correction ``c`` carries over, inside the new clamp
``|c| ≤ v̄_H``), and the subject's damping steps with it (``b_h_steps``, built by
:func:`make_subject` as ``‖γ_xy‖ / v_i`` times the subject's factor; in the realistic
simulator they replace the scenario's ``human.b_h_steps``).

A subject with ``v_target = None`` is *passive*: ``u_H = u_intent`` and no gait ripple unless
``gait_ratio > 0`` — the paper's model, for the checks of Theorems 2 and 5.

The compiled implementation of these equations, shared by the realistic simulator, the SIL
plant and ``simulate(scenario, subject=...)``, is :mod:`aeroguide.realism.subject_model`.

Examples
--------
>>> import numpy as np
>>> traits = draw_traits(SubjectPopulation(), 3, np.random.default_rng(0))
>>> s = make_subject(traits[0], SubjectPopulation(), v_bar=0.1, gamma_xy_norm=3.0)
>>> s.v_target, round(s.b_h / 30.0, 3) == round(traits[0].b_h_factor, 3)
(0.1, True)
>>> Subject.passive(30.0).is_reactive
False
"""

from __future__ import annotations

import itertools
import math
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from aeroguide.params import MAX_B_H_STEPS, Finite, NonNegative, Positive

__all__ = [
    "MAX_SPEED_STEPS",
    "Subject",
    "SubjectPopulation",
    "SubjectTraits",
    "draw_traits",
    "make_subject",
]

MAX_SPEED_STEPS = 8
"""Most entries of ``Subject.speed_steps`` (a fixed-size block of the compiled subject)."""


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Subject(_Frozen):
    """One walking human (see the module docstring for the equations)."""

    m_h: Positive = Field(75.0, description="body mass m_H [kg]")
    b_h: Positive = Field(30.0, description="apparent damping b_H [kg/s] (tab:damping_summary)")
    u_intent: tuple[Finite, Finite, Finite] = Field(
        (0.0, 0.0, 0.0), description="constant intent force [N] (paper: ≈ 0)"
    )
    v_target: Positive | None = Field(
        None, description="instructed speed v̄_H [m/s]; None: passive mass–damper"
    )
    tau_keep: Positive = Field(1.5, description="speed-keeping time constant [s]")
    tau_oral: Positive | None = Field(
        10.0,
        description="time constant of the pace correction by oral feedback, walking alone "
        "[s]; None: none",
    )
    reaction_delay: NonNegative = Field(
        0.2, description="delay of the perceived force [s] (rounded to sim.dt)"
    )
    f_perceive: NonNegative = Field(
        0.3, description="felt planar force below which a walking subject stops [N]"
    )
    f_follow: Positive = Field(
        0.8, description="felt planar force above which a stopped subject walks [N]"
    )
    tau_stop: Positive = Field(0.7, description="braking time constant without a cue [s]")
    stiffening: NonNegative = Field(1.0, description="extra damping at full oscillation / b_H")
    slowing: Annotated[float, Field(ge=0, lt=1)] = Field(
        0.3, description="fraction of v_target given up at full oscillation"
    )
    osc_ref: Positive = Field(0.5, description="force RMS of full oscillation response [N]")
    osc_tau: Positive = Field(2.0, description="time constant of the oscillation detector [s]")
    gait_ratio: NonNegative = Field(0.0, description="relative handle-velocity ripple α [-]")
    step_frequency: Positive = Field(1.0, description="step frequency f_step [Hz]")
    gait_phase: Finite = Field(0.0, description="gait phase φ [rad]")
    gait_leak: Positive = Field(2.0, description="leak τ_leak of the handle offset [s]")
    speed_steps: tuple[tuple[NonNegative, Positive], ...] = Field(
        (),
        description="a walk whose instructed speed changes: [[t1, v1], ...], v̄_H [m/s] from "
        "t_i [s] on (piecewise constant, times increasing; before t1: v_target); reactive only",
    )
    b_h_steps: tuple[tuple[NonNegative, Positive], ...] = Field(
        (),
        description="the subject's damping steps [[t1, b1], ...], planar b_H [kg/s] from t_i "
        "[s] on (as human.b_h_steps, which they replace in the realistic simulator)",
    )

    @field_validator("speed_steps", "b_h_steps")
    @classmethod
    def _increasing(cls, v, info):
        times = [t for t, _ in v]
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise ValueError(f"{info.field_name}: step times must increase strictly, got {times}")
        most = MAX_SPEED_STEPS if info.field_name == "speed_steps" else MAX_B_H_STEPS
        if len(v) > most:
            raise ValueError(f"{info.field_name}: at most {most} steps, got {len(v)}")
        return v

    @model_validator(mode="after")
    def _speed_steps_need_a_speed(self):
        if self.speed_steps and self.v_target is None:
            raise ValueError(
                f"speed_steps = {[list(x) for x in self.speed_steps]} needs a reactive subject "
                "(v_target given): a passive mass–damper keeps no speed"
            )
        return self

    def speed_at(self, t: float) -> float | None:
        """The instructed speed v̄_H [m/s] at ``t`` [s] (``speed_steps``; None if passive).

        Examples
        --------
        >>> s = Subject(v_target=0.075, speed_steps=((60.0, 0.2), (120.0, 0.1)))
        >>> s.speed_at(0.0), s.speed_at(60.0), s.speed_at(200.0)
        (0.075, 0.2, 0.1)
        """
        v = self.v_target
        for t_i, v_i in self.speed_steps:
            if t >= t_i:
                v = v_i
        return v

    def human_updates(self) -> dict:
        """The scenario's ``human.*`` the subject replaces in the realistic simulator: its
        ``m_h`` and ``b_h``, and its ``b_h_steps`` when it has any.

        Examples
        --------
        >>> Subject(b_h=40.0, b_h_steps=((60.0, 15.0),)).human_updates()["human.b_h_steps"]
        ((60.0, 15.0),)
        """
        out: dict = {"human.m_h": self.m_h, "human.b_h": self.b_h}
        if self.b_h_steps:
            out["human.b_h_steps"] = self.b_h_steps
        return out

    @property
    def is_reactive(self) -> bool:
        """Whether the subject keeps a speed and reacts (``v_target`` given)."""
        return self.v_target is not None

    @property
    def k_keep(self) -> float:
        """Speed-keeping gain ``m_H / τ_keep`` [kg/s]."""
        return self.m_h / self.tau_keep

    @property
    def k_stop(self) -> float:
        """Braking gain ``m_H / τ_stop`` [kg/s]."""
        return self.m_h / self.tau_stop

    @property
    def oral_gain(self) -> float:
        """Integral gain ``k_oral = (1 + b_H / k_keep) / τ_oral`` of the oral feedback [1/s]
        (0 without oral feedback or for a passive subject).

        Examples
        --------
        >>> s = Subject(b_h=50.0, m_h=75.0, tau_keep=1.5, v_target=0.1, tau_oral=10.0)
        >>> s.oral_gain  # (1 + 50/50) / 10 s
        0.2
        """
        if not (self.is_reactive and self.tau_oral):
            return 0.0
        return (1.0 + self.b_h / self.k_keep) / self.tau_oral

    @classmethod
    def passive(cls, b_h: float, m_h: float = 70.0, u_intent=(0.0, 0.0, 0.0)) -> Subject:
        """The paper's mass–damper (``eqn:humanModel``): no gait, no speed keeping, no reaction."""
        return cls(m_h=m_h, b_h=b_h, u_intent=tuple(u_intent), v_target=None, reaction_delay=0.0)


class SubjectPopulation(_Frozen):
    """Nominal subject and the seeded spread between subjects.

    Each subject draws one standard normal ``z_k`` per trait; a trait is
    ``nominal · exp(spread · z_k)`` (log-normal: positive, relative spread about ``spread``), the
    gait phase is uniform in [0, 2π) (a default: the phase belongs to a trial rather than to a
    person, and the reproduction draws one per run). The same person keeps its traits at every
    speed and under both laws. The step frequency falls with speed as
    ``f_ref · sqrt(v̄_H / v_ref)`` (assumption: cadence decreases with walking speed; square-root
    form, f_ref = 1.8 Hz at 1.3 m/s, typical of normal walking). All nominal values are
    assumptions of adult walking, except b_H (paper).
    """

    m_h: Positive = Field(75.0, description="nominal body mass [kg] (assumption: adult)")
    tau_keep: Positive = Field(1.5, description="nominal speed-keeping time constant [s]")
    tau_oral: Positive | None = Field(
        10.0,
        description="time constant of the pace correction by oral feedback, walking alone [s] "
        "(assumption: the experimenter corrects the pace over ~10 s); None: none",
    )
    reaction_delay: NonNegative = Field(
        0.2, description="nominal reaction delay [s] (assumption: haptic reaction ~0.2 s)"
    )
    f_perceive: NonNegative = Field(
        0.3,
        description="nominal stop threshold [N] (assumption: a pull below ~10% of γ is "
        "not taken as a cue)",
    )
    f_follow: Positive = Field(
        0.8, description="nominal walk-again threshold [N] (assumption: hysteresis 0.5 N)"
    )
    tau_stop: Positive = Field(0.7, description="nominal braking time constant [s]")
    stiffening: NonNegative = Field(1.0, description="nominal relative stiffening [-]")
    slowing: Annotated[float, Field(ge=0, lt=1)] = Field(0.3, description="nominal slowing [-]")
    osc_ref: Positive = Field(0.5, description="nominal oscillation reference [N]")
    osc_tau: Positive = Field(2.0, description="oscillation detector time constant [s]")
    gait_ratio: NonNegative = Field(
        0.2, description="nominal relative handle-velocity ripple α (assumption; form: vyas2021)"
    )
    step_frequency_ref: Positive = Field(1.8, description="step frequency at v_ref [Hz]")
    v_ref: Positive = Field(1.3, description="reference walking speed of the cadence law [m/s]")
    spread: NonNegative = Field(0.15, description="log-normal relative spread of every trait")


TRAITS = (
    "m_h",
    "b_h",
    "tau_keep",
    "reaction_delay",
    "f_perceive",
    "tau_stop",
    "stiffening",
    "osc_ref",
    "gait_ratio",
    "step_frequency",
)
"""Traits that vary between subjects, in the order of the normal draws."""


class SubjectTraits(_Frozen):
    """Multipliers of one subject (``exp(spread · z)``) and its gait phase."""

    index: int = Field(description="subject number, 1-based")
    m_h_factor: Positive
    b_h_factor: Positive
    tau_keep_factor: Positive
    reaction_delay_factor: Positive
    f_perceive_factor: Positive
    tau_stop_factor: Positive
    stiffening_factor: Positive
    osc_ref_factor: Positive
    gait_ratio_factor: Positive
    step_frequency_factor: Positive
    gait_phase: Finite


def draw_traits(
    population: SubjectPopulation, n: int, rng: np.random.Generator
) -> tuple[SubjectTraits, ...]:
    """Draw ``n`` subjects' traits from ``rng`` (``len(TRAITS)`` normals and a phase each)."""
    if n < 1:
        raise ValueError(f"n must be >= 1 subjects, got {n}")
    out = []
    for i in range(n):
        z = rng.standard_normal(len(TRAITS))
        phase = float(rng.uniform(0.0, 2.0 * math.pi))
        factors = {f"{name}_factor": float(np.exp(population.spread * zk)) for name, zk in
                   zip(TRAITS, z, strict=True)}  # fmt: skip
        out.append(SubjectTraits(index=i + 1, gait_phase=phase, **factors))
    return tuple(out)


def make_subject(
    traits: SubjectTraits,
    population: SubjectPopulation,
    v_bar: float,
    gamma_xy_norm: float,
    speed_steps: tuple[tuple[float, float], ...] = (),
) -> Subject:
    """The subject ``traits`` instructed to walk at ``v_bar`` [m/s] under ‖γ_xy‖ [N].

    ``b_H = ‖γ_xy‖ / v̄_H`` times the subject's factor (Table ``tab:damping_summary``). With
    ``speed_steps`` ``[[t1, v1], ...]`` the instructed speed changes during the walk and the
    damping with it, ``b_i = ‖γ_xy‖ / v_i`` times the same factor (``Subject.b_h_steps``: the
    paper's ``b_H ≈ ‖γ_xy‖ / v̄_H`` at every speed); the other traits (cadence, oral gain,
    stiffening) stay those of the first speed.

    Examples
    --------
    >>> tr = draw_traits(SubjectPopulation(spread=0.0), 1, np.random.default_rng(0))[0]
    >>> s = make_subject(tr, SubjectPopulation(spread=0.0), 0.075, 3.0, ((60.0, 0.2),))
    >>> round(s.b_h, 6), s.b_h_steps, s.speed_at(61.0)
    (40.0, ((60.0, 15.0),), 0.2)
    """
    p = population
    f_perc = p.f_perceive * traits.f_perceive_factor
    b_factor = gamma_xy_norm * traits.b_h_factor
    return Subject(
        m_h=p.m_h * traits.m_h_factor,
        b_h=b_factor / v_bar,
        speed_steps=tuple((float(t), float(v)) for t, v in speed_steps),
        b_h_steps=tuple((float(t), b_factor / v) for t, v in speed_steps),
        v_target=v_bar,
        tau_keep=p.tau_keep * traits.tau_keep_factor,
        tau_oral=p.tau_oral,
        reaction_delay=p.reaction_delay * traits.reaction_delay_factor,
        f_perceive=f_perc,
        f_follow=f_perc + (p.f_follow - p.f_perceive),
        tau_stop=p.tau_stop * traits.tau_stop_factor,
        stiffening=p.stiffening * traits.stiffening_factor,
        slowing=p.slowing,
        osc_ref=p.osc_ref * traits.osc_ref_factor,
        osc_tau=p.osc_tau,
        gait_ratio=p.gait_ratio * traits.gait_ratio_factor,
        step_frequency=p.step_frequency_ref
        * math.sqrt(v_bar / p.v_ref)
        * traits.step_frequency_factor,
        gait_phase=traits.gait_phase,
    )
