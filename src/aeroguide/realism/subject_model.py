"""The subject's compiled model, written once for every loop that has a walking human.

:class:`~aeroguide.realism.subject.Subject` gives the equations (see its module); this module
is their one implementation: the parameter vector (:data:`SUBJECT`, packed by
:func:`pack_subject`), the held perception and three inlinable functions that the realistic
loop (:mod:`aeroguide.sim.realistic_kernel`) and the SIL plant (:mod:`aeroguide.sim.plant`)
call, so a subject behaves the same in both:

- :func:`perceive` — once per physics step: the reaction-delay buffer of the felt planar
  force, the oscillation detector, the stop/go hysteresis and the oral feedback; returns the
  new perception state and the held *cue* ``(ê_x, ê_y, g, Δb, v_t)``;
- :func:`subject_force` — ``u_H`` [N] for a body velocity and the held cue (in every stage);
- :func:`gait_rate` — ``ḋ`` of the handle offset (``p_H = p_B + d``, the gait ripple);
- :func:`gate_stop` — a walk → stop switch of the gate (the ``gate_stops`` metric).

The functions take the parameters as ``(p, o)``: an array and the offset of the
:data:`SUBJECT` block in it (the realistic loop keeps the block inside its per-run vector,
``RP_SUBJECT``; the plant passes the packed vector and 0). With a literal offset the indices
fold to constants.

A *passive* subject (``v_target = None``) has ``reactive = 0``: ``u_H = u_intent`` exactly,
no reaction delay; the perception still runs (it only feeds the record).

Examples
--------
>>> from aeroguide.realism import Subject
>>> p = pack_subject(Subject(v_target=0.2, reaction_delay=0.2), dt=0.01)
>>> int(p[SUBJECT.offset("react_steps")]), float(p[SUBJECT.offset("v_target")])
(20, 0.2)
>>> st, cue = perception_start(p, 0)
>>> st, cue = perceive(np.empty((reaction_steps(p, 0) + 1, 2)), 0, 0.0, 2.0, 0.0, 0.0, st, p, 0)[:2]
>>> cue[:3]  # pulled along y by 2 N > f_follow: walking towards +y
(0.0, 1.0, 1.0)
>>> subject_force(0.0, 0.0, 0.0, cue, p, 0)[1] > 0  # speeds up towards v_t
True
"""

from __future__ import annotations

import math

import numpy as np

from aeroguide._jit import inner
from aeroguide.layout import Layout
from aeroguide.realism.subject import MAX_SPEED_STEPS, Subject

__all__ = [
    "N_PERCEPTION",
    "N_SUBJECT",
    "PERCEPTION",
    "SUBJECT",
    "gait_rate",
    "gate_stop",
    "load_perception",
    "pack_subject",
    "perceive",
    "perception_start",
    "reaction_steps",
    "store_perception",
    "subject_force",
    "subject_reaction_steps",
]

_TINY = 1e-12

SUBJECT = Layout(
    "subject",
    [
        ("reactive", 1),  # weight of the reactive terms of u_H: 1 reactive, 0 passive
        ("k_keep", 1),  # speed-keeping gain [kg/s]
        ("v_target", 1),  # instructed speed [m/s] (0: passive)
        ("react_steps", 1),  # reaction delay [physics steps] (a count; sizes the buffer)
        ("f_perceive", 1),  # stop threshold [N]
        ("f_follow", 1),  # walk-again threshold [N]
        ("k_stop", 1),  # braking gain [kg/s]
        ("db_max", 1),  # extra damping at full oscillation [kg/s]
        ("slowing", 1),  # fraction of v_t given up at full oscillation
        ("osc_ref", 1),  # force RMS of full oscillation response [N]
        ("osc_beta", 1),  # 1 − exp(−dt/τ_osc)
        ("alpha", 1),  # gait ripple ratio α
        ("omega", 1),  # 2π f_step [rad/s]
        ("phase", 1),  # gait phase φ [rad]
        ("leak", 1),  # 1/τ_leak [1/s]
        ("u_intent", 3),  # constant intent force [N]
        ("oral", 1),  # dt · k_oral, the oral feedback's integral gain (0: none)
        ("n_speed", 1),  # entries of Subject.speed_steps
        ("speed_k", MAX_SPEED_STEPS),  # first physics step of each instructed speed
        ("speed_v", MAX_SPEED_STEPS),  # instructed speed from then on [m/s]
    ],
)
"""The subject's parameters as the compiled functions read them (per physics step ``dt``)."""
SJ_REACTIVE = SUBJECT.offset("reactive")
SJ_KKEEP = SUBJECT.offset("k_keep")
SJ_VT = SUBJECT.offset("v_target")
SJ_REACT = SUBJECT.offset("react_steps")
SJ_FPER = SUBJECT.offset("f_perceive")
SJ_FFOL = SUBJECT.offset("f_follow")
SJ_KSTOP = SUBJECT.offset("k_stop")
SJ_DBMAX = SUBJECT.offset("db_max")
SJ_SLOW = SUBJECT.offset("slowing")
SJ_OSCREF = SUBJECT.offset("osc_ref")
SJ_OSCBETA = SUBJECT.offset("osc_beta")
SJ_ALPHA = SUBJECT.offset("alpha")
SJ_OMEGA = SUBJECT.offset("omega")
SJ_PHASE = SUBJECT.offset("phase")
SJ_LEAK = SUBJECT.offset("leak")
SJ_UI0 = SUBJECT.offset("u_intent")
SJ_ORAL = SUBJECT.offset("oral")
SJ_NSPEED = SUBJECT.offset("n_speed")
SJ_SPEEDK = SUBJECT.offset("speed_k")
SJ_SPEEDV = SUBJECT.offset("speed_v")
N_SUBJECT = SUBJECT.size


