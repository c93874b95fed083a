"""Layout of the flat arrays the runtime's compiled functions share, named here and nowhere else.

The node keeps all its mutable state in float64 arrays owned by
:class:`aeroguide.runtime.node.GuidanceNode` (so that one compiled call per message and one per
set-point does all the work, see :mod:`aeroguide.runtime.node`):

- ``par`` (:data:`PAR`): real node parameters packed from
  :class:`~aeroguide.runtime.config.NodeConfig` (``PAR_*``), read-only;
- ``ipar`` (:data:`IPAR`, ``int64``): the node's codes, flags and counts (``IP_*``: which
  streams are required, the estimator code, the law code, the law's position source, planar
  v_H, the number of goals, the self-pause switch), read-only;
- ``ns`` (:data:`NS`): node state (``NS_*``): clock, state machine, the admittance reference,
  the held input, the estimate and the counters;
- ``streams`` (:data:`N_STREAMS` × :data:`N_SC`): one row per input stream (:data:`STREAMS`),
  columns :data:`SC`: the newest accepted message and the per-stream counters;
- ``out`` (:data:`OUT`): the set-point of the last step (``O_*``).

Every offset is derived from a :class:`aeroguide.layout.Layout` field list
(``docs/conventions.md``, "Named layouts"). Stream rows follow the sensor list
:data:`aeroguide.sensor_table.SENSORS` (names in :data:`STREAM_NAMES`); the rows the
controller reads by role: :data:`WRENCH`, :data:`HANDLE_POSE`, :data:`ODOMETRY`,
:data:`HANDLE_VELOCITY`.
"""

from __future__ import annotations

import numpy as np

from aeroguide.estimation.spec import (
    EST_FINITE_DIFFERENCE,
    EST_KALMAN,
    EST_MEASURED,
    EST_SAVGOL,
    ESTIMATOR_CODES,
)
from aeroguide.layout import Layout
from aeroguide.sensor_table import SENSORS, range_tables

# ---------------------------------------------------------------------------------------------
# Streams
STREAM_NAMES = tuple(spec.name for spec in SENSORS)
"""Stream names, in row order (the sensor list :data:`aeroguide.sensor_table.SENSORS`); also
the ``on_<name>`` methods and the timeout fields."""
STREAMS = Layout("streams", [(name, 1) for name in STREAM_NAMES])
"""The rows of the stream table."""
WRENCH = STREAMS.offset("wrench")
HANDLE_POSE = STREAMS.offset("handle_pose")
ODOMETRY = STREAMS.offset("odometry")
HANDLE_VELOCITY = STREAMS.offset("handle_velocity")
N_STREAMS = STREAMS.size
STREAM_PARTS = np.array([len(spec.parts) for spec in SENSORS], dtype=np.int64)
"""Number of 3-vector parts of each stream's value (1 or 2)."""
RANGE_BOX_AXIS, RANGE_NORM_BOUND = range_tables(SENSORS)
"""Range rules of the streams as data (:func:`aeroguide.sensor_table.range_tables`): the
workspace axis of each value entry (−1: none) and the norm bound of each 3-vector part
(−1: none, 0: ``in_max_force``, 1: ``in_max_speed``)."""

SC = Layout(
    "stream_row",
    [
        ("stamp", 1),  # stamp of the newest accepted message [s], NaN before the first
        ("value", 6),  # its value (odometry: p_R then v_R; the others: 3 used)
        ("accepted", 1),
        ("nonfinite", 1),  # rejected: NaN or inf in the stamp or the value
        ("range", 1),  # rejected: value outside the input limits
        ("old", 1),  # dropped: stamp older than the newest accepted one (out of order)
        ("duplicate", 1),  # dropped: stamp equal to the newest accepted one
        ("future", 1),  # rejected: stamp beyond the node clock + max_clock_skew
        ("stale_events", 1),  # fresh → stale transitions seen by step()
        ("stale", 1),  # 1 while the stream is stale (edge detection)
    ],
)
"""Columns of a stream row (counters are float state: they only count)."""
SC_STAMP = SC.offset("stamp")
SC_VAL0 = SC.offset("value")
SC_ACCEPTED = SC.offset("accepted")
SC_NONFINITE = SC.offset("nonfinite")
SC_RANGE = SC.offset("range")
SC_OLD = SC.offset("old")
SC_DUPLICATE = SC.offset("duplicate")
SC_FUTURE = SC.offset("future")
SC_STALE_EVENTS = SC.offset("stale_events")
SC_STALE = SC.offset("stale")
N_SC = SC.size

