"""The guidance loop linearised about a state, for many scenarios at once.

``eqn:closedLoopSystemDyn`` (``eqn:humanModel``, ``eqn:cableForce``, ``eqn:admittance``) with
the law ``eqn:controller`` or ``eqn:controllerVelFeedback``, ideal model, the cable taut. The
state is ``[p_H,xy, v_H,xy, p_R, v_R]`` (10): the human's vertical position and velocity are
constant (ground constraint) and would only add two zero eigenvalues. With ``l = p_R − p_H``,
``L = ‖l‖`` and ``ê = l / L`` the taut cable has the stiffness
``∂f_c/∂l = k_c [(1 − l̄_c/L) I + (l̄_c/L) ê êᵀ]`` (at a slack point the just-taut value
``L = l̄_c``). The saturated law has ``∂γ_xy/∂p_R,xy = −(γ_max/d)(I − d̂ d̂ᵀ)`` at planar goal
distance d (``−k_H I`` when not saturated); Γ_H adds ``∂u_A/∂v_H = B_A``. The plant is
``ẋ = A x + B u_A``, the law ``u_A = K x``, the closed loop ``A + B K``. Used by
:mod:`aeroguide.analysis.step_size`; checked against central differences of the compiled
:func:`aeroguide.model.rhs` and :func:`aeroguide.control.guidance.guidance` in the tests.

Examples
--------
>>> from aeroguide.params import Scenario
>>> A, B, K = linearise(Scenario())
>>> A.shape, B.shape, K.shape
((10, 10), (10, 3), (3, 10))
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from aeroguide.analysis.theory import v_h_weight
from aeroguide.params import Scenario

__all__ = ["NX", "LoopParams", "jacobians", "linearise"]

NX = 10
"""Size of the reduced state ``[p_H,xy, v_H,xy, p_R, v_R]``."""
PH, VH, PR, VR = slice(0, 2), slice(2, 4), slice(4, 7), slice(7, 10)


@dataclass(frozen=True)
class LoopParams:
    """Parameters of m scenarios as stacked arrays (SI), for :func:`jacobians`."""

    m_h: np.ndarray
    B_H: np.ndarray
    M_inv: np.ndarray
    B_A: np.ndarray
    k_c: np.ndarray
    l_c: np.ndarray
    k_h: np.ndarray
    g_max: np.ndarray
    w: np.ndarray
    f_z: np.ndarray
    goal: np.ndarray
    x0: np.ndarray

    @classmethod
    def of(cls, scenarios: Sequence[Scenario]) -> LoopParams:
        s = scenarios
        return cls(
            m_h=np.array([x.human.m_h for x in s]),
            B_H=np.array([x.human.B_H for x in s]),
            M_inv=np.linalg.inv(np.array([x.robot.M_A for x in s])),
            B_A=np.array([x.robot.B_A for x in s]),
            k_c=np.array([x.cable.k_c for x in s]),
            l_c=np.array([x.cable.l_c for x in s]),
            k_h=np.array([x.controller.k_h for x in s]),
            g_max=np.array([x.controller.gamma_max for x in s]),
            w=np.array([v_h_weight(x) for x in s]),
            f_z=np.array([x.controller.f_z for x in s]),
            goal=np.array([x.reference.goals[0] for x in s]),
            x0=np.array([x.initial_state() for x in s]),
        )

    def steady_points(self) -> tuple[np.ndarray, np.ndarray]:
        """States on the saturated trajectory (human at its initial position), shape (m, 12),
        and whether each exists (a taut steady cable, a defined direction to the goal)."""
        d = self.goal[:, :2] - self.x0[:, 0:2]
        n = np.hypot(d[:, 0], d[:, 1])
        ok = n > 0
        g_xy = self.g_max[:, None] * d / np.where(ok, n, 1.0)[:, None]
        a = self.B_H[:, :2, :2] + (1.0 - self.w)[:, None, None] * self.B_A[:, :2, :2]
        v = np.zeros((len(n), 3))
        v[:, :2] = np.linalg.solve(a, g_xy[..., None])[..., 0]
        gamma = np.concatenate([g_xy, self.f_z[:, None]], axis=1)
        f_c = gamma - (1.0 - self.w)[:, None] * np.einsum("mij,mj->mi", self.B_A, v)
        ten = np.linalg.norm(f_c, axis=1)
        ok &= ten > 0
        length = self.l_c + ten / self.k_c
        cable = f_c * (length / np.where(ten > 0, ten, 1.0))[:, None]
        p_h = self.x0[:, 0:3]
        return np.concatenate([p_h, v, p_h + cable, v], axis=1), ok


def jacobians(p: LoopParams, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Plant ``A`` (m, 10, 10), input ``B`` (m, 10, 3) and law ``K`` (m, 3, 10) at states x."""
    m = x.shape[0]
    lvec = x[:, 6:9] - x[:, 0:3]
    length = np.linalg.norm(lvec, axis=1)
    e = np.where(length[:, None] > 0, lvec / np.where(length > 0, length, 1.0)[:, None], 0.0)
    e[length == 0, 2] = 1.0
    eff = np.maximum(length, p.l_c)  # taut; just taut where slack
    ratio = (p.l_c / eff)[:, None, None]
    kc = p.k_c[:, None, None] * ((1.0 - ratio) * np.eye(3) + ratio * np.einsum("mi,mj->mij", e, e))
    A = np.zeros((m, NX, NX))
    i2 = np.eye(2)
    A[:, PH, VH] = i2
    A[:, VH, PH] = -kc[:, :2, :2] / p.m_h[:, None, None]
    A[:, VH, VH] = -p.B_H[:, :2, :2] / p.m_h[:, None, None]
    A[:, VH, PR] = kc[:, :2, :] / p.m_h[:, None, None]
    A[:, PR, VR] = np.eye(3)
    A[:, VR, PH] = p.M_inv @ kc[:, :, :2]
    A[:, VR, PR] = -(p.M_inv @ kc)
    A[:, VR, VR] = -(p.M_inv @ p.B_A)
    B = np.zeros((m, NX, 3))
    B[:, VR, :] = p.M_inv
    d = p.goal[:, :2] - x[:, 6:8]
    dist = np.hypot(d[:, 0], d[:, 1])
    sat = p.k_h * dist > p.g_max
    dh = d / np.where(dist > 0, dist, 1.0)[:, None]
    g_sat = -(p.g_max / np.where(dist > 0, dist, 1.0))[:, None, None] * (
        i2 - np.einsum("mi,mj->mij", dh, dh)
    )
    K = np.zeros((m, 3, NX))
    K[:, :2, 4:6] = np.where(sat[:, None, None], g_sat, -p.k_h[:, None, None] * i2)
    K[:, :, VH] = p.w[:, None, None] * p.B_A[:, :, :2]
    return A, B, K


def linearise(scenario: Scenario, x: np.ndarray | None = None):
    """The linearised loop ``(A, B, K)`` at state ``x`` (default: the initial state).

    State order ``[p_H,xy, v_H,xy, p_R, v_R]`` (10), input u_A (3); the closed loop is
    ``A + B K`` (module notes).
    """
    p = LoopParams.of([scenario])
    x = p.x0 if x is None else np.asarray(x, dtype=float).reshape(1, 12)
    A, B, K = jacobians(p, x)
    return A[0], B[0], K[0]
