"""Layout of the flat arrays the runtime's compiled functions share, named here and nowhere else.

The node keeps all its mutable state in four float64 arrays owned by
:class:`aeroguide.runtime.node.GuidanceNode` (so that one compiled call per message and one per
set-point does all the work, see :mod:`aeroguide.runtime.node`):

- ``par`` (:data:`N_PAR`): node parameters packed from :class:`~aeroguide.runtime.config.NodeConfig`
  (``PAR_*``), read-only;
- ``ns`` (:data:`N_NS`): node state (``NS_*``): clock, state machine, the admittance reference,
  the held input, the estimate and the counters;
- ``streams`` (:data:`N_STREAMS` × :data:`N_SC`): one row per input stream (``SC_*``): the newest
  accepted message and the per-stream counters;
- ``out`` (:data:`N_OUT`): the set-point of the last step (``O_*``).

Stream rows, in order: :data:`WRENCH`, :data:`HANDLE_POSE`, :data:`ODOMETRY`,
:data:`HANDLE_VELOCITY` (names in :data:`STREAM_NAMES`).
"""

from __future__ import annotations

from aeroguide.estimation.spec import (
    EST_FINITE_DIFFERENCE,
    EST_KALMAN,
    EST_MEASURED,
    EST_SAVGOL,
    ESTIMATOR_CODES,
)

# ---------------------------------------------------------------------------------------------
# Streams
WRENCH = 0
HANDLE_POSE = 1
ODOMETRY = 2
HANDLE_VELOCITY = 3
N_STREAMS = 4
STREAM_NAMES = ("wrench", "handle_pose", "odometry", "handle_velocity")
"""Stream names, in row order; also the ``on_<name>`` methods and the timeout fields."""

# Columns of a stream row.
SC_STAMP = 0  # stamp of the newest accepted message [s], NaN before the first
SC_VAL0 = 1  # its value, 6 entries (odometry: p_R then v_R; the others: 3 used)
SC_ACCEPTED = 7
SC_NONFINITE = 8  # rejected: NaN or inf in the stamp or the value
SC_RANGE = 9  # rejected: value outside the input limits
SC_OLD = 10  # dropped: stamp older than the newest accepted one (out of order)
SC_DUPLICATE = 11  # dropped: stamp equal to the newest accepted one
SC_FUTURE = 12  # rejected: stamp beyond the node clock + max_clock_skew
SC_STALE_EVENTS = 13  # fresh → stale transitions seen by step()
SC_STALE = 14  # 1 while the stream is stale (edge detection)
N_SC = 15

# Return codes of ingest().
ACCEPTED = 0
REJECTED_NONFINITE = 1
REJECTED_RANGE = 2
OUT_OF_ORDER = 3
DUPLICATE = 4
REJECTED_FUTURE = 5
INGEST_NAMES = (
    "accepted",
    "rejected_nonfinite",
    "rejected_range",
    "out_of_order",
    "duplicate",
    "rejected_future",
)

# ---------------------------------------------------------------------------------------------
# Velocity sources: the one code table of aeroguide.estimation.spec (names kept here)
SRC_SAVGOL = EST_SAVGOL
SRC_FINITE_DIFFERENCE = EST_FINITE_DIFFERENCE
SRC_KALMAN = EST_KALMAN
SRC_MEASURED = EST_MEASURED
SOURCE_CODES = ESTIMATOR_CODES

# ---------------------------------------------------------------------------------------------
# Node parameters
PAR_PERIOD = 0  # set-point period 1/rate_hz [s]
PAR_TIMEOUT0 = 1  # per-stream timeout [s], N_STREAMS entries
PAR_REQUIRED0 = 5  # 1 if the stream gates guidance, N_STREAMS entries
PAR_SOURCE = 9  # velocity source code (SRC_* = aeroguide.estimation.ESTIMATOR_CODES)
PAR_LAW_POSITION = 10  # 0: the law reads p_R from odometry, 1: from the reference
PAR_PLANAR = 11  # 1: zero the vertical component of the v_H estimate
PAR_RECOVERY = 12  # all streams fresh for this long before DEGRADED → GUIDING [s]
PAR_SKEW = 13  # stamps later than clock + skew are rejected [s]
PAR_MAX_U = 14  # bound on ‖u_A‖ [N]
PAR_MAX_SPEED = 15  # bound on the set-point speed [m/s]
PAR_MAX_ACCEL = 16  # bound on the set-point acceleration [m/s²]
PAR_IN_MAX_FORCE = 17  # bound on ‖wrench force‖ [N]
PAR_IN_MAX_SPEED = 18  # bound on ‖v_R‖ and ‖v_H‖ of the inputs [m/s]
PAR_WS_MIN0 = 19  # workspace box lower corner [m], 3 entries
PAR_WS_MAX0 = 22  # workspace box upper corner [m], 3 entries
PAR_RADIUS = 25  # waypoint arrival radius [m]
PAR_N_GOALS = 26  # number of goals
PAR_SP_ENABLED = 27  # 1: the self-pause rule is on (aeroguide.runtime.pause)
PAR_SP_MAX = 28  # longest own pause the rule bridges, and bound on a stream's excuse [s]
PAR_SP_MIN_TENSION = 29  # ‖wrench‖ below this before a pause: slack, not bridged [N]
N_PAR = 30

