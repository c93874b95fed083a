"""Figures of the reproduction, equivalent to the paper's ``fig:damping``,
``fig:time_force_vel`` and ``fig:all_force_vel``, and a top-view animation of one run.

Every function returns a :class:`matplotlib.figure.Figure` built without pyplot (Agg), except
:func:`write_animation`, which writes a small GIF with Pillow's writer.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from aeroguide.plots import LAW_LABELS

__all__ = ["fig_all_force_vel", "fig_damping", "fig_time_force_vel", "write_animation"]

_COLORS = {"gamma": "C3", "gamma_h": "C0"}


def fig_damping(config) -> Figure:
    """Admittance damping b_A against the limit ``4 b_H = 4 ‖γ_xy‖ / v̄_H`` (``fig:damping``)."""
    fig = Figure(figsize=(5.5, 3.8), layout="constrained")
    ax = fig.subplots()
    v = np.linspace(0.05, 0.25, 200)
    ax.plot(
        v, 4.0 * config.gamma_xy / v, "k-", label=r"limit $4 b_H = 4\Vert\gamma_{xy}\Vert/\bar v_H$"
    )
    ax.plot(config.speeds, config.b_a_gamma_h, "o", color=_COLORS["gamma_h"], ms=7,
            label=r"$b_A$ used for $\Gamma_H$")  # fmt: skip
    ax.axhline(config.b_a_gamma, color=_COLORS["gamma"], ls="--", label=r"$b_A$ used for $\Gamma$")
    ax.set(xlabel=r"$\bar v_H$ [m/s]", ylabel=r"damping [kg/s]", title="admittance damping")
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
    over subjects, per speed (columns) and law (``fig:time_force_vel``)."""
    speeds = list(rep.config.speeds)
    fig = Figure(figsize=(3.6 * len(speeds), 5.5), layout="constrained")
    axes = np.atleast_2d(fig.subplots(2, len(speeds), sharex=True, squeeze=False))
    groups = _groups(rep)
    for c, v in enumerate(speeds):
        for law in ("gamma", "gamma_h"):
            idx = groups.get((law, v), [])
            if not idx:
                continue
            n = min(rep.series[i]["t"].size for i in idx)
            step = max(1, n // max_points)
            t = rep.series[idx[0]]["t"][:n:step]
            for row, key in ((0, "force_error"), (1, "speed")):
                data = np.array([rep.series[i][key][:n:step] for i in idx])
                mu, sd = data.mean(axis=0), data.std(axis=0)
                ax = axes[row, c]
                ax.plot(t, mu, color=_COLORS[law], lw=1.2, label=LAW_LABELS[law])
                ax.fill_between(t, mu - sd, mu + sd, color=_COLORS[law], alpha=0.25, lw=0)
        axes[0, c].set_title(rf"$\bar v_H$ = {v:g} m/s")
        axes[0, c].set_ylabel(r"$\Vert\gamma_{xy}-f_{c,xy}\Vert$ [N]")
        axes[1, c].set_ylabel(r"$\Vert v_{H,xy}\Vert$ [m/s]")
        axes[1, c].set_xlabel("time in window [s]")
        for r in range(2):
            axes[r, c].grid(True, alpha=0.3)
            axes[r, c].set_ylim(bottom=0.0)
    axes[0, 0].legend(fontsize="small")
    return fig


def fig_all_force_vel(rep, std_scale: float = 0.125) -> Figure:
    """Per run mean force error against mean human speed, bars ``std_scale`` × std, and the
    linear fit per law (``fig:all_force_vel``; the paper scales the bars by 0.125)."""
    fig = Figure(figsize=(6.0, 4.2), layout="constrained")
    ax = fig.subplots()
    for law, ls in (("gamma", ":"), ("gamma_h", "-")):
        runs = [r for r in rep.runs if r["controller"] == law]
        x = np.array([r["human_speed_mean"] for r in runs])
        y = np.array([r["force_error_mean"] for r in runs])
        ax.errorbar(
            x, y, xerr=std_scale * np.array([r["human_speed_std"] for r in runs]),
            yerr=std_scale * np.array([r["force_error_std"] for r in runs]),
            fmt="o", color=_COLORS[law], ms=5, capsize=2, label=LAW_LABELS[law],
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
        title=f"per run (bars: {std_scale:g} × std)",
    )
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return fig


def write_animation(rep, index: int, path: str | Path, frames: int = 40, fps: int = 8) -> Path:
    """Top view of run ``index``: human, robot and cable, ``frames`` frames, GIF at ``path``.

    The static background is drawn once and each frame blits the moving artists on a copy of
    it (Agg); Pillow writes the GIF.
    """
    from PIL import Image

    s = rep.series[index]
    r = rep.runs[index]
    t, p_h, p_v = s["t_full"], s["p_h"], s["p_v"]
    idx = np.linspace(0, t.size - 1, frames).astype(int)
    fig = Figure(figsize=(4.8, 2.6), dpi=72, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    ax = fig.subplots()
    step = max(1, t.size // 1000)
    ax.plot(p_h[::step, 0], p_h[::step, 1], color="C0", lw=0.6, alpha=0.4, label="human")
    ax.plot(p_v[::step, 0], p_v[::step, 1], color="C1", lw=0.6, alpha=0.4, ls="--", label="robot")
    pad = 0.5
    ax.set_xlim(min(p_h[:, 0].min(), p_v[:, 0].min()) - pad,
                max(p_h[:, 0].max(), p_v[:, 0].max()) + pad)  # fmt: skip
    ax.set_ylim(-1.0, 1.0)
    law = LAW_LABELS[r["controller"]]
    ax.set(xlabel="x [m]", ylabel="y [m]")
    ax.set_title(f"{law}, v̄ = {r['speed']:g} m/s, subject {r['subject']}")
    ax.legend(loc="lower right", fontsize=7)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    (hum,) = ax.plot([], [], "o", color="C0", animated=True)
    (rob,) = ax.plot([], [], "s", color="C1", animated=True)
    (cab,) = ax.plot([], [], "-", color="k", lw=1, animated=True)
    txt = ax.text(0.02, 0.88, "", transform=ax.transAxes, fontsize=8, animated=True)
    images = []
    for k in idx:
        canvas.restore_region(background)
        hum.set_data([p_h[k, 0]], [p_h[k, 1]])
        rob.set_data([p_v[k, 0]], [p_v[k, 1]])
        cab.set_data([p_h[k, 0], p_v[k, 0]], [p_h[k, 1], p_v[k, 1]])
        txt.set_text(f"t = {t[k]:.1f} s")
        for artist in (cab, hum, rob, txt):
            ax.draw_artist(artist)
        canvas.blit(fig.bbox)
        images.append(Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3].copy()))
    path = Path(path)
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:],
                   duration=int(1000 / fps), loop=0)  # fmt: skip
    return path
