"""Layouts of the realistic loop's arrays (:mod:`aeroguide.sim.realistic_kernel`), named here
and nowhere else: the continuous state (:data:`STATE`, ``S_*``), the per-run realism parameters
(real ones :data:`RPAR`, ``RP_*``; integer ones :data:`RIPAR`, ``RI_*``, both packed by
:mod:`aeroguide.sim.realistic`), the recorded columns (:data:`REC`, ``RR_*``), the columns of
the control-tick samples (:data:`SAMPLE`, ``SC_*``) and the running sums over the metrics
window (:data:`ACC`, ``RA_*``); the sensors' constants (:data:`SENSOR_DIM`,
:data:`SENSOR_TRUTH`, :data:`SENSOR_NOISY`, :data:`MEAS_OFFSET`, from the sensor list
:data:`aeroguide.sensor_table.SENSORS`). Periods, latencies and delays are in physics
steps. Every offset is derived from a :class:`aeroguide.layout.Layout` field list
(``docs/conventions.md``, "Named layouts"). The node's own arrays (the controller) have
their layout in :mod:`aeroguide.runtime.layout`.
"""

import numpy as np

from aeroguide.layout import Layout
from aeroguide.params import MAX_B_H_STEPS
from aeroguide.realism.subject_model import N_SUBJECT
from aeroguide.runtime.adaptation_state import N_FIELDS as AD_FIELDS
from aeroguide.sensor_table import MAX_VALUE, SENSORS, TRUTH, truth_indices

# Continuous state: body, vehicle, the rendering error of the admittance driven by the model
# error δ (p_e, v_e) and the handle offset d.
STATE = Layout(
    "realistic_state",
    [("p_b", 3), ("v_b", 3), ("p_v", 3), ("v_v", 3), ("p_e", 3), ("v_e", 3), ("d", 3)],
)
S_PB = STATE.offset("p_b")
S_VB = STATE.offset("v_b")
S_PV = STATE.offset("p_v")
S_VV = STATE.offset("v_v")
S_PE = STATE.offset("p_e")
S_VE = STATE.offset("v_e")
S_D = STATE.offset("d")
N_S = STATE.size

# The sensors (the one sensor list, aeroguide.sensor_table.SENSORS, in stream-row order):
# constants of the compiled loop.
N_SENSORS = len(SENSORS)
SENSOR_DIM = np.array([spec.dim for spec in SENSORS], dtype=np.int64)
"""Numbers in each sensor's value."""
SENSOR_TRUTH = np.zeros((N_SENSORS, MAX_VALUE), dtype=np.int64)
"""Offset in :data:`aeroguide.sensor_table.TRUTH` of each number a sensor samples."""
for _q, _spec in enumerate(SENSORS):
    SENSOR_TRUTH[_q, : _spec.dim] = truth_indices(_spec)
SENSOR_NOISY = np.array([spec.model is not None for spec in SENSORS], dtype=np.int64)
"""1: a modelled sensor (bias and noise added); 0: the exact truth."""
N_TRUTH = TRUTH.size

# Integer realism parameters of a run: per sensor its period and latency, whether the node is
# fed its samples, and where its kept samples start in the run's flat sample row;
# flags (the subject's reaction delay is in its own block, aeroguide.realism.subject_model).
RIPAR = Layout(
    "realistic_ipar",
    [
        ("per", N_SENSORS),  # sampling period [steps]
        ("lat", N_SENSORS),  # latency [steps]
        ("fed", N_SENSORS),  # 1: the samples go to the node
        ("smp0", N_SENSORS),  # offset of its samples in the run's row of `smp`
        ("trk_ideal", 1),  # 1: vehicle = set-point (plus the δ rendering error)
        ("n_b_h_steps", 1),  # entries of human.b_h_steps (0: constant b_H)
    ],
    dtype=np.int64,
)
RI_PER0 = RIPAR.offset("per")
RI_LAT0 = RIPAR.offset("lat")
RI_FED0 = RIPAR.offset("fed")
RI_SMP0 = RIPAR.offset("smp0")
RI_TRK_IDEAL = RIPAR.offset("trk_ideal")
RI_N_B_H_STEPS = RIPAR.offset("n_b_h_steps")
N_RI = RIPAR.size

