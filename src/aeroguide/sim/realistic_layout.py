"""Layouts of the realistic loop's arrays (:mod:`aeroguide.sim.realistic_kernel`), named here
and nowhere else: the continuous state (``S_*``), the per-run realism parameter vector
(``RP_*``, built by :mod:`aeroguide.sim.realistic`), the recorded columns (``RR_*``), the
columns of the control-tick samples (``SC_*``) and the running sums over the metrics window
(``RA_*``). Periods, latencies and delays are in physics steps. The node's own arrays (the
controller) have their layout in :mod:`aeroguide.runtime.layout`.
"""

from aeroguide.realism.subject_model import N_SUBJECT

# Offsets of the continuous state: body, vehicle, the rendering error of the admittance
# driven by the model error δ (p_e, v_e) and the handle offset d.
S_PB, S_VB, S_PV, S_VV, S_PE, S_VE, S_D = 0, 3, 6, 9, 12, 15, 18
N_S = 21

# Layout of the per-run realism parameter vector.
RP_F_PER = 0  # force sensor period [steps]
RP_F_LAT = 1  # force sensor latency [steps]
RP_M_PER = 2  # handle (motion capture) period [steps]
RP_M_LAT = 3
RP_P_PER = 4  # robot pose estimate period [steps]
RP_P_LAT = 5
RP_VH_TRUE = 6  # 1: the true handle velocity goes to the node at control ticks ("ideal")
RP_TRK_IDEAL = 7  # 1: vehicle = set-point (plus the δ rendering error)
RP_KP = 8  # tracking outer gain [1/s]
RP_KV = 9  # tracking inner gain [1/s]
RP_AMAX = 10  # [m/s²]
RP_VMAX = 11  # [m/s]
RP_SUBJECT = 12  # the subject, aeroguide.realism.subject_model.SUBJECT (pack_subject)
RP_FNEAR = RP_SUBJECT + N_SUBJECT  # near-zero planar force threshold [N]
N_RP = RP_FNEAR + 1

# Recorded columns.
RR_T = 0
RR_PH = 1  # handle position (true)
RR_VH = 4  # handle velocity (true)
RR_PV = 7  # vehicle position
RR_VV = 10
RR_PREF = 13  # set-point of the node (admittance reference) as the vehicle tracks it
RR_VREF = 16
RR_UA = 19  # admittance input u_A of the node's last set-point
RR_G = 22  # γ of the node's last set-point
RR_F = 25  # cable force on the human (true)
RR_TEN = 28
RR_FM = 29  # force on the robot as available to the controller
RR_MH = 32  # handle position as available
RR_MP = 35  # robot position estimate as available
RR_MV = 38  # robot velocity estimate as available
RR_VE = 41  # human velocity read by the law (the node's; NaN: none yet)
RR_UH = 44  # subject force u_H
RR_DB = 47  # subject extra damping [kg/s]
RR_VT = 48  # subject target speed [m/s]
RR_GATE = 49  # subject walking (1) or stopped (0)
RR_OSC = 50  # perceived force RMS [N]
RR_EST = 51  # last estimator status
RR_GOAL = 52
RR_STATE = 53  # node state (aeroguide.runtime.NodeState)
N_RR = 54

# Columns of the control-tick samples (kept with ``keep_samples``): the node's output at the
# tick (aeroguide.runtime.layout O_*), the wrench it holds and the true v_H.
SC_G = 0  # γ [N]
SC_UA = 3  # u_A [N]
SC_VE = 6  # v_H read by the law [m/s] (NaN: none)
SC_PREF = 9  # set-point position p [m]
SC_VREF = 12  # set-point velocity v [m/s]
SC_AREF = 15  # set-point acceleration a [m/s²]
SC_FM = 18  # force on the robot the node holds (newest accepted wrench) [N]
SC_VHT = 21  # true handle velocity at the tick (fed to the node with estimator "ideal") [m/s]
SC_GOAL = 24
SC_STATE = 25  # node state code
N_SC = 26

# Running sums over the metrics window.
RA_N = 0
RA_SPEED = 1
RA_SPEED2 = 2
RA_FORCE = 3
RA_ERR = 4
RA_ERR2 = 5
RA_SLACK = 6
RA_NEAR = 7  # samples with ‖f_c,xy‖ < f_near
RA_TRACK = 8  # Σ ‖p_V − vehicle target‖ (set-point plus the δ rendering error)
RA_VERR2 = 9  # Σ ‖v_H,xy read by the law − v_H,xy true‖² over steps with an estimate
RA_NVE = 10  # steps with an estimate
N_RA = 11
