"""Event-driven integration of the closed loop with ``solve_ivp``, under
:mod:`aeroguide.sim.reference`.

The closed loop's right-hand side is smooth except where the cable goes slack or taut
(``eqn:cableForce``), where the guidance law enters or leaves saturation, and where a goal
switches. :class:`ClosedLoop` gives the scenario's equations (the compiled functions, called
from Python) and the switching functions whose zero sets are those points;
:class:`EventIntegrator` integrates up to the next zero with terminal events, restarts from the
event state, and keeps the solution as :class:`Segment` pieces with their dense outputs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from aeroguide.control.guidance import CT_GAMMA_MAX, guidance_into
from aeroguide.control.waypoints import advance_goal, goals_array
from aeroguide.model.system import plant_rhs_into
from aeroguide.params import Scenario
from aeroguide.sim.packing import scenario_arrays
from aeroguide.state import I_DELTA, I_UH, NU, NX, NY, P_H, P_R, V_H, Y_P_R, Y_V_H

MAX_EVENTS = 1_000_000
"""Guard against an event that keeps firing without the time advancing."""


@dataclass(frozen=True)
class LoopArgs:
    """A scenario's packed parameters and time grid (as :func:`aeroguide.sim.simulate` uses)."""

    x0: np.ndarray
    theta: np.ndarray
    ctheta: np.ndarray
    law: int
    goals: np.ndarray
    radius: float
    u_h: np.ndarray
    delta: np.ndarray
    dt: float
    substeps: int
    n_ctrl: int
    continuous: bool
    win_start: int

    @classmethod
    def from_scenario(cls, s: Scenario, x0: np.ndarray | None = None) -> LoopArgs:
        a = scenario_arrays([s], [None if x0 is None else np.array(x0, dtype=float)])
        sim = s.sim
        return cls(
            x0=a.x0[0],
            theta=a.theta[0],
            ctheta=a.ctheta[0],
            law=int(a.law[0]),
            goals=goals_array(s.reference.goals),
            radius=float(a.radius[0]),
            u_h=a.u_h[0],
            delta=a.delta[0],
            dt=sim.dt,
            substeps=sim.substeps,
            n_ctrl=sim.n_steps // sim.substeps,
            continuous=sim.control_mode == "continuous",
            # metrics window: the samples t_k >= T - window (sim.result.METRIC_NAMES)
            win_start=int(a.win_start[0]),
        )

    @property
    def n_steps(self) -> int:
        return self.n_ctrl * self.substeps


@dataclass(frozen=True)
class Segment:
    """A piece of the solution between two restarts."""

    t0: float
    t1: float
    sol: Callable  # scipy OdeSolution, called with an array of times -> (12, m)
    gi: int
    u_a: np.ndarray | None  # held input (zoh) or None (law evaluated at the state)
    gamma: np.ndarray | None