# Real realism parameters of a run: tracking, the subject (one block packed by
# aeroguide.realism.subject_model.pack_subject) and the near-zero force threshold.
RPAR = Layout(
    "realistic_par",
    [
        ("kp", 1),  # tracking outer gain [1/s]
        ("kv", 1),  # tracking inner gain [1/s]
        ("amax", 1),  # [m/s²]
        ("vmax", 1),  # [m/s]
        ("subject", N_SUBJECT),  # the subject (aeroguide.realism.subject_model.SUBJECT)
        ("fnear", 1),  # near-zero planar force threshold [N]
        # a human who changes (human.b_h_steps): planar b_H [kg/s] from t [s] on
        ("b_h_t", MAX_B_H_STEPS),
        ("b_h_v", MAX_B_H_STEPS),
    ],
)
RP_KP = RPAR.offset("kp")
RP_KV = RPAR.offset("kv")
RP_AMAX = RPAR.offset("amax")
RP_VMAX = RPAR.offset("vmax")
RP_SUBJECT = RPAR.offset("subject")
RP_FNEAR = RPAR.offset("fnear")
RP_B_H_T = RPAR.offset("b_h_t")
RP_B_H_V = RPAR.offset("b_h_v")
N_RP = RPAR.size

# What the loop carries from one segment of steps to the next (the run's state between calls
# of aeroguide.sim.realistic_kernel.run_realistic): real values, then counters.
CARRY = Layout(
    "realistic_carry",
    [
        ("s", N_S),  # the continuous state
        ("sp", 10),  # the set-point (p, v, a, t_k) the vehicle tracks
        ("ua", 3),  # the node's last u_A, γ and v_H read by the law
        ("g", 3),
        ("ve", 3),
        ("state", 1),  # node state code
        ("goal", 1),  # goal index
        ("perception", 4),  # the subject's (mean ‖f̃‖, variance, walking 0/1, oral)
        ("cue", 5),  # the subject's held cue (ê_x, ê_y, g, Δb, v_t)
    ],
)
CR_S = CARRY.offset("s")
CR_SP = CARRY.offset("sp")
CR_UA = CARRY.offset("ua")
CR_G = CARRY.offset("g")
CR_VE = CARRY.offset("ve")
CR_STATE = CARRY.offset("state")
CR_GOAL = CARRY.offset("goal")
CR_PERC = CARRY.offset("perception")
CR_CUE = CARRY.offset("cue")
N_CR = CARRY.size
ICARRY = Layout(
    "realistic_icarry",
    [
        ("next_bh", 1),  # next entry of human.b_h_steps
        ("row", 1),  # next recorded row
        ("next_rec", 1),  # next recorded step
        ("next_tick", 1),  # next control tick [step]
    ],
    dtype=np.int64,
)
CI_NEXT_BH = ICARRY.offset("next_bh")
CI_ROW = ICARRY.offset("row")
CI_NEXT_REC = ICARRY.offset("next_rec")
CI_NEXT_TICK = ICARRY.offset("next_tick")
N_CI = ICARRY.size

# Recorded columns. The sensors with recorded signals (Part.signal) write their value as
# available at RR_MEAS0 + MEAS_OFFSET[q] (−1: not recorded).
MEAS_OFFSET = np.full(N_SENSORS, -1, dtype=np.int64)
_n = 0
for _q, _spec in enumerate(SENSORS):
    if all(p.signal for p in _spec.parts):
        MEAS_OFFSET[_q] = _n
        _n += _spec.dim
