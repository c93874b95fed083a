"""Frozen, validated parameter objects of a scenario, in SI units with the paper's symbols.

Every section is a pydantic model with ``extra="forbid"`` and ``frozen=True``: a misspelt key,
a NaN, a negative mass or a wrong shape is rejected with the field's dotted path, the value
and the rule. Matrix-valued gains (``b_h``, ``M_a``, ``b_a``) accept a scalar ``s`` (meaning
``s·I``), a diagonal ``[a, b, c]`` or a full symmetric 3×3 matrix, and must be positive
definite, as the paper requires.

Defaults are the paper's values where it gives them (section EXPERIMENTAL VALIDATION: rest
length 1.5 m, M_A = 5 kg, ‖γ_xy‖ = 3 N, b_A = 13 kg/s for Γ) and documented assumptions where
it does not (human mass, cable stiffness, k_H, f_z).

Examples
--------
>>> s = Scenario()
>>> s.robot.M_a, s.controller.gamma_max, s.cable.l_c
(5.0, 3.0, 1.5)
>>> float(s.human.B_H[0, 0])
30.0
>>> Scenario.model_validate({"human": {"m_h": -1}})
Traceback (most recent call last):
...
pydantic_core._pydantic_core.ValidationError: 1 validation error for Scenario
human.m_h
  Input should be greater than 0 ...
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from functools import cached_property
from typing import Annotated, Literal, TypeVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

M = TypeVar("M", bound=BaseModel)

G = 9.81
"""Gravitational acceleration g [m/s^2] (``eqn:humanModel``)."""

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Vec3 = Annotated[tuple[Finite, Finite, Finite], Field()]
GainMatrix = (
    Annotated[float, Field(allow_inf_nan=False)]
    | tuple[Finite, Finite, Finite]
    | tuple[Vec3, Vec3, Vec3]
)


def as_matrix(value: GainMatrix) -> np.ndarray:
    """Return a scalar, diagonal or full gain as a 3×3 float array.

    Examples
    --------
    >>> as_matrix(2.0).diagonal()
    array([2., 2., 2.])
    >>> as_matrix((1.0, 2.0, 3.0))[2, 2].item()
    3.0
    """
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        return float(a) * np.eye(3)
    if a.ndim == 1:
        return np.diag(a)
    return a


def _check_spd(value: GainMatrix) -> GainMatrix:
    m = as_matrix(value)
    if not np.allclose(m, m.T, rtol=1e-12, atol=1e-12):
        raise ValueError(f"must be a symmetric matrix, got {m.tolist()}")
    eig = np.linalg.eigvalsh(m)
    if eig.min() <= 0:
        raise ValueError(f"must be positive definite, got eigenvalues {eig.round(6).tolist()}")
    return value


def _read_only(a: np.ndarray) -> np.ndarray:
    """``a`` made read-only: the derived matrices of a frozen section are frozen too."""
    a.flags.writeable = False
    return a


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, ignored_types=(cached_property,))


class HumanParams(_Section):
    """Human mass–damper on the ground (``eqn:humanModel``).

    ``m_H a_H = -g_H - B_H v_H + f_c + f_g + u_H`` with ``v_H·z_W = 0``.
    """

    m_h: Positive = Field(70.0, description="apparent human mass m_H [kg] (assumption: adult)")
    b_h: GainMatrix = Field(
        30.0,
        description="apparent human damping B_H [kg/s], scalar, diagonal or SPD 3x3. "
        "Default 30 kg/s ≈ 3 N / 0.1 m/s, Table tab:damping_summary",
    )
    u_h: Vec3 = Field((0.0, 0.0, 0.0), description="constant human intent force u_H [N]")
    b_h_steps: tuple[tuple[NonNegative, Positive], ...] = Field(
        (),
        description="a human who changes: [[t0, b_h0], [t1, b_h1], ...], planar b_H [kg/s] "
        "from t_i [s] on (piecewise constant, times increasing and before sim.duration; before "
        "t0: b_h). In the ideal simulator the t_i are whole control periods",
    )

    _spd = field_validator("b_h")(_check_spd)

    @field_validator("b_h_steps")
    @classmethod
    def _increasing(cls, v):
        times = [t for t, _ in v]
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise ValueError(f"step times must increase strictly, got {times}")
        if len(v) > MAX_B_H_STEPS:
            raise ValueError(f"at most {MAX_B_H_STEPS} steps, got {len(v)}")
        return v

    @cached_property
    def B_H(self) -> np.ndarray:
        """Damping matrix B_H, shape (3, 3) [kg/s]."""
        return _read_only(as_matrix(self.b_h))


class CableParams(_Section):
    """Unilateral-spring cable (``eqn:cableForce``)."""

    k_c: Positive = Field(500.0, description="elastic coefficient k_c [N/m] (assumption)")
    l_c: Positive = Field(1.5, description="rest length l̄_c [m] (paper: 1.5 m)")


class RobotParams(_Section):
    """Admittance-controlled robot (``eqn:admittance``)."""

    M_a: GainMatrix = Field(5.0, description="virtual inertia M_A [kg] (paper: 5 kg)")
    b_a: GainMatrix = Field(13.0, description="virtual damping B_A [kg/s] (paper: 13 for Γ)")
    delta: Vec3 = Field((0.0, 0.0, 0.0), description="constant model error δ [N]")

    _spd = field_validator("M_a", "b_a")(_check_spd)

    @cached_property
    def M_A(self) -> np.ndarray:
        """Virtual inertia matrix M_A, shape (3, 3) [kg]."""
        return _read_only(as_matrix(self.M_a))

    @cached_property
    def B_A(self) -> np.ndarray:
        """Virtual damping matrix B_A, shape (3, 3) [kg/s]."""
        return _read_only(as_matrix(self.b_a))


LAWS: dict[str, str] = {
    "gamma": "Γ, robot-state law (eqn:controller)",
    "gamma_h": "Γ_H = Γ + B_A v_H, human-state-aware law (eqn:controllerVelFeedback)",
}
"""The guidance laws by name, with their meaning: the one list. Each name's integer code and
equation are in :mod:`aeroguide.control.guidance` (``LAW_CODES``, ``apply_law``); how to add
a law is in docs/conventions.md ("How to extend")."""

LawName = Literal[tuple(LAWS)]  # type: ignore[valid-type]


MAX_B_H_STEPS = 16
"""Most entries of ``human.b_h_steps`` (a fixed-size block of the compiled loop's parameters)."""

ADAPTATIONS: dict[str, str] = {
    "none": "fixed B_A (robot.b_a)",
    "rls": "b̂_H by recursive least squares with exponential forgetting, B_A scheduled from it",
    "kalman": "b̂_H by a random-walk Kalman filter, B_A scheduled from it",
}
"""Online adaptation of b_A (issue #11; :mod:`aeroguide.runtime.adaptation`)."""


class AdaptationParams(_Section):
    """The section ``adaptive``: settings of ``controller.adaptation``
    (:mod:`aeroguide.runtime.adaptation`: the estimator of b_H, the schedule b̂_H → b_A, its
    rate limit and the energy tank)."""

    b_h_prior: Positive = Field(30.0, description="initial b̂_H [kg/s] (Table tab:damping_summary)")
    sd_prior: Positive = Field(20.0, description="initial standard deviation of b̂_H [kg/s]")
    b_h_range: tuple[Positive, Positive] = Field(
        (10.0, 200.0), description="b̂_H is kept in this range [kg/s] (the humans expected)"
    )
    filter_tau: Positive = Field(
        0.5, description="time constant of the regressor's low-pass filter [s]"
    )
    memory: Positive = Field(
        1.0, description="RLS forgetting time constant [s] (factor exp(−T/memory) per step)"
    )
    q: Positive = Field(0.2, description="Kalman random-walk intensity of b_H [(kg/s)²/s]")
    r: Positive = Field(0.05, description="variance of the filtered force equation error [N²]")
    min_tension: NonNegative = Field(1.0, description="gate: ‖f_c‖ at least this (taut cable) [N]")
    min_speed: Positive = Field(
        0.03, description="gate: filtered planar ‖v_H‖ at least this (excitation) [m/s]"
    )
    reset_after: Positive = Field(
        1.0, description="gate closed this long: reset (re-engagement) when it opens [s]"
    )
    settle: NonNegative = Field(
        1.0, description="the estimate is trusted only after this long of updates [s]"
    )
    trust_sd: Positive = Field(
        0.15, description="the estimate is trusted only if its relative sd is at most this"
    )
    n_sigma: NonNegative = Field(
        2.0, description="the schedule uses the lower bound b̂_H − n_sigma·sd"
    )
    ratio: Annotated[float, Field(gt=0, le=1)] = Field(
        0.8, description="b_A = ratio · 4 b̂_H: margin to Theorem 5's B_H − B_A/4 ≻ 0"
    )
    limit_margin: Annotated[float, Field(ge=0, lt=1)] = Field(
        0.2, description="relative margin to the exact limits of b_A (the node's table)"
    )
    rate_limit: Positive = Field(40.0, description="bound on |db_A/dt| [kg/s²]")
    fallback_b_a: Positive | None = Field(
        None,
        description="b_A when the estimate is not trusted, and the tank's certified gain "
        "[kg/s], below 4·b_h_range[0] (default: min(robot.b_a, ratio·4·b_h_range[0]))",
    )
    tank_initial: NonNegative = Field(1.0, description="initial energy of the tank [J]")
    tank_max: Positive = Field(2.0, description="the tank holds at most this [J]")
    tank_floor: NonNegative = Field(0.2, description="the tank never goes below this [J]")

    @model_validator(mode="after")
    def _ordered(self):
        lo, hi = self.b_h_range
        if not lo < hi:
            raise ValueError(f"b_h_range = {self.b_h_range} must be (low, high) with low < high")
        if not lo <= self.b_h_prior <= hi:
            raise ValueError(f"b_h_prior = {self.b_h_prior} must lie in b_h_range {self.b_h_range}")
        fb = self.fallback_b_a
        if fb is not None and not fb < 4.0 * lo:
            raise ValueError(
                f"fallback_b_a = {fb} must be below 4·b_h_range[0] = {4.0 * lo:g} (Theorem 5 for "
                "the least damped human expected: the certified gain of the tank)"
            )
        if not self.tank_floor <= self.tank_initial <= self.tank_max:
            raise ValueError(
                f"tank_floor <= tank_initial <= tank_max is required, got {self.tank_floor}, "
                f"{self.tank_initial}, {self.tank_max}"
            )
        return self


class ControllerParams(_Section):
    """Guidance law Γ (``eqn:controller``) or Γ_H (``eqn:controllerVelFeedback``)."""

    law: LawName = Field(
        "gamma", description='"gamma" (robot-state law Γ) or "gamma_h" (Γ_H = Γ + B_A v_H)'
    )
    k_h: Positive = Field(1.5, description="planar position gain k_H of K_H [N/m] (assumption)")
    f_z: Finite = Field(5.0, description="vertical force reference f_z [N], 0 < f_z < m_H g")
    gamma_max: Positive = Field(
        3.0, description="bound on the planar guidance force ‖γ_xy‖ [N] (paper: 3 N)"
    )
    adaptation: Literal[tuple(ADAPTATIONS)] = Field(  # type: ignore[valid-type]
        "none",
        description='"none" (fixed b_A), "rls" or "kalman": b̂_H online and B_A scheduled from it '
        "(settings: adaptive.*; Γ_H, guidance node only)",
    )


class ReferenceParams(_Section):
    """Goal of the human, p_H^r (``eqn:regulation:pRRef``), optionally through waypoints."""

    p_h: Vec3 = Field((10.0, 0.0, 0.0), description="final goal p_H^r [m], on the ground (z = 0)")
    waypoints: tuple[Vec3, ...] = Field(
        (), description="goals visited in order before p_h [m], each on the ground"
    )
    arrival_radius: Positive = Field(
        0.25, description="planar distance to a waypoint at which the next one is taken [m]"
    )

    @field_validator("p_h")
    @classmethod
    def _on_ground(cls, v):
        if v[2] != 0.0:
            raise ValueError(f"must lie on the ground (z = 0), got z = {v[2]}")
        return v

    @field_validator("waypoints")
    @classmethod
    def _waypoints_on_ground(cls, v):
        bad = [i for i, w in enumerate(v) if w[2] != 0.0]
        if bad:
            raise ValueError(f"waypoints {bad} must lie on the ground (z = 0)")
        return v

    @property
    def goals(self) -> np.ndarray:
        """All goals in visiting order, the final goal last, shape (n, 3) [m]."""
        return np.array([*self.waypoints, self.p_h], dtype=float)


class InitialParams(_Section):
    """Initial state. ``p_r = None`` puts the robot above the human at the taut rest height."""

    p_h: Vec3 = Field((0.0, 0.0, 0.0), description="initial human position [m], z = 0")
    v_h: Vec3 = Field((0.0, 0.0, 0.0), description="initial human velocity [m/s], z = 0")
    p_r: Vec3 | None = Field(None, description="initial robot position [m]")
    v_r: Vec3 = Field((0.0, 0.0, 0.0), description="initial robot velocity [m/s]")

    @field_validator("p_h", "v_h")
    @classmethod
    def _planar(cls, v):
        if v[2] != 0.0:
            raise ValueError(f"human is on the ground: z component must be 0, got {v[2]}")
        return v


DEFAULT_RECORD_DT = 0.01
"""Recording period [s] of a trajectory when ``sim.record_dt`` is unset (100 Hz: plots, bags
of the slow topics; ``simulate --bag`` records faster, at its fastest topic's rate)."""


class SimParams(_Section):
    """Time grid and integrator."""

    duration: Positive = Field(60.0, description="simulated time T [s]")
    dt: Positive = Field(1e-3, description="physics (integrator) step [s]")
    control_dt: Positive | None = Field(
        None, description="control period [s], an integer multiple of dt (default: dt)"
    )
    method: Literal["rk4", "rk2", "euler"] = Field("rk4", description="fixed-step integrator")
    control_mode: Literal["zoh", "continuous"] = Field(
        "zoh",
        description='"zoh": law sampled every control period and held; '
        '"continuous": law evaluated inside every integrator stage (the paper\'s ODE)',
    )
    metrics_window: Positive | None = Field(
        None, description="final window for steady-state metrics [s] (default: last half)"
    )
    record_dt: NonNegative | None = Field(
        None,
        description="recording period of the trajectory [s], an integer multiple of dt; "
        "0: every physics step; default: 0.01 s (100 Hz), rounded down to a multiple of dt "
        "(metrics use every physics step whatever is recorded; sim.record_every = n, "
        "0.1's setting, is an alias of record_dt = n·dt, record_every = 1 of 0)",
    )
    seed: Annotated[int, Field(ge=0)] = Field(0, description="seed of numpy.random.Generator")

    @model_validator(mode="before")
    @classmethod
    def _record_every_alias(cls, data):
        """``record_every = n`` (0.1's setting, an alias): sets ``record_dt = n·dt``."""
        if not (isinstance(data, Mapping) and "record_every" in data):
            return data
        data = dict(data)
        n = data.pop("record_every")
        if isinstance(n, bool) or not (isinstance(n, int | float) and n >= 1 and n == int(n)):
            raise ValueError(
                f"sim.record_every = {n!r} must be an integer ≥ 1 (physics steps per recorded "
                "sample; sim.record_dt sets the period in seconds)"
            )
        dt = data.get("dt", cls.model_fields["dt"].default)
        if n == 1:  # every step, whatever dt (0.1's default, in saved scenario files)
            data["record_dt"] = 0.0
        elif isinstance(dt, int | float) and not isinstance(dt, bool):
            data["record_dt"] = int(n) * float(dt)
        return data  # a bad dt: its own error

    @model_validator(mode="after")
    def _grid(self):
        if self.record_dt:
            steps = self.record_dt / self.dt
            if not math.isfinite(steps) or abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
                raise ValueError(
                    f"record_dt = {self.record_dt} must be 0 (every step) or an integer "
                    f"multiple of dt = {self.dt}; the ratio is {steps:.9g}"
                )
        ratio = self.control_period / self.dt
        if (
            not math.isfinite(ratio)  # control_dt = 1e306 overflows it (found by fuzzing)
            or abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio)
            or round(ratio) < 1
        ):
            raise ValueError(
                f"control_dt = {self.control_dt} must be an integer multiple (≥ 1) of "
                f"dt = {self.dt}; the ratio is {ratio:.9g}"
            )
        if self.dt > self.duration:
            raise ValueError(f"dt = {self.dt} must not exceed duration = {self.duration}")
        if self.metrics_window is not None and self.metrics_window > self.duration:
            raise ValueError(
                f"metrics_window = {self.metrics_window} must not exceed duration = {self.duration}"
            )
        return self

    @property
    def control_period(self) -> float:
        """Control period [s] (``control_dt`` or ``dt``)."""
        return self.dt if self.control_dt is None else self.control_dt

    @property
    def record_every(self) -> int:
        """Physics steps per recorded sample (from ``record_dt``; see its description)."""
        if self.record_dt is None:
            return max(1, math.floor(DEFAULT_RECORD_DT / self.dt + 1e-9))
        return max(1, round(self.record_dt / self.dt))

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return round(self.control_period / self.dt)

    @property
    def n_steps(self) -> int:
        """Number of physics steps, ``ceil(duration / dt)`` rounded to whole control periods."""
        n_ctrl = math.ceil(self.duration / self.control_period - 1e-9)
        return n_ctrl * self.substeps

    @property
    def window(self) -> float:
        """Final window of the steady-state metrics [s]."""
        return 0.5 * self.duration if self.metrics_window is None else self.metrics_window