def subject_reaction_steps(subject: Subject, dt: float) -> int:
    """The reaction delay in physics steps of ``dt`` [s] (0 for a passive subject)."""
    return round(subject.reaction_delay / dt) if subject.is_reactive else 0


def pack_subject(subject: Subject, dt: float) -> np.ndarray:
    """The :data:`SUBJECT` vector of ``subject`` for the physics step ``dt`` [s]."""
    reactive = subject.is_reactive
    steps = subject.speed_steps
    pad = MAX_SPEED_STEPS - len(steps)
    return SUBJECT.pack(
        {
            "reactive": 1.0 if reactive else 0.0,
            "k_keep": subject.k_keep,
            "v_target": subject.v_target or 0.0,
            "react_steps": subject_reaction_steps(subject, dt),
            "f_perceive": subject.f_perceive,
            "f_follow": subject.f_follow,
            "k_stop": subject.k_stop,
            "db_max": subject.stiffening * subject.b_h if reactive else 0.0,
            "slowing": subject.slowing if reactive else 0.0,
            "osc_ref": subject.osc_ref,
            "osc_beta": 1.0 - math.exp(-dt / subject.osc_tau),
            "alpha": subject.gait_ratio,
            "omega": 2.0 * math.pi * subject.step_frequency,
            "phase": subject.gait_phase,
            "leak": 1.0 / subject.gait_leak,
            "u_intent": subject.u_intent,
            "oral": subject.oral_gain * dt,
            "n_speed": len(steps),  # from the first physics step t_k >= t_i (as b_h_steps)
            "speed_k": [math.ceil(t / dt - 1e-9) for t, _ in steps] + [0] * pad,
            "speed_v": [v for _, v in steps] + [0.0] * pad,
        }
    )


@inner
def reaction_steps(p, o):
    """Reaction delay [steps]; the caller's buffer has ``reaction_steps + 1`` rows of 2."""
    return int(p[o + SJ_REACT])


@inner
def perception_start(p, o):
    """The perception of a subject standing at t = 0: the state ``(mean ‖f̃‖, its variance,
    walking, oral correction)`` and the held cue ``(ê_x, ê_y, g, Δb, v_t)``."""
    return (0.0, 0.0, False, 0.0), (0.0, 0.0, 0.0, 0.0, p[o + SJ_VT])


@inner
def perceive(buf, k, fx, fy, vbx, vby, state, p, o):
    """One physics step ``k`` of the perception.

    Parameters
    ----------
    buf : array, shape (reaction_steps + 1, 2)
        The reaction-delay buffer of the felt planar force (filled with the force at k = 0:
        before t = 0 the subject felt the initial force, steadily).
    k : int
        Physics step (``t = k dt``).
    fx, fy : float
        Planar cable force on the human now [N].
    vbx, vby : float
        Planar body velocity now [m/s] (the oral feedback's speed).
    state : tuple
        From :func:`perception_start` or the previous call.
    p, o : array, int
        Parameters and the offset of the :data:`SUBJECT` block in ``p``.

    Returns
    -------
    state, cue, osc
        New state, the held cue ``(ê_x, ê_y, g, Δb, v_t)`` and the RMS of the felt force [N].
    """
    mean_f, var_f, walking, oral = state
    n = buf.shape[0]
    if k == 0:
        for q in range(n):
            buf[q, 0] = fx
            buf[q, 1] = fy
    w = k % n
    r = (k + 1) % n  # slot of step k − delay
    buf[w, 0] = fx
    buf[w, 1] = fy
    px, py = buf[r, 0], buf[r, 1]
    fn = math.sqrt(px * px + py * py)
    if k == 0:  # before t = 0 the subject felt the initial force, steadily
        mean_f = fn
    beta = p[o + SJ_OSCBETA]
    mean_f += beta * (fn - mean_f)
    var_f += beta * ((fn - mean_f) * (fn - mean_f) - var_f)
    osc = math.sqrt(max(var_f, 0.0))
    ox = min(1.0, osc / p[o + SJ_OSCREF])
    # stop/go decision with hysteresis: stop below f_perceive, walk again above f_follow
    if walking and fn < p[o + SJ_FPER]:
        walking = False
    elif not walking and fn > p[o + SJ_FFOL]:
        walking = True
    g = 1.0 if walking else 0.0
    # oral feedback on the average speed: integral action on the commanded speed
    v_bar = p[o + SJ_VT]
    for i in range(int(p[o + SJ_NSPEED])):  # the instructed speed changes (speed_steps)
        if k >= p[o + SJ_SPEEDK + i]:
            v_bar = p[o + SJ_SPEEDV + i]
    speed_b = math.sqrt(vbx * vbx + vby * vby)
    oral = min(max(oral + p[o + SJ_ORAL] * (v_bar - speed_b), -v_bar), v_bar)
    inv = 1.0 / max(fn, _TINY)
    cue = (
        px * inv,
        py * inv,
        g,
        p[o + SJ_DBMAX] * ox,
        (v_bar + oral) * (1.0 - p[o + SJ_SLOW] * ox),
    )
    return (mean_f, var_f, walking, oral), cue, osc