# ---------------------------------------------------------------------------------------------
# Node state
NS_CLOCK = 0  # time of the last step [s] (monotone), NaN before the first
NS_STATE = 1  # NodeState code
NS_ARMED = 2  # 1 after start()
NS_STOPPED = 3  # 1 after stop()
NS_REF_INIT = 4  # 1 once the reference has been initialised from odometry
NS_MODE = 5  # motion of the reference over the interval after the last step (MODE_*)
NS_GOAL = 6  # index of the goal tracked
NS_FRESH_SINCE = 7  # step time since which every required input is usable, NaN if not
NS_EST_STATUS = 8  # status of the last estimator update (aeroguide.estimation codes)
NS_P0 = 9  # reference position p_ref [m], 3 entries
NS_V0 = 12  # reference velocity v_ref [m/s], 3 entries
NS_A0 = 15  # set-point acceleration at the last step [m/s²], 3 entries
NS_F0 = 18  # held cable force on the human f_c = −(measured force on the robot) [N], 3
NS_U0 = 21  # held admittance input u_A [N], 3 entries
NS_G0 = 24  # guidance force γ of the last step [N], 3 entries
NS_VH0 = 27  # latest human velocity estimate (or measurement) [m/s], 3 entries
NS_STEPS = 30  # step() calls
NS_MISSES = 31  # set-point periods skipped between steps (deadline misses)
NS_CLOCK_ERRORS = 32  # steps stamped before the previous one
NS_LIM_U = 33  # steps where ‖u_A‖ was scaled to max_force
NS_LIM_SPEED = 34  # steps where the set-point speed was scaled to max_speed
NS_LIM_ACCEL = 35  # steps where the set-point acceleration was limited to max_accel
NS_GAP_RESETS = 36  # estimator restarts on sampling gaps (GAP_RESET)
NS_START_T = 37  # time given to the last start() [s], NaN if none
# Self-pause rule (aeroguide.runtime.pause)
NS_SELF_PAUSES = 38  # episodes of steps at which the rule kept a required stream fresh
NS_SELF_PAUSE_STEPS = 39  # steps at which it did
NS_SELF_PAUSE_MAX = 40  # longest own pause seen at a step (gap − one period) [s]
NS_LONG_PAUSES = 41  # own pauses longer than self_pause.max_pause (not bridged)
NS_PAUSE_NEXT = 42  # ring index of the next pause to record
NS_PAUSE_ACTIVE = 43  # 1 if the rule kept a required stream fresh at the last step
PAUSE_RING = 8  # pauses remembered (older ones are forgotten: a smaller excuse, safe side)
NS_PAUSE0 = 44  # bridged pauses as (start, wake-up) [s], PAUSE_RING pairs, NaN when empty
N_NS = NS_PAUSE0 + 2 * PAUSE_RING

MODE_HOLD = 0  # the reference does not move (IDLE, STOPPED)
MODE_ADMITTANCE = 1  # integrate eqn:admittance with the held force and u_A (GUIDING)
MODE_BRAKE = 2  # decelerate to rest at max_accel, then hold (DEGRADED)

# ---------------------------------------------------------------------------------------------
# Set-point output
O_T = 0
O_P0 = 1  # position [m]
O_V0 = 4  # velocity [m/s]
O_A0 = 7  # acceleration [m/s²]
O_U0 = 10  # admittance input u_A [N]
O_G0 = 13  # guidance force γ [N]
O_VH0 = 16  # human velocity read by the law [m/s]
O_GOAL0 = 19  # goal tracked p_H^r [m]
O_STATE = 22  # NodeState code
O_GOAL_INDEX = 23
N_OUT = 24

# ---------------------------------------------------------------------------------------------
# Reasons: bits of the mask step() returns, and their names (bit i is REASON_NAMES[i]).
R_NOT_STARTED = 0
R_WAITING0 = 1  # "waiting:<stream>", N_STREAMS bits: never received
R_STALE0 = 5  # "stale:<stream>", N_STREAMS bits: older than its timeout
R_VH_UNAVAILABLE = 9
R_RECOVERING = 10
R_LIMIT_U = 11
R_LIMIT_SPEED = 12
R_LIMIT_ACCEL = 13
R_STOPPED = 14
R_DEADLINE_MISS = 15
R_CLOCK_BACKWARDS = 16
R_BRAKING = 17
R_HOLDING = 18
R_SELF_PAUSE = 19  # a required stream is fresh only because the node's own pause is excused
REASON_NAMES = (
    "not_started",
    *(f"waiting:{s}" for s in STREAM_NAMES),
    *(f"stale:{s}" for s in STREAM_NAMES),
    "v_h_unavailable",
    "recovering",
    "limit:u_a",
    "limit:speed",
    "limit:accel",
    "stopped",
    "deadline_miss",
    "clock_backwards",
    "braking",
    "holding",
    "self_pause",
)
"""Name of each reason bit; :attr:`aeroguide.runtime.node.Setpoint.reasons` lists the set ones."""
