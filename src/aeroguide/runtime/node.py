"""The transport-free guidance controller: measurements in, admittance set-points out.

:class:`GuidanceNode` is what runs on the robot's onboard computer in the paper's experiment
(section ``sec:experimental_validation``): it takes the force-sensor wrench (800 Hz), the
human handle pose (motion capture, ~100 Hz) and the robot odometry (~100 Hz) as they arrive,
estimates the human velocity, evaluates the guidance law and integrates the admittance filter,
and returns the set-point of the position controller (an MPC) at a fixed rate. It knows no
transport: ``aeroguide node`` wires it to DDS topics, tests feed it directly.

**Same code as the simulator.** The law is :func:`aeroguide.control.guidance.apply_law`
(Γ, ``eqn:controller``, or Γ_H, ``eqn:controllerVelFeedback``, with the planar saturation),
goals switch by :func:`aeroguide.control.waypoints.advance_goal` on the measured handle
position, the admittance is :func:`aeroguide.model.robot.robot_accel` (``eqn:admittance``),
the velocity estimators are the compiled ``*_update`` of :mod:`aeroguide.estimation`. Nothing
is re-implemented; fed the simulator's own measurements at its control ticks the node returns
the simulator's γ and u_A (``tests/runtime/test_node.py``).

**Timing.** All times ``t`` are seconds on one clock shared by the messages and ``step``.
Each ``on_*`` call checks and stores one message (one compiled call,
:func:`aeroguide.runtime.streams.ingest`); ``step(t)``, called at ``config.rate_hz``, computes
one set-point (one compiled call, :func:`aeroguide.runtime.step.node_step`). The law is
sampled at steps and held in between (zero-order hold, as the simulator's ``"zoh"`` mode).

**What the law reads.** ``y = [p_R, v_H]``: p_R from the newest odometry (the paper's EKF
state estimate; ``law_position="reference"`` takes the admittance reference instead); v_H from
the estimator on the handle pose (``estimator.method`` ``"savgol"``, ``"finite_difference"``,
``"kalman"``, :mod:`aeroguide.estimation.spec`) or from ``on_handle_velocity``
(``"measured"``), with its vertical component
zeroed by default (the human stays on the ground, ``eqn:humanModel``).

**Admittance reference.** ``M_A a = −B_A v − f_c + u_A`` with ``f_c = −(force on the robot)``,
RK4 with the force and u_A held between steps, initialised from the newest odometry when the
node leaves IDLE (:mod:`aeroguide.runtime.admittance`). The set-point is
``(p_ref, v_ref, a_ref)``.

**Faults.** Non-finite, out-of-range, future-stamped, out-of-order and duplicate messages are
dropped and counted, never fed to the law (:mod:`aeroguide.runtime.streams`). A required stream
with no message for longer than its timeout makes the node DEGRADED: no guidance force
(u_A = ``f_z z_W``), the reference brakes to rest at ``max_accel`` and holds; GUIDING resumes
by itself after every input has been usable for ``recovery_time``. A pause of the node's own
process is not a stale sensor: ages are counted in the node's awake time, within safe bounds
(:mod:`aeroguide.runtime.pause`, counted as ``self_pauses``). States, the safe outputs and
the limits are specified in :mod:`aeroguide.runtime.step`; reasons are strings such as
``"stale:wrench"``, ``"limit:u_a"``, ``"braking"`` (:data:`~aeroguide.runtime.layout.
REASON_NAMES`).

**For a transport.** The node is not thread-safe: call all its methods from one thread (or
serialise them with a lock), e.g. queue DDS callbacks into the set-point loop. Do not publish
a set-point whose :attr:`Setpoint.valid` is False (IDLE before any odometry). Take
:attr:`GuidanceNode.diagnostics` at a low rate (it sorts the timing windows, ~0.1 ms). Forces
and velocities are in the world frame: rotate a sensor-frame wrench before ``on_wrench``.

Examples
--------
>>> from aeroguide import Scenario
>>> node = GuidanceNode(Scenario())
>>> node.start(0.0)
>>> for ok in (node.on_odometry(0.0, [0, 0, 1.51], [0, 0, 0]), node.on_handle_pose(0.0, [0, 0, 0]),
...            node.on_wrench(0.0, [0, 0, -5.0])):
...     assert ok
>>> sp = node.step(0.0)
>>> sp.state, sp.gamma.tolist(), sp.p.tolist()  # far goal: saturated 3 N along +x
(<NodeState.GUIDING: 1>, [3.0, 0.0, 5.0], [0.0, 0.0, 1.51])
>>> node.on_wrench(0.001, [float("nan"), 0, 0]), node.diagnostics.streams["wrench"].rejected
(False, 1)
"""

