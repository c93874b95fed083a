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
    ``kernel.run_block``.

Samples are taken from the dense output at ``t_k = k·dt`` (every ``record_every``-th and the
last), with the same meaning of every field as :func:`aeroguide.sim.simulate`; the metrics use
every physics-step sample of the final window, like the compiled loop.

Examples
--------
>>> from aeroguide import Scenario
>>> s = Scenario().with_updates({"sim.duration": 1.0, "sim.control_mode": "continuous"})
>>> ref = simulate_reference(s)
>>> ref.x.shape, float(ref.t[-1])  # a sample every sim.record_dt = 0.01 s
((101, 12), 1.0)
>>> from aeroguide.sim import simulate
>>> bool(abs(simulate(s).final_state - ref.final_state).max() < 1e-9)
True
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

import numpy as np

from aeroguide.analysis.metric_sums import N_SUMS, SUMS, sample_sums
from aeroguide.model.cable import cable_force
from aeroguide.params import Scenario
from aeroguide.sim import kernel as K
from aeroguide.sim.events import ClosedLoop, EventIntegrator, LoopArgs, side_of
from aeroguide.sim.result import SimResult, metrics_from_sums
from aeroguide.state import NX, V_H

GoalSwitch = Literal["tick", "event"]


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
    args = LoopArgs.from_scenario(scenario)
    return ClosedLoop(scenario, args).continuous_rhs(goal_index)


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
    args = LoopArgs.from_scenario(scenario, x0)
    loop = ClosedLoop(scenario, args)
    integ = EventIntegrator(loop, rtol, atol, method)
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
    return SimResult.ideal(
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


def _integrate_continuous(integ: EventIntegrator, goal_switch: GoalSwitch) -> int:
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
    sides = {"cable": side_of(loop.cable_gap(x)), "sat": side_of(loop.saturation_gap(x, gi))}
    while t < t_final:
        t_stop = t_final if pending is None or pending >= n else pending * dt
        watch = pending is None and gi + 1 < n_goals
        t, x, arrived = integ.span(loop.continuous_rhs(gi), t, t_stop, x, sides, gi, arrival=watch)
        if arrived and goal_switch == "event":
            gi += 1
            while gi + 1 < n_goals and loop.arrival_gap(x, gi) < 0:
                gi += 1
            sides["sat"] = side_of(loop.saturation_gap(x, gi))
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
                sides["sat"] = side_of(loop.saturation_gap(x, gi))
                if loop.advance(x, gi) != gi:
                    pending = round(t / dt) + a.substeps
    return gi


def _integrate_zoh(integ: EventIntegrator) -> int:
    """Sample-and-hold law: one span per control period. Returns the last goal index."""
    loop, a = integ.loop, integ.loop.args
    x = a.x0.copy()
    gi = 0
    sides = {"cable": side_of(loop.cable_gap(x))}
    for j in range(a.n_ctrl):
        k = j * a.substeps
        gi = loop.advance(x, gi)
        gamma, u_a = loop.law(x, gi)
        fun = loop.held_rhs(loop.input_with(u_a))
        t1 = (k + a.substeps) * a.dt
        _, x, _ = integ.span(fun, k * a.dt, t1, x, sides, gi, u_a=u_a, gamma=gamma)
    return gi


def _evaluate(integ: EventIntegrator, ts: np.ndarray, t_final: float, x_final, gi_final):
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
    """The compiled loop's running sums (``kernel.ACC``; the metrics table's ``SUMS``, from
    the arrays) over the window samples."""
    sums = sample_sums(
        speed=np.hypot(x[:, V_H.start], x[:, V_H.start + 1]),
        force=np.hypot(f_c[:, 0], f_c[:, 1]),
        err=np.hypot(gamma[:, 0] - f_c[:, 0], gamma[:, 1] - f_c[:, 1]),
        tension=tension,
    )
    acc = np.zeros(K.N_ACC)
    acc[K.ACC_N : K.ACC_N + N_SUMS] = SUMS.pack(sums)
    return acc
