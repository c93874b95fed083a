"""Reference simulator: the same closed loop integrated by ``scipy.integrate.solve_ivp``.

This is the independent check of the compiled fixed-step loop (:mod:`aeroguide.sim.kernel`)
and the baseline of ``benchmarks/bench_sim.py``. It evaluates the very same equations (the
compiled plant :func:`aeroguide.model.system.plant_rhs_into` and guidance law
:func:`aeroguide.control.guidance.guidance_into`, called from Python), but integrates them with
an adaptive high-order method and treats every non-smooth point exactly:

- **slack/taut switch** of the unilateral cable (``eqn:cableForce``): a terminal event on
  ``‖p_R − p_H‖ − l̄_c = 0``; the integration restarts from the event state;
- **saturation switch** of the guidance law (``‖k_H e_R,xy‖ = gamma_max``, continuous mode
  only, where the law is inside the right-hand side): a terminal event as well;
- **goal switching**: a terminal event on the human entering ``arrival_radius`` of the current
  waypoint. With ``goal_switch="tick"`` (default) the goal then changes at the next control
  tick, where the arrival test of :func:`aeroguide.control.waypoints.advance_goal` is applied
  to the state exactly as the compiled loop does; with ``"event"`` it changes at the crossing.

Control modes (``scenario.sim.control_mode``):

``"continuous"``
    ``x_dot = f(x, Γ(x))`` (``eqn:closedLoopSystemDyn`` with ``eqn:controller`` or
    ``eqn:controllerVelFeedback``), one integration interrupted only by events.
``"zoh"``
    One ``solve_ivp`` per control period with u_A sampled at the tick and held, as in
    ``kernel.run_loop``.

Samples are taken from the dense output at ``t_k = k·dt`` (every ``record_every``-th and the
last), with the same meaning of every field as :func:`aeroguide.sim.simulate`; the metrics use
every physics-step sample of the final window, like the compiled loop.

Examples
--------
>>> from aeroguide import Scenario
>>> s = Scenario().with_updates({"sim.duration": 1.0, "sim.control_mode": "continuous"})
>>> ref = simulate_reference(s)
>>> ref.x.shape, float(ref.t[-1])
((1001, 12), 1.0)
>>> from aeroguide.sim import simulate
>>> bool(abs(simulate(s).final_state - ref.final_state).max() < 1e-9)
True
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.integrate import solve_ivp

from aeroguide.control.guidance import CT_GAMMA_MAX, guidance_into, pack_controller
from aeroguide.control.waypoints import advance_goal, goals_array
from aeroguide.model.cable import cable_force
from aeroguide.model.system import pack_plant, plant_rhs_into
from aeroguide.params import Scenario
from aeroguide.sim import kernel as K
from aeroguide.sim.result import SimResult, metrics_from_sums
from aeroguide.state import I_DELTA, I_UH, NU, NX, NY, P_H, P_R, V_H, Y_P_R, Y_V_H

GoalSwitch = Literal["tick", "event"]

_MAX_EVENTS = 1_000_000
"""Guard against an event that keeps firing without the time advancing."""


@dataclass(frozen=True)
class _Args:
    """A scenario's packed parameters and time grid (as :func:`aeroguide.sim.simulate` uses)."""

    x0: np.ndarray
    theta: np.ndarray
    ctheta: np.ndarray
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
    def from_scenario(cls, s: Scenario, x0: np.ndarray | None = None) -> _Args:
        sim = s.sim
        n_steps = sim.n_steps
        return cls(
            x0=s.initial_state() if x0 is None else np.array(x0, dtype=float),
            theta=pack_plant(s),
            ctheta=pack_controller(s),
            goals=goals_array(s.reference.goals),
            radius=s.reference.arrival_radius,
            u_h=np.asarray(s.human.u_h, dtype=float),
            delta=np.asarray(s.robot.delta, dtype=float),
            dt=sim.dt,
            substeps=sim.substeps,
            n_ctrl=n_steps // sim.substeps,
            continuous=sim.control_mode == "continuous",
            # metrics window: the samples t_k >= T - window (sim.result.METRIC_NAMES)
            win_start=max(n_steps - round(sim.window / sim.dt), 0),
        )

    @property
    def n_steps(self) -> int:
        return self.n_ctrl * self.substeps


@dataclass(frozen=True)
class _Segment:
    """A piece of the solution between two restarts."""

    t0: float
    t1: float
    sol: Callable  # scipy OdeSolution, called with an array of times -> (12, m)
    gi: int
    u_a: np.ndarray | None  # held input (zoh) or None (law evaluated at the state)
    gamma: np.ndarray | None


