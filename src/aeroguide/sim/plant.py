"""The simulated system for software-in-the-loop runs: human and cable, robot on set-points.

:class:`SimulatedPlant` is the plant side of ``aeroguide plant`` without the transport: it
integrates the human and the cable of a scenario with the model's equations
(:func:`aeroguide.model.system.plant_rhs`, ``eqn:humanModel`` and ``eqn:cableForce``; no
other equations) while the robot *follows the set-points it receives*. The admittance
dynamics (``eqn:admittance``) are not integrated here: they run in the controller
(:class:`aeroguide.runtime.GuidanceNode`), whose set-points are the admittance state.

Robot tracking model (ideal tracking of the set-point trajectory). A set-point received
with stamp ``t_s`` carries ``(p, v, a)``; from then on the robot is at::

    τ = min(t − t_s, timeout),  p_R(t) = p + v τ + a τ²/2,  v_R(t) = v + a τ

the position a perfect position controller reaches when it is given the reference with its
derivatives (``tracking="extrapolate"``, default). With ``tracking="hold"`` the robot sits
at ``(p, v)`` of the latest set-point (zero-order hold, τ = 0). If no new set-point arrives
for ``setpoint_timeout`` seconds, the robot stops at its last position (v_R = 0), as a
position controller whose reference stopped. Before the first set-point it holds its
initial position (v_R = 0); the scenario's initial state, robot above the human at rest
with the cable holding f_z, is an equilibrium of that (``eqn:regulation:pRRef``).

Time grid: the force sensor samples every ``1 / wrench_rate`` s; the human is integrated
with the classical RK4 on ``substeps`` equal physics steps per sensor period, the fewest
with a step ≤ ``scenario.sim.dt``. Pose, odometry and ground truth are sampled every
``wrench_rate / pose_rate`` sensor periods (an integer, checked).

Metrics (:meth:`SimulatedPlant.metrics`) are :data:`aeroguide.sim.result.METRIC_NAMES` from
the physics-step samples, as :func:`aeroguide.simulate` defines them: γ is the guidance law
(``eqn:controller`` / ``eqn:controllerVelFeedback``) at the true state, the goal advancing
on arrival as in the simulator.

Examples
--------
>>> from aeroguide import Scenario
>>> plant = SimulatedPlant(Scenario())
>>> plant.period, plant.substeps, plant.pose_every
(0.00125, 2, 8)
>>> s = plant.step()  # no set-point yet: the robot holds, the system rests
>>> s.t, s.f_c.round(9).tolist()
(0.00125, [0.0, 0.0, 5.0])
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from aeroguide._jit import inner, kernel
from aeroguide.analysis.metric_sums import finalise, sample_sums, sample_terms
from aeroguide.control.guidance import apply_law
from aeroguide.control.waypoints import advance_goal, goals_array
from aeroguide.layout import Layout
from aeroguide.model.cable import cable_force_of
from aeroguide.model.layout import TH_K_C, TH_L_C
from aeroguide.model.system import pack_input, plant_rhs
from aeroguide.params import Scenario
from aeroguide.sim.integrator import explicit_rk, tableau
from aeroguide.sim.packing import scenario_arrays
from aeroguide.sim.result import METRIC_NAMES
from aeroguide.state import P_H, P_R, V_H, V_R

ROW = Layout(
    "plant log row",
    [("t", 1), ("speed", 1), ("force", 1), ("err", 1), ("tension", 1)],
)
"""Columns of the per-physics-step log: time [s], ‖v_H,xy‖ [m/s], ‖f_c,xy‖ [N],
‖γ_xy − f_c,xy‖ [N], tension [N]."""
ROW_T = ROW.offset("t")
ROW_SPEED = ROW.offset("speed")
ROW_FORCE = ROW.offset("force")
ROW_ERR = ROW.offset("err")
ROW_TENSION = ROW.offset("tension")
N_ROW = ROW.size
SETPOINT = Layout("set-point", [("t", 1), ("p", 3), ("v", 3), ("a", 3), ("timeout", 1)])
"""The set-point vector read by the kernel: stamp [s], p [m], v [m/s], a [m/s²], timeout [s]."""
SP_T = SETPOINT.offset("t")
SP_P = SETPOINT.offset("p")
SP_V = SETPOINT.offset("v")
SP_A = SETPOINT.offset("a")
SP_TIMEOUT = SETPOINT.offset("timeout")
N_SP = SETPOINT.size
_RK4_A, _RK4_B = tableau("rk4")


@inner
def _robot_at(t, sp):
    """Robot ``(p_R, v_R)`` as a 6-tuple at time ``t`` for the set-point vector ``sp``."""
    dt = t - sp[SP_T]
    tau = min(max(dt, 0.0), sp[SP_TIMEOUT])
    moving = 1.0 if dt <= sp[SP_TIMEOUT] else 0.0
    h = 0.5 * tau * tau
    return (
        sp[SP_P] + sp[SP_V] * tau + sp[SP_A] * h,
        sp[SP_P + 1] + sp[SP_V + 1] * tau + sp[SP_A + 1] * h,
        sp[SP_P + 2] + sp[SP_V + 2] * tau + sp[SP_A + 2] * h,
        moving * (sp[SP_V] + sp[SP_A] * tau),
        moving * (sp[SP_V + 1] + sp[SP_A + 1] * tau),
        moving * (sp[SP_V + 2] + sp[SP_A + 2] * tau),
    )


@inner
def _with_robot(h, r):
    """The 12-state of the human part of ``h`` and the robot ``r = (p_R, v_R)``."""
    return (h[0], h[1], h[2], h[3], h[4], h[5], r[0], r[1], r[2], r[3], r[4], r[5])


@inner
def _human_stage(x, tau, args):
    """``(ṗ_H, v̇_H)`` from the full model with the robot prescribed at ``t + tau`` (the
    robot part of the derivative is zero: the robot is not integrated, it is placed)."""
    t, sp, u, theta = args
    xd, _, _ = plant_rhs(_with_robot(x, _robot_at(t + tau, sp)), u, theta)
    return (xd[0], xd[1], xd[2], xd[3], xd[4], xd[5], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


_human_step = explicit_rk(_human_stage)


@kernel
def advance(x, t0, n, dt, sp, u, law, theta, ctheta, goals, gi, radius, rows, r0):
    """Integrate ``n`` RK4 steps of the human from ``t0``; robot from ``sp``; log rows.

    ``x`` (12,) is updated in place (its robot part set to the prescribed robot at the end
    time). Row ``r0 + i`` of ``rows`` gets the sample at the start of step ``i``: time,
    ‖v_H,xy‖, ‖f_c,xy‖, ‖γ_xy − f_c,xy‖ and the tension. Returns the goal index.
    """
    last = goals.shape[0] - 1
    h = _with_robot(x, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    for i in range(n):
        t = t0 + i * dt
        r = _robot_at(t, sp)
        xt = _with_robot(h, r)
        fx, fy, _, ten = cable_force_of(xt, theta[TH_K_C], theta[TH_L_C])
        gi = advance_goal(h[0], h[1], goals[gi, 0], goals[gi, 1], gi, last, radius)
        g, _ = apply_law(
            (r[0], r[1], r[2], h[3], h[4], h[5]), goals[gi, 0], goals[gi, 1], law, ctheta, theta
        )
        j = r0 + i
        rows[j, ROW_T] = t
        terms = sample_terms(h[3], h[4], fx, fy, g[0], g[1], ten)  # the metrics table's
        rows[j, ROW_SPEED] = terms[1]
        rows[j, ROW_FORCE] = terms[3]
        rows[j, ROW_ERR] = terms[4]
        rows[j, ROW_TENSION] = ten
        args = (t, sp, u, theta)
        h = _human_step(h, _human_stage(h, 0.0, args), dt, _RK4_A, _RK4_B, args)
    r = _robot_at(t0 + n * dt, sp)
    for i in range(6):
        x[i] = h[i]
        x[6 + i] = r[i]
    return gi


@dataclass(frozen=True)
class PlantSample:
    """Measurements of the plant at time ``t`` [s] (arrays of shape (3,), SI units)."""

    t: float
    p_h: np.ndarray
    v_h: np.ndarray
    p_r: np.ndarray
    v_r: np.ndarray
    f_c: np.ndarray
    """Cable force on the human; the force sensor on the robot reads ``-f_c``."""
    pose_due: bool
    """Whether pose, odometry and ground truth are sampled at this tick."""


class SimulatedPlant:
    """Human and cable of ``scenario``, robot on received set-points (see the module notes).

    Parameters
    ----------
    scenario : Scenario
    wrench_rate : float
        Force sensor rate [Hz] (the paper's sensor: 800 Hz); one :meth:`step` per sample.
    pose_rate : float
        Rate of handle pose, odometry and ground truth [Hz]; must divide ``wrench_rate``.
    setpoint_timeout : float
        After this long [s] without a new set-point the robot stops.
    tracking : {"extrapolate", "hold"}
    history : float, optional
        Keep the physics-step log (:meth:`log`, :meth:`metrics`) for this long [s] only, so
        that a long run has bounded memory; default: the whole run.
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        wrench_rate: float = 800.0,
        pose_rate: float = 100.0,
        setpoint_timeout: float = 0.1,
        tracking: Literal["extrapolate", "hold"] = "extrapolate",
        history: float | None = None,
    ) -> None:
        for name, v in (("wrench_rate", wrench_rate), ("pose_rate", pose_rate)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v}: must be a finite rate > 0 Hz")
        ratio = wrench_rate / pose_rate
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise ValueError(
                f"pose_rate = {pose_rate} Hz must divide wrench_rate = {wrench_rate} Hz "
                f"(ratio {ratio:.6g})"
            )
        if not (math.isfinite(setpoint_timeout) and setpoint_timeout > 0):
            raise ValueError(f"setpoint_timeout = {setpoint_timeout}: must be > 0 s")
        if history is not None and not (math.isfinite(history) and history > 0):
            raise ValueError(f"history = {history}: must be a finite time > 0 s")
        if tracking not in ("extrapolate", "hold"):
            raise ValueError(f"tracking = {tracking!r}: must be 'extrapolate' or 'hold'")
        self.scenario = scenario
        self.tracking = tracking
        self.period = 1.0 / wrench_rate
        self.substeps = max(1, math.ceil(self.period / scenario.sim.dt - 1e-9))
        self.dt = self.period / self.substeps
        self.pose_every = round(ratio)
        self._x = scenario.initial_state()
        self._k = 0
        self._sp = np.zeros(N_SP)
        self._sp[SP_P : SP_P + 3] = self._x[P_R]
        self._sp[SP_TIMEOUT] = setpoint_timeout
        self._sp_t = -math.inf
        self._u = pack_input(np.zeros(3), scenario)
        packed = scenario_arrays([scenario])
        self._theta, self._ctheta, self._law = packed.theta[0], packed.ctheta[0], packed.law[0]
        self._goals = goals_array(scenario.reference.goals)
        self._gi = 0
        self.history = history
        self._rows = np.empty((1024 * self.substeps, N_ROW))
        self._nrow = 0
        self.setpoints_accepted = 0
        self.setpoints_rejected = 0
        """Non-finite set-points, and set-points older than the current one."""
        self.first_setpoint_t: float | None = None
        # Compile (or load from the cache) before any real-time use: zero steps.
        advance(
            self._x.copy(), 0.0, 0, self.dt, self._sp, self._u, self._law, self._theta,
            self._ctheta, self._goals, 0, scenario.reference.arrival_radius, self._rows, 0,
        )  # fmt: skip

    @property
    def t(self) -> float:
        """Current time [s] (sensor ticks × period, exact)."""
        return self._k * self.period

    @property
    def ticks(self) -> int:
        """Sensor periods stepped so far."""
        return self._k

    @property
    def state(self) -> np.ndarray:
        """Current state x (12,), a copy; its robot part is the tracked set-point."""
        return self._x.copy()

    def command(self, t: float, p, v, a) -> bool:
        """Take a set-point stamped ``t`` [s]: position [m], velocity [m/s], acceleration
        [m/s²]. Returns False (and counts it) for a non-finite one or one older than the
        current set-point; the robot follows it from the next :meth:`step` on."""
        vals = np.concatenate([[t], np.ravel(p), np.ravel(v), np.ravel(a)])
        if vals.shape != (10,) or not np.all(np.isfinite(vals)) or t < self._sp_t:
            self.setpoints_rejected += 1
            return False
        self._sp_t = t
        self._sp[SP_T] = t
        self._sp[SP_P : SP_P + 3] = vals[1:4]
        self._sp[SP_V : SP_V + 3] = vals[4:7]
        self._sp[SP_A : SP_A + 3] = 0.0 if self.tracking == "hold" else vals[7:10]
        self.setpoints_accepted += 1
        if self.first_setpoint_t is None:
            self.first_setpoint_t = self.t
        return True

    def step(self) -> PlantSample:
        """Advance one sensor period and return the measurements at the new time."""
        n = self.substeps
        if self._nrow + n > self._rows.shape[0]:
            self._make_room(n)
        r0 = self._nrow
        sp = self._sp
        if self.tracking == "hold":
            sp = sp.copy()
            sp[SP_T] = np.inf  # τ clips to 0: p_R = p, v_R = v (no extrapolation)
            if self.t - self._sp_t > self._sp[SP_TIMEOUT]:
                sp[SP_V : SP_V + 3] = 0.0
        self._gi = advance(
            self._x, self.t, n, self.dt, sp, self._u, self._law, self._theta, self._ctheta,
            self._goals, self._gi, self.scenario.reference.arrival_radius, self._rows, r0,
        )  # fmt: skip
        self._k += 1
        self._nrow += n
        x = self._x
        fx, fy, fz, _ = cable_force_of(x, self._theta[TH_K_C], self._theta[TH_L_C])
        return PlantSample(
            self.t,
            x[P_H].copy(),
            x[V_H].copy(),
            x[P_R].copy(),
            x[V_R].copy(),
            np.array([fx, fy, fz]),
            self._k % self.pose_every == 0,
        )

    def _make_room(self, n: int) -> None:
        rows = self._rows[: self._nrow]
        if self.history is not None:
            keep = rows[:, ROW_T] >= self.t - self.history - self.period
            if self._nrow - np.count_nonzero(keep) >= n:  # drop the old rows, in place
                kept = rows[keep].copy()
                self._rows[: kept.shape[0]] = kept
                self._nrow = kept.shape[0]
                return
        self._rows = np.concatenate([self._rows, np.empty_like(self._rows)])

    def log(self) -> np.ndarray:
        """Physics-step samples so far, shape (n, 5): t, ‖v_H,xy‖, ‖f_c,xy‖, ‖γ_xy − f_c,xy‖,
        tension (a copy)."""
        return self._rows[: self._nrow].copy()

    def metrics(self, window: float | None = None) -> dict[str, float]:
        """:data:`~aeroguide.sim.result.METRIC_NAMES` over the final ``window`` [s]
        (default: the scenario's ``sim.window``; at most the time run, or ``history``)."""
        rows = self._rows[: self._nrow]
        if rows.shape[0] == 0:
            raise ValueError("no samples yet: step the plant first")
        w = self.scenario.sim.window if window is None else float(window)
        if not (math.isfinite(w) and w > 0):
            raise ValueError(f"window = {window}: must be a finite length > 0 s")
        sel = rows[rows[:, ROW_T] >= self.t - w - 1e-9]
        sums = sample_sums(
            speed=sel[:, ROW_SPEED],
            force=sel[:, ROW_FORCE],
            err=sel[:, ROW_ERR],
            tension=sel[:, ROW_TENSION],
        )
        return finalise(sums, METRIC_NAMES)


__all__ = ["PlantSample", "SimulatedPlant", "advance"]