class ClosedLoop:
    """The scenario's equations as Python callables, with preallocated buffers."""

    def __init__(self, scenario: Scenario, args: LoopArgs):
        self.args = args
        self.cable = scenario.cable
        self.l_c = scenario.cable.l_c
        self.gamma_max = scenario.controller.gamma_max
        self.ctheta_unsat = args.ctheta.copy()
        self.ctheta_unsat[CT_GAMMA_MAX] = np.inf
        self._y = np.empty(NY)
        self._gamma = np.empty(3)
        self._u = np.zeros(NU)
        self._u[I_UH : I_UH + 3] = args.u_h
        self._u[I_DELTA : I_DELTA + 3] = args.delta

    # --- the equations, through the compiled functions' Python entry points ---------------
    def law(self, x: np.ndarray, gi: int, ctheta: np.ndarray | None = None):
        """``(γ, u_A)`` at state ``x`` for goal ``gi`` (copies)."""
        y = self._y
        y[Y_P_R] = x[P_R]
        y[Y_V_H] = x[V_H]
        ct = self.args.ctheta if ctheta is None else ctheta
        a = self.args
        guidance_into(y, a.goals, gi, a.law, ct, a.theta, self._gamma, self._u)
        return self._gamma.copy(), self._u[:3].copy()

    def input_with(self, u_a: np.ndarray) -> np.ndarray:
        """Plant input ``[u_A, u_H, δ]`` of shape (9,)."""
        u = self._u.copy()
        u[:3] = u_a
        return u

    def continuous_rhs(self, gi: int) -> Callable[[float, np.ndarray], np.ndarray]:
        """``f(t, x) = plant(x, Γ(x))`` for goal ``gi``."""
        theta, ctheta, goals = self.args.theta, self.args.ctheta, self.args.goals
        law = self.args.law
        y, gamma, u, f_c = np.empty(NY), np.empty(3), self._u.copy(), np.empty(3)
        out = np.empty(NX)

        def f(t: float, x: np.ndarray) -> np.ndarray:
            x = np.ascontiguousarray(x, dtype=float)
            y[Y_P_R] = x[P_R]
            y[Y_V_H] = x[V_H]
            guidance_into(y, goals, gi, law, ctheta, theta, gamma, u)
            plant_rhs_into(x, u, theta, f_c, out)
            return out.copy()

        return f

    def held_rhs(self, u9: np.ndarray) -> Callable[[float, np.ndarray], np.ndarray]:
        """``f(t, x) = plant(x, u)`` with a constant input of shape (9,)."""
        theta, f_c, out = self.args.theta, np.empty(3), np.empty(NX)
        u9 = np.ascontiguousarray(u9, dtype=float)

        def f(t: float, x: np.ndarray) -> np.ndarray:
            plant_rhs_into(np.ascontiguousarray(x, dtype=float), u9, theta, f_c, out)
            return out.copy()

        return f

    # --- switching functions (their zero sets are where the right-hand side has a kink) ----
    def cable_gap(self, x: np.ndarray) -> float:
        """``‖p_R − p_H‖ − l̄_c`` [m]: positive iff the cable is taut (``eqn:cableForce``)."""
        d = x[P_R] - x[P_H]
        return math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - self.l_c

    def saturation_gap(self, x: np.ndarray, gi: int) -> float:
        """``‖k_H e_R,xy‖ − gamma_max`` [N]: positive iff the law is saturated."""
        g, _ = self.law(x, gi, self.ctheta_unsat)
        return math.hypot(g[0], g[1]) - self.gamma_max

    def arrival_gap(self, x: np.ndarray, gi: int) -> float:
        """Planar distance of the human to goal ``gi`` minus the arrival radius [m]."""
        goal = self.args.goals[gi]
        return math.hypot(x[0] - goal[0], x[1] - goal[1]) - self.args.radius

    def advance(self, x: np.ndarray, gi: int) -> int:
        """The compiled loop's arrival test at a control tick."""
        goals = self.args.goals
        return int(
            advance_goal(
                float(x[0]),
                float(x[1]),
                float(goals[gi, 0]),
                float(goals[gi, 1]),
                gi,
                goals.shape[0] - 1,
                self.args.radius,
            )
        )


def side_of(value: float) -> int:
    return 1 if value > 0.0 else -1


def terminal_event(fun: Callable[[float, np.ndarray], float], side: int):
    """A terminal event that fires when ``fun`` leaves the side ``side`` (±1)."""

    def ev(t: float, x: np.ndarray) -> float:
        return fun(t, x)

    ev.terminal = True
    ev.direction = -side
    return ev


class EventIntegrator:
    """Event-driven integration of one scenario, collecting solution segments."""

    def __init__(self, loop: ClosedLoop, rtol: float, atol: float, method: str):
        self.loop = loop
        self.opts = {"rtol": rtol, "atol": atol, "method": method, "dense_output": True}
        self.segments: list[Segment] = []
        self.n_events = 0

    def span(self, fun, t0, t1, x, sides, gi, u_a=None, gamma=None, arrival=False):
        """Integrate from ``t0`` to ``t1``, restarting at cable (and saturation) events.

        ``sides`` maps ``"cable"`` (and ``"sat"`` in continuous mode) to the current side
        (±1) and is updated in place. Returns ``(t, x, arrived)``: the end time (``t1``, or
        the arrival time if ``arrival`` and the human reached the goal's radius), the state
        there and whether arrival ended the span.
        """
        loop = self.loop
        t = t0
        while t < t1:
            names = list(sides)
            funs = {
                "cable": lambda _t, z: loop.cable_gap(z),
                "sat": lambda _t, z: loop.saturation_gap(z, gi),
            }
            events = [terminal_event(funs[n], sides[n]) for n in names]
            if arrival:
                names.append("arrival")
                events.append(terminal_event(lambda _t, z: loop.arrival_gap(z, gi), +1))
            sol = solve_ivp(fun, (t, t1), x, events=events, **self.opts)
            if sol.status < 0:
                raise RuntimeError(f"solve_ivp failed at t = {sol.t[-1]}: {sol.message}")
            t_end, x = float(sol.t[-1]), sol.y[:, -1].copy()
            if t_end > t:
                self.segments.append(Segment(t, t_end, sol.sol, gi, u_a, gamma))
            t = t_end
            if sol.status == 1:
                self.n_events += 1
                if self.n_events > MAX_EVENTS:
                    raise RuntimeError(f"more than {MAX_EVENTS} events before t = {t}")
                fired = [
                    n
                    for n, te in zip(names, sol.t_events, strict=True)
                    if te.size and te[-1] == t_end
                ]
                for n in fired:
                    if n != "arrival":
                        sides[n] = -sides[n]
                if "arrival" in fired:
                    return t, x, True
        return t, x, False
