"""Online estimation of the human's damping and adaptation of b_A, inside the compiled node.

The paper's conclusion asks for "an online estimation and adaptation law to properly detect and
react to changes in the human dynamic parameters" (issue #11). :func:`adapt` runs at every
GUIDING set-point of :func:`aeroguide.runtime.step.node_step` when
``controller.adaptation`` is ``"rls"`` or ``"kalman"`` (Γ_H only); the simulator and
:class:`~aeroguide.runtime.GuidanceNode` therefore run the same code. With ``"none"`` nothing
here runs and every result is the former one, bit for bit.

**Regressor** (``eqn:humanModel``, planar, isotropic ``B_H = b_H I``):
``m_H v̇_H = −b_H v_H + f_c + u_H``. Both sides go through the same first-order low-pass
``F = 1/(τ_f s + 1)`` (``adaptive.filter_tau``), which needs no differentiated velocity:
with ``v_f = F v_H``, ``f_f = F f_c`` and ``a_f = (v_H − v_f)/τ_f = s F v_H``,

    y = f_f − m_H a_f = b_H v_f − F u_H          (x and y: two scalar equations per step)

``m_H`` is the configured ``human.m_h`` (known, not estimated); ``f_c`` is the newest wrench
(``−`` the force on the robot), ``v_H`` the node's estimate (the law's input).
*Unbiased when* ``u_H = 0`` (the paper's model, the passive subject), at steady state and in
transients alike. *What bias remains*: the human's own push. Under Γ_H at steady state
``f_c = γ`` (Remark after ``thm:stability:posCtrlSat:Hvel``) and ``v_H = (γ + u_H)/b_H``, so the
estimate is ``b_H γ/(γ + u_H)`` along the walking direction: low when the human pushes
forward. A speed-keeping subject (:mod:`aeroguide.realism.subject`, ``u_H = k_keep (v_t −
‖v‖) ê``) is seen as its *incremental* damping ``b_H + k_keep`` with a force bias
``−k_keep v_t``; that incremental damping is the one the loop's stability depends on.
**m_H and a constant force bias are not identified**: at the steady walk ``a_f ≈ 0`` and ``v_f``
is constant, so ``[v_f, a_f, 1]`` has rank one: a bias along the walk is collinear with
``b_H v_f`` and m_H is unexcited (only start, stop and gait transients excite them); estimating
them would let the forgetting wind their variance up between transients.

**Estimators** (``adaptive.q``, ``r``, ``memory``): one scalar state b̂_H with variance P and
two sequential scalar updates per step (``K = P φ/(r + φ² P)``, ``b̂ += K e``,
``P −= K φ P``), the prediction being RLS with exponential forgetting (``P ← P/λ``,
``λ = exp(−h/memory)``, only while the gate is open and excited, so P cannot wind up) or a
random-walk Kalman filter (``P ← P + q h``). P never exceeds ``sd_prior²``; b̂_H stays in
``b_h_range``.

**Gating**: an update needs the velocity estimator past its warm-up (status ``ok``), the
cable taut (``‖f_c‖ ≥ min_tension``, not slack) and the
filtered planar speed ``‖v_f‖ ≥ min_speed`` (enough excitation: the information of a step is
``‖v_f‖²/r``). **Reset on re-engagement**: when the gate opens after being closed for
``reset_after`` (the human stopped and waited, the cable went slack), P returns to
``sd_prior²`` and the filters start from the current values; b̂_H is kept as the prior.

**Confidence**: ``sd = sqrt(P · max(1, NIS))`` with NIS the running mean (time constant
``memory``) of the normalised innovation squared ``e²/(r + φ² P)`` (1 when the model fits; a
misfit inflates sd). The estimate is *trusted* after ``settle`` seconds of updates since the
last reset, while ``sd/b̂ ≤ trust_sd`` and the gate has not been closed for ``reset_after``.

**Schedule** b̂_H → b_A: ``b_A* = ratio · 4 b_lo`` with ``b_lo = b̂_H − n_sigma · sd`` (Theorem
``thm:stability:velFeedback:diagonalDamping``'s ``b_A < 4 b_H``, also the passivity condition of
``thm:passivity:regulation``, with the margin ``1 − ratio`` on a lower confidence bound), then
kept within ``[(1 + limit_margin) b_min(b̂), (1 − limit_margin) b_max(b̂)]``, the exact limits of
the node's sampled loop (``NodeConfig.b_a_limits``, a table interpolated linearly in log b_H,
computed at configuration by :func:`aeroguide.analysis.linear_report.b_a_limits`; the
realistic simulator fills it for its realism). Not trusted: ``b_A* = fallback_b_a``. Then
``|Δb_A| ≤ rate_limit · h``, except that a trusted b_A never stays above its bound
``ratio · 4 b_lo`` (capped by the exact limit): when the estimate drops (the human sped up),
b_A drops with it at once; stability before comfort.

**Passivity guard** (energy tank, Ferraguti, Secchi et al.): the fixed fallback gain ``b_0``
is the certified one (Γ_H with ``b_0 < 4 b_H`` is passive, ``thm:passivity:regulation``;
``b_0 < 4 b_h_range[0]`` is checked, so it holds for every human expected). With
``b_A = b_0 + Δb`` the admittance ``M_A v̇ = −b_A v − f_c + γ + b_A v_H`` receives, beyond the
certified controller, the power ``P_Δ = Δb v·(v_H − v)`` (v the reference velocity). The tank
pays ``P_Δ h`` for the coming period and is refilled by ``−P_Δ h`` when it is negative (up to
``tank_max``); a change that would take it below ``tank_floor`` is scaled down towards ``b_0``
(the tank's bound has priority over the rate limit), so the tank never goes below its floor.
The power is the sampled one, held over the period, as the node holds its inputs.

B_A is planar: the adapted value replaces the x and y diagonal of the node's B_A (the one in
the admittance and in Γ_H's ``B_A v_H``); the vertical entry stays ``robot.b_a``'s.
"""

