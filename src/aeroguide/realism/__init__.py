"""Realistic sensing, vehicle tracking and human subjects for the experiment of the paper.

- :mod:`~aeroguide.realism.sensing`: sensors (rate, noise, bias, latency) and the human
  velocity estimator;
- :mod:`~aeroguide.realism.tracking`: how the vehicle follows the admittance reference;
- :mod:`~aeroguide.realism.subject`: the walking subjects.

:class:`Realism` bundles sensing, estimator and tracking; the subject is given per run. All
models are frozen pydantic models that reject unknown keys (``extra="forbid"``).

Examples
--------
>>> r = Realism()
>>> r.sensing.force.rate, r.estimator.method, r.tracking.mode
(800.0, 'savgol', 'model')
>>> Realism.ideal().sensing.is_ideal, Realism.ideal().tracking.is_ideal
(True, True)
"""

from pydantic import BaseModel, ConfigDict, Field

from aeroguide.estimation import EstimatorSpec, Measured, SavitzkyGolay
from aeroguide.realism.sensing import ESTIMATOR_CODES, PoseSensor, Sensing, Sensor, VelocityEstimate
from aeroguide.realism.subject import (
    Subject,
    SubjectPopulation,
    SubjectTraits,
    draw_traits,
    make_subject,
)
from aeroguide.realism.tracking import Tracking


class Realism(BaseModel):
    """Sensing, velocity estimator and tracking of the realistic loop."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    sensing: Sensing = Field(
        default_factory=Sensing, description="sensors: rate, noise, bias, latency of each stream"
    )
    estimator: EstimatorSpec = Field(
        default_factory=SavitzkyGolay,
        description="human-velocity estimator on the handle samples (aeroguide.estimation."
        "spec; sampled at the handle sensor's rate; Kalman r default: its noise_std²)",
    )
    tracking: Tracking = Field(
        default_factory=Tracking, description="how the vehicle follows the node's set-point"
    )

    @property
    def kalman_r_default(self) -> float:
        """The Kalman ``r`` when not set: the handle sensor's noise variance [m²] (0 in ideal
        sensing, floored at 1e-10 m² so that the filter is defined)."""
        std = 0.0 if self.sensing.is_ideal else self.sensing.handle.noise_std
        return max(std**2, 1e-10)

    @classmethod
    def ideal(cls) -> "Realism":
        """True-state sensing, ideal estimator, vehicle = reference: the paper's model."""
        return cls(
            sensing=Sensing(mode="ideal"),
            estimator=Measured(),
            tracking=Tracking(mode="ideal"),
        )


__all__ = [
    "ESTIMATOR_CODES",
    "PoseSensor",
    "Realism",
    "Sensing",
    "Sensor",
    "Subject",
    "SubjectPopulation",
    "SubjectTraits",
    "Tracking",
    "VelocityEstimate",
    "draw_traits",
    "make_subject",
]