class Scenario(_Section):
    """A whole scenario: the system's parameters, the goal, the initial state and the grid."""

    name: str = Field("default", description="free-form label")
    human: HumanParams = HumanParams()
    cable: CableParams = CableParams()
    robot: RobotParams = RobotParams()
    controller: ControllerParams = ControllerParams()
    reference: ReferenceParams = ReferenceParams()
    initial: InitialParams = InitialParams()
    sim: SimParams = SimParams()
    adaptive: AdaptationParams = AdaptationParams()

    @model_validator(mode="after")
    def _adaptive_law(self):
        if self.controller.adaptation != "none" and self.controller.law != "gamma_h":
            raise ValueError(
                f"controller.adaptation = {self.controller.adaptation!r} adapts the B_A of Γ_H: "
                f"it needs controller.law = 'gamma_h', got {self.controller.law!r}"
            )
        return self

    @model_validator(mode="after")
    def _b_h_steps_in_run(self):
        for i, (t, _) in enumerate(self.human.b_h_steps):
            if t >= self.sim.duration:
                raise ValueError(
                    f"human.b_h_steps[{i}][0] = {t!r} s must be < sim.duration = "
                    f"{self.sim.duration!r} s (a step at or after the end changes nothing)"
                )
        return self

    @model_validator(mode="after")
    def _theorem1_fz(self):
        # Theorem thm:stability: 0 < f_z < m_H g (cable taut, human not lifted off the ground).
        f_z, lim = self.controller.f_z, self.human.m_h * G
        if not 0.0 < f_z < lim:
            raise ValueError(
                f"controller.f_z = {f_z} must satisfy 0 < f_z < human.m_h * g = {lim:.6g} N "
                "(Theorem thm:stability)"
            )
        return self

    def initial_state(self) -> np.ndarray:
        """Initial state ``x0`` of shape (12,); see :mod:`aeroguide.state`.

        Without ``initial.p_r`` the robot starts straight above the human at the height where
        the cable holds the vertical force f_z: ``l̄_c + f_z / k_c`` (``eqn:regulation:pRRef``).

        Examples
        --------
        >>> float(Scenario().initial_state()[8])
        1.51
        """
        ini = self.initial
        p_r = ini.p_r
        if p_r is None:
            h = self.cable.l_c + self.controller.f_z / self.cable.k_c
            p_r = (ini.p_h[0], ini.p_h[1], ini.p_h[2] + h)
        return np.array([*ini.p_h, *ini.v_h, *p_r, *ini.v_r], dtype=float)

    def with_updates(self, updates: dict[str, object]) -> Scenario:
        """Return a new validated scenario with dotted-path updates, e.g. ``{"human.b_h": 15}``.

        Examples
        --------
        >>> Scenario().with_updates({"human.b_h": 15.0}).human.b_h
        15.0
        """
        return with_dotted_updates(self, updates)


