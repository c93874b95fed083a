"""The reactive subject in the exact lifted node loop (issue 10, item 6).

:mod:`aeroguide.analysis.node_loop` lifts the guidance node's sampled loop with a passive
mass–damper human. A *reactive* subject (:class:`aeroguide.realism.Subject` with
``v_target``; :mod:`aeroguide.realism.subject_model`) adds, linearised about its steady walk
(walking, ``g = 1``; no oscillation, ``o = 0``; the oral correction inside its clamp):

- **the operating point** (:func:`walk_points`): with oral feedback the walk is at the
  instructed speed, ``v* = v̄_H d̂`` (the integral makes it so), the push ``u_H* = b_H v* − f*``
  along the felt force ``f* = γ − (1 − w) B_A v*`` (``eqn:cableForce_posCtrlSat``), held by the
  commanded-speed correction ``c* = (u_H*·ê*)/k_keep``; without oral feedback ``c = 0`` and
  ``(b_H + k_keep + (1 − w) b_A) v* = ‖γ‖ + k_keep v̄_H``. It exists when the felt force points
  forward and exceeds the stop threshold ``f_perceive`` and ``|c*| < v̄_H``;
- **speed keeping** ``k_keep (v_t − ‖v_B‖) ê``: ``−k_keep ê* d̂ᵀ δv_B`` on the body's own
  velocity (continuous, no delay), ``k_keep ê* δc`` and ``K* δê`` with ``K* = k_keep (v_t* −
  v*)`` and ``δê = (I − ê*ê*ᵀ) δf̃ / ‖f*‖``: the rotation of the **delayed** felt force;
- **oral feedback**: one state, ``c_k = c_{k−1} − dt k_oral d̂ᵀ δv_B,k`` per physics step;
- **reaction delay** of ``D`` physics steps (:func:`reaction_steps`): an exact delay line of
  ``D + 1`` planar force samples, one per physics step, as the subject's buffer
  (``f̃_k = f_{k−D}``; the sample at a control tick is the force before the set-point
  changes, as :mod:`aeroguide.sim.realistic_kernel` perceives it).

The cue ``(ê, v_t)`` is held over each physics step, so the interval map of the node loop is
the product of ``N`` exact physics-step maps ``S`` (``expm`` of the plant with the held cue as
input, then the buffer shift): :meth:`ReactiveSubjects.interval_maps`. The node loop's
states gain ``[c, f_k, …, f_{k−D}]`` (:func:`aeroguide.analysis.node_loop.node_loop` with
``subjects=``).

Not linear, so not in the model: the stop/go gate (a threshold: it acts when ‖f̃‖ crosses
``f_perceive``), the oscillation detector (``σ_f`` is the RMS of the felt force: positively
homogeneous of degree one in a perturbation, not differentiable at zero — its stiffening and
slowing are off in the linear checks, ``stiffening = slowing = 0``), the clamp of ``c``, and
the gait ripple (a periodic forcing, not a stability matter).

Examples
--------
>>> from aeroguide import Scenario
>>> from aeroguide.realism import Realism, Subject
>>> s = Scenario().with_updates({"sim.dt": 0.00125, "sim.control_dt": 0.01, "robot.b_a": 13.0})
>>> sub = Subject(m_h=75.0, b_h=30.0, v_target=0.1, reaction_delay=0.01)
>>> from aeroguide.analysis.node_loop import node_spectrum
>>> sp = node_spectrum([s], Realism(), subjects=[sub], vectors=False)
>>> bool(sp.stable[0]), sp.eigenvalues.shape  # 54 node states + c + 9 force samples of 2
(True, (1, 73))
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from aeroguide.analysis.linearisation import LoopParams
from aeroguide.params import Scenario

__all__ = ["ReactiveSubjects", "reaction_steps", "reactive_subjects", "walk_points"]

NW = 19
"""Size of node_loop's interval state (the subject's states follow it)."""
_VH = slice(2, 4)


def walk_points(p: LoopParams, v_bar, k_keep, oral, f_perceive):
    """The steady walk of a reactive subject (module notes).

    Parameters
    ----------
    p : LoopParams
        The scenarios with the subjects' m_H and b_H.
    v_bar, k_keep, f_perceive : arrays (m,)
        Instructed speed [m/s], speed-keeping gain [kg/s], stop threshold [N].
    oral : bool
        Whether the subjects correct their pace by oral feedback (then ``v* = v̄_H``).

    Returns
    -------
    x : array (m, 12)
        The state on the walk (human at its initial position).
    ok : bool array (m,)
    push : array (m,)
        ``K* = k_keep (v_t* − v*)`` [N], the steady push along the felt force.
    felt : array (m,)
        ``‖f*_xy‖`` [N].
    why : list of str
        Why there is no walking point ("" where there is).
    """
    m = len(p.k_c)
    d = p.goal[:, :2] - p.x0[:, 0:2]
    n = np.hypot(d[:, 0], d[:, 1])
    dh = d / np.where(n > 0, n, 1.0)[:, None]
    g_xy = p.g_max[:, None] * dh
    b_h = p.B_H[:, 0, 0]
    b_a = p.B_A[:, 0, 0]
    cross = (1.0 - p.w) * b_a
    if oral:
        speed = np.asarray(v_bar, float).copy()
    else:
        speed = (p.g_max + k_keep * v_bar) / (b_h + k_keep + cross)
    v = np.zeros((m, 3))
    v[:, :2] = speed[:, None] * dh
    gamma = np.concatenate([g_xy, p.f_z[:, None]], axis=1)
    f_c = gamma - (1.0 - p.w)[:, None] * np.einsum("mij,mj->mi", p.B_A, v)
    felt = np.einsum("mi,mi->m", f_c[:, :2], dh)  # along d̂ (f* ∥ d̂ for isotropic B_A)
    push = b_h * speed - felt  # u_H* along d̂; ê* = d̂ where felt > 0
    c = push / k_keep if oral else np.zeros(m)
    ten = np.linalg.norm(f_c, axis=1)
    why = []
    for j in range(m):
        if n[j] == 0:
            why.append("no direction to the goal")
        elif felt[j] <= f_perceive[j]:
            why.append(
                f"the steady felt planar force {felt[j]:.3g} N is not above the stop threshold "
                f"f_perceive = {f_perceive[j]:.3g} N: the subject stops (force level, no walk)"
            )
        elif oral and abs(c[j]) >= v_bar[j]:
            why.append(f"the oral correction c* = {c[j]:.3g} m/s is at its clamp ±v̄_H")
        else:
            why.append("")
    ok = np.array([w == "" for w in why]) & (ten > 0)
    length = p.l_c + ten / p.k_c
    cable = f_c * (length / np.where(ten > 0, ten, 1.0))[:, None]
    p_h = p.x0[:, 0:3]
    x = np.concatenate([p_h, v, p_h + cable, v], axis=1)
    return x, ok, push, np.abs(felt), why


@dataclass(frozen=True)
class ReactiveSubjects:
    """The reactive subjects of m scenarios as arrays (module notes)."""

    v_bar: np.ndarray  # instructed speed [m/s]
    k_keep: np.ndarray  # speed-keeping gain [kg/s]
    k_oral: np.ndarray  # oral integral gain [1/s]
    delay: np.ndarray  # reaction delay [physics steps] (int)
    f_perceive: np.ndarray  # stop threshold [N]
    oral: bool

    @property
    def size(self) -> int:
        """Number of subject states ``[c, f_k, …, f_{k−D_max}]``."""
        return int(self.oral) + 2 * (int(self.delay.max()) + 1)

    @property
    def axes(self) -> list[int]:
        """Axis of each subject state (2: not planar; the force samples: x, y pairs)."""
        return [2] * int(self.oral) + [0, 1] * (int(self.delay.max()) + 1)

    def points(self, p: LoopParams):
        """:func:`walk_points` of these subjects."""
        return walk_points(p, self.v_bar, self.k_keep, self.oral, self.f_perceive)

    def interval_maps(self, F, p, x, kc, rp, dt: float, n: int) -> list[np.ndarray]:
        """The maps ``E_j`` (m, 19 + size, 19 + size) over ``j = 0..n`` physics steps.

        ``F`` (m, 19, 19) is node_loop's interval dynamics with the passive human, ``kc``
        (m, 3, 3) the cable stiffness ``∂f_c/∂l``, ``rp`` the slice of the robot position in
        the interval state.
        """
        m = F.shape[0]
        _, _, push, felt, _ = self.points(p)
        d = p.goal[:, :2] - p.x0[:, 0:2]
        dh = d / np.hypot(d[:, 0], d[:, 1])[:, None]
        dd = np.einsum("mi,mj->mij", dh, dh)
        mh = p.m_h[:, None, None]
        Fs = F.copy()
        Fs[:, _VH, _VH] -= self.k_keep[:, None, None] * dd / mh  # −k_keep ê* d̂ᵀ δv_B
        Bu = np.zeros((m, NW, 3))  # input: the delayed felt force δf̃ (2) and δc
        Bu[:, _VH, 0:2] = (push / felt)[:, None, None] * (np.eye(2) - dd) / mh
        Bu[:, _VH, 2] = (self.k_keep / p.m_h)[:, None] * dh
        big = np.zeros((m, NW + 3, NW + 3))
        big[:, :NW, :NW] = Fs
        big[:, :NW, NW:] = Bu
        ex = scipy.linalg.expm(big * dt)
        E1, G1 = ex[:, :NW, :NW], ex[:, :NW, NW:]
        nc, nb = int(self.oral), int(self.delay.max()) + 1
        nw = NW + nc + 2 * nb
        b0 = NW + nc  # the newest force sample
        # the held cue's input u = [f̃ = f_{k−D}, c_k] as rows over ω = [w, c_{k−1}, buffer]
        u = np.zeros((m, 3, nw))
        for j in range(m):
            s = b0 + 2 * int(self.delay[j])
            u[j, 0:2, s : s + 2] = np.eye(2)
        if self.oral:
            u[:, 2, NW] = 1.0
            u[:, 2, _VH] = -dt * self.k_oral[:, None] * dh
        S = np.zeros((m, nw, nw))
        S[:, :NW, :NW] = E1
        S[:, :NW] += G1[:, :, : 2 + nc] @ u[:, : 2 + nc]
        if self.oral:
            S[:, NW] = u[:, 2]
        Cf = np.zeros((m, 2, NW))  # planar force on the human, eqn:cableForce
        Cf[:, :, rp] = kc[:, 0:2, :]
        Cf[:, :, 0:2] -= kc[:, 0:2, 0:2]
        S[:, b0 : b0 + 2] = Cf @ S[:, :NW]  # the newest sample, after the step
        S[:, b0 + 2 : nw, b0 : nw - 2] = np.eye(2 * nb - 2)  # the shift
        # E_{j+1} = S E_j: only S's first b0 + 2 rows are full, the rest is the buffer shift
        top = np.ascontiguousarray(S[:, : b0 + 2])
        E = [np.broadcast_to(np.eye(nw), (m, nw, nw)), S]
        for _ in range(n - 1):
            nxt = np.empty_like(S)
            nxt[:, : b0 + 2] = top @ E[-1]
            nxt[:, b0 + 2 :] = E[-1][:, b0 : nw - 2]
            E.append(nxt)
        return E[: n + 1]


def reaction_steps(subject: Any, dt: float) -> int:
    """The reactive ``subject``'s reaction delay in physics steps of ``dt`` [s], rounded to the
    nearest as the simulators do (:func:`aeroguide.realism.subject_model.
    subject_reaction_steps`, a tier this package does not import)."""
    return round(subject.reaction_delay / dt)


def reactive_subjects(
    scenarios: Sequence[Scenario], subjects: Sequence[Any], dt: float
) -> tuple[list[Scenario], ReactiveSubjects]:
    """The scenarios with the subjects' m_H and b_H (as the realistic simulator runs them) and
    the subjects as arrays for the physics step ``dt`` [s].

    Raises
    ------
    ValueError
        A passive subject, a count that does not match, or subjects that differ in whether they
        take oral feedback.
    """
    subjects = list(subjects)
    if len(subjects) != len(scenarios):
        raise ValueError(f"{len(subjects)} subjects for {len(scenarios)} scenarios")
    if not all(s.is_reactive for s in subjects):
        raise ValueError("subjects: every subject must be reactive (v_target given)")
    oral = {s.oral_gain > 0 for s in subjects}
    if len(oral) != 1:
        raise ValueError("subjects: all or none must take oral feedback (tau_oral)")
    sc = [
        s.with_updates({"human.m_h": u.m_h, "human.b_h": u.b_h})
        for s, u in zip(scenarios, subjects, strict=True)
    ]
    return sc, ReactiveSubjects(
        v_bar=np.array([s.v_target for s in subjects], float),
        k_keep=np.array([s.k_keep for s in subjects], float),
        k_oral=np.array([s.oral_gain for s in subjects], float),
        delay=np.array([reaction_steps(s, dt) for s in subjects], int),
        f_perceive=np.array([s.f_perceive for s in subjects], float),
        oral=oral.pop(),
    )