# Return codes of ingest(): the index of the name.
INGEST_NAMES = (
    "accepted",
    "rejected_nonfinite",
    "rejected_range",
    "out_of_order",
    "duplicate",
    "rejected_future",
)
ACCEPTED = INGEST_NAMES.index("accepted")
REJECTED_NONFINITE = INGEST_NAMES.index("rejected_nonfinite")
REJECTED_RANGE = INGEST_NAMES.index("rejected_range")
OUT_OF_ORDER = INGEST_NAMES.index("out_of_order")
DUPLICATE = INGEST_NAMES.index("duplicate")
REJECTED_FUTURE = INGEST_NAMES.index("rejected_future")

# ---------------------------------------------------------------------------------------------
# Velocity sources: the one code table of aeroguide.estimation.spec (names kept here)
SRC_SAVGOL = EST_SAVGOL
SRC_FINITE_DIFFERENCE = EST_FINITE_DIFFERENCE
SRC_KALMAN = EST_KALMAN
SRC_MEASURED = EST_MEASURED
SOURCE_CODES = ESTIMATOR_CODES

# ---------------------------------------------------------------------------------------------
# Node parameters
ADAPT_TABLE = 12
"""Most points of the node's table of exact b_A limits (``NodeConfig.b_a_limits``)."""
PAR = Layout(
    "node_par",
    [
        ("period", 1),  # set-point period 1/rate_hz [s]
        ("timeout", N_STREAMS),  # per-stream timeout [s]
        ("recovery", 1),  # all streams fresh for this long before DEGRADED → GUIDING [s]
        ("skew", 1),  # stamps later than clock + skew are rejected [s]
        ("max_u", 1),  # bound on ‖u_A‖ [N]
        ("max_speed", 1),  # bound on the set-point speed [m/s]
        ("max_accel", 1),  # bound on the set-point acceleration [m/s²]
        ("in_max_force", 1),  # bound on ‖wrench force‖ [N]
        ("in_max_speed", 1),  # bound on ‖v_R‖ and ‖v_H‖ of the inputs [m/s]
        ("ws_min", 3),  # workspace box lower corner [m]
        ("ws_max", 3),  # workspace box upper corner [m]
        ("radius", 1),  # waypoint arrival radius [m]
        ("sp_max", 1),  # longest own pause the rule bridges, and bound on an excuse [s]
        ("sp_min_tension", 1),  # ‖wrench‖ below this before a pause: slack, not bridged [N]
        # Adaptation of b_A (aeroguide.runtime.adaptation; AdaptationParams, same names)
        ("ad_m_h", 1),  # m_H of the regressor [kg] (human.m_h)
        ("ad_b_prior", 1),
        ("ad_p0", 1),  # sd_prior² [(kg/s)²]
        ("ad_b_lo", 1),
        ("ad_b_hi", 1),
        ("ad_tau_f", 1),
        ("ad_memory", 1),
        ("ad_q", 1),
        ("ad_r", 1),
        ("ad_min_tension", 1),
        ("ad_min_speed", 1),
        ("ad_reset_after", 1),
        ("ad_settle", 1),
        ("ad_trust_sd", 1),
        ("ad_n_sigma", 1),
        ("ad_ratio", 1),
        ("ad_margin", 1),
        ("ad_rate", 1),
        ("ad_fallback", 1),
        ("ad_tank0", 1),
        ("ad_tank_max", 1),
        ("ad_tank_floor", 1),
        ("ad_table_b_h", ADAPT_TABLE),  # table of the exact limits: b_H [kg/s], increasing
        ("ad_table_max", ADAPT_TABLE),  # largest stable b_A at that b_H [kg/s] (inf: none)
        ("ad_table_min", ADAPT_TABLE),  # smallest stable b_A at that b_H [kg/s] (0: none)
    ],
)
"""The node's real parameters (``par``)."""
PAR_PERIOD = PAR.offset("period")
PAR_TIMEOUT0 = PAR.offset("timeout")
PAR_RECOVERY = PAR.offset("recovery")
PAR_SKEW = PAR.offset("skew")
PAR_MAX_U = PAR.offset("max_u")
PAR_MAX_SPEED = PAR.offset("max_speed")
PAR_MAX_ACCEL = PAR.offset("max_accel")
PAR_IN_MAX_FORCE = PAR.offset("in_max_force")
PAR_IN_MAX_SPEED = PAR.offset("in_max_speed")
PAR_WS_MIN0 = PAR.offset("ws_min")
PAR_WS_MAX0 = PAR.offset("ws_max")
PAR_RADIUS = PAR.offset("radius")
PAR_SP_MAX = PAR.offset("sp_max")
PAR_SP_MIN_TENSION = PAR.offset("sp_min_tension")
PAR_AD0 = PAR.offset("ad_m_h")
PAR_AD_TABLE_B_H = PAR.offset("ad_table_b_h")
PAR_AD_TABLE_MAX = PAR.offset("ad_table_max")
PAR_AD_TABLE_MIN = PAR.offset("ad_table_min")
N_PAR = PAR.size