from __future__ import annotations

import math

from aeroguide._jit import inner, leaf
from aeroguide.estimation import OK
from aeroguide.model.layout import TH_B_A0
from aeroguide.runtime import layout as L

__all__ = ["ADAPT_CODES", "adapt", "b_a_in_use", "gate_closed", "start", "write_outputs"]

ADAPT_CODES = {"none": 0, "rls": 1, "kalman": 2}
"""Codes of ``controller.adaptation`` (``ipar[IP_ADAPT]``)."""
AD_RLS = ADAPT_CODES["rls"]

_M_H = L.PAR.offset("ad_m_h")
_B_PRIOR = L.PAR.offset("ad_b_prior")
_P0 = L.PAR.offset("ad_p0")
_B_LO = L.PAR.offset("ad_b_lo")
_B_HI = L.PAR.offset("ad_b_hi")
_TAU_F = L.PAR.offset("ad_tau_f")
_MEMORY = L.PAR.offset("ad_memory")
_Q = L.PAR.offset("ad_q")
_R = L.PAR.offset("ad_r")
_MIN_TENSION = L.PAR.offset("ad_min_tension")
_MIN_SPEED = L.PAR.offset("ad_min_speed")
_RESET_AFTER = L.PAR.offset("ad_reset_after")
_SETTLE = L.PAR.offset("ad_settle")
_TRUST_SD = L.PAR.offset("ad_trust_sd")
_N_SIGMA = L.PAR.offset("ad_n_sigma")
_RATIO = L.PAR.offset("ad_ratio")
_MARGIN = L.PAR.offset("ad_margin")
_RATE = L.PAR.offset("ad_rate")
_FALLBACK = L.PAR.offset("ad_fallback")
_TANK0 = L.PAR.offset("ad_tank0")
_TANK_MAX = L.PAR.offset("ad_tank_max")
_TANK_FLOOR = L.PAR.offset("ad_tank_floor")


@leaf
def start(ns, par):
    """Initial adaptation state in ``ns``, at the first step of a node that has seen nothing
    (``ns[NS_AD_B_A]`` NaN, :func:`aeroguide.runtime.arrays.fresh_state`): b̂_H the prior,
    P = sd_prior², b_A the fallback, the tank at its initial energy, counters zero."""
    ns[L.NS_AD_B] = par[_B_PRIOR]
    ns[L.NS_AD_P] = par[_P0]
    ns[L.NS_AD_NIS] = 1.0
    ns[L.NS_AD_VF0 : L.NS_AD_VF0 + 2] = math.nan
    ns[L.NS_AD_FF0 : L.NS_AD_FF0 + 2] = math.nan
    ns[L.NS_AD_OPEN] = 0.0
    ns[L.NS_AD_CLOSED_AT] = math.nan
    ns[L.NS_AD_UPD_TIME] = 0.0
    ns[L.NS_AD_TRUSTED] = 0.0
    ns[L.NS_AD_B_A] = par[_FALLBACK]
    ns[L.NS_AD_TANK] = par[_TANK0]
    ns[L.NS_AD_UPDATES] = 0.0
    ns[L.NS_AD_RESETS] = 0.0
    ns[L.NS_AD_GUARDED] = 0.0


