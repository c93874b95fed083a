"""Figures of the reproduction, equivalent to the paper's ``fig:damping``,
``fig:time_force_vel`` and ``fig:all_force_vel``, and an animation of Γ and Γ_H side by side;
for a population study (:mod:`~aeroguide.experiments.population`) the metrics as distributions
across subjects and the share of subjects per claim.

Every function returns a :class:`matplotlib.figure.Figure` built without pyplot (Agg), except
:func:`animation_writers` (the animation: :mod:`aeroguide.plots.anim`).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from aeroguide.plots import LAW_LABELS
from aeroguide.plots.style import LAW_STYLE

__all__ = [
    "animation_runs",
    "animation_writers",
    "fig_all_force_vel",
    "fig_claim_shares",
    "fig_damping",
    "fig_population_metrics",
    "fig_time_force_vel",
]

_COLORS = {law: style["color"] for law, style in LAW_STYLE.items()}


def fig_damping(config) -> Figure:
    """Admittance damping b_A against the limit ``4 b_H = 4 ‖γ_xy‖ / v̄_H`` (``fig:damping``)."""
    fig = Figure(figsize=(5.5, 3.8), layout="constrained")
    ax = fig.subplots()
    v = np.linspace(0.05, 0.25, 200)
    ax.plot(
        v, 4.0 * config.gamma_xy / v, "k-", label=r"limit $4 b_H = 4\Vert\gamma_{xy}\Vert/\bar v_H$"
    )
    ax.plot(config.speeds, config.b_a_gamma_h, "o", color=_COLORS["gamma_h"], ms=7,
            label=r"$b_A$ used for $\Gamma_H$ (Table I)")  # fmt: skip
    ax.axhline(config.b_a_gamma, color=_COLORS["gamma"], ls="--",
               label=r"$b_A$ used for $\Gamma$ (Table I)")  # fmt: skip
    ax.set(xlabel=r"instructed speed $\bar v_H$ [m/s]", ylabel=r"damping $b_A$ [kg/s]",
           title="admittance damping")  # fmt: skip
    ax.set_ylim(0, 300)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return fig


def _groups(rep):
    """(law, speed) -> list of run indices."""
    out: dict = {}
    for i, r in enumerate(rep.runs):
        out.setdefault((r["controller"], r["speed"]), []).append(i)
    return out


def fig_time_force_vel(rep, max_points: int = 600) -> Figure:
    """Force error (top) and human speed (bottom) over the steady-state window, mean ± std
    over subjects, per speed (columns) and law (``fig:time_force_vel``).

    Each row shares its y-scale, so the speeds compare at a glance; Γ is dashed vermillion and
    Γ_H solid blue (:data:`aeroguide.plots.style.LAW_STYLE`); the legend sits above the panels.
    """
    speeds = list(rep.config.speeds)
    fig = Figure(figsize=(3.6 * len(speeds), 5.8), layout="constrained")
    axes = np.atleast_2d(fig.subplots(2, len(speeds), sharex=True, sharey="row", squeeze=False))
    groups = _groups(rep)
    for c, v in enumerate(speeds):
        for law in ("gamma", "gamma_h"):
            idx = groups.get((law, v), [])
            if not idx:
                continue
            n = min(rep.series[i].t.size for i in idx)
            step = max(1, n // max_points)
            t = rep.series[idx[0]].t[:n:step]
            style = LAW_STYLE[law]
            for row, key in ((0, "force_error"), (1, "speed")):
                data = np.array([getattr(rep.series[i], key)[:n:step] for i in idx])
                mu, sd = data.mean(axis=0), data.std(axis=0)
                ax = axes[row, c]
                ax.plot(t, mu, color=style["color"], ls=style["ls"], lw=1.2,
                        label=f"{LAW_LABELS[law]} mean over {len(idx)} subjects")  # fmt: skip
                ax.fill_between(t, mu - sd, mu + sd, color=style["color"], alpha=0.2, lw=0,
                                label=f"{LAW_LABELS[law]} ± 1 std")  # fmt: skip
        axes[0, c].set_title(rf"instructed $\bar v_H$ = {v:g} m/s")
        axes[1, c].axhline(v, color="0.3", lw=0.8, ls=":", label=r"instructed $\bar v_H$")
        axes[1, c].set_xlabel("time in steady-state window [s]")
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    for row in axes:  # after all columns are drawn: the shared scale must fit every one
        row[0].set_ylim(bottom=0.0)
    axes[0, 0].set_ylabel(r"force error $\Vert\gamma_{xy}-f_{c,xy}\Vert$ [N]")
    axes[1, 0].set_ylabel(r"human speed $\Vert v_{H,xy}\Vert$ [m/s]")
    handles, labels = axes[1, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside upper center", ncols=5, fontsize="small")
    return fig


def fig_all_force_vel(rep, std_scale: float = 0.125) -> Figure:
    """Per run mean force error against mean human speed, bars ``std_scale`` × std, and the
    linear fit per law (``fig:all_force_vel``; the paper scales the bars by 0.125)."""
    fig = Figure(figsize=(6.0, 4.2), layout="constrained")
    ax = fig.subplots()
    for law, ls in (("gamma", ":"), ("gamma_h", "-")):
        style = LAW_STYLE[law]
        runs = [r for r in rep.runs if r["controller"] == law]
        x = np.array([r["human_speed_mean"] for r in runs])
        y = np.array([r["force_error_mean"] for r in runs])
        ax.errorbar(
            x, y, xerr=std_scale * np.array([r["human_speed_std"] for r in runs]),
            yerr=std_scale * np.array([r["force_error_std"] for r in runs]),
            fmt=style["marker"], color=style["color"], ms=5, capsize=2, label=LAW_LABELS[law],
        )  # fmt: skip
        if x.size >= 2 and np.ptp(x) > 0:
            a, b = np.polyfit(x, y, 1)
            xx = np.linspace(0.0, max(0.25, x.max() * 1.1), 50)
            sign = "−" if b < 0 else "+"
            label = f"fit {LAW_LABELS[law]}: {a:.2f}·v {sign} {abs(b):.2f} N"
            ax.plot(xx, a * xx + b, "k", ls=ls, lw=1, label=label)
    ax.set(
        xlabel=r"mean $\Vert v_{H,xy}\Vert$ [m/s]",
        ylabel=r"mean $\Vert\gamma_{xy}-f_{c,xy}\Vert$ [N]",
        title=f"one point per run (bars: {std_scale:g} × std)",
    )
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize="small")  # Γ rises to the right: the corner is free
    return fig


def animation_runs(rep) -> list[int]:
    """Indices of the runs the animation shows: Γ and Γ_H for the first subject at the highest
    speed (the paper's problem case), side by side."""
    top = max(rep.config.speeds)
    first = min(r["subject"] for r in rep.runs)
    return [next(i for i, r in enumerate(rep.runs) if r["controller"] == law
                 and r["speed"] == top and r["subject"] == first) for law in ("gamma", "gamma_h")
            if any(r["controller"] == law for r in rep.runs)]  # fmt: skip


def animation_writers(rep) -> dict:
    """Writers of the top and side view animation (GIF, and MP4 with ``imageio-ffmpeg``) of
    :func:`animation_runs` (:func:`aeroguide.plots.anim.animation_writers`)."""
    from aeroguide.plots.anim import Track, animation_writers

    tracks = []
    for i in animation_runs(rep):
        r = rep.runs[i]
        label = (f"{LAW_LABELS[r['controller']]}, $b_A$ = {r['b_a']:g} kg/s "
                 f"($\\bar v_H$ = {r['speed']:g} m/s, subject {r['subject']})")  # fmt: skip
        tracks.append(Track.from_result(rep.results[i], label=label))
    return animation_writers(tracks)


POPULATION_PANELS = (
    ("force_error_mean", r"mean force error $\Vert\gamma_{xy}-f_{c,xy}\Vert$ [N]"),
    ("cable_force_planar_mean", r"mean felt force $\Vert f_{c,xy}\Vert$ [N]"),
    ("human_speed_mean", r"mean human speed $\Vert v_{H,xy}\Vert$ [m/s]"),
    ("slack_fraction", "slack share of the window [-]"),
    ("near_zero_force_fraction", "near-zero felt force share of the window [-]"),
    ("gate_stops", "stop-and-go: gate stops per run [-]"),
)
"""Metrics shown by :func:`fig_population_metrics`: key of a run row and axis label."""


def fig_population_metrics(runs: list[dict], speeds) -> Figure:
    """Per instructed speed and law, the distribution across subjects of each metric of
    :data:`POPULATION_PANELS` (one value per subject and arm): boxes of the quartiles, the
    median line, whiskers from the 5th to the 95th percentile, the subjects beyond them as
    dots; above each box, the share of subjects with a value > 0 where that share is below 1
    (slack, e.g.), and a note where every subject has 0."""
    speeds = list(speeds)
    fig = Figure(figsize=(13.0, 6.8), layout="constrained")
    axes = fig.subplots(2, 3).ravel()
    n = len({r["subject"] for r in runs})
    fig.suptitle(f"{n} subjects: one value per subject and arm")
    width, off = 0.34, {"gamma": -0.2, "gamma_h": 0.2}
    for ax, (key, label) in zip(axes, POPULATION_PANELS, strict=True):
        for law in ("gamma", "gamma_h"):
            data = [np.array([r[key] for r in runs if r["controller"] == law and r["speed"] == v])
                    for v in speeds]  # fmt: skip
            pos = np.arange(len(speeds)) + off[law]
            keep = [i for i, d in enumerate(data) if d.size]
            if not keep:
                continue
            color = _COLORS[law]
            ax.boxplot([data[i] for i in keep], positions=pos[keep], widths=width, whis=(5, 95),
                       patch_artist=True, boxprops={"facecolor": color, "alpha": 0.35},
                       medianprops={"color": color, "lw": 1.8},
                       flierprops={"marker": ".", "ms": 2, "mec": color, "alpha": 0.5},
                       label=LAW_LABELS[law])  # fmt: skip
            for i in keep:
                share = float(np.mean(data[i] > 0))
                if 0 < share < 1:
                    ax.annotate(f"{share:.0%} > 0", (pos[i], np.max(data[i])), ha="center",
                                va="bottom", fontsize="x-small", color=color)  # fmt: skip
        ax.set_xticks(np.arange(len(speeds)), [f"{v:g}" for v in speeds])
        ax.set(xlabel=r"instructed speed $\bar v_H$ [m/s]", ylabel=label)
        ax.grid(True, axis="y", alpha=0.3)
        if not any(r[key] for r in runs):
            ax.set_ylim(0.0, 1.0)
            ax.text(0.5, 0.5, "0 for every subject and arm", transform=ax.transAxes,
                    ha="center", va="center", color="0.3")  # fmt: skip
        else:
            ax.margins(y=0.1)  # room for the share notes above the boxes
            ax.set_ylim(bottom=0.0)
    axes[0].legend(loc="upper left", fontsize="small")
    return fig


def fig_claim_shares(claims: list[dict]) -> Figure:
    """Per claim, the share of subjects for which it holds with its 95 % interval
    (``claims`` from :func:`aeroguide.experiments.population.claim_shares`); a filled marker
    where the claim holds on the means over all subjects."""
    fig = Figure(figsize=(7.5, 0.45 * len(claims) + 1.4), layout="constrained")
    ax = fig.subplots()
    y = np.arange(len(claims))[::-1]
    share = np.array([c["share"] for c in claims])
    lo = share - np.array([c["share_ci95"][0] for c in claims])
    hi = np.array([c["share_ci95"][1] for c in claims]) - share
    ax.errorbar(share, y, xerr=[lo, hi], fmt="none", ecolor="0.3", capsize=3, lw=1)
    held = np.array([c["verdict"] == "confirmed" for c in claims])
    ax.plot(share[held], y[held], "o", color="0.1", label="holds on the means over subjects")
    ax.plot(share[~held], y[~held], "o", mfc="white", mec="0.1",
            label="does not hold on the means")  # fmt: skip
    ax.set_yticks(y, [c["id"] for c in claims], fontsize="small")
    n = claims[0]["subjects"] if claims else 0
    ax.set(xlim=(-0.02, 1.02), xlabel=f"share of the {n} subjects for which the claim holds "
           "[-]\n(bars: 95 % Clopper–Pearson interval)")  # fmt: skip
    ax.grid(True, axis="x", alpha=0.3)
    fig.legend(loc="outside upper center", ncols=2, fontsize="small")
    return fig
