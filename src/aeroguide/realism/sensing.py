"""Sensors and the human-velocity estimator of the realistic loop (section EXPERIMENTAL VALIDATION).

The paper's setup (``sec:experimental_validation``):

- cable force f_c from a 6-axis Rokubi force-torque sensor between cable and drone, **800 Hz**;
- handle position p_H from a motion-capture system, **100 Hz**;
- robot position and velocity p_R, v_R from an EKF fusing motion capture and IMU, **100 Hz**;
- human velocity v_H for Γ_H (``eqn:controllerVelFeedback``) from a Savitzky–Golay filter of
  the handle positions (window and order not given): the estimator spec of
  :mod:`aeroguide.estimation.spec`, shared with the node (``Realism.estimator``).

Each sensor here is a sample-and-hold with its own rate, a constant bias, white Gaussian noise
and a pure latency: the sample taken at ``t_i = i / rate`` is ``true(t_i) + bias + noise_i`` and
becomes available to the controller at ``t_i + latency``; it is held until the next one. The
EKF is modelled the same way (its output is a noisy, biased, delayed copy of the true vehicle
state): the paper gives no filter details, and what the guidance law sees from an EKF that is
fed by motion capture is exactly that (assumption). Noise values are drawn as the loop goes
from the scenario's seeded :class:`numpy.random.Generator` (:mod:`aeroguide.sim.realistic`).

The sensors and their defaults are the modelled entries of the one sensor list,
:data:`aeroguide.sensor_table.SENSORS` (:data:`MODELLED`); :class:`Sensing` has one field per
entry (its ``model`` name) and is generated from the list, as is each two-part model
(:class:`PoseSensor`, :func:`sensor_model`). Numbers that the paper does not give are
documented assumptions (each field's description says so).

Examples
--------
>>> s = Sensing()
>>> s.force.rate, s.handle.rate, s.robot.rate
(800.0, 100.0, 100.0)
>>> Sensing(mode="ideal").is_ideal
True
>>> from aeroguide.estimation import SavitzkyGolay  # the estimator spec, shared with the node
>>> round(SavitzkyGolay().delay(0.01), 6)  # causal SG, order 1, 15 samples: 7 samples
0.07
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, create_model

from aeroguide.estimation import ESTIMATOR_CODES, EstimatorSpecBase, parse_estimator
from aeroguide.params import Finite, NonNegative, Positive
from aeroguide.sensor_table import SENSORS, TRUTH, SensorSpec, truth_indices

Vec3 = tuple[Finite, Finite, Finite]

__all__ = [
    "ESTIMATOR_CODES",
    "MODELLED",
    "PoseSensor",
    "Sensing",
    "Sensor",
    "VelocityEstimate",
    "noise_model",
    "sensor_model",
]


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Sensor(_Frozen):
    """A sample-and-hold sensor of a 3-vector: rate, white noise, constant bias, latency (a
    sensor of one axis of a 3-vector quantity takes that axis of the bias)."""

    rate: Positive = Field(description="sampling rate [Hz]; 1/rate must be a multiple of sim.dt")
    noise_std: NonNegative = Field(description="white Gaussian noise std per axis [unit]")
    bias: Vec3 = Field((0.0, 0.0, 0.0), description="constant additive bias [unit]")
    latency: NonNegative = Field(
        0.0, description="time from sampling to availability [s]; a multiple of sim.dt"
    )


def _defaults_note(spec: SensorSpec) -> str:
    notes = [spec.note, *(p.note for p in spec.parts)]
    return "; ".join(n for n in notes if n)


def sensor_model(spec: SensorSpec) -> type[BaseModel]:
    """The realism model class of a sensor of the list: :class:`Sensor` for one part, else a
    class with ``rate``, ``<key>_noise_std``, ``<key>_bias`` per part and ``latency``, its
    defaults from the list (:data:`aeroguide.sensor_table.SENSORS`)."""
    if len(spec.parts) == 1:
        return Sensor
    fields: dict = {"rate": (Positive, Field(spec.rate, description="output rate [Hz]"))}
    for p in spec.parts:
        fields[f"{p.key}_noise_std"] = (
            NonNegative,
            Field(p.noise_std, description=f"{p.key} noise std per axis [{p.unit}]"),
        )
        fields[f"{p.key}_bias"] = (
            Vec3,
            Field(p.bias, description=f"constant {p.key} bias [{p.unit}]"),
        )
    fields["latency"] = (  # after the parts: the field order of the 0.1 PoseSensor
        NonNegative,
        Field(spec.latency, description="time from sampling to availability [s]"),
    )
    doc = f"The {spec.model} sensor, {spec.description} ({_defaults_note(spec)})."
    name = spec.model.title() + "Sensor"
    return create_model(name, __base__=_Frozen, __doc__=doc, __module__=__name__, **fields)


def noise_model(sensor: BaseModel, spec: SensorSpec) -> tuple[np.ndarray, np.ndarray]:
    """``(bias, std)`` of each number of a sample of ``spec`` modelled by ``sensor``, shape
    ``(spec.dim,)``; a one-axis part takes its axis of the bias."""
    bias: list[float] = []
    std: list[float] = []
    for p in spec.parts:
        base = TRUTH.offset(p.truth.partition(".")[0])
        one = len(spec.parts) == 1
        b = sensor.bias if one else getattr(sensor, f"{p.key}_bias")
        sd = sensor.noise_std if one else getattr(sensor, f"{p.key}_noise_std")
        bias += [b[i - base] for i in truth_indices(p)]
        std += [sd] * len(truth_indices(p))
    return np.array(bias), np.array(std)


MODELLED = tuple(spec for spec in SENSORS if spec.model is not None)
"""The sensors of the list that the realism models (``Sensing.<model>``)."""
_MODELS = {spec.model: sensor_model(spec) for spec in MODELLED}
globals().update({m.__name__: m for m in _MODELS.values()})  # importable by name (pickle)
PoseSensor = _MODELS["robot"]
"""Robot position/velocity estimate (the paper's EKF, modelled as noisy delayed samples);
``RobotSensor``, generated from the ``odometry`` entry of the sensor list."""


def _default(spec: SensorSpec):
    if len(spec.parts) == 1:
        p = spec.parts[0]
        return lambda: Sensor(rate=spec.rate, noise_std=p.noise_std, bias=p.bias,
                              latency=spec.latency)  # fmt: skip
    return _MODELS[spec.model]


class _SensingBase(_Frozen):
    mode: Literal["realistic", "ideal"] = Field(
        "realistic", description='"realistic": sensors below; "ideal": true state, no delay'
    )

    @property
    def is_ideal(self) -> bool:
        """Whether the law reads the true state."""
        return self.mode == "ideal"


Sensing = create_model(
    "Sensing",
    __base__=_SensingBase,
    __doc__="""All sensors of the loop. ``mode="ideal"``: the law reads the true state (checks).

    One field per modelled sensor of :data:`aeroguide.sensor_table.SENSORS`: ``force`` (the
    force on the robot, ``-f_c``, ``eqn:admittance``; the admittance filter integrates with
    it), ``handle`` (p_H; its samples feed the velocity estimator), ``robot`` (p_R, read by
    Γ, and v_R, recorded only).
    """,
    **{
        spec.model: (
            _MODELS[spec.model],
            Field(
                default_factory=_default(spec),
                description=f"{spec.description}; defaults: {_defaults_note(spec)}",
            ),
        )
        for spec in MODELLED
    },
)


def VelocityEstimate(**settings) -> EstimatorSpecBase:
    """The estimator spec of ``settings`` (:func:`aeroguide.estimation.parse_estimator`).

    Kept for code written against 0.1, where this was the realism's own estimator class; new
    code uses :class:`~aeroguide.estimation.SavitzkyGolay`, ``FiniteDifference``, ``Kalman``
    or ``Measured`` (the realism's ``"ideal"``) directly.
    """
    return parse_estimator(settings)
