"""Sensors and the human-velocity estimator of the realistic loop (section EXPERIMENTAL VALIDATION).

The paper's setup (``sec:experimental_validation``):

- cable force f_c from a 6-axis Rokubi force-torque sensor between cable and drone, **800 Hz**;
- handle position p_H from a motion-capture system, **100 Hz**;
- robot position and velocity p_R, v_R from an EKF fusing motion capture and IMU, **100 Hz**;
- human velocity v_H for Γ_H (``eqn:controllerVelFeedback``) from a Savitzky–Golay filter of
  the handle positions (window and order not given).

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
>>> round(VelocityEstimate().delay(0.01), 6)  # causal SG, order 1, 15 samples: 7 samples
0.07
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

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


ESTIMATOR_CODES = {"ideal": 0, "savgol": 1, "fd": 2, "kalman": 3}
"""Integer code of each human-velocity estimator in the compiled loop."""


class VelocityEstimate(_Frozen):
    """Human-velocity estimator fed with the handle samples (:mod:`aeroguide.estimation`).

    ``"savgol"`` (the paper's choice): causal Savitzky–Golay differentiator
    (:func:`aeroguide.estimation.savgol_update`); ``"fd"``: backward difference with low-pass
    ``tau`` (:func:`~aeroguide.estimation.fd_update`); ``"kalman"``: constant-velocity Kalman
    filter (:func:`~aeroguide.estimation.kalman_update`); ``"ideal"``: the true handle velocity
    (for checks). The paper gives neither window nor order; the default (15 samples, order 1,
    i.e. 0.15 s of 100 Hz data with a 70 ms delay) is an assumption.
    """

    method: Literal["savgol", "fd", "kalman", "ideal"] = Field("savgol", description="estimator")
    window: Annotated[int, Field(ge=2)] = Field(15, description="SG window [samples]")
    order: Annotated[int, Field(ge=1)] = Field(1, description="SG polynomial order, < window")
    tau: NonNegative = Field(0.05, description="FD low-pass time constant [s] (0: none)")
    q: Positive = Field(0.05, description="Kalman white-acceleration density [m²/s³] (assumption)")
    r: Positive | None = Field(
        None, description="Kalman position noise variance [m²]; default: handle noise_std²"
    )

    @model_validator(mode="after")
    def _order(self):
        if self.order >= self.window:
            raise ValueError(
                f"order = {self.order} must be < window = {self.window} (Savitzky–Golay fit)"
            )
        return self

    def estimator(self, dt: float, r_default: float = 2.5e-7):
        """The thin-class estimator of :mod:`aeroguide.estimation` for sample period ``dt`` [s].

        ``None`` for ``"ideal"``.
        """
        from aeroguide.estimation import (
            FiniteDifferenceVelocity,
            KalmanVelocity,
            SavitzkyGolayVelocity,
        )

        if self.method == "savgol":
            return SavitzkyGolayVelocity(self.window, self.order, dt)
        if self.method == "fd":
            return FiniteDifferenceVelocity(self.tau, dt)
        if self.method == "kalman":
            r = self.r if self.r is not None else max(r_default, 1e-12)
            return KalmanVelocity(self.q, r, dt=dt, steady_state=False)
        return None

    def delay(self, dt: float, r_default: float = 2.5e-7) -> float:
        """Group delay at 0 Hz of the estimator [s] (sampling latency not included).

        Computed by :mod:`aeroguide.estimation` (``delay()`` of the estimator class); 0 for
        ``"ideal"``.
        """
        est = self.estimator(dt, r_default)
        return 0.0 if est is None else float(est.delay())