IPAR = Layout(
    "node_ipar",
    [
        ("required", N_STREAMS),  # 1 if the stream gates guidance
        ("source", 1),  # velocity source code (SRC_* = aeroguide.estimation.ESTIMATOR_CODES)
        ("law", 1),  # guidance law code (aeroguide.control.guidance.LAW_CODES)
        ("law_position", 1),  # 0: the law reads p_R from odometry, 1: from the reference
        ("planar", 1),  # 1: zero the vertical component of the v_H estimate
        ("n_goals", 1),  # number of goals
        ("sp_enabled", 1),  # 1: the self-pause rule is on (aeroguide.runtime.pause)
        # Adaptation of b_A (aeroguide.runtime.adaptation)
        ("adapt", 1),  # ADAPT_CODES: 0 none, 1 rls, 2 kalman
        ("ad_table_n", 1),  # points of the table of exact b_A limits (0: none)
    ],
    dtype=np.int64,
)
"""The node's integer parameters (``ipar``): codes, flags and counts."""
IP_REQUIRED0 = IPAR.offset("required")
IP_SOURCE = IPAR.offset("source")
IP_LAW = IPAR.offset("law")
IP_LAW_POSITION = IPAR.offset("law_position")
IP_PLANAR = IPAR.offset("planar")
IP_N_GOALS = IPAR.offset("n_goals")
IP_SP_ENABLED = IPAR.offset("sp_enabled")
IP_ADAPT = IPAR.offset("adapt")
IP_AD_TABLE_N = IPAR.offset("ad_table_n")
N_IPAR = IPAR.size

