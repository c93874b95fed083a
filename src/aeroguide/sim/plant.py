"""The simulated system for software-in-the-loop runs: human and cable, robot on set-points.

:class:`SimulatedPlant` is the plant side of ``aeroguide plant`` without the transport: it
integrates the human and the cable of a scenario with the model's equations
(``eqn:humanModel`` on the body, :func:`~aeroguide.model.human.human_accel`, and
``eqn:cableForce`` on the handle) while the robot *follows the set-points it receives*. The
human is a subject (:class:`~aeroguide.realism.Subject`; default the scenario's ``[human]``,
the paper's passive mass–damper) stepped by the compiled subject model the realistic
simulator runs (:mod:`aeroguide.realism.subject_model`: perception of the delayed felt force
once per physics step, ``u_H`` and the gait offset ``d`` in every stage; ``p_H = p_B + d``).
The admittance dynamics (``eqn:admittance``) are not integrated here: they run in the controller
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
from aeroguide.model.human import human_accel
from aeroguide.model.layout import TH_K_C, TH_L_C
from aeroguide.model.system import pack_input
from aeroguide.params import Scenario
from aeroguide.realism.subject import Subject
from aeroguide.realism.subject_model import (
    PC_CUE,
    PC_OSC,
    PERCEPTION,
    gait_rate,
    load_perception,
    pack_subject,
    perceive,
    store_perception,
    subject_force,
    subject_reaction_steps,
)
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
def _handle_and_rate(hb, t, r, sj):
    """The 12-state (handle, robot ``r``) and the offset rate ``ḋ`` for the human part
    ``hb = (p_B, v_B, d, …)`` at ``t``: ``p_H = p_B + d``, ``v_H = v_B + ḋ``."""
    dd = gait_rate(t, hb[3], hb[4], hb[5], hb[6], hb[7], hb[8], sj, 0)
    x = (hb[0] + hb[6], hb[1] + hb[7], hb[2] + hb[8], hb[3] + dd[0], hb[4] + dd[1],
         hb[5] + dd[2], r[0], r[1], r[2], r[3], r[4], r[5])  # fmt: skip
    return x, dd


@inner
def _human_stage(hb, tau, args):
    """``(ṗ_B, v̇_B, ḋ)`` of the human part ``hb`` with the robot prescribed at ``t + tau``
    (the robot is not integrated, it is placed): ``eqn:humanModel`` on the body velocity with
    the subject's force ``u_H`` (:mod:`aeroguide.realism.subject_model`), the cable on the
    handle."""
    t, sp, u, theta, cue, sj = args
    x, dd = _handle_and_rate(hb, t + tau, _robot_at(t + tau, sp), sj)
    fx, fy, fz, _ = cable_force_of(x, theta[TH_K_C], theta[TH_L_C])
    uh = subject_force(hb[3], hb[4], hb[5], cue, sj, 0)
    u9 = (u[0], u[1], u[2], uh[0], uh[1], uh[2], u[6], u[7], u[8])
    xb = (hb[0], hb[1], hb[2], hb[3], hb[4], hb[5], x[6], x[7], x[8], x[9], x[10], x[11])
    ab = human_accel(xb, (fx, fy, fz), u9, theta)
    return (hb[3], hb[4], hb[5], ab[0], ab[1], ab[2], dd[0], dd[1], dd[2], 0.0, 0.0, 0.0)


_human_step = explicit_rk(_human_stage)


@kernel
def advance(x, hb, t0, k0, n, dt, sp, u, law, theta, ctheta, goals, gi, radius, sj, rbuf, perc,
            rows, r0):  # fmt: skip
    """Integrate ``n`` RK4 steps of the human from ``t0`` (physics step ``k0``); robot from
    ``sp``; subject ``sj`` (:data:`~aeroguide.realism.subject_model.SUBJECT`, reaction buffer
    ``rbuf``, perception ``perc``); log rows.

    ``hb`` (12,) holds the body ``p_B, v_B`` and the handle offset ``d`` (then zeros) and is
    updated in place, as ``perc``; ``x`` (12,) gets the handle and the prescribed robot at the
    end time. Row ``r0 + i`` of ``rows`` gets the sample at the start of step ``i``: time,
    ‖v_H,xy‖, ‖f_c,xy‖, ‖γ_xy − f_c,xy‖ and the tension. Returns the goal index.
    """
    last = goals.shape[0] - 1
    h = (hb[0], hb[1], hb[2], hb[3], hb[4], hb[5], hb[6], hb[7], hb[8], 0.0, 0.0, 0.0)
    state, cue = load_perception(perc)
    osc = perc[PC_OSC]
    for i in range(n):
        t = t0 + i * dt
        xt, _ = _handle_and_rate(h, t, _robot_at(t, sp), sj)
        fx, fy, _, ten = cable_force_of(xt, theta[TH_K_C], theta[TH_L_C])
        state, cue, osc = perceive(rbuf, k0 + i, fx, fy, h[3], h[4], state, sj, 0)
        gi = advance_goal(xt[0], xt[1], goals[gi, 0], goals[gi, 1], gi, last, radius)
        g, _ = apply_law(
            (xt[6], xt[7], xt[8], xt[3], xt[4], xt[5]), goals[gi, 0], goals[gi, 1], law, ctheta,
            theta,
        )  # fmt: skip
        j = r0 + i
        rows[j, ROW_T] = t
        terms = sample_terms(xt[3], xt[4], fx, fy, g[0], g[1], ten)  # the metrics table's
        rows[j, ROW_SPEED] = terms[1]
        rows[j, ROW_FORCE] = terms[3]
        rows[j, ROW_ERR] = terms[4]
        rows[j, ROW_TENSION] = ten
        args = (t, sp, u, theta, cue, sj)
        h = _human_step(h, _human_stage(h, 0.0, args), dt, _RK4_A, _RK4_B, args)
    t = t0 + n * dt
    xt, _ = _handle_and_rate(h, t, _robot_at(t, sp), sj)
    for i in range(12):
        x[i] = xt[i]
    for i in range(9):
        hb[i] = h[i]
    store_perception(perc, state, cue, osc)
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
    subject : Subject, optional
        The walking human (:mod:`aeroguide.realism.subject`: gait, speed keeping, reactions),
        stepped by the same compiled functions as in the realistic simulator
        (:mod:`aeroguide.realism.subject_model`); its m_H and b_H replace the scenario's.
        Default: the scenario's ``[human]`` as the paper's passive mass–damper (``u_H`` the
        scenario's, any B_H).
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
        subject: Subject | None = None,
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
        self.subject = subject
        self.tracking = tracking
        self.period = 1.0 / wrench_rate
        self.substeps = max(1, math.ceil(self.period / scenario.sim.dt - 1e-9))
        self.dt = self.period / self.substeps
        self.pose_every = round(ratio)
        self._x = scenario.initial_state()
        self._hb = np.zeros(12)  # body p_B, v_B (at the handle at t = 0) and the offset d
        self._hb[:6] = self._x[:6]
        self._k = 0
        self._sp = np.zeros(N_SP)
        self._sp[SP_P : SP_P + 3] = self._x[P_R]
        self._sp[SP_TIMEOUT] = setpoint_timeout
        self._sp_t = -math.inf
        self._u = pack_input(np.zeros(3), scenario)
        if subject is None:  # the scenario's human; its B_H stays in theta
            h = scenario.human
            sub = Subject.passive(float(h.B_H[0, 0]), h.m_h, tuple(h.u_h))
            packed = scenario_arrays([scenario])
        else:
            sub = subject
            eff = scenario.with_updates({"human.m_h": sub.m_h, "human.b_h": sub.b_h})
            packed = scenario_arrays([eff])
        self._sj = pack_subject(sub, self.dt)
        self._rbuf = np.empty((subject_reaction_steps(sub, self.dt) + 1, 2))
        self._perc = PERCEPTION.pack(
            {"mean_f": 0.0, "var_f": 0.0, "walking": 0.0, "oral": 0.0, "osc": 0.0,
             "cue": (0.0, 0.0, 0.0, 0.0, sub.v_target or 0.0)}
        )  # fmt: skip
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
            self._x.copy(), self._hb.copy(), 0.0, 0, 0, self.dt, self._sp, self._u, self._law,
            self._theta, self._ctheta, self._goals, 0, scenario.reference.arrival_radius,
            self._sj, self._rbuf.copy(), self._perc.copy(), self._rows, 0,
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

    @property
    def perception(self) -> dict[str, float]:
        """The subject's perception held over the last physics step: the cue direction
        ``e_x, e_y``, walking ``g`` (1/0), extra damping ``db`` [kg/s], target speed ``v_t``
        [m/s] and the felt-force RMS ``osc`` [N]
        (:func:`~aeroguide.realism.subject_model.perceive`)."""
        c = self._perc[PC_CUE : PC_CUE + 5]
        keys = ("e_x", "e_y", "g", "db", "v_t")
        return {
            **{k: float(v) for k, v in zip(keys, c, strict=True)},
            "osc": float(self._perc[PC_OSC]),
        }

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
            self._x, self._hb, self.t, self._k * n, n, self.dt, sp, self._u, self._law,
            self._theta, self._ctheta, self._goals, self._gi,
            self.scenario.reference.arrival_radius, self._sj, self._rbuf, self._perc,
            self._rows, r0,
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