def with_dotted_updates(model: M, updates: dict[str, object]) -> M:
    """A new validated copy of a (nested) pydantic model with dotted-path updates.

    ``{"a.b": 1}`` sets field ``b`` of section ``a``; an unknown key is left to the model's
    validation (which rejects it with its path), a path through a plain value is an error.
    Setting the discriminator of a union section to another member (``estimator.method`` of
    :mod:`aeroguide.estimation.spec`) starts that section afresh from the new member's
    defaults, with the other updates of the same call applied to it.

    Examples
    --------
    >>> with_dotted_updates(Scenario(), {"sim.duration": 2.0}).sim.duration
    2.0
    """
    data = model.model_dump(mode="python")
    switches = {p for p, v in updates.items() if _switches_member(model, p, v)}
    for path in sorted(updates, key=lambda p: p not in switches):  # switches first
        node = data
        *parents, leaf = path.split(".")
        for key in parents:
            node = node.setdefault(key, {})
            if not isinstance(node, dict):
                raise ValueError(f"{path}: {key!r} is a value, not a section")
        if path in switches:
            node.clear()
        node[leaf] = updates[path]
    return type(model).model_validate(data)


def _switches_member(model: BaseModel, path: str, value: object) -> bool:
    """Whether ``path`` sets a union section's discriminator to a value other than its own."""
    *parents, leaf = path.split(".")
    obj, field = model, None
    for key in parents:
        if not isinstance(obj, BaseModel) or key not in type(obj).model_fields:
            return False
        field, obj = type(obj).model_fields[key], getattr(obj, key)
    return (
        field is not None
        and field.discriminator == leaf
        and isinstance(obj, BaseModel)
        and getattr(obj, leaf, None) != value
    )


