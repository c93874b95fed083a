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
fed by motion capture is exactly that (assumption). Noise values are drawn up front from the
scenario's seeded :class:`numpy.random.Generator` (:mod:`aeroguide.sim.realistic`).

Numbers that the paper does not give are documented assumptions (each field says so).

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

from pydantic import BaseModel, ConfigDict, Field

from aeroguide.estimation import ESTIMATOR_CODES, EstimatorSpecBase, parse_estimator
from aeroguide.params import Finite, NonNegative, Positive

Vec3 = tuple[Finite, Finite, Finite]

__all__ = ["ESTIMATOR_CODES", "PoseSensor", "Sensing", "Sensor", "VelocityEstimate"]


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Sensor(_Frozen):
    """A sample-and-hold sensor of a 3-vector: rate, white noise, constant bias, latency."""

    rate: Positive = Field(description="sampling rate [Hz]; 1/rate must be a multiple of sim.dt")
    noise_std: NonNegative = Field(description="white Gaussian noise std per axis [unit]")
    bias: Vec3 = Field((0.0, 0.0, 0.0), description="constant additive bias [unit]")
    latency: NonNegative = Field(
        0.0, description="time from sampling to availability [s]; a multiple of sim.dt"
    )


class PoseSensor(_Frozen):
    """Robot position/velocity estimate (the paper's EKF, modelled as noisy delayed samples)."""

    rate: Positive = Field(100.0, description="output rate [Hz] (paper: 100 Hz)")
    position_noise_std: NonNegative = Field(
        0.002, description="position noise std per axis [m] (assumption: mm-level mocap+IMU EKF)"
    )
    velocity_noise_std: NonNegative = Field(
        0.01, description="velocity noise std per axis [m/s] (assumption)"
    )
    position_bias: Vec3 = Field(
        (0.002, -0.001, 0.0), description="constant position bias [m] (assumption: marker offset)"
    )
    velocity_bias: Vec3 = Field((0.0, 0.0, 0.0), description="constant velocity bias [m/s]")
    latency: NonNegative = Field(
        0.01, description="estimate latency [s] (assumption: mocap pipeline + EKF, ~10 ms)"
    )


def _force_default() -> Sensor:
    return Sensor(
        rate=800.0,  # paper: Rokubi force-torque sensor at 800 Hz
        noise_std=0.05,  # assumption: order of a small 6-axis F/T sensor's resolution [N]
        bias=(0.03, -0.02, 0.05),  # assumption: residual offset after taring [N]
        latency=0.0025,  # assumption: 2 samples of filtering and bus delay [s]
    )


def _handle_default() -> Sensor:
    return Sensor(
        rate=100.0,  # paper: motion capture of the handle at 100 Hz
        noise_std=0.0005,  # assumption: sub-millimetre marker noise [m]
        bias=(0.001, 0.0, 0.0),  # assumption: marker-to-attachment offset [m]
        latency=0.01,  # assumption: motion-capture pipeline delay [s]
    )


class Sensing(_Frozen):
    """All sensors of the loop. ``mode="ideal"``: the law reads the true state (checks).

    The force sensor measures the force on the robot, ``-f_c`` (``eqn:admittance``); the
    admittance filter integrates with it. The handle sensor measures p_H; its samples feed the
    velocity estimator. The pose sensor gives p_R (read by Γ) and v_R (recorded only: the
    admittance filter integrates its own reference velocity).
    """

    mode: Literal["realistic", "ideal"] = Field(
        "realistic", description='"realistic": sensors below; "ideal": true state, no delay'
    )
    force: Sensor = Field(default_factory=_force_default, description="cable force [N]")
    handle: Sensor = Field(default_factory=_handle_default, description="handle position [m]")
    robot: PoseSensor = Field(default_factory=PoseSensor, description="robot pose estimate")

    @property
    def is_ideal(self) -> bool:
        """Whether the law reads the true state."""
        return self.mode == "ideal"


def VelocityEstimate(**settings) -> EstimatorSpecBase:
    """The estimator spec of ``settings`` (:func:`aeroguide.estimation.parse_estimator`).

    Kept for code written against 0.1, where this was the realism's own estimator class; new
    code uses :class:`~aeroguide.estimation.SavitzkyGolay`, ``FiniteDifference``, ``Kalman``
    or ``Measured`` (the realism's ``"ideal"``) directly.
    """
    return parse_estimator(settings)
