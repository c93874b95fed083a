"""The panels of a run's figure that show a human who changes and the adaptation of b_A.

Drawn by :func:`aeroguide.plots.plot_run` below its four panels when the run has them
(:mod:`aeroguide.sim.adaptation_result`: the true planar ``b_h`` in ``states`` with
``human.b_h_steps`` or adaptation; ``b_h_est``, ``b_h_sd`` and ``b_a`` in ``estimates`` with
``controller.adaptation``):

1. **human damping**: the true b_H and, with adaptation, the node's estimate b̂_H with the
   band b̂_H ± n·sd (n = ``adaptive.n_sigma``, the confidence the schedule discounts);
2. **robot damping**: the b_A in use (the adapted one, or ``robot.b_a`` when fixed) next to
   Theorem 5's bound 4 b_H of the true human (``thm:stability:velFeedback:diagonalDamping``,
   Γ_H stable for 0 < b_A < 4 b_H) and, with adaptation, the fallback b_A.

The times of ``human.b_h_steps`` are marked in both.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["adaptation_series", "damping_title", "draw_adaptation"]


def damping_title(scenario: Any) -> str:
    """The dampings of a figure title: ``$b_A$ = 60 kg/s`` or ``$b_A$ adapted (rls)``, and
    ``$b_H$ = 40 kg/s`` or, with ``human.b_h_steps``, ``$b_H$ = 40 → 15 → 30 kg/s``.

    Examples
    --------
    >>> from aeroguide import Scenario
    >>> damping_title(Scenario().with_updates({"human.b_h_steps": [[5.0, 15.0]]}))
    '$b_A$ = 13 kg/s, $b_H$ = 30 → 15 kg/s'
    """
    c = scenario.controller
    b_a = f"$b_A$ adapted ({c.adaptation})" if c.adaptation != "none" else (
        f"$b_A$ = {scenario.robot.B_A[0, 0]:g} kg/s")  # fmt: skip
    values = [scenario.human.B_H[0, 0], *(b for _, b in scenario.human.b_h_steps)]
    return f"{b_a}, $b_H$ = {' → '.join(f'{b:g}' for b in values)} kg/s"


def adaptation_series(result: Any) -> dict[str, np.ndarray] | None:
    """The signals the panels draw, or None when the run has neither b_H steps nor
    adaptation: ``b_h`` [kg/s] always, ``b_h_est``, ``b_h_sd``, ``b_a`` [kg/s] with
    adaptation."""
    states = getattr(result, "states", None)
    if states is None or "b_h" not in states:
        return None
    out = {"b_h": np.asarray(states["b_h"])}
    estimates = getattr(result, "estimates", None)
    if estimates is not None and "b_h_est" in estimates:
        out.update({k: np.asarray(estimates[k]) for k in ("b_h_est", "b_h_sd", "b_a")})
    return out


def draw_adaptation(ax_h, ax_a, result: Any, series: dict[str, np.ndarray], sl) -> None:
    """Draw the two panels (module notes) on ``ax_h`` and ``ax_a``, samples ``sl``."""
    s = result.scenario
    t = np.asarray(result.t)[sl]
    b_h = series["b_h"][sl]
    adapted = "b_h_est" in series
    ax_h.plot(t, b_h, color="k", lw=1.4, drawstyle="steps-post", label=r"true $b_H$")
    top = float(b_h.max())
    if adapted:
        est, sd = series["b_h_est"][sl], series["b_h_sd"][sl]
        n = s.adaptive.n_sigma
        ax_h.fill_between(t, est - n * sd, est + n * sd, color="C0", alpha=0.2, lw=0,
                          label=rf"$\hat b_H \pm {n:g}\,\sigma$")  # fmt: skip
        ax_h.plot(t, est, color="C0", label=r"estimate $\hat b_H$")
        top = max(top, float(est.max()))
    ax_h.set(xlabel=r"$t$ [s]", ylabel=r"damping [kg/s]", title="human damping")
    ax_h.set_ylim(0.0, 1.4 * top)

    bound = 4.0 * b_h
    if adapted:
        from aeroguide.runtime.config import fallback_b_a

        b_a = series["b_a"][sl]
        ax_a.axhline(fallback_b_a(s), color="C2", ls=":", lw=1.2, label="fallback $b_A$")
        label = r"adapted $b_A$"
    else:
        b_a = np.full(t.shape, float(s.robot.B_A[0, 0]))
        label = r"fixed $b_A$ (robot.b_a)"
    ax_a.plot(t, bound, color="C3", ls="--", drawstyle="steps-post",
              label=r"Theorem 5 bound $4 b_H$")  # fmt: skip
    ax_a.plot(t, b_a, color="C1", label=label)
    ax_a.set(xlabel=r"$t$ [s]", ylabel=r"damping [kg/s]", title="robot damping")
    ax_a.set_ylim(0.0, 1.5 * max(float(bound.max()), float(b_a.max())))  # room for the legend

    for ax in (ax_h, ax_a):
        for i, (t_i, _) in enumerate(s.human.b_h_steps):
            ax.axvline(t_i, color="0.5", lw=0.8, ls="-.", label="$b_H$ step" if i == 0 else None)
        ax.set_xlim(t[0], t[-1])
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