class _ClosedLoop:
    """The scenario's equations as Python callables, with preallocated buffers."""

    def __init__(self, scenario: Scenario, args: _Args):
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
        guidance_into(y, self.args.goals, gi, ct, self._gamma, self._u)
        return self._gamma.copy(), self._u[:3].copy()

    def input_with(self, u_a: np.ndarray) -> np.ndarray:
        """Plant input ``[u_A, u_H, δ]`` of shape (9,)."""
        u = self._u.copy()
        u[:3] = u_a
        return u

    def continuous_rhs(self, gi: int) -> Callable[[float, np.ndarray], np.ndarray]:
        """``f(t, x) = plant(x, Γ(x))`` for goal ``gi``."""
        theta, ctheta, goals = self.args.theta, self.args.ctheta, self.args.goals
        y, gamma, u, f_c = np.empty(NY), np.empty(3), self._u.copy(), np.empty(3)
        out = np.empty(NX)

        def f(t: float, x: np.ndarray) -> np.ndarray:
            x = np.ascontiguousarray(x, dtype=float)
            y[Y_P_R] = x[P_R]
            y[Y_V_H] = x[V_H]
            guidance_into(y, goals, gi, ctheta, gamma, u)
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


def _side(value: float) -> int:
    return 1 if value > 0.0 else -1


def _event(fun: Callable[[float, np.ndarray], float], side: int):
    """A terminal event that fires when ``fun`` leaves the side ``side`` (±1)."""

    def ev(t: float, x: np.ndarray) -> float:
        return fun(t, x)

    ev.terminal = True
    ev.direction = -side
    return ev


class _Integrator:
    """Event-driven integration of one scenario, collecting solution segments."""

    def __init__(self, loop: _ClosedLoop, rtol: float, atol: float, method: str):
        self.loop = loop
        self.opts = {"rtol": rtol, "atol": atol, "method": method, "dense_output": True}
        self.segments: list[_Segment] = []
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
            events = [_event(funs[n], sides[n]) for n in names]
            if arrival:
                names.append("arrival")
                events.append(_event(lambda _t, z: loop.arrival_gap(z, gi), +1))
            sol = solve_ivp(fun, (t, t1), x, events=events, **self.opts)
            if sol.status < 0:
                raise RuntimeError(f"solve_ivp failed at t = {sol.t[-1]}: {sol.message}")
            t_end, x = float(sol.t[-1]), sol.y[:, -1].copy()
            if t_end > t:
                self.segments.append(_Segment(t, t_end, sol.sol, gi, u_a, gamma))
            t = t_end
            if sol.status == 1:
                self.n_events += 1
                if self.n_events > _MAX_EVENTS:
                    raise RuntimeError(f"more than {_MAX_EVENTS} events before t = {t}")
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


def closed_loop_rhs(scenario: Scenario, goal_index: int = 0) -> Callable:
    """Closed-loop right-hand side ``f(t, x)`` of the continuous-mode ODE.

    ``f(t, x) = plant(x, [Γ(x), u_H, δ])`` (``eqn:closedLoopSystemDynPassivity`` with
    ``eqn:controller`` or ``eqn:controllerVelFeedback`` as ``scenario.controller.law``
    selects), for the fixed goal ``scenario.reference.goals[goal_index]``. Goal switching is
    not part of it. Suitable for ``scipy.integrate.solve_ivp``; this is the baseline of the
    benchmark.

    Parameters
    ----------
    scenario : Scenario
    goal_index : int, default 0
        Which goal of ``scenario.reference.goals`` the law tracks.

    Returns
    -------
    callable
        ``f(t: float, x: ndarray (12,)) -> ndarray (12,)``, a new array on each call.

    Examples
    --------
    >>> from aeroguide import Scenario
    >>> s = Scenario()
    >>> f = closed_loop_rhs(s)
    >>> f(0.0, s.initial_state())[9:].round(6).tolist()  # robot pulled along +x by 3 N
    [0.6, 0.0, 0.0]
    """
    n_goals = len(scenario.reference.goals)
    if not 0 <= goal_index < n_goals:
        raise ValueError(f"goal_index = {goal_index} must be in [0, {n_goals})")
    args = _Args.from_scenario(scenario)
    return _ClosedLoop(scenario, args).continuous_rhs(goal_index)