from __future__ import annotations

import collections
import math
import time
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike

from aeroguide.estimation import EST_GAIT_EKF, STATUS_NAMES, gait_step_frequency
from aeroguide.params import Scenario
from aeroguide.runtime import layout as L
from aeroguide.runtime.adaptation_state import N_FIELDS as N_AD_FIELDS
from aeroguide.runtime.adaptation_state import NAMES as AD_NAMES
from aeroguide.runtime.adaptation_state import adaptation_row
from aeroguide.runtime.arrays import arm, fresh_state, pack
from aeroguide.runtime.config import NodeConfig
from aeroguide.runtime.diagnostics import (
    AdaptationState,
    Diagnostics,
    StreamStats,
    TimingBuffer,
    Transition,
)
from aeroguide.runtime.step import NodeState, node_step
from aeroguide.runtime.streams import ingest
from aeroguide.sensor_table import SENSORS, truth_indices

_perf = time.perf_counter
# the compiled loops' function, run as Python (itself when numba is disabled)
_adaptation_row = getattr(adaptation_row, "py_func", adaptation_row)
_STATES = tuple(NodeState)
_N_TRANSITIONS = 256
_ROWS = {name: i for i, name in enumerate(L.STREAM_NAMES)}


@dataclass(frozen=True, slots=True, eq=False)
class Setpoint:
    """One output of :meth:`GuidanceNode.step` (world frame F_W, REP 103, SI).

    Attributes
    ----------
    t : float
        Time of the set-point [s] (the node clock).
    p, v, a : numpy.ndarray, shape (3,)
        Reference position [m], velocity [m/s], acceleration [m/s²] for the position
        controller. NaN position only in IDLE before any odometry (see :attr:`valid`).
    u_a : numpy.ndarray, shape (3,)
        Admittance input u_A fed to the reference [N] (``f_z z_W`` when not guiding).
    gamma : numpy.ndarray, shape (3,)
        Guidance force γ, the saturated Γ [N] (``f_z z_W`` when not guiding).
    v_h_estimate : numpy.ndarray, shape (3,)
        Human velocity as the law reads it [m/s], NaN when unavailable.
    state : NodeState
    reasons : tuple of str
        Why the node is not guiding, and which limits acted (``REASON_NAMES``).
    goal : numpy.ndarray, shape (3,)
        Goal tracked, p_H^r [m].
    goal_index : int
        Its index in ``scenario.reference.goals``.
    b_a : float
        Planar b_A of this set-point [kg/s] with ``controller.adaptation`` (the admittance's
        and Γ_H's, :mod:`aeroguide.runtime.adaptation`); NaN without adaptation.
    """

    t: float
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    u_a: np.ndarray
    gamma: np.ndarray
    v_h_estimate: np.ndarray
    state: NodeState
    reasons: tuple[str, ...]
    goal: np.ndarray
    goal_index: int
    b_a: float = math.nan

    @property
    def valid(self) -> bool:
        """Whether the set-point can be sent (finite position, velocity and acceleration)."""
        return bool(np.isfinite(self.p).all() and np.isfinite(self.v).all())


def _vec3(value: ArrayLike, name: str) -> tuple[float, float, float]:
    try:
        x, y, z = value
        return float(x), float(y), float(z)
    except (TypeError, ValueError, OverflowError):  # OverflowError: 10**400 (found by fuzzing)
        raise ValueError(f"{name} must have 3 real components, got {value!r}") from None


def _number(value, name: str) -> float:
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None


def _time(t: float) -> float:
    try:
        return float(t)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"t must be a real number [s], got {t!r}") from None