N_MEAS = _n
REC = Layout(
    "realistic_rec",
    [
        ("t", 1),
        ("ph", 3),  # handle position (true)
        ("vh", 3),  # handle velocity (true)
        ("pv", 3),  # vehicle position
        ("vv", 3),
        ("pref", 3),  # set-point of the node (admittance reference) as the vehicle tracks it
        ("vref", 3),
        ("ua", 3),  # admittance input u_A of the node's last set-point
        ("g", 3),  # γ of the node's last set-point
        ("f", 3),  # cable force on the human (true)
        ("ten", 1),
        ("meas", N_MEAS),  # the recorded sensors' values as available (MEAS_OFFSET)
        ("ve", 3),  # human velocity read by the law (the node's; NaN: none yet)
        ("uh", 3),  # subject force u_H
        ("db", 1),  # subject extra damping [kg/s]
        ("vt", 1),  # subject target speed [m/s]
        ("gate", 1),  # subject walking (1) or stopped (0)
        ("osc", 1),  # perceived force RMS [N]
        ("est", 1),  # last estimator status
        ("goal", 1),
        ("state", 1),  # node state (aeroguide.runtime.NodeState)
        # b_H and the adaptation of b_A (the node's, aeroguide.runtime.adaptation)
        ("b_h", 1),  # true planar b_H of the plant [kg/s]
        ("b_h_est", 1),  # the node's b̂_H [kg/s] (NaN: no adaptation)
        ("b_h_sd", 1),
        ("b_a", 1),  # the node's planar b_A [kg/s]
        ("tank", 1),  # [J]
    ],
)
RR_T = REC.offset("t")
RR_PH = REC.offset("ph")
RR_VH = REC.offset("vh")
RR_PV = REC.offset("pv")
RR_VV = REC.offset("vv")
RR_PREF = REC.offset("pref")
RR_VREF = REC.offset("vref")
RR_UA = REC.offset("ua")
RR_G = REC.offset("g")
RR_F = REC.offset("f")
RR_TEN = REC.offset("ten")
RR_MEAS0 = REC.offset("meas")
RR_VE = REC.offset("ve")
RR_UH = REC.offset("uh")
RR_DB = REC.offset("db")
RR_VT = REC.offset("vt")
RR_GATE = REC.offset("gate")
RR_OSC = REC.offset("osc")
RR_EST = REC.offset("est")
RR_GOAL = REC.offset("goal")
RR_STATE = REC.offset("state")
RR_B_H = REC.offset("b_h")
RR_B_H_EST = REC.offset("b_h_est")
RR_B_H_SD = REC.offset("b_h_sd")
RR_B_A = REC.offset("b_a")
RR_TANK = REC.offset("tank")
N_RR = REC.size

# Columns of the control-tick samples (kept with ``keep_samples``): the node's output at the
# tick (aeroguide.runtime.layout O_*) and the wrench it holds.
SAMPLE = Layout(
    "realistic_sample",
    [
        ("g", 3),  # γ [N]
        ("ua", 3),  # u_A [N]
        ("ve", 3),  # v_H read by the law [m/s] (NaN: none)
        ("pref", 3),  # set-point position p [m]
        ("vref", 3),  # set-point velocity v [m/s]
        ("aref", 3),  # set-point acceleration a [m/s²]
        ("fm", 3),  # force on the robot the node holds (newest accepted wrench) [N]
        ("goal", 1),
        ("state", 1),  # node state code
        ("ad", AD_FIELDS),  # the adaptation's report (aeroguide.runtime.adaptation_state)
    ],
)
SC_G = SAMPLE.offset("g")
SC_UA = SAMPLE.offset("ua")
SC_VE = SAMPLE.offset("ve")
SC_PREF = SAMPLE.offset("pref")
SC_VREF = SAMPLE.offset("vref")
SC_AREF = SAMPLE.offset("aref")
SC_FM = SAMPLE.offset("fm")
SC_GOAL = SAMPLE.offset("goal")
SC_STATE = SAMPLE.offset("state")
SC_AD = SAMPLE.offset("ad")
SC_AD_END = SC_AD + AD_FIELDS
N_SC = SAMPLE.size

# Running sums over the metrics window.
ACC = Layout(
    "realistic_acc",
    [
        ("n", 1),
        ("speed", 1),
        ("speed2", 1),
        ("force", 1),
        ("err", 1),
        ("err2", 1),
        ("slack", 1),
        ("near", 1),  # samples with ‖f_c,xy‖ < f_near
        ("track", 1),  # Σ ‖p_V − vehicle target‖ (set-point plus the δ rendering error)
        ("verr2", 1),  # Σ ‖v_H,xy read by the law − v_H,xy true‖² over steps with an estimate
        ("nve", 1),  # steps with an estimate
        ("gstop", 1),  # walk → stop switches of the reactive subject's gate (passive: 0)
    ],
)
RA_N = ACC.offset("n")
RA_SPEED = ACC.offset("speed")
RA_SPEED2 = ACC.offset("speed2")
RA_FORCE = ACC.offset("force")
RA_ERR = ACC.offset("err")
RA_ERR2 = ACC.offset("err2")
RA_SLACK = ACC.offset("slack")
RA_NEAR = ACC.offset("near")
RA_TRACK = ACC.offset("track")
RA_VERR2 = ACC.offset("verr2")
RA_NVE = ACC.offset("nve")
RA_GSTOP = ACC.offset("gstop")
N_RA = ACC.size