@inner
def gate_stop(g_prev, cue, p, o):
    """1.0 when the reactive subject's stop/go gate switched from walking (``g_prev``, the
    gate of the previous cue) to stopped in this step's ``cue``, else 0.0; always 0.0 for a
    passive subject (its perception runs, for the record, but no gate acts on its body, so it
    never stops at one): the ``gate_stops`` metric."""
    if p[o + SJ_REACTIVE] == 0.0:
        return 0.0
    return 1.0 if g_prev > 0.5 and cue[2] < 0.5 else 0.0


@inner
def subject_force(vx, vy, vz, cue, p, o):
    """``u_H`` [N] for the body velocity ``(vx, vy, vz)`` [m/s] and the held ``cue``."""
    ex, ey, g, db, vt = cue
    speed = math.sqrt(vx * vx + vy * vy)
    r = p[o + SJ_REACTIVE]
    keep = g * p[o + SJ_KKEEP] * (vt - speed)
    damp = (1.0 - g) * p[o + SJ_KSTOP] + db
    return (
        p[o + SJ_UI0] + r * (keep * ex - damp * vx),
        p[o + SJ_UI0 + 1] + r * (keep * ey - damp * vy),
        p[o + SJ_UI0 + 2] - r * damp * vz,
    )


@inner
def gait_rate(t, vx, vy, vz, dx, dy, dz, p, o):
    """``ḋ = α sin(2π f_step t + φ) v_B − d / τ_leak`` [m/s] at ``t`` [s] (the handle
    offset; ``v_H = v_B + ḋ``)."""
    sn = p[o + SJ_ALPHA] * math.sin(p[o + SJ_OMEGA] * t + p[o + SJ_PHASE])
    il = p[o + SJ_LEAK]
    return (sn * vx - il * dx, sn * vy - il * dy, sn * vz - il * dz)


PERCEPTION = Layout(
    "subject perception",
    [("mean_f", 1), ("var_f", 1), ("walking", 1), ("oral", 1), ("cue", 5), ("osc", 1)],
)
"""The perception held between calls of a compiled loop that stops and resumes (the SIL
plant): the state of :func:`perceive` (``walking`` stored as 0/1), the held cue and the RMS."""
PC_MEAN = PERCEPTION.offset("mean_f")
PC_VAR = PERCEPTION.offset("var_f")
PC_WALK = PERCEPTION.offset("walking")
PC_ORAL = PERCEPTION.offset("oral")
PC_CUE = PERCEPTION.offset("cue")
PC_OSC = PERCEPTION.offset("osc")
N_PERCEPTION = PERCEPTION.size


@inner
def load_perception(a):
    """The ``(state, cue)`` stored in ``a`` (:data:`PERCEPTION`)."""
    state = (a[PC_MEAN], a[PC_VAR], a[PC_WALK] != 0.0, a[PC_ORAL])
    cue = (a[PC_CUE], a[PC_CUE + 1], a[PC_CUE + 2], a[PC_CUE + 3], a[PC_CUE + 4])
    return state, cue


@inner
def store_perception(a, state, cue, osc):
    """Store ``state``, ``cue`` and ``osc`` in ``a`` (:data:`PERCEPTION`)."""
    a[PC_MEAN], a[PC_VAR], a[PC_ORAL] = state[0], state[1], state[3]
    a[PC_WALK] = 1.0 if state[2] else 0.0
    for i in range(5):
        a[PC_CUE + i] = cue[i]
    a[PC_OSC] = osc