@inner
def gate_closed(ns, t):
    """A step at ``t`` [s] that is not GUIDING: no update, the gate counts as closed."""
    if ns[L.NS_AD_OPEN] != 0.0:
        ns[L.NS_AD_CLOSED_AT] = t
    ns[L.NS_AD_OPEN] = 0.0


@inner
def b_a_in_use(ns, theta, out_theta):
    """Copy ``theta`` into ``out_theta`` with the planar B_A replaced by the adapted one."""
    for i in range(theta.shape[0]):
        out_theta[i] = theta[i]
    b = ns[L.NS_AD_B_A]
    out_theta[TH_B_A0] = b
    out_theta[TH_B_A0 + 4] = b


@leaf
def _table(par, ipar, b, field):
    """The table column at ``field`` interpolated linearly in log b_H at ``b`` (clamped at
    the ends); NaN without a table."""
    n = ipar[L.IP_AD_TABLE_N]
    if n == 0:
        return math.nan
    x0 = L.PAR_AD_TABLE_B_H
    if n == 1 or b <= par[x0]:
        return par[field]
    if b >= par[x0 + n - 1]:
        return par[field + n - 1]
    i = 0
    while par[x0 + i + 1] < b:
        i += 1
    w = math.log(b / par[x0 + i]) / math.log(par[x0 + i + 1] / par[x0 + i])
    lo, hi = par[field + i], par[field + i + 1]
    if math.isinf(lo) or math.isinf(hi):
        return math.inf
    return lo + w * (hi - lo)


@leaf
def _estimate(ns, par, ipar, h, t, f, vh):
    """Gate, filter and update b̂_H (module docstring)."""
    tension = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    warm = ipar[L.IP_SOURCE] == L.SRC_MEASURED or ns[L.NS_EST_STATUS] == OK
    if tension < par[_MIN_TENSION] or not warm:
        gate_closed(ns, t)
        return
    fresh = not math.isfinite(ns[L.NS_AD_VF0])
    closed_at = ns[L.NS_AD_CLOSED_AT]
    if fresh or (ns[L.NS_AD_OPEN] == 0.0 and t - closed_at >= par[_RESET_AFTER]):
        for i in range(2):
            ns[L.NS_AD_VF0 + i] = vh[i]
            ns[L.NS_AD_FF0 + i] = f[i]
        ns[L.NS_AD_P] = par[_P0]
        ns[L.NS_AD_NIS] = 1.0
        ns[L.NS_AD_UPD_TIME] = 0.0
        ns[L.NS_AD_RESETS] += 1.0
        h = 0.0
    ns[L.NS_AD_OPEN] = 1.0
    ns[L.NS_AD_CLOSED_AT] = math.nan
    tau = par[_TAU_F]
    alpha = 1.0 - math.exp(-h / tau)
    vf0 = ns[L.NS_AD_VF0] + alpha * (vh[0] - ns[L.NS_AD_VF0])
    vf1 = ns[L.NS_AD_VF0 + 1] + alpha * (vh[1] - ns[L.NS_AD_VF0 + 1])
    ff0 = ns[L.NS_AD_FF0] + alpha * (f[0] - ns[L.NS_AD_FF0])
    ff1 = ns[L.NS_AD_FF0 + 1] + alpha * (f[1] - ns[L.NS_AD_FF0 + 1])
    ns[L.NS_AD_VF0] = vf0
    ns[L.NS_AD_VF0 + 1] = vf1
    ns[L.NS_AD_FF0] = ff0
    ns[L.NS_AD_FF0 + 1] = ff1
    if h <= 0.0 or math.sqrt(vf0 * vf0 + vf1 * vf1) < par[_MIN_SPEED]:
        return
    m = par[_M_H]
    r = par[_R]
    p0 = par[_P0]
    b = ns[L.NS_AD_B]
    p = ns[L.NS_AD_P]
    if ipar[L.IP_ADAPT] == AD_RLS:
        p = p / math.exp(-h / par[_MEMORY])
    else:
        p = p + par[_Q] * h
    p = min(p, p0)
    beta = 1.0 - math.exp(-h / par[_MEMORY])
    nis = ns[L.NS_AD_NIS]
    for axis in range(2):
        phi = vf0 if axis == 0 else vf1
        y = (ff0 - m * (vh[0] - vf0) / tau) if axis == 0 else (ff1 - m * (vh[1] - vf1) / tau)
        s = r + phi * phi * p
        e = y - b * phi
        k = p * phi / s
        b += k * e
        p -= k * phi * p
        nis += beta * (e * e / s - nis)
    ns[L.NS_AD_B] = min(max(b, par[_B_LO]), par[_B_HI])
    ns[L.NS_AD_P] = p
    ns[L.NS_AD_NIS] = nis
    ns[L.NS_AD_UPD_TIME] += h
    ns[L.NS_AD_UPDATES] += 1.0