def dotted_grid(model: M, axes: Mapping[str, Sequence[object]]) -> list[M]:
    """All combinations of dotted-path values over ``model``, last axis fastest.

    Member ``i`` equals ``with_dotted_updates(model, combination_i)``. Each distinct value of
    a section (e.g. ``human`` with ``b_h = 30``) is validated once and shared by the members
    that use it, and the model's own validators run on every member; so a sweep costs
    microseconds per member instead of a full validation. A combination that fails is
    validated again as a whole, so that the error names the full dotted paths.

    Examples
    --------
    >>> grid = dotted_grid(Scenario(), {"human.b_h": [15.0, 30.0], "robot.b_a": [10.0, 13.0]})
    >>> [(s.human.b_h, s.robot.b_a) for s in grid]
    [(15.0, 10.0), (15.0, 13.0), (30.0, 10.0), (30.0, 13.0)]
    >>> grid[0].human is grid[1].human  # one validated section, shared
    True
    """
    keys = list(axes)
    fields = type(model).model_fields
    sections: dict[str, list[int]] = {}
    for i, key in enumerate(keys):
        sections.setdefault(key.split(".", 1)[0], []).append(i)
    cache: dict[tuple, BaseModel] = {}
    out = []
    for values in itertools.product(*(axes[k] for k in keys)):
        try:
            data = dict(model)
            for name, idx in sections.items():
                nested = {keys[i].split(".", 1)[1]: values[i] for i in idx if "." in keys[i]}
                if not nested:  # a plain field or a whole section: validated with the model
                    data[name] = values[idx[-1]]
                    continue
                current = getattr(model, name) if name in fields else None
                if len(nested) < len(idx) or not isinstance(current, BaseModel):
                    raise ValueError  # mixed or unknown paths: the general path below
                # Keyed by type and repr, not by ==: 1, 1.0 and True, or 0.0 and -0.0, are
                # equal but are not the same input; lists get a key too.
                key = (name, tuple((k, type(v), repr(v)) for k, v in nested.items()))
                section = cache.get(key)
                if section is None:
                    section = cache[key] = with_dotted_updates(current, nested)
                data[name] = section
            out.append(type(model).model_validate(data))
        except ValueError:  # pydantic's ValidationError too: redo it whole for full paths
            out.append(with_dotted_updates(model, dict(zip(keys, values, strict=True))))
    return out
