"""The sampled loop the controller really is, lifted exactly over one control period.

The guidance node (:func:`aeroguide.runtime.step.node_step`) with the realistic sensors,
velocity estimator and vehicle tracking (:class:`aeroguide.realism.Realism`), as the realistic
simulator runs it (:mod:`aeroguide.sim.realistic_kernel`), linearised about an operating
point of :mod:`aeroguide.analysis.linear_loop` (cable taut, no output limit active, passive
mass–damper human). Per control tick ``t_k`` (period ``T = N dt``, ``dt`` the physics step):

1. **Plant between ticks** (exact, ``expm``): human ``p_H,xy, v_H,xy`` (``eqn:humanModel``
   with the linearised cable ``eqn:cableForce``), vehicle ``p_V, v_V`` under the tracking
   model (:mod:`aeroguide.realism.tracking`, ``a_V = k_v(v_tg + k_p(p_tg − p_V) − v_V)``), and
   the vehicle's target, the node's set-point extrapolated ``p + vτ + aτ²/2`` (three states
   ``q_p, q_v, q_a`` with ``q̇_p = q_v, q̇_v = q_a``). With ideal tracking the robot *is* the
   target (the vehicle states are unused and zeroed).
2. **Sensors** (sample and hold, latency): the newest sample of a sensor of period ``P`` and
   latency ``Lt`` (in physics steps, ``P`` dividing ``N``) available at a tick was taken
   ``d = Lt + (−Lt mod P)`` steps before it, i.e. at sub-step ``N − (d mod N)`` of the interval
   ``⌊d/N⌋`` periods back: a tap on the exact interval map, through a delay line of
   ``⌊d/N⌋`` tick registers when it is older than one period. The estimator gets every handle
   sample of the period (``N/P`` of them, oldest first).
3. **Estimator**: its own linear filter from handle positions to velocity (the ``(b, a)`` of
   :mod:`aeroguide.estimation`: the Savitzky–Golay FIR, the low-passed finite difference, the
   Kalman filter at its steady-state gain) as a state-space realisation per planar axis;
   ``"measured"``: the true handle velocity at the tick (the node's ``measured`` source).
4. **Node step**: the reference ``(p_ref, v_ref)`` advanced over the period by one RK4 step
   with the force and u_A held since the previous tick (the exact linear RK4 map
   ``P₄(GT) x + T Q₃(GT) H e``, :mod:`aeroguide.runtime.admittance`); the newest wrench held;
   the law on the newest odometry position and the estimate (``∂u_A/∂p_R``, ``∂u_A/∂v_H`` of
   :func:`aeroguide.analysis.linearisation.jacobians`); the set-point
   ``(p_ref, v_ref, M_A⁻¹(−B_A v_ref − f_c + u_A))``.

The tick-to-tick map ``z_{k+1} = M z_k`` is exact for this linear system; the loop is stable
iff its spectral radius is < 1 (:func:`aeroguide.analysis.linear_loop.spectrum`). The human's
reaction delay (:attr:`aeroguide.realism.Subject.reaction_delay`) acts only on a *reactive*
subject's cue (speed keeping, stop/go): the passive mass–damper of the paper responds to the
cable physically, without delay, and that is the human of this model, unless ``subjects`` are
given: then the reactive subject's speed keeping, oral feedback and reaction delay are states
of the loop (:mod:`aeroguide.analysis.subject_loop`).

Examples
--------
>>> from aeroguide import Scenario
>>> from aeroguide.realism import Realism
>>> s = Scenario().with_updates({"sim.dt": 0.00125, "sim.control_dt": 0.01})
>>> sp = node_spectrum([s], Realism())
>>> bool(sp.stable[0]), sp.eigenvalues.shape
(True, (1, 54))
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy  # its submodules load on first use: a command that needs none skips ~1 s

from aeroguide.analysis.linear_loop import Point, Spectrum, motion_direction, operating_points
from aeroguide.analysis.linear_loop import spectrum as _spectrum
from aeroguide.analysis.linearisation import LoopParams, jacobians
from aeroguide.analysis.matrix_exp import expm_stack
from aeroguide.params import Scenario

__all__ = ["NodeLoop", "Timing", "estimator_filter", "node_loop", "node_spectrum", "timing"]

CHUNK = 1024
"""Scenarios per chunk of :func:`node_spectrum`."""
NW = 19
"""Interval state ``[p_H,xy, v_H,xy, p_V, v_V, q_p, q_v, q_a]``."""


@dataclass(frozen=True)
class Timing:
    """Physics step, steps per control period and the sample lags of each sensor [steps]."""

    dt: float
    n: int
    d_force: int
    d_odometry: int
    handle: tuple[int, ...]  # lags of the handle samples ingested per tick, oldest first
    handle_period: int

    @property
    def period(self) -> float:
        """Control period [s]."""
        return self.n * self.dt


def _steps(name: str, seconds: float, dt: float) -> int:
    k = round(seconds / dt)
    if abs(seconds / dt - k) > 1e-6 * max(1.0, k):
        raise ValueError(
            f"{name} = {seconds!r} s must be a whole number of sim.dt = {dt!r} s "
            "(the paper's 800 Hz and 100 Hz sensors need e.g. sim.dt = 0.00125)"
        )
    return k


def timing(scenario: Scenario, realism: Any) -> Timing:
    """Sensor lags of ``realism`` on the scenario's grid (module notes, item 2).

    Raises
    ------
    ValueError
        When a sensor period or latency is not a whole number of ``sim.dt``, or a sensor period
        does not divide the control period (the lifted map would span several periods).
    """
    dt, n = scenario.sim.dt, scenario.sim.substeps
    sen = realism.sensing

    def lag(name, rate, latency):
        if sen.is_ideal:
            return 1, 0
        per, lat = (
            _steps(f"realism.sensing.{name} period", 1.0 / rate, dt),
            _steps(f"realism.sensing.{name}.latency", latency, dt),
        )
        if per < 1 or n % per:
            raise ValueError(
                f"realism.sensing.{name}: period {per} steps must divide the control period "
                f"{n} steps (sim.control_dt / sim.dt) for the linear analysis"
            )
        return per, lat + (-lat) % per

    _, d_f = lag("force", sen.force.rate, sen.force.latency)
    _, d_o = lag("robot", sen.robot.rate, sen.robot.latency)
    p_h, d_h = lag("handle", sen.handle.rate, sen.handle.latency)
    handle = tuple(d_h + r * p_h for r in range(n // p_h - 1, -1, -1))
    return Timing(dt, n, d_f, d_o, handle, p_h)


def estimator_filter(scenario: Scenario, realism: Any, sample_dt: float):
    """State space ``(A, B, C, D)`` of the velocity estimator per axis, handle position
    samples → velocity [1/s], or ``None`` for ``"measured"`` (module notes, item 3)."""
    return _filter(realism.estimator, realism.kalman_r_default, float(sample_dt))


@functools.lru_cache(maxsize=16)
def _filter(spec: Any, r_default: float, sample_dt: float):
    """:func:`estimator_filter` of a (frozen, hashable) estimator spec, cached: building a
    Savitzky–Golay estimator costs ~0.3 s, and a map builds its loops in chunks."""
    obj = spec.estimator(sample_dt, r_default=r_default)
    if obj is None:
        return None
    if hasattr(obj, "coefficients"):  # Savitzky–Golay FIR, oldest sample first
        b, a = np.asarray(obj.coefficients)[::-1], np.array([1.0])
    else:
        b, a = obj.transfer_function()
    k = max(len(b), len(a))
    b = np.pad(np.asarray(b, float), (0, k - len(b)))
    a = np.pad(np.asarray(a, float), (0, k - len(a)))
    return scipy.signal.tf2ss(b, a)


@dataclass(frozen=True)
class NodeLoop:
    """The lifted tick map of m scenarios (shape (m, n, n)) and what :func:`spectrum` needs."""

    M: np.ndarray
    axes: np.ndarray
    translation: np.ndarray | None
    direction: np.ndarray | None
    period: float

    def spectrum(self, vectors: bool = True) -> Spectrum:
        """Eigenvalues per control period, the translation mode removed (``vectors``: as
        :func:`aeroguide.analysis.linear_loop.spectrum`)."""
        t, d = self.translation, self.direction
        return _spectrum(self.M, self.axes, t, d, True, self.period, vectors)


class _Z:
    """Layout of the tick state z: named blocks, their axes and translation entries."""

    def __init__(self) -> None:
        self.blocks: dict[str, slice] = {}
        self.axes: list[int] = []
        self.shift: list[int] = []  # 1: a planar position component (x or y), 0: not

    def add(self, name: str, axes: Sequence[int], shift: Sequence[int]) -> None:
        i = len(self.axes)
        self.blocks[name] = slice(i, i + len(axes))
        self.axes += list(axes)
        self.shift += list(shift)


def node_loop(
    scenarios: Sequence[Scenario],
    realism: Any,
    point: Point = "saturated",
    subjects: Sequence[Any] | None = None,
) -> NodeLoop:
    """The lifted tick map of the node loop of each scenario (module notes).

    ``subjects``: one reactive :class:`aeroguide.realism.Subject` per scenario, linearised
    about its steady walk with its speed keeping, oral feedback and reaction delay as states
    (:mod:`aeroguide.analysis.subject_loop`; saturated point only); ``None``: the passive human.

    ``realism`` is an :class:`aeroguide.realism.Realism` (the same tier as this package: taken,
    not imported). All scenarios share ``sim.dt``, ``sim.control_dt`` and ``realism``; the physical
    parameters (b_A, b_H, m_H, k_c, gains, law) may differ: one vectorised pass.

    Raises
    ------
    ValueError
        Different time grids, a sensor timing that does not fit the grid (:func:`timing`) or no
        operating point.
    """
    tm = timing(scenarios[0], realism)
    if any((s.sim.dt, s.sim.substeps) != (tm.dt, tm.n) for s in scenarios):
        raise ValueError("node_loop: every scenario must have the same sim.dt and sim.control_dt")
    sub = None
    if subjects is not None:  # the reactive subject's states (aeroguide.analysis.subject_loop)
        from aeroguide.analysis.subject_loop import reactive_subjects

        if point != "saturated":
            raise ValueError("node_loop: a reactive subject walks: point must be 'saturated'")
        scenarios, sub = reactive_subjects(scenarios, subjects, tm.dt)
    p = LoopParams.of(scenarios)
    x, ok = operating_points(p, point) if sub is None else sub.points(p)[:2]
    if not ok.all():
        why = "" if sub is None else ": " + "; ".join(w for w in sub.points(p)[4] if w)
        raise ValueError(f"no {point} operating point for scenarios {np.flatnonzero(~ok)}{why}")
    m = x.shape[0]
    A, _, K = jacobians(p, x)
    kc = -np.linalg.solve(p.M_inv, A[:, 7:10, 4:7])  # ∂f_c/∂p_R, eqn:cableForce
    ideal_trk = realism.tracking.is_ideal
    rp = slice(10, 13) if ideal_trk else slice(4, 7)
    i3, i2 = np.eye(3), np.eye(2)

    # 1. interval dynamics F (m, 19, 19), exact map E_j = expm(F j dt)
    F = np.zeros((m, NW, NW))
    F[:, 0:2, 2:4] = i2
    F[:, 2:4, 0:4] = A[:, 2:4, 0:4]
    F[:, 2:4, rp] += A[:, 2:4, 4:7]
    if not ideal_trk:
        kp, kv = realism.tracking.k_p, realism.tracking.k_v
        F[:, 4:7, 7:10] = i3
        F[:, 7:10, 13:16] = kv * i3
        F[:, 7:10, 10:13] = kv * kp * i3
        F[:, 7:10, 4:7] = -kv * kp * i3
        F[:, 7:10, 7:10] = -kv * i3
    F[:, 10:13, 13:16] = i3
    F[:, 13:16, 16:19] = i3
    # one stacked expm of every scenario's F (aeroguide.analysis.matrix_exp)
    E1 = expm_stack(F * tm.dt)
    E = [np.broadcast_to(np.eye(NW), E1.shape)]
    for _ in range(tm.n):
        E.append(E[-1] @ E1)
    if sub is not None:
        E = sub.interval_maps(F, p, x, kc, rp, tm.dt, tm.n)
    nw = E[0].shape[-1]

    # output maps over w
    C_f = np.zeros((m, 3, nw))
    C_f[:, :, rp] = kc
    C_f[:, :, 0:2] = -kc[:, :, 0:2]
    C_h = np.zeros((m, 2, nw))
    C_h[:, :, 0:2] = i2
    C_o = np.zeros((m, 3, nw))
    C_o[:, :, rp] = i3

    # 2. layout of z
    flt = estimator_filter(scenarios[0], realism, tm.handle_period * tm.dt)
    z = _Z()
    z.add("c", [0, 1, 0, 1, 0, 1, 2, 0, 1, 2], [1, 1, 0, 0] + [0 if ideal_trk else 1] * 2 + [0] * 4)
    z.add("p", [0, 1, 2], [1, 1, 0])
    z.add("v", [0, 1, 2], [0, 0, 0])
    z.add("f", [0, 1, 2], [0, 0, 0])
    z.add("u", [0, 1, 2], [0, 0, 0])
    ne = 0 if flt is None else flt[0].shape[0]
    z.add("est", [0, 1] * ne, [1, 1] * ne)  # scaled by the DC state below
    if sub is not None:
        z.add("subject", sub.axes, [0] * sub.size)
    taps = [("f", C_f, tm.d_force, 0), ("o", C_o, tm.d_odometry, 1)]
    if flt is not None:
        taps += [(f"h{r}", C_h, d, 1) for r, d in enumerate(tm.handle)]
    for name, C, d, sh in taps:
        dim = C.shape[1]
        for s in range(d // tm.n):
            z.add(f"{name}.{s}", list(range(dim)), [sh] * min(dim, 2) + [0] * (dim - 2))
    nz = len(z.axes)

    def sel(name):
        out = np.zeros((m, z.blocks[name].stop - z.blocks[name].start, nz))
        out[:, :, z.blocks[name]] = np.eye(out.shape[1])
        return out

    # set-point q and w = W z
    Minv, B_A = p.M_inv, p.B_A
    W = np.zeros((m, nw, nz))
    W[:, 0:10] = sel("c")[:, :, :]
    W[:, 10:13] = sel("p")
    W[:, 13:16] = sel("v")
    W[:, 16:19] = Minv @ (-B_A @ sel("v") - sel("f") + sel("u"))
    if sub is not None:
        W[:, NW:] = sel("subject")
    M = np.zeros((m, nz, nz))
    rows = {}

    def tap(name, C, d):
        j, a = tm.n - d % tm.n, d // tm.n
        cur = C @ E[j] @ W
        if a == 0:
            return cur
        rows[f"{name}.0"] = cur
        for s in range(1, a):
            rows[f"{name}.{s}"] = sel(f"{name}.{s - 1}")
        return sel(f"{name}.{a - 1}")

    c_next = (E[tm.n] @ W)[:, 0:10]
    if ideal_trk:
        c_next[:, 4:10] = 0.0
    rows["c"] = c_next
    if sub is not None:
        rows["subject"] = (E[tm.n] @ W)[:, NW:]
    # 4. reference: one RK4 step of ṗ = v, v̇ = M⁻¹(−B_A v + e), e = u − f, over T
    h = tm.period
    G = np.zeros((m, 6, 6))
    G[:, 0:3, 3:6] = i3
    G[:, 3:6, 3:6] = -Minv @ B_A
    Gh = G * h
    I6 = np.eye(6)
    Gh2 = Gh @ Gh
    P4 = I6 + Gh + Gh2 / 2 + Gh2 @ Gh / 6 + Gh2 @ Gh2 / 24
    Q3 = I6 + Gh / 2 + Gh2 / 6 + Gh2 @ Gh / 24
    Hm = np.zeros((m, 6, 3))
    Hm[:, 3:6] = Minv
    pv = np.concatenate([sel("p"), sel("v")], axis=1)
    ref = P4 @ pv + h * (Q3 @ Hm) @ (sel("u") - sel("f"))
    rows["p"], rows["v"] = ref[:, 0:3], ref[:, 3:6]
    rows["f"] = tap("f", C_f, tm.d_force)
    p_r = tap("o", C_o, tm.d_odometry)
    # 3. estimator
    if flt is None:
        C_v = np.zeros((m, 2, nw))
        C_v[:, :, 2:4] = i2
        vhat = tap("vh", C_v, 0)
    else:
        Ae, Be, Ce, De = (np.kron(np.asarray(a, float), i2) for a in flt)
        s = sel("est")
        vhat = None
        for r, d in enumerate(tm.handle):
            y = tap(f"h{r}", C_h, d)
            vhat = Ce @ s + De @ y
            s = Ae @ s + Be @ y
        rows["est"] = s
    rows["u"] = K[:, :, 4:7] @ p_r + K[:, :, 2:4] @ vhat
    for name, blk in z.blocks.items():
        if blk.stop > blk.start:
            M[:, blk] = rows[name]

    d_hat = motion_direction(p, x, point)
    t = None
    if d_hat is not None:
        shift = np.array(z.shift, dtype=float)
        ax = np.array(z.axes)
        t = np.where(ax == 0, d_hat[:, 0:1], d_hat[:, 1:2]) * shift
        if ne:  # the estimator's state at a constant position: (I − A)⁻¹ B per axis
            dc = np.linalg.solve(np.eye(ne) - flt[0], flt[1])[:, 0]
            t[:, z.blocks["est"]] *= np.repeat(dc, 2)
    return NodeLoop(M, np.array(z.axes), t, d_hat, tm.period)


def node_spectrum(
    scenarios: Sequence[Scenario],
    realism: Any,
    point: Point = "saturated",
    vectors: bool = True,
    subjects: Sequence[Any] | None = None,
) -> Spectrum:
    """:meth:`NodeLoop.spectrum` of :func:`node_loop`, built and analysed in chunks of
    :data:`CHUNK` scenarios (bounded memory: a loop of the default realism is 55 × 55).
    ``subjects``: as there."""
    parts = [
        node_loop(
            scenarios[i : i + CHUNK],
            realism,
            point,
            None if subjects is None else subjects[i : i + CHUNK],
        ).spectrum(vectors)
        for i in range(0, len(scenarios), CHUNK)
    ]
    if len(parts) == 1:
        return parts[0]
    return Spectrum(
        *(np.concatenate([getattr(q, f) for q in parts]) for f in ("eigenvalues", "lateral")),
        parts[0].discrete,
        np.concatenate([q.period for q in parts]),
    )
