"""Realism settings of one run: the ``[realism]`` section of a scenario file.

:class:`RealismSettings` is a :class:`~aeroguide.realism.Realism` (sensing, velocity
estimator, tracking — defaults: those of ``aeroguide reproduce``) plus the choice of the
walking subject, :class:`SubjectChoice`:

- ``kind = "passive"`` (the default): the scenario's ``[human]`` (m_H, scalar b_H, u_H) as
  the paper's mass–damper (``eqn:humanModel``), no gait or speed keeping — the same human as
  ``aeroguide simulate``, so the theorems' predicted steady state still applies;
- ``kind = "reactive"``: subject number ``index`` of the reproduction, drawn from
  ``population`` with master seed ``seed`` exactly as ``aeroguide reproduce --seed SEED``
  draws it (:func:`~aeroguide.realism.draw_traits` on ``SeedSequence([seed, 0])``) and
  instructed to walk at ``speed`` under ‖γ_xy‖ = ``controller.gamma_max``
  (:func:`~aeroguide.realism.make_subject`); its gait phase is the drawn one unless
  ``gait_phase`` is given (the reproduction draws one per trial). Its m_H and b_H replace the
  scenario's human. With ``speed_steps`` the instructed speed changes during the walk and the
  subject's b_H with it (:attr:`~aeroguide.realism.Subject.speed_steps`; its damping steps
  replace the scenario's ``human.b_h_steps``).

Examples
--------
>>> from aeroguide import Scenario
>>> r = RealismSettings()
>>> r.subject.kind, r.subject.build(Scenario()) is None, r.realism() == Realism()
('passive', True, True)
>>> s = RealismSettings(subject={"kind": "reactive", "speed": 0.2}).subject.build(Scenario())
>>> s.v_target, round(s.b_h / 15.0, 3) > 0
(0.2, True)
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from aeroguide.params import Finite, NonNegative, Positive, Scenario
from aeroguide.realism import Realism, Subject, SubjectPopulation, draw_traits, make_subject

__all__ = ["RealismSettings", "SubjectChoice"]


class SubjectChoice(BaseModel):
    """Which subject walks in a single realistic run (module notes)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    kind: Literal["passive", "reactive"] = Field(
        "passive",
        description="\"passive\": the scenario's [human] as the paper's mass–damper; "
        '"reactive": subject `index` of the reproduction (speed keeping, gait, reactions)',
    )
    index: Annotated[int, Field(ge=1)] = Field(
        1, description="reactive: subject number of the reproduction's draw (1-based)"
    )
    speed: Positive = Field(
        0.1, description="reactive: instructed average walking speed v̄_H [m/s] (paper: 0.1)"
    )
    speed_steps: tuple[tuple[NonNegative, Positive], ...] = Field(
        (),
        description="reactive: the instructed speed changes, [[t1, v1], ...]: v̄_H [m/s] from "
        "t_i [s] on, b_H = ‖γ‖/v̄ with it (Subject.speed_steps, b_h_steps)",
    )
    seed: Annotated[int, Field(ge=0)] = Field(
        0, description="reactive: master seed of the draw (as aeroguide reproduce --seed)"
    )
    gait_phase: Finite | None = Field(
        None, description="reactive: gait phase φ [rad]; default: the drawn one"
    )
    population: SubjectPopulation = Field(
        default_factory=SubjectPopulation,
        description="reactive: the population the subject is drawn from (nominal traits)",
    )

    def build(self, scenario: Scenario) -> Subject | None:
        """The subject for ``scenario``; ``None`` for ``"passive"`` (the scenario's human,
        :func:`aeroguide.sim.realistic.simulate_realistic` with ``subject=None``)."""
        if self.kind == "passive":
            return None
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, 0]))
        traits = draw_traits(self.population, self.index, rng)[self.index - 1]
        sub = make_subject(
            traits, self.population, self.speed, scenario.controller.gamma_max, self.speed_steps
        )
        if self.gait_phase is not None:
            sub = sub.model_copy(update={"gait_phase": self.gait_phase})
        return sub


class RealismSettings(Realism):
    """Sensing, estimator, tracking (:class:`~aeroguide.realism.Realism`) and the subject."""

    subject: SubjectChoice = Field(
        default_factory=SubjectChoice, description="the walking human: passive or reactive"
    )

    def realism(self) -> Realism:
        """The :class:`~aeroguide.realism.Realism` part (without the subject)."""
        return Realism(**{k: getattr(self, k) for k in Realism.model_fields})