@leaf
def adapt(ns, par, ipar, h, t, f, vh, v, theta_out):
    """One adaptation step at GUIDING set-point ``t`` [s] (``h`` [s] since the last step):
    estimate, trust, schedule, rate limit and tank (module docstring). Writes the new b_A into
    ``ns`` and ``theta_out``'s planar B_A; returns the new b_A [kg/s]."""
    _estimate(ns, par, ipar, h, t, f, vh)
    b = ns[L.NS_AD_B]
    sd = math.sqrt(ns[L.NS_AD_P] * max(1.0, ns[L.NS_AD_NIS]))
    closed_long = ns[L.NS_AD_OPEN] == 0.0 and t - ns[L.NS_AD_CLOSED_AT] >= par[_RESET_AFTER]
    trusted = ns[L.NS_AD_UPD_TIME] >= par[_SETTLE] and sd <= par[_TRUST_SD] * b and not closed_long
    ns[L.NS_AD_TRUSTED] = 1.0 if trusted else 0.0
    b0 = par[_FALLBACK]
    target = b0
    bound = math.inf
    if trusted:
        b_lo = max(par[_B_LO], b - par[_N_SIGMA] * sd)
        bound = par[_RATIO] * 4.0 * b_lo
        margin = par[_MARGIN]
        hi = _table(par, ipar, b, L.PAR_AD_TABLE_MAX)
        lo = _table(par, ipar, b, L.PAR_AD_TABLE_MIN)
        if math.isfinite(hi):
            bound = min(bound, (1.0 - margin) * hi)
        target = bound
        if math.isfinite(lo):
            target = max(target, (1.0 + margin) * lo)
    prev = ns[L.NS_AD_B_A]
    step = par[_RATE] * h
    # rate-limited, but never above the bound at the estimate: a gain that must come down
    # for stability comes down at once
    b_a = min(prev + min(max(target - prev, -step), step), max(bound, target))
    # the tank pays for the power the change from the certified b_0 injects
    db = b_a - b0
    power = db * (
        v[0] * (vh[0] - v[0]) + v[1] * (vh[1] - v[1])
    )  # the planar entries change; v_H has no vertical part
    need = power * h
    tank = ns[L.NS_AD_TANK]
    floor = par[_TANK_FLOOR]
    if need > 0.0 and tank - need < floor:
        s = max(0.0, (tank - floor) / need)
        b_a = b0 + s * db
        need *= s
        ns[L.NS_AD_GUARDED] += 1.0
    ns[L.NS_AD_TANK] = max(floor, min(par[_TANK_MAX], tank - need))
    ns[L.NS_AD_B_A] = b_a
    theta_out[TH_B_A0] = b_a
    theta_out[TH_B_A0 + 4] = b_a
    return b_a


@inner
def write_outputs(ns, ipar, out):
    """The adaptation fields of the set-point ``out`` (NaN with adaptation "none")."""
    if ipar[L.IP_ADAPT] == 0:
        for o in (L.O_B_H_EST, L.O_B_H_SD, L.O_B_A, L.O_TANK, L.O_TRUSTED):
            out[o] = math.nan
        return
    out[L.O_B_H_EST] = ns[L.NS_AD_B]
    out[L.O_B_H_SD] = math.sqrt(ns[L.NS_AD_P] * max(1.0, ns[L.NS_AD_NIS]))
    out[L.O_B_A] = ns[L.NS_AD_B_A]
    out[L.O_TANK] = ns[L.NS_AD_TANK]
    out[L.O_TRUSTED] = ns[L.NS_AD_TRUSTED]