# ---------------------------------------------------------------------------------------------
# Node state
PAUSE_RING = 8  # pauses remembered (older ones are forgotten: a smaller excuse, safe side)
NS = Layout(
    "node_state",
    [
        ("clock", 1),  # time of the last step [s] (monotone), NaN before the first
        ("state", 1),  # NodeState code
        ("armed", 1),  # 1 after start()
        ("stopped", 1),  # 1 after stop()
        ("ref_init", 1),  # 1 once the reference has been initialised from odometry
        ("mode", 1),  # motion of the reference over the interval after the last step (MODE_*)
        ("goal", 1),  # index of the goal tracked
        ("fresh_since", 1),  # step time since which every required input is usable, NaN if not
        ("est_status", 1),  # status of the last estimator update (aeroguide.estimation codes)
        ("p", 3),  # reference position p_ref [m]
        ("v", 3),  # reference velocity v_ref [m/s]
        ("a", 3),  # set-point acceleration at the last step [m/s²]
        ("f", 3),  # held cable force on the human f_c = −(measured force on the robot) [N]
        ("u", 3),  # held admittance input u_A [N]
        ("g", 3),  # guidance force γ of the last step [N]
        ("vh", 3),  # latest human velocity estimate (or measurement) [m/s]
        ("steps", 1),  # step() calls
        ("misses", 1),  # set-point periods skipped between steps (deadline misses)
        ("clock_errors", 1),  # steps stamped before the previous one
        ("lim_u", 1),  # steps where ‖u_A‖ was scaled to max_force
        ("lim_speed", 1),  # steps where the set-point speed was scaled to max_speed
        ("lim_accel", 1),  # steps where the set-point acceleration was limited to max_accel
        ("gap_resets", 1),  # estimator restarts on sampling gaps (GAP_RESET)
        ("start_t", 1),  # time given to the last start() [s], NaN if none
        # Self-pause rule (aeroguide.runtime.pause)
        ("self_pauses", 1),  # episodes of steps at which the rule kept a required stream fresh
        ("self_pause_steps", 1),  # steps at which it did
        ("self_pause_max", 1),  # longest own pause seen at a step (gap − one period) [s]
        ("long_pauses", 1),  # own pauses longer than self_pause.max_pause (not bridged)
        ("pause_next", 1),  # ring index of the next pause to record
        ("pause_active", 1),  # 1 if the rule kept a required stream fresh at the last step
        ("pauses", 2 * PAUSE_RING),  # bridged pauses as (start, wake-up) [s], NaN when empty
        # Adaptation of b_A (aeroguide.runtime.adaptation)
        ("ad_b", 1),  # estimate b̂_H [kg/s]
        ("ad_p", 1),  # its variance [(kg/s)²]
        ("ad_nis", 1),  # running mean of the normalised innovation squared (consistency)
        ("ad_vf", 2),  # low-pass filtered planar v_H [m/s], NaN before the first update
        ("ad_ff", 2),  # low-pass filtered planar f_c [N]
        ("ad_open", 1),  # 1 if the gate was open at the last step
        ("ad_closed_at", 1),  # time the gate closed [s], NaN if open or never opened
        ("ad_upd_time", 1),  # time of gated updates since that reset [s]
        ("ad_trusted", 1),  # 1 if the estimate was trusted at the last step
        ("ad_b_a", 1),  # the b_A in use (planar) [kg/s], NaN before the first step: fallback
        ("ad_tank", 1),  # energy of the tank [J]
        ("ad_updates", 1),  # gated estimator updates
        ("ad_resets", 1),  # resets on (re-)engagement
        ("ad_guarded", 1),  # steps at which the tank limited the change of b_A
    ],
)
"""The node's mutable state (``ns``): the one state array the compiled step changes."""
NS_CLOCK = NS.offset("clock")
NS_STATE = NS.offset("state")
NS_ARMED = NS.offset("armed")
NS_STOPPED = NS.offset("stopped")
NS_REF_INIT = NS.offset("ref_init")
NS_MODE = NS.offset("mode")
NS_GOAL = NS.offset("goal")
NS_FRESH_SINCE = NS.offset("fresh_since")
NS_EST_STATUS = NS.offset("est_status")
NS_P0 = NS.offset("p")
NS_V0 = NS.offset("v")
NS_A0 = NS.offset("a")
NS_F0 = NS.offset("f")
NS_U0 = NS.offset("u")
NS_G0 = NS.offset("g")
NS_VH0 = NS.offset("vh")
NS_STEPS = NS.offset("steps")
NS_MISSES = NS.offset("misses")
NS_CLOCK_ERRORS = NS.offset("clock_errors")
NS_LIM_U = NS.offset("lim_u")
NS_LIM_SPEED = NS.offset("lim_speed")
NS_LIM_ACCEL = NS.offset("lim_accel")
NS_GAP_RESETS = NS.offset("gap_resets")
NS_START_T = NS.offset("start_t")
NS_SELF_PAUSES = NS.offset("self_pauses")
NS_SELF_PAUSE_STEPS = NS.offset("self_pause_steps")
NS_SELF_PAUSE_MAX = NS.offset("self_pause_max")
NS_LONG_PAUSES = NS.offset("long_pauses")
NS_PAUSE_NEXT = NS.offset("pause_next")
NS_PAUSE_ACTIVE = NS.offset("pause_active")
NS_PAUSE0 = NS.offset("pauses")
NS_AD_B = NS.offset("ad_b")
NS_AD_P = NS.offset("ad_p")
NS_AD_NIS = NS.offset("ad_nis")
NS_AD_VF0 = NS.offset("ad_vf")
NS_AD_FF0 = NS.offset("ad_ff")
NS_AD_OPEN = NS.offset("ad_open")
NS_AD_CLOSED_AT = NS.offset("ad_closed_at")
NS_AD_UPD_TIME = NS.offset("ad_upd_time")
NS_AD_TRUSTED = NS.offset("ad_trusted")
NS_AD_B_A = NS.offset("ad_b_a")
NS_AD_TANK = NS.offset("ad_tank")
NS_AD_UPDATES = NS.offset("ad_updates")
NS_AD_RESETS = NS.offset("ad_resets")
NS_AD_GUARDED = NS.offset("ad_guarded")
N_NS = NS.size

