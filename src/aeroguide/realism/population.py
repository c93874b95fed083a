"""A documented population of walking subjects, drawn subject by subject from a seed.

The paper had three subjects (section EXPERIMENTAL VALIDATION); a population study draws
``N`` from the model below and asks, per claim, for how many of them it holds
(:mod:`aeroguide.experiments.population`).

**Model.** Every subject is the nominal subject of
:class:`~aeroguide.realism.subject.SubjectPopulation` (its values are the *medians*) with each
trait multiplied by its own log-normal factor ``exp(σ z)``, ``z`` standard normal, independent
between traits (assumption: no correlations are known for these traits). ``σ`` is the standard
deviation of the trait's logarithm, about its relative spread (``σ = 0.2``: the middle 68 % of
subjects lie within −18 % … +22 % of the median). Positive by construction. The traits, with
their unit, median and spread:

- pace ``v_t / v̄_H`` [–]: median 1 (the arm's instructed speed v̄_H); σ 0.05; assumption:
  the oral feedback keeps each subject's average within ~5 % of the instructed speed (the
  paper ensured the average speed, not how closely);
- body mass m_H [kg]: median 75 (``m_h``); σ 0.17; assumption: adult body mass, ~17 %
  between adults;
- damping b_H [kg/s]: median ‖γ_xy‖ / v̄_H (paper, Table ``tab:damping_summary``); σ 0.25;
  assumption (how hard a subject leans into the pull is not reported);
- speed keeping τ_keep [s]: median 1.5 (``tau_keep``); σ 0.30; assumption;
- reaction delay [s]: median 0.2 (``reaction_delay``); σ 0.25; assumption: haptic reaction
  times of ~0.15–0.3 s;
- stop threshold f_perceive [N]: median 0.3 (``f_perceive``; walk again 0.5 N above it);
  σ 0.30; assumption: force-perception thresholds differ between people;
- braking τ_stop [s]: median 0.7 (``tau_stop``); σ 0.30; assumption;
- stiffening [–] (extra damping at full oscillation / b_H): median 1.0 (``stiffening``);
  σ 0.50; assumption: the paper reports the reaction, not its size;
- oscillation reference [N]: median 0.5 (``osc_ref``); σ 0.30; assumption;
- gait ripple α [–]: median 0.2 (``gait_ratio``); σ 0.30; assumption (form: vyas2021);
- step frequency [Hz]: median 1.8 √(v̄_H / 1.3 m/s) (``step_frequency_ref``, ``v_ref``);
  σ 0.08; assumption: cadence at a given speed differs by ~8 % between adults.

Fixed for everyone (population-wide, from ``SubjectPopulation``): the oral-feedback time
constant τ_oral, the slowing at full oscillation, the oscillation detector's time constant and
the walk-again hysteresis. A spread of 0 makes a trait the median for everyone.

**Seeding.** Subject ``i`` (0-based) owns ``SeedSequence(seed).spawn(N)[i]``, which is
``SeedSequence(seed, spawn_key=(i,))`` whatever ``N``: its traits come from that sequence's
first child (``spawn_key = (i, 0)``), so subject ``i`` is the same person in a population of any
size and in any chunk of subjects (the experiment draws the sensor noise and the trial's gait
phase from the children ``(i, 1, …)`` and ``(i, 2, …)``).

Examples
--------
>>> m = PopulationModel()
>>> a = draw_members(m, seed=0, indices=range(4))
>>> b = draw_members(m, seed=0, indices=[2, 3])
>>> a[2:] == b, [s.index for s in b]
(True, [3, 4])
>>> round(member_subject(a[0], SubjectPopulation(), 0.1, 3.0).b_h / 30.0, 9) == round(
...     a[0].traits.b_h_factor, 9)
True
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from aeroguide.params import NonNegative, Positive
from aeroguide.realism.subject import (
    TRAITS,
    Subject,
    SubjectPopulation,
    SubjectTraits,
    make_subject,
)

__all__ = [
    "POPULATION_TRAITS",
    "PopulationMember",
    "PopulationModel",
    "draw_members",
    "member_seed",
    "member_subject",
]

POPULATION_TRAITS = ("pace", *TRAITS)
"""Traits drawn per subject, in the order of its standard normals."""


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _sigma(default: float, what: str) -> NonNegative:
    return Field(default, description=f"σ of ln({what}) between subjects [-] (module table)")


class PopulationModel(_Frozen):
    """Spread of each trait between subjects: ``σ`` of its logarithm (the medians are the
    nominal subject of :class:`~aeroguide.realism.subject.SubjectPopulation`; units, sources
    and assumptions in the module table)."""

    pace: NonNegative = _sigma(0.05, "target speed / instructed speed")
    m_h: NonNegative = _sigma(0.17, "body mass m_H")
    b_h: NonNegative = _sigma(0.25, "damping b_H")
    tau_keep: NonNegative = _sigma(0.30, "speed-keeping time constant")
    reaction_delay: NonNegative = _sigma(0.25, "reaction delay")
    f_perceive: NonNegative = _sigma(0.30, "stop threshold")
    tau_stop: NonNegative = _sigma(0.30, "braking time constant")
    stiffening: NonNegative = _sigma(0.50, "stiffening")
    osc_ref: NonNegative = _sigma(0.30, "oscillation reference")
    gait_ratio: NonNegative = _sigma(0.30, "gait ripple α")
    step_frequency: NonNegative = _sigma(0.08, "step frequency")


class PopulationMember(_Frozen):
    """One drawn subject: its trait factors (``exp(σ z)``) and pace factor."""

    index: int = Field(description="subject number, 1-based (= draw index + 1)")
    traits: SubjectTraits
    pace_factor: Positive = Field(description="target speed / instructed speed [-]")


def member_seed(seed: int, i: int) -> np.random.SeedSequence:
    """Subject ``i``'s (0-based) seed sequence, ``SeedSequence(seed).spawn(N)[i]`` for any N.

    Examples
    --------
    >>> member_seed(7, 3).generate_state(2).tolist() == (
    ...     np.random.SeedSequence(7).spawn(10)[3].generate_state(2).tolist())
    True
    """
    return np.random.SeedSequence(seed, spawn_key=(int(i),))


def draw_members(
    model: PopulationModel, seed: int, indices: Iterable[int]
) -> list[PopulationMember]:
    """The subjects of draw indices ``indices`` (0-based) of the population ``seed``.

    Each subject's draw depends only on ``(model, seed, i)``, not on the other indices.
    """
    sigma = np.array([getattr(model, name) for name in POPULATION_TRAITS])
    out = []
    for i in indices:
        if isinstance(i, bool) or int(i) != i or i < 0:
            raise ValueError(f"subject index = {i!r} must be an integer >= 0")
        i = int(i)
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i, 0)))
        f = np.exp(sigma * rng.standard_normal(len(POPULATION_TRAITS)))
        phase = float(rng.uniform(0.0, 2.0 * math.pi))
        factors = {f"{k}_factor": float(v) for k, v in zip(TRAITS, f[1:], strict=True)}
        traits = SubjectTraits(index=i + 1, gait_phase=phase, **factors)
        out.append(PopulationMember(index=i + 1, traits=traits, pace_factor=float(f[0])))
    return out


def member_subject(
    member: PopulationMember,
    nominal: SubjectPopulation,
    v_bar: float,
    gamma_xy_norm: float,
) -> Subject:
    """The reactive subject ``member`` instructed to walk at ``v_bar`` [m/s] under ‖γ_xy‖ [N]:
    :func:`~aeroguide.realism.subject.make_subject` with its target speed ``v̄_H`` times its
    pace factor (b_H from the instructed speed, Table ``tab:damping_summary``)."""
    sub = make_subject(member.traits, nominal, v_bar, gamma_xy_norm)
    return sub.model_copy(update={"v_target": v_bar * member.pace_factor})
