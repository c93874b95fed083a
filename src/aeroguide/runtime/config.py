"""Configuration of the controller runtime: rates, timeouts, velocity estimate, limits.

:class:`NodeConfig` is a frozen pydantic model with ``extra="forbid"`` like
:class:`aeroguide.params.Scenario`: a misspelt key, a NaN, a negative timeout or an empty
workspace box is rejected with the field's dotted path, the value and the rule. The physics
and the law (masses, gains, goals) come from the :class:`~aeroguide.params.Scenario` the node
is built with; the config only says how the node runs them.

Defaults follow the paper's experiment (section ``sec:experimental_validation``): set-points at
the 800 Hz rate of the force sensor, the handle pose from motion capture at 100 Hz
differentiated by a Savitzky–Golay filter, robot state estimates at 100 Hz. The estimator is
the one spec of :mod:`aeroguide.estimation.spec` with its defaults, the same as the realistic
simulation's (15 samples of order 1 at 100 Hz: the paper gives no window or order). Since 0.2
``velocity_source`` is ``estimator.method`` and ``estimator.handle_rate_hz`` is
``handle_rate_hz``; the old keys are refused with the new name.

Examples
--------
>>> c = NodeConfig()
>>> c.rate_hz, c.timeouts.wrench, c.estimator.method, c.estimator.window
(800.0, 0.05, 'savgol', 15)
>>> c.with_updates({"estimator.method": "kalman"}).estimator
Kalman(method='kalman', q=0.05, r=None, model='cv')
>>> NodeConfig.model_validate({"velocity_source": "kalman"})
Traceback (most recent call last):
...
pydantic_core._pydantic_core.ValidationError: 1 validation error for NodeConfig
  Value error, velocity_source = 'kalman' was replaced: use estimator.method = 'kalman' ...
>>> NodeConfig.model_validate({"timeouts": {"wrench": -1}})
Traceback (most recent call last):
...
pydantic_core._pydantic_core.ValidationError: 1 validation error for NodeConfig
timeouts.wrench
  Input should be greater than 0 ...
"""

from __future__ import annotations

import itertools
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, create_model, model_validator

from aeroguide.control.guidance import law_code
from aeroguide.control.waypoints import goals_array
from aeroguide.estimation import EstimatorSpec, SavitzkyGolay
from aeroguide.params import Finite, NonNegative, Positive, Scenario, with_dotted_updates
from aeroguide.runtime import layout as L
from aeroguide.runtime.adaptation import ADAPT_CODES
from aeroguide.sensor_table import SENSORS

Vec3 = tuple[Finite, Finite, Finite]


MAX_RATE_HZ = 1e9
"""Highest set-point rate [Hz]: a 1 ns period, the resolution of ROS 2 stamps (found by
fuzzing: rate_hz = 1e308 gave a period that no step time resolves)."""


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


Timeouts = create_model(
    "Timeouts",
    __base__=_Section,
    __doc__="Per-stream timeout [s]: a stream whose newest accepted stamp is older than this at "
    "a step is *stale* (``stale:<stream>``, node DEGRADED). One field per sensor of "
    ":data:`aeroguide.sensor_table.SENSORS`, defaults :attr:`~aeroguide.sensor_table."
    "SensorSpec.timeout`.",
    **{
        spec.name: (Positive, Field(spec.timeout, description=f"{spec.description} [s]"))
        for spec in SENSORS
    },
)


class OutputLimits(_Section):
    """Limits on what the node outputs; each action is counted and reported (``limit:*``)."""

    max_force: Positive = Field(100.0, description="bound on ‖u_A‖ [N] (scaled, eqn:admittance)")
    max_speed: Positive = Field(2.0, description="bound on the set-point speed [m/s]")
    max_accel: Positive = Field(
        5.0, description="bound on the set-point acceleration [m/s²]; also the braking rate"
    )