def simulate_reference(
    scenario: Scenario,
    x0: np.ndarray | None = None,
    *,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: str = "DOP853",
    t_eval: np.ndarray | None = None,
    goal_switch: GoalSwitch = "tick",
) -> SimResult:
    """Simulate a scenario with ``solve_ivp``, treating every switch as an exact event.

    Parameters
    ----------
    scenario : Scenario
        As for :func:`aeroguide.sim.simulate`; ``sim.method`` is ignored (``method`` is
        used), ``sim.control_mode`` selects continuous or zero-order-hold control.
    x0 : numpy.ndarray, shape (12,), optional
        Initial state; default ``scenario.initial_state()``.
    rtol, atol : float
        ``solve_ivp`` tolerances (relative, absolute [SI units of each state]).
    method : str, default "DOP853"
        ``solve_ivp`` method.
    t_eval : array_like, optional
        Sample times [s] in ``[0, T]``, ``T = sim.n_steps·dt``, non-decreasing. Default: the
        grid of :func:`aeroguide.sim.simulate`, ``t_k = k·dt`` for every ``record_every``-th
        ``k`` and the last.
    goal_switch : {"tick", "event"}
        ``"tick"``: the goal changes at the first control tick at which the human is inside
        the arrival radius, as in the compiled loop. ``"event"``: exactly when the human
        enters it (continuous mode only).

    Returns
    -------
    SimResult
        Same fields and meaning as :func:`aeroguide.sim.simulate`; the metrics are computed
        from the samples at every physics step ``t_k`` of the final window.

    Raises
    ------
    ValueError
        For a non-positive tolerance, an unknown ``goal_switch``, ``"event"`` with zero-order
        hold, ``t_eval`` outside ``[0, T]`` or decreasing, or ``x0`` of the wrong shape.
    """
    _check_options(scenario, x0, rtol, atol, goal_switch)
    args = _Args.from_scenario(scenario, x0)
    loop = _ClosedLoop(scenario, args)
    integ = _Integrator(loop, rtol, atol, method)
    dt, n = args.dt, args.n_steps
    t_final = n * dt
    if args.continuous:
        gi_last = _integrate_continuous(integ, goal_switch)
    else:
        gi_last = _integrate_zoh(integ)
    x_final = np.asarray(integ.segments[-1].sol(t_final), dtype=float).reshape(NX)
    # The compiled loop takes one more arrival test at T before its last sample.
    gi_final = loop.advance(x_final, gi_last) if goal_switch == "tick" else gi_last

    if t_eval is None:
        every = scenario.sim.record_every
        ks = np.arange(0, n + 1, every)
        if ks[-1] != n:
            ks = np.append(ks, n)
        t_rec = ks * dt
    else:
        t_rec = np.asarray(t_eval, dtype=float).reshape(-1)
        if t_rec.size and (t_rec[0] < 0 or t_rec[-1] > t_final or np.any(np.diff(t_rec) < 0)):
            raise ValueError(
                f"t_eval must be non-decreasing within [0, T = {t_final}], got "
                f"[{t_rec.min()}, {t_rec.max()}]"
            )
    rec = _evaluate(integ, t_rec, t_final, x_final, gi_final)
    win = _evaluate(integ, np.arange(args.win_start, n + 1) * dt, t_final, x_final, gi_final)
    x, u_a, gamma, f_c, tension, gidx = rec
    for a in (x, u_a, gamma, f_c, tension, gidx, t_rec, x_final):
        a.flags.writeable = False
    return SimResult(
        scenario=scenario,
        t=t_rec,
        x=x,
        u_a=u_a,
        gamma=gamma,
        f_c=f_c,
        tension=tension,
        goal_index=gidx,
        final_state=x_final,
        metrics=metrics_from_sums(_window_sums(*win)),
        seed=scenario.sim.seed,
    )


def _check_options(scenario, x0, rtol, atol, goal_switch) -> None:
    for name, value in (("rtol", rtol), ("atol", atol)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} = {value} must be a positive finite number")
    if goal_switch not in ("tick", "event"):
        raise ValueError(f'goal_switch = {goal_switch!r} must be "tick" or "event"')
    if goal_switch == "event" and scenario.sim.control_mode != "continuous":
        raise ValueError(
            'goal_switch = "event" needs sim.control_mode = "continuous", got '
            f"{scenario.sim.control_mode!r} (a held law changes goals at control ticks)"
        )
    if x0 is not None and np.shape(x0) != (NX,):
        raise ValueError(f"x0 must have shape (12,), got {np.shape(x0)}")


