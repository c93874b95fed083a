"""Exact linear stability of the guidance loop: the ideal model, continuous and sampled.

The loop of :mod:`aeroguide.analysis.linearisation` (``ẋ = A x + B u_A``, ``u_A = K x``, state
``[p_H,xy, v_H,xy, p_R, v_R]``) linearised about one of two operating points
(:func:`operating_points`):

- ``"regulation"``: Theorem ``thm:stability`` / ``thm:stability:velFeedback``'s equilibrium
  (human at the goal, robot above it, ``eqn:regulation:pRRef``), ``∂γ/∂p_R = −K_H``;
- ``"saturated"``: the constant-velocity trajectory of Theorems ``thm:stability:posCtrlSat`` and
  ``thm:stability:posCtrlSat:Hvel`` in the frame that moves with it, at the scenario's initial
  distance to the goal (the goal distance d only enters the slow heading mode through
  ``γ_max/d``; it is frozen: the co-moving loop is linear time-invariant for fixed d).

Two models of the controller (:func:`ideal_loop`):

- ``"continuous"``: the paper's ODE, the closed loop ``A + B K``; stable iff its spectral
  abscissa ``max Re λ < 0``;
- ``"zoh"``: the ideal simulator with ``sim.control_mode = "zoh"``: the law sampled every
  control period T and held, the plant continuous. Lifted over one period exactly,
  ``x_{k+1} = (Φ + Γ K) x_k`` with ``[Φ Γ] = expm([[A, B], [0, 0]] T)``; stable iff the
  spectral radius ``< 1``.

**The translation mode.** On the saturated trajectory the loop does not care where it is along
the direction of motion d̂ (γ depends only on the direction to the goal): shifting every
position by d̂ is an eigenvector with eigenvalue 0 (continuous) or 1 (sampled). It is the
motion itself, not a mode of the co-moving frame, and is removed exactly: with Q an orthonormal
basis of the complement of that vector t, the quotient ``Qᵀ M Q`` has the other eigenvalues
(``M t = λ t`` makes M block triangular in the basis ``[t, Q]``). :func:`spectrum` does that.

**Heading and in-plane modes.** For gains that do not couple the axes the loop splits into the
vertical plane of the motion (the cable's inclination and the felt force) and the lateral
direction (the heading towards the goal, rate of order ``γ_max / (d (b_A + b_H))``). Every
eigenvalue is labelled by the share of its eigenvector that is lateral (:attr:`Spectrum.lateral`);
the felt force of a walk along the goal direction settles with the slowest *in-plane* mode.

Examples
--------
>>> from aeroguide import Scenario
>>> s = Scenario().with_updates({"controller.law": "gamma_h", "robot.b_a": 100.0})
>>> sp = spectrum_of([s], "continuous")
>>> bool(sp.stable[0]), round(float(sp.time_constant()[0]), 1)
(True, 26.0)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy  # its submodules load on first use: a command that needs none skips ~1 s

from aeroguide.analysis.linearisation import NX, LoopParams, jacobians
from aeroguide.params import Scenario

__all__ = [
    "IDEAL_AXES",
    "IDEAL_POSITIONS",
    "Spectrum",
    "ideal_loop",
    "motion_direction",
    "operating_points",
    "spectrum",
    "spectrum_of",
    "translation",
]

Point = Literal["saturated", "regulation"]
Model = Literal["continuous", "zoh"]

IDEAL_AXES = np.array([0, 1, 0, 1, 0, 1, 2, 0, 1, 2])
"""Axis (0 x, 1 y, 2 z) of each state of ``[p_H,xy, v_H,xy, p_R, v_R]``."""
IDEAL_POSITIONS = np.array([1, 0, 0, 0, 1, 0, 0, 0, 0, 0], dtype=bool)
"""Planar position x-components of the same state (the y-component is the next index)."""


def operating_points(p: LoopParams, point: Point = "saturated") -> tuple[np.ndarray, np.ndarray]:
    """States (m, 12) of the operating point and whether each exists.

    ``"saturated"``: :meth:`LoopParams.steady_points` (human at its initial position);
    ``"regulation"``: human at the goal, robot ``l̄_c + f_z/k_c`` above it, at rest.
    """
    if point == "saturated":
        return p.steady_points()
    if point != "regulation":
        raise ValueError(f"point must be 'saturated' or 'regulation', got {point!r}")
    m = len(p.k_c)
    x = np.zeros((m, 12))
    x[:, 0:2] = p.goal[:, :2]
    x[:, 6:8] = p.goal[:, :2]
    x[:, 8] = p.l_c + p.f_z / p.k_c
    return x, np.ones(m, dtype=bool)


def motion_direction(p: LoopParams, x: np.ndarray, point: Point) -> np.ndarray | None:
    """Unit planar direction d̂ (m, 2) of the motion on the saturated trajectory, else None."""
    if point != "saturated":
        return None
    d = p.goal[:, :2] - x[:, 6:8]
    n = np.hypot(d[:, 0], d[:, 1])
    return d / np.where(n > 0, n, 1.0)[:, None]


def ideal_loop(p: LoopParams, x: np.ndarray, model: Model, period: np.ndarray | float = 0.0):
    """Closed loop matrices (m, 10, 10) of the ideal model at states x (module notes).

    ``model="continuous"``: ``A + B K``; ``"zoh"``: the transition over one control
    ``period`` [s] (scalar or (m,)), ``Φ + Γ K``.
    """
    A, B, K = jacobians(p, x)
    if model == "continuous":
        return A + B @ K
    if model != "zoh":
        raise ValueError(f"model must be 'continuous' or 'zoh', got {model!r}")
    m = A.shape[0]
    T = np.broadcast_to(np.asarray(period, dtype=float), (m,))
    big = np.zeros((m, NX + 3, NX + 3))
    big[:, :NX, :NX] = A
    big[:, :NX, NX:] = B
    E = scipy.linalg.expm(big * T[:, None, None])
    return E[:, :NX, :NX] + E[:, :NX, NX:] @ K


@dataclass(frozen=True)
class Spectrum:
    """Eigenvalues of m linear loops (translation mode removed, module notes).

    Attributes
    ----------
    eigenvalues : complex array, shape (m, n)
        Continuous eigenvalues [1/s] or discrete multipliers per ``period``.
    lateral : array, shape (m, n)
        Share (0–1) of each eigenvector in the lateral direction (0 when there is none).
    discrete : bool
    period : array, shape (m,)
        Sampling period [s] (0 for continuous).
    """

    eigenvalues: np.ndarray
    lateral: np.ndarray
    discrete: bool
    period: np.ndarray

    @property
    def rates(self) -> np.ndarray:
        """Continuous-time rate ``Re λ`` [1/s] of every mode (``ln|μ| / T`` when sampled)."""
        if not self.discrete:
            return self.eigenvalues.real
        with np.errstate(divide="ignore"):
            return np.log(np.abs(self.eigenvalues)) / self.period[:, None]

    @property
    def abscissa(self) -> np.ndarray:
        """Spectral abscissa ``max Re λ`` [1/s] (continuous models)."""
        return self.eigenvalues.real.max(axis=1)

    @property
    def radius(self) -> np.ndarray:
        """Spectral radius ``max |μ|`` (sampled models)."""
        return np.abs(self.eigenvalues).max(axis=1)

    @property
    def stable(self) -> np.ndarray:
        """Exact asymptotic stability of the linear loop: abscissa < 0 or radius < 1."""
        return self.radius < 1.0 if self.discrete else self.abscissa < 0.0

    def slowest(self, in_plane: bool = True) -> np.ndarray:
        """Index (m,) of the mode with the largest rate (only in-plane modes if asked and any)."""
        r = self.rates.copy()
        if in_plane:
            lat = self.lateral > 0.5
            r = np.where(lat & ~lat.all(axis=1, keepdims=True), -np.inf, r)
        return np.argmax(r, axis=1)

    def time_constant(self, in_plane: bool = True) -> np.ndarray:
        """Dominant time constant ``−1 / rate`` [s] of the slowest (in-plane) mode; ``inf``
        when it does not decay."""
        i = self.slowest(in_plane)
        r = np.take_along_axis(self.rates, i[:, None], axis=1)[:, 0]
        with np.errstate(divide="ignore"):
            return np.where(r < 0, -1.0 / np.minimum(r, -1e-300), np.inf)

    def frequency(self, in_plane: bool = True) -> np.ndarray:
        """Angular frequency [rad/s] of that mode (0 for a real one)."""
        i = self.slowest(in_plane)
        lam = np.take_along_axis(self.eigenvalues, i[:, None], axis=1)[:, 0]
        if self.discrete:
            return np.abs(np.angle(lam)) / self.period
        return np.abs(lam.imag)


def translation(positions: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """The translation vector (m, n): every planar position (``positions`` (n,) marks its
    x-component, the y-component is the next state) shifted by d̂ (m, 2)."""
    t = np.zeros((direction.shape[0], positions.shape[0]))
    ix = np.flatnonzero(positions)
    t[:, ix] = direction[:, 0:1]
    t[:, ix + 1] = direction[:, 1:2]
    return t


def spectrum(
    M: np.ndarray,
    axes: np.ndarray,
    t: np.ndarray | None,
    direction: np.ndarray | None,
    discrete: bool,
    period: np.ndarray | float = 0.0,
    vectors: bool = True,
) -> Spectrum:
    """Eigen-analysis of closed loops ``M`` (m, n, n) with state axes ``axes`` (n,).

    With the motion ``direction`` d̂ (m, 2) and its translation vector ``t`` (m, n)
    (:func:`translation`), the translation is removed (module notes) and the lateral share of
    every mode computed; ``direction=None``: nothing is removed, no mode is lateral.
    ``vectors=False`` skips the eigenvectors (about 3× faster; every lateral share is then 0,
    so :meth:`Spectrum.time_constant` is over all modes): enough for :attr:`Spectrum.stable`.
    """
    m = M.shape[0]
    T = np.broadcast_to(np.asarray(period, dtype=float), (m,)).copy()
    if direction is None or t is None:
        lam = np.linalg.eigvals(M)
        return Spectrum(lam, np.zeros(lam.shape), discrete, T)
    q, _ = np.linalg.qr(t[:, :, None], mode="complete")
    Q = q[:, :, 1:]
    Mq = np.swapaxes(Q, 1, 2) @ M @ Q
    if not vectors:
        lam = np.linalg.eigvals(Mq)
        return Spectrum(lam, np.zeros(lam.shape), discrete, T)
    lam, vec = np.linalg.eig(Mq)
    v = Q @ vec  # eigenvectors in the original coordinates (modulo t)
    xs = np.flatnonzero(axes == 0)
    ys = np.flatnonzero(axes == 1)
    if len(xs) != len(ys) or np.any(ys != xs + 1):
        raise ValueError("every planar x-state must be followed by its y-state")
    hx, hy = -direction[:, 1:2, None], direction[:, 0:1, None]
    lat = hx * v[:, xs, :] + hy * v[:, ys, :]
    tot = np.sum(np.abs(v) ** 2, axis=1)
    share = np.sum(np.abs(lat) ** 2, axis=1) / np.where(tot > 0, tot, 1.0)
    return Spectrum(lam, share, discrete, T)


def spectrum_of(
    scenarios: Sequence[Scenario], model: Model = "continuous", point: Point = "saturated"
) -> Spectrum:
    """:func:`spectrum` of the ideal loop of each scenario (``"zoh"`` at its control period).

    Raises
    ------
    ValueError
        If a scenario has no such operating point (slack cable, no direction to the goal).
    """
    p = LoopParams.of(scenarios)
    x, ok = operating_points(p, point)
    if not ok.all():
        raise ValueError(f"no {point} operating point for scenarios {np.flatnonzero(~ok)}")
    period = np.array([s.sim.control_period for s in scenarios])
    M = ideal_loop(p, x, model, period)
    d = motion_direction(p, x, point)
    t = None if d is None else translation(IDEAL_POSITIONS, d)
    return spectrum(M, IDEAL_AXES, t, d, model == "zoh", period)