class InputLimits(_Section):
    """Ranges outside of which a message is rejected and counted (never fed to the law)."""

    max_force: Positive = Field(200.0, description="bound on ‖force‖ of a wrench [N]")
    max_speed: Positive = Field(10.0, description="bound on ‖v_R‖ and ‖v_H‖ of a message [m/s]")
    workspace_min: Vec3 = Field((-100.0, -100.0, -5.0), description="box lower corner [m]")
    workspace_max: Vec3 = Field((100.0, 100.0, 50.0), description="box upper corner [m]")

    @model_validator(mode="after")
    def _box(self):
        pairs = zip("xyz", self.workspace_min, self.workspace_max, strict=True)
        bad = [a for a, lo, hi in pairs if lo >= hi]
        if bad:
            raise ValueError(
                f"workspace_min must be below workspace_max on every axis; not on {bad}: "
                f"{self.workspace_min} vs {self.workspace_max}"
            )
        return self


class SelfPause(_Section):
    """The self-pause rule: a pause of the node's own process is not a stale sensor
    (semantics and safety conditions in :mod:`aeroguide.runtime.pause`)."""

    enabled: bool = Field(
        True, description="count stream ages in the node's awake time (False: wall clock)"
    )
    max_pause: Annotated[float, Field(gt=0, le=1.0, allow_inf_nan=False)] = Field(
        0.1,
        description="longest own pause bridged, and the most a stream's age is discounted "
        "[s] (0 < max_pause <= 1 s; longer is an outage, not a pause)",
    )
    min_tension: NonNegative = Field(
        1.0, description="a pause is bridged only if the newest ‖wrench‖ is at least this [N]"
    )


class NodeConfig(_Section):
    """How :class:`~aeroguide.runtime.node.GuidanceNode` runs (semantics in its module)."""

    rate_hz: Annotated[Positive, Field(le=MAX_RATE_HZ)] = Field(
        800.0, description="set-point rate [Hz] (paper: force at 800 Hz)"
    )
    timeouts: Timeouts = Timeouts()
    estimator: EstimatorSpec = Field(
        default_factory=SavitzkyGolay,
        description="v_H for Γ_H: an estimator on the handle pose (method savgol, "
        "finite_difference, kalman, gait_ekf), or on_handle_velocity (measured)",
    )
    handle_rate_hz: Positive = Field(
        100.0, description="nominal handle-pose rate [Hz]; the estimator's sample period"
    )
    planar_velocity: bool = Field(
        True, description="zero the vertical v_H before the law (ground constraint, eqn:humanModel)"
    )
    law_position: Literal["odometry", "reference"] = Field(
        "odometry", description="p_R read by the law: the robot state estimate or the reference"
    )
    recovery_time: NonNegative = Field(
        0.2, description="every input usable this long before DEGRADED → GUIDING [s]"
    )
    max_clock_skew: Positive = Field(
        0.5, description="messages stamped later than the node clock + this are rejected [s]"
    )
    limits: OutputLimits = OutputLimits()
    input_limits: InputLimits = InputLimits()
    self_pause: SelfPause = SelfPause()
    b_a_limits: tuple[tuple[Positive, Positive | None, NonNegative | None], ...] = Field(
        (),
        description="exact limits of b_A for controller.adaptation: (b_H, max stable b_A or "
        "None, min stable b_A or None) [kg/s], b_H increasing, at most "
        f"{L.ADAPT_TABLE} rows (aeroguide.sim.realistic_node fills it for its realism; "
        "empty: only the Theorem 5 schedule)",
    )

    @model_validator(mode="before")
    @classmethod
    def _renamed(cls, data: Any) -> Any:
        if isinstance(data, dict) and "velocity_source" in data:
            raise ValueError(
                f"velocity_source = {data['velocity_source']!r} was replaced: use "
                f"estimator.method = {data['velocity_source']!r} (after 0.1.0)"
            )
        return data

    @model_validator(mode="after")
    def _table(self):
        rows = self.b_a_limits
        if len(rows) > L.ADAPT_TABLE:
            raise ValueError(f"b_a_limits has {len(rows)} rows, at most {L.ADAPT_TABLE}")
        b = [r[0] for r in rows]
        if any(y <= x for x, y in itertools.pairwise(b)):
            raise ValueError(f"b_a_limits: b_H must increase strictly, got {b}")
        return self

    @model_validator(mode="after")
    def _finite_period_and_estimator(self):
        if not 0.0 < self.period < float("inf"):  # found by fuzzing: rate_hz = 5e-324
            raise ValueError(f"rate_hz = {self.rate_hz}: its period 1/rate_hz is not finite")
        try:  # the estimator's own checks, at validation rather than when the node starts
            estimator_params(self)
        except ValueError as exc:  # found by fuzzing: handle_rate_hz = 5e-324, kalman_q = 1e308
            dt = 1.0 / self.handle_rate_hz
            raise ValueError(
                f"estimator settings for {self.estimator.method!r} (dt = 1/handle_rate_hz = "
                f"{dt:g} s): {exc}"
            ) from None
        return self

    @property
    def period(self) -> float:
        """Set-point period ``1 / rate_hz`` [s]."""
        return 1.0 / self.rate_hz

    @property
    def velocity_source(self) -> str:
        """``estimator.method`` (read-only; the name of that setting before 0.2)."""
        return self.estimator.method

    @property
    def required_streams(self) -> tuple[str, ...]:
        """Streams that gate guidance (:attr:`aeroguide.sensor_table.SensorSpec.required`):
        wrench, handle pose, odometry (+ handle velocity when ``estimator.method ==
        "measured"``)."""
        measured = self.estimator.method == "measured"
        return tuple(
            spec.name
            for spec in SENSORS
            if spec.required == "always" or (spec.required == "measured" and measured)
        )

    def with_updates(self, updates: dict[str, object]) -> NodeConfig:
        """A new validated config with dotted-path updates, e.g. ``{"timeouts.wrench": 0.1}``."""
        return with_dotted_updates(self, updates)