class GuidanceNode:
    """The guidance controller runtime (semantics in the module docstring).

    Parameters
    ----------
    scenario : Scenario
        Physics and law: ``controller`` (law, k_H, f_z, gamma_max), ``robot`` (M_A, B_A of the
        admittance filter) and ``reference`` (goals, arrival radius). Its ``sim`` and
        ``initial`` sections are not used.
    config : NodeConfig
        Rates, timeouts, velocity source and limits.
    """

    def __init__(self, scenario: Scenario, config: NodeConfig | None = None) -> None:
        self.scenario = scenario
        self.config = NodeConfig() if config is None else config
        self._par, self._ipar, self._ctheta, self._theta, self._goals, self._est_par = pack(
            scenario, self.config
        )
        self._period = self.config.period
        self._reason_cache: dict[int, tuple[str, ...]] = {}
        self.latency = TimingBuffer()
        self.step_time = TimingBuffer()
        self.message_time = TimingBuffer()
        self.reset()
        self._warm_up()

    def _warm_up(self) -> None:
        """Run each compiled function once on scratch copies (loads or compiles the machine
        code now rather than at the first message); the node's state is untouched."""
        streams, ns, est = self._streams.copy(), self._ns.copy(), self._est_state.copy()
        ingest(streams, ns, self._par, self._ipar, est, self._est_par, L.WRENCH, 0.0,
               *(0.0,) * 6)  # fmt: skip
        node_step(streams, ns, self._par, self._ipar, self._goals, self._ctheta, self._theta,
                  0.0, self._out.copy())  # fmt: skip

    # -- lifecycle -----------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget everything: state IDLE (not started), no messages, counters and timing zero."""
        self._streams, self._ns, self._est_state, self._out = fresh_state(
            self.config.estimator.method, self._est_par
        )
        self._overruns = 0
        self._newest_arrival = math.nan
        self._pending = False
        self._transitions: collections.deque[Transition] = collections.deque(maxlen=_N_TRANSITIONS)
        for b in (self.latency, self.step_time, self.message_time):
            b.clear()

    def start(self, t: float) -> None:
        """Arm the node at time ``t`` [s]: it guides from the first step at which every required
        stream has delivered (IDLE until then). Also restarts after :meth:`stop`; the reference
        is then re-initialised from the newest odometry."""
        previous = self.state
        arm(self._ns, t)
        self._log(float(t), previous, ("started",))

    def stop(self, t: float) -> None:
        """Stop guiding at time ``t`` [s]: state STOPPED at once; set-points hold the position
        of the last set-point (the newest odometry position if the node never guided) with
        zero velocity and acceleration, until :meth:`start`."""
        ns = self._ns
        previous = self.state
        if ns[L.NS_REF_INIT] == 0.0:
            ns[L.NS_P0 : L.NS_P0 + 3] = self._streams[L.ODOMETRY, L.SC_VAL0 : L.SC_VAL0 + 3]
        ns[L.NS_V0 : L.NS_V0 + 6] = 0.0  # velocity and acceleration
        ns[L.NS_STOPPED] = 1.0
        ns[L.NS_MODE] = L.MODE_HOLD
        ns[L.NS_STATE] = NodeState.STOPPED
        self._log(float(t), previous, ("stopped",))

    @property
    def state(self) -> NodeState:
        """Current state."""
        return _STATES[int(self._ns[L.NS_STATE])]

    # -- inputs --------------------------------------------------------------------------------
    def _take(self, stream: int, t: float, a, b=(0.0, 0.0, 0.0), now: float | None = None):
        c0 = _perf()
        code = ingest(
            self._streams, self._ns, self._par, self._ipar, self._est_state, self._est_par,
            stream, _time(t), a[0], a[1], a[2], b[0], b[1], b[2],
        )  # fmt: skip
        if code == L.ACCEPTED:
            self._newest_arrival = c0 if now is None else now
            self._pending = True
        self.message_time.add(_perf() - c0)
        return code == L.ACCEPTED

    def on_measurement(self, stream: str, t: float, *parts, now: float | None = None) -> bool:
        """One message of the sensor ``stream`` (a name of :data:`~aeroguide.runtime.layout.
        STREAM_NAMES`, the sensor list :data:`aeroguide.sensor_table.SENSORS`) stamped ``t``
        [s]: its parts in the sensor's order, each a 3-vector (a number for a one-axis part),
        world frame, in the part's unit. ``now`` as in :meth:`on_wrench`. Returns whether
        the message was accepted. ``on_<stream>`` is the same call.

        Examples
        --------
        >>> from aeroguide import Scenario
        >>> GuidanceNode(Scenario()).on_measurement("odometry", 0.0, [0, 0, 1.5], [0, 0, 0])
        True
        """
        row = _ROWS.get(stream)
        if row is None:
            raise ValueError(f"stream must be one of {L.STREAM_NAMES}, got {stream!r}")
        spec = SENSORS[row]
        if len(parts) != len(spec.parts):
            raise ValueError(
                f"{stream}: {len(spec.parts)} value part(s) expected "
                f"({', '.join(p.truth for p in spec.parts)}), got {len(parts)}"
            )
        v: list[float] = []
        for part, value in zip(spec.parts, parts, strict=True):
            if len(truth_indices(part)) == 3:
                v += _vec3(value, part.truth)
            else:
                v.append(_number(value, part.truth))
        v += [0.0] * (6 - len(v))
        return self._take(row, t, v[:3], v[3:], now=now)

    def on_wrench(self, t: float, force: ArrayLike, now: float | None = None) -> bool:
        """Force the cable applies to the robot, ``−f_c`` [N], world frame, stamped ``t`` [s].

        ``now``: arrival time for the latency statistics (default ``time.perf_counter()``).
        Returns whether the message was accepted.
        """
        return self._take(L.WRENCH, t, _vec3(force, "force"), now=now)

    def on_handle_pose(self, t: float, p: ArrayLike, now: float | None = None) -> bool:
        """Handle position p_H [m] stamped ``t`` [s]; also feeds the velocity estimator."""
        return self._take(L.HANDLE_POSE, t, _vec3(p, "p"), now=now)

    def on_odometry(
        self, t: float, p_r: ArrayLike, v_r: ArrayLike, now: float | None = None
    ) -> bool:
        """Robot position p_R [m] and velocity v_R [m/s] (world frame) stamped ``t`` [s]."""
        return self._take(L.ODOMETRY, t, _vec3(p_r, "p_r"), _vec3(v_r, "v_r"), now=now)

    def on_handle_velocity(self, t: float, v: ArrayLike, now: float | None = None) -> bool:
        """Measured handle velocity v_H [m/s]; the law's v_H when ``estimator.method`` is
        ``"measured"`` (otherwise only counted)."""
        return self._take(L.HANDLE_VELOCITY, t, _vec3(v, "v"), now=now)

    # -- output --------------------------------------------------------------------------------
    def _reasons(self, mask: int) -> tuple[str, ...]:
        r = self._reason_cache.get(mask)
        if r is None:
            r = tuple(name for i, name in enumerate(L.REASON_NAMES) if mask >> i & 1)
            self._reason_cache[mask] = r
        return r

    def step(self, t: float, now: float | None = None) -> Setpoint:
        """Compute the set-point at time ``t`` [s]; call at ``config.rate_hz``.

        ``now``: the output time for the latency statistics (default ``time.perf_counter()``
        at the end of the call), on the clock of the ``now`` given to the ``on_*`` methods.
        """
        c0 = _perf()
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"step: t must be a finite time [s], got {t!r}")
        if abs(t) * 2.0**-52 > self._period:  # found by fuzzing: t = 1e308 overflowed counters
            raise ValueError(
                f"step: t = {t!r} s is too large to resolve the {self._period} s period"
            )
        previous = self._ns[L.NS_STATE]
        mask = node_step(
            self._streams, self._ns, self._par, self._ipar, self._goals, self._ctheta,
            self._theta, t, self._out,
        )  # fmt: skip
        o = self._out.copy()
        o.flags.writeable = False
        state = _STATES[int(o[L.O_STATE])]
        reasons = self._reasons(mask)
        sp = Setpoint(
            float(o[L.O_T]), o[L.O_P0 : L.O_P0 + 3], o[L.O_V0 : L.O_V0 + 3],
            o[L.O_A0 : L.O_A0 + 3], o[L.O_U0 : L.O_U0 + 3], o[L.O_G0 : L.O_G0 + 3],
            o[L.O_VH0 : L.O_VH0 + 3], state, reasons, o[L.O_GOAL0 : L.O_GOAL0 + 3],
            int(o[L.O_GOAL_INDEX]), float(o[L.O_B_A]),
        )  # fmt: skip
        if state != previous:
            self._log(sp.t, _STATES[int(previous)], reasons)
        c1 = _perf()
        elapsed = c1 - c0
        self.step_time.add(elapsed)
        if elapsed > self._period:
            self._overruns += 1
        if self._pending:
            self.latency.add((c1 if now is None else now) - self._newest_arrival)
            self._pending = False
        return sp

    # -- reporting -----------------------------------------------------------------------------
    def _log(self, t: float, previous: NodeState, reasons: tuple[str, ...]) -> None:
        if self.state != previous:
            self._transitions.append(Transition(t, previous, self.state, reasons))

    @property
    def transitions(self) -> tuple[Transition, ...]:
        """The most recent state changes, oldest first."""
        return tuple(self._transitions)

    @property
    def step_frequency(self) -> float:
        """The gait EKF's step-frequency diagnostic [Hz] (:func:`aeroguide.estimation.
        gait_step_frequency`); NaN with another estimator or before a handle pose."""
        if self.config.estimator.code != EST_GAIT_EKF:
            return math.nan
        return gait_step_frequency(self._est_state)

    @property
    def diagnostics(self) -> Diagnostics:
        """A frozen snapshot of the counters, the state and the timing statistics."""
        s, ns = self._streams, self._ns
        streams = {}
        for i, name in enumerate(L.STREAM_NAMES):
            row = s[i]
            streams[name] = StreamStats(
                name=name,
                required=bool(self._ipar[L.IP_REQUIRED0 + i]),
                accepted=int(row[L.SC_ACCEPTED]),
                rejected_nonfinite=int(row[L.SC_NONFINITE]),
                rejected_range=int(row[L.SC_RANGE]),
                rejected_future=int(row[L.SC_FUTURE]),
                out_of_order=int(row[L.SC_OLD]),
                duplicate=int(row[L.SC_DUPLICATE]),
                stale_events=int(row[L.SC_STALE_EVENTS]),
                stale=bool(row[L.SC_STALE]),
                last_stamp=float(row[L.SC_STAMP]),
            )
        status = int(ns[L.NS_EST_STATUS])
        return Diagnostics(
            t=float(ns[L.NS_CLOCK]),
            state=self.state,
            streams=MappingProxyType(streams),
            steps=int(ns[L.NS_STEPS]),
            deadline_misses=int(ns[L.NS_MISSES]),
            self_pauses=int(ns[L.NS_SELF_PAUSES]),
            self_pause_steps=int(ns[L.NS_SELF_PAUSE_STEPS]),
            self_pause_max_s=float(ns[L.NS_SELF_PAUSE_MAX]),
            long_pauses=int(ns[L.NS_LONG_PAUSES]),
            overruns=self._overruns,
            clock_errors=int(ns[L.NS_CLOCK_ERRORS]),
            u_a_limited=int(ns[L.NS_LIM_U]),
            speed_limited=int(ns[L.NS_LIM_SPEED]),
            accel_limited=int(ns[L.NS_LIM_ACCEL]),
            velocity_source=self.config.estimator.method,
            estimator_status=STATUS_NAMES.get(status, "none"),
            gap_resets=int(ns[L.NS_GAP_RESETS]),
            goal_index=int(ns[L.NS_GOAL]),
            latency=self.latency.stats(),
            step_time=self.step_time.stats(),
            message_time=self.message_time.stats(),
            transitions=self.transitions,
            adaptation=self.adaptation,
        )

    def adaptation_values(self) -> np.ndarray:
        """The adaptation's report of the last step, the values of
        :data:`aeroguide.runtime.adaptation_state.FIELDS` in their order (shape
        ``(N_FIELDS,)``, a new array; NaN estimates with ``controller.adaptation="none"``).
        Cheap (no sorting): a transport can publish it at every step."""
        row = np.empty(N_AD_FIELDS)
        _adaptation_row(self._ns, self._out, row)
        return row

    @property
    def adaptation(self) -> AdaptationState | None:
        """The adaptation of b_A at the last step (also ``diagnostics.adaptation``, without
        the timing statistics' cost); None with ``controller.adaptation = "none"``."""
        method = self.scenario.controller.adaptation
        if method == "none":
            return None
        v = dict(zip(AD_NAMES, self.adaptation_values().tolist(), strict=True))
        return AdaptationState(
            method=method,
            b_h_estimate=v["b_h_estimate"],
            b_h_sd=v["b_h_sd"],
            b_a=v["b_a"],
            tank=v["tank"],
            trusted=v["trusted"] == 1.0,
            gate_open=v["gate_open"] == 1.0,
            updates=int(v["updates"]),
            resets=int(v["resets"]),
            guarded_steps=int(v["guarded_steps"]),
        )


def _named_entry(name: str, description: str):
    def on_stream(self, t: float, *parts, now: float | None = None) -> bool:
        return self.on_measurement(name, t, *parts, now=now)

    on_stream.__name__ = on_stream.__qualname__ = f"on_{name}"
    on_stream.__doc__ = (
        f"One message of the ``{name}`` stream, {description}: "
        f":meth:`GuidanceNode.on_measurement` ``({name!r}, t, *parts, now=now)``."
    )
    return on_stream


for _spec in SENSORS:  # a sensor of the list without a hand-written entry point gets one
    if not hasattr(GuidanceNode, f"on_{_spec.name}"):
        setattr(GuidanceNode, f"on_{_spec.name}", _named_entry(_spec.name, _spec.description))