MODE_NAMES = ("hold", "admittance", "brake")
MODE_HOLD = MODE_NAMES.index("hold")  # the reference does not move (IDLE, STOPPED)
MODE_ADMITTANCE = MODE_NAMES.index("admittance")  # eqn:admittance, held f and u_A (GUIDING)
MODE_BRAKE = MODE_NAMES.index("brake")  # decelerate to rest at max_accel, then hold (DEGRADED)

# ---------------------------------------------------------------------------------------------
# Set-point output
OUT = Layout(
    "setpoint",
    [
        ("t", 1),
        ("p", 3),  # position [m]
        ("v", 3),  # velocity [m/s]
        ("a", 3),  # acceleration [m/s²]
        ("u", 3),  # admittance input u_A [N]
        ("g", 3),  # guidance force γ [N]
        ("vh", 3),  # human velocity read by the law [m/s]
        ("goal", 3),  # goal tracked p_H^r [m]
        ("state", 1),  # NodeState code
        ("goal_index", 1),
        # Adaptation of b_A (aeroguide.runtime.adaptation; NaN with adaptation "none")
        ("b_h_est", 1),  # estimate b̂_H [kg/s]
        ("b_h_sd", 1),  # its standard deviation [kg/s]
        ("b_a", 1),  # planar b_A in use at this set-point [kg/s]
        ("tank", 1),  # energy of the tank [J]
        ("trusted", 1),  # 1 if the estimate is trusted (else b_A → the fallback)
    ],
)
"""The set-point of the last step (``out``)."""
O_T = OUT.offset("t")
O_P0 = OUT.offset("p")
O_V0 = OUT.offset("v")
O_A0 = OUT.offset("a")
O_U0 = OUT.offset("u")
O_G0 = OUT.offset("g")
O_VH0 = OUT.offset("vh")
O_GOAL0 = OUT.offset("goal")
O_STATE = OUT.offset("state")
O_GOAL_INDEX = OUT.offset("goal_index")
O_B_H_EST = OUT.offset("b_h_est")
O_B_H_SD = OUT.offset("b_h_sd")
O_B_A = OUT.offset("b_a")
O_TANK = OUT.offset("tank")
O_TRUSTED = OUT.offset("trusted")
N_OUT = OUT.size

# ---------------------------------------------------------------------------------------------
# Reasons: bits of the mask step() returns, and their names (bit i is REASON_NAMES[i]).
REASONS = Layout(
    "reasons",
    [
        ("not_started", 1),
        ("waiting", N_STREAMS),  # "waiting:<stream>": never received
        ("stale", N_STREAMS),  # "stale:<stream>": older than its timeout
        ("v_h_unavailable", 1),
        ("recovering", 1),
        ("limit:u_a", 1),
        ("limit:speed", 1),
        ("limit:accel", 1),
        ("stopped", 1),
        ("deadline_miss", 1),
        ("clock_backwards", 1),
        ("braking", 1),
        ("holding", 1),
        ("self_pause", 1),  # a required stream is fresh only because of the node's own pause
    ],
)
"""Bit positions of the reason mask."""
R_NOT_STARTED = REASONS.offset("not_started")
R_WAITING0 = REASONS.offset("waiting")
R_STALE0 = REASONS.offset("stale")
R_VH_UNAVAILABLE = REASONS.offset("v_h_unavailable")
R_RECOVERING = REASONS.offset("recovering")
R_LIMIT_U = REASONS.offset("limit:u_a")
R_LIMIT_SPEED = REASONS.offset("limit:speed")
R_LIMIT_ACCEL = REASONS.offset("limit:accel")
R_STOPPED = REASONS.offset("stopped")
R_DEADLINE_MISS = REASONS.offset("deadline_miss")
R_CLOCK_BACKWARDS = REASONS.offset("clock_backwards")
R_BRAKING = REASONS.offset("braking")
R_HOLDING = REASONS.offset("holding")
R_SELF_PAUSE = REASONS.offset("self_pause")
REASON_NAMES = tuple(
    f"{name}:{s}" if n > 1 else name
    for name, n in REASONS.fields
    for s in (STREAM_NAMES if n > 1 else (None,))
)
"""Name of each reason bit; :attr:`aeroguide.runtime.node.Setpoint.reasons` lists the set ones."""