def pack_node(config: NodeConfig, scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """The node's parameters ``(par, ipar)``: the real ones (:data:`~aeroguide.runtime.layout.
    PAR`, float) and the codes, flags and counts (:data:`~aeroguide.runtime.layout.IPAR`,
    int64), each packed once; the law code is ``scenario.controller.law``'s.

    Examples
    --------
    >>> par, ipar = pack_node(NodeConfig(), Scenario())
    >>> float(par[L.PAR_PERIOD]), ipar[L.IPAR.slice("required")].tolist(), ipar.dtype.name
    (0.00125, [1, 1, 1, 0], 'int64')
    """
    required = config.required_streams
    lim, inp, sp = config.limits, config.input_limits, config.self_pause
    par = L.PAR.pack(
        {
            "period": config.period,
            "timeout": [getattr(config.timeouts, name) for name in L.STREAM_NAMES],
            "recovery": config.recovery_time,
            "skew": config.max_clock_skew,
            "max_u": lim.max_force,
            "max_speed": lim.max_speed,
            "max_accel": lim.max_accel,
            "in_max_force": inp.max_force,
            "in_max_speed": inp.max_speed,
            "ws_min": inp.workspace_min,
            "ws_max": inp.workspace_max,
            "radius": scenario.reference.arrival_radius,
            "sp_max": sp.max_pause,
            "sp_min_tension": sp.min_tension,
            **_adaptation_par(config, scenario),
        }
    )
    ipar = L.IPAR.pack(
        {
            "required": [name in required for name in L.STREAM_NAMES],
            "source": config.estimator.code,
            "law": law_code(scenario),
            "law_position": config.law_position == "reference",
            "planar": config.planar_velocity,
            "n_goals": len(scenario.reference.goals),
            "sp_enabled": sp.enabled,
            "adapt": ADAPT_CODES[scenario.controller.adaptation],
            "ad_table_n": len(config.b_a_limits),
        }
    )
    return par, ipar


def fallback_b_a(scenario: Scenario) -> float:
    """The fixed b_A of ``controller.adaptation`` [kg/s]: ``adaptive.fallback_b_a``, else
    ``min(robot.b_a, ratio · 4 · b_h_range[0])`` (Theorem 5 with the margin for the least
    damped human expected: the gain the tank certifies). ``robot.b_a`` must be isotropic in
    the plane.

    Raises
    ------
    ValueError
        Adaptation with a ``robot.b_a`` that is not ``b I`` in the plane.
    """
    b_a = scenario.robot.B_A
    planar = b_a[0, 0] == b_a[1, 1] and b_a[0, 1] == b_a[1, 0] == 0.0
    planar = planar and b_a[0, 2] == b_a[1, 2] == 0.0
    if scenario.controller.adaptation != "none" and not planar:
        raise ValueError(
            f"controller.adaptation = {scenario.controller.adaptation!r} adapts a planar "
            f"B_A = b_A I: robot.b_a must be isotropic in the plane, got {scenario.robot.b_a}"
        )
    a = scenario.adaptive
    if a.fallback_b_a is not None:
        return a.fallback_b_a
    return min(float(b_a[0, 0]), a.ratio * 4.0 * a.b_h_range[0])


def _adaptation_par(config: NodeConfig, scenario: Scenario) -> dict[str, object]:
    """The ``ad_*`` fields of ``par`` (:mod:`aeroguide.runtime.adaptation`)."""
    a = scenario.adaptive
    n = len(config.b_a_limits)
    pad = L.ADAPT_TABLE - n
    rows = config.b_a_limits
    return {
        "ad_m_h": scenario.human.m_h,
        "ad_b_prior": a.b_h_prior,
        "ad_p0": a.sd_prior**2,
        "ad_b_lo": a.b_h_range[0],
        "ad_b_hi": a.b_h_range[1],
        "ad_tau_f": a.filter_tau,
        "ad_memory": a.memory,
        "ad_q": a.q,
        "ad_r": a.r,
        "ad_min_tension": a.min_tension,
        "ad_min_speed": a.min_speed,
        "ad_reset_after": a.reset_after,
        "ad_settle": a.settle,
        "ad_trust_sd": a.trust_sd,
        "ad_n_sigma": a.n_sigma,
        "ad_ratio": a.ratio,
        "ad_margin": a.limit_margin,
        "ad_rate": a.rate_limit,
        "ad_fallback": fallback_b_a(scenario),
        "ad_tank0": a.tank_initial,
        "ad_tank_max": a.tank_max,
        "ad_tank_floor": a.tank_floor,
        "ad_table_b_h": [r[0] for r in rows] + [0.0] * pad,
        "ad_table_max": [np.inf if r[1] is None else r[1] for r in rows] + [0.0] * pad,
        "ad_table_min": [0.0 if r[2] is None else r[2] for r in rows] + [0.0] * pad,
    }


def pack_goals(scenario: Scenario) -> np.ndarray:
    """The scenario's goals, visited in order, as a C-contiguous (n, 3) array [m]."""
    return goals_array(scenario.reference.goals)


def estimator_params(config: NodeConfig) -> np.ndarray:
    """Parameter vector of the configured estimator, at the sample period
    ``1 / handle_rate_hz`` (:meth:`aeroguide.estimation.EstimatorSpecBase.params`).

    ``"measured"`` uses none: a one-element placeholder (the compiled code never reads it).

    Examples
    --------
    >>> estimator_params(NodeConfig()).shape  # Savitzky–Golay, w = 15: 5 + w²
    (230,)
    """
    return config.estimator.params(1.0 / config.handle_rate_hz)