def _integrate_continuous(integ: _Integrator, goal_switch: GoalSwitch) -> int:
    """Continuous law: one integration with event restarts. Returns the last goal index."""
    loop, a = integ.loop, integ.loop.args
    n_goals = a.goals.shape[0]
    dt, n, period = a.dt, a.n_steps, a.substeps * a.dt
    t_final = n * dt
    x = a.x0.copy()
    t = 0.0
    gi = loop.advance(x, 0)  # the compiled loop's test at tick 0
    pending = None  # sample index of the tick at which the arrival test is taken next
    if goal_switch == "tick" and loop.advance(x, gi) != gi:
        pending = a.substeps
    elif goal_switch == "event":
        while gi + 1 < n_goals and loop.arrival_gap(x, gi) < 0:
            gi += 1
    sides = {"cable": _side(loop.cable_gap(x)), "sat": _side(loop.saturation_gap(x, gi))}
    while t < t_final:
        t_stop = t_final if pending is None or pending >= n else pending * dt
        watch = pending is None and gi + 1 < n_goals
        t, x, arrived = integ.span(loop.continuous_rhs(gi), t, t_stop, x, sides, gi, arrival=watch)
        if arrived and goal_switch == "event":
            gi += 1
            while gi + 1 < n_goals and loop.arrival_gap(x, gi) < 0:
                gi += 1
            sides["sat"] = _side(loop.saturation_gap(x, gi))
        elif arrived:
            j = math.floor(t / period) + 1
            while j * a.substeps * dt <= t:
                j += 1
            pending = j * a.substeps
        elif pending is not None and t < t_final:
            # A control tick: the compiled loop's arrival test on the current state.
            new = loop.advance(x, gi)
            pending = None
            if new != gi:
                gi = new
                sides["sat"] = _side(loop.saturation_gap(x, gi))
                if loop.advance(x, gi) != gi:
                    pending = round(t / dt) + a.substeps
    return gi


def _integrate_zoh(integ: _Integrator) -> int:
    """Sample-and-hold law: one span per control period. Returns the last goal index."""
    loop, a = integ.loop, integ.loop.args
    x = a.x0.copy()
    gi = 0
    sides = {"cable": _side(loop.cable_gap(x))}
    for j in range(a.n_ctrl):
        k = j * a.substeps
        gi = loop.advance(x, gi)
        gamma, u_a = loop.law(x, gi)
        fun = loop.held_rhs(loop.input_with(u_a))
        t1 = (k + a.substeps) * a.dt
        _, x, _ = integ.span(fun, k * a.dt, t1, x, sides, gi, u_a=u_a, gamma=gamma)
    return gi


def _evaluate(integ: _Integrator, ts: np.ndarray, t_final: float, x_final, gi_final):
    """States and signals at times ``ts`` from the segments' dense output."""
    loop = integ.loop
    segs = integ.segments
    m = ts.shape[0]
    x = np.empty((m, NX))
    u_a = np.empty((m, 3))
    gamma = np.empty((m, 3))
    gidx = np.empty(m, dtype=np.int64)
    starts = np.array([s.t0 for s in segs])
    which = np.clip(np.searchsorted(starts, ts, side="right") - 1, 0, len(segs) - 1)
    for j in np.unique(which):
        sel = np.flatnonzero(which == j)
        seg = segs[j]
        x[sel] = np.asarray(seg.sol(ts[sel])).T
        gidx[sel] = seg.gi
        if seg.u_a is not None:
            u_a[sel] = seg.u_a
            gamma[sel] = seg.gamma
        else:
            for i in sel:
                gamma[i], u_a[i] = loop.law(x[i], seg.gi)
    last = np.flatnonzero(ts == t_final)
    for i in last:  # the compiled loop's final sample: goal test, then the law at x(T)
        x[i] = x_final
        gidx[i] = gi_final
        gamma[i], u_a[i] = loop.law(x_final, gi_final)
    f_c, tension = cable_force(x, loop.cable)
    return x, u_a, gamma, f_c, tension, gidx


def _window_sums(x, u_a, gamma, f_c, tension, gidx) -> np.ndarray:
    """The compiled loop's running sums (``kernel.ACC_*``) over the window samples."""
    speed2 = x[:, V_H.start] ** 2 + x[:, V_H.start + 1] ** 2
    err2 = (gamma[:, 0] - f_c[:, 0]) ** 2 + (gamma[:, 1] - f_c[:, 1]) ** 2
    acc = np.zeros(K.N_ACC)
    acc[K.ACC_N] = x.shape[0]
    acc[K.ACC_SPEED] = np.sqrt(speed2).sum()
    acc[K.ACC_SPEED2] = speed2.sum()
    acc[K.ACC_FORCE] = np.hypot(f_c[:, 0], f_c[:, 1]).sum()
    acc[K.ACC_ERR] = np.sqrt(err2).sum()
    acc[K.ACC_ERR2] = err2.sum()
    acc[K.ACC_SLACK] = np.count_nonzero(tension == 0.0)
    return acc
