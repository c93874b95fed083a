"""The figure of a stability map (:mod:`aeroguide.experiments.stability_map`): one panel per
law, first axis horizontal, second vertical; the settling time of the linear model in colour
(log scale) where it is exactly stable, the exactly unstable region grey, the exact boundary
black, the paper's sufficient bound dashed, the simulated points that oscillate or diverge as
markers.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from aeroguide.plots import LAW_LABELS
from aeroguide.plots.style import setting_label

__all__ = ["plot_stability_map"]


def _log_axis(v: np.ndarray) -> bool:
    return bool(v.min() > 0 and v.max() / v.min() > 20)


def plot_stability_map(smap: Any) -> Figure:
    """A :class:`~matplotlib.figure.Figure` of ``smap`` (module notes)."""
    k0, k1 = smap.axes
    x, y = (np.asarray(smap.axes[k], float) for k in (k0, k1))
    n = len(smap.laws)
    fig = Figure(figsize=(5.2 * n + 1.2, 4.6), layout="constrained")
    axs = fig.subplots(1, n, squeeze=False)[0]
    st_all = np.concatenate([smap.settling_time_s[law].ravel() for law in smap.laws])
    good = st_all[np.isfinite(st_all) & (st_all > 0)]
    # colour range: up to the 98th percentile (next to the boundary τ → ∞ would squash it)
    top = float(np.percentile(good, 98)) if good.size else 0.0
    norm = LogNorm(good.min(), max(top, good.min() * 1.01)) if good.size else None
    X, Y = np.meshgrid(x, y, indexing="ij")
    mesh = None
    for ax, law in zip(axs, smap.laws, strict=True):
        ex = smap.exact_stable[law]
        st = np.where(ex, smap.settling_time_s[law], np.nan)
        st = np.where(st > 0, st, np.nan)
        ax.pcolormesh(
            X, Y, np.where(ex, np.nan, 1.0), cmap="Greys", vmin=0, vmax=2.5, shading="nearest"
        )
        if norm is not None:
            mesh = ax.pcolormesh(X, Y, st, cmap="viridis", norm=norm, shading="nearest")
            if np.isfinite(st).sum() > 3 and min(st.shape) > 1:
                lv = [v for v in (1, 2, 5, 10, 20, 50, 100, 200, 500) if norm.vmin < v < norm.vmax]
                if lv:
                    cs = ax.contour(X, Y, st, levels=lv, colors="white", linewidths=0.7)
                    ax.clabel(cs, fmt="%g s", fontsize=7)
        if min(ex.shape) > 1:
            if ex.any() and not ex.all():
                ax.contour(X, Y, ex.astype(float), levels=[0.5], colors="black", linewidths=1.8)
            ps = smap.paper_stable[law]
            if ps.any() and not ps.all():
                ax.contour(
                    X,
                    Y,
                    ps.astype(float),
                    levels=[0.5],
                    colors="tab:red",
                    linewidths=1.6,
                    linestyles="--",
                )
        s = smap.sim_status[law]
        for status, mk, col in (
            ("ok", ".", "white"),
            ("oscillating", "^", "tab:orange"),
            ("diverged", "x", "tab:red"),
        ):
            i, j = np.nonzero(s == status)
            if i.size:
                ax.scatter(
                    x[i],
                    y[j],
                    marker=mk,
                    c=col,
                    s=10 if mk == "." else 22,
                    linewidths=0.6 if mk == "." else 1.0,
                    edgecolors=None if mk == "x" else "black",
                    zorder=3,
                )
        if _log_axis(x):
            ax.set_xscale("log")
        if _log_axis(y):
            ax.set_yscale("log")
        ax.set_xlabel(setting_label(k0))
        ax.set_ylabel(setting_label(k1))
        ax.set_title(f"{LAW_LABELS.get(law, law)}: {smap.model} model, {smap.operating_point}")
    if mesh is not None:
        fig.colorbar(mesh, ax=list(axs), label="settling time (5 %, linear) [s]", extend="max")
    handles = [
        Patch(color="0.6", label="exactly unstable"),
        Line2D([], [], color="black", lw=1.8, label="exact boundary"),
        Line2D([], [], color="tab:red", lw=1.6, ls="--", label="paper's sufficient bound"),
        Line2D([], [], marker="^", ls="", color="tab:orange", mec="black", label="sim oscillates"),
        Line2D([], [], marker="x", ls="", color="tab:red", label="sim diverges"),
        Line2D([], [], marker=".", ls="", color="white", mec="0.3", label="sim ok"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=3 * n, fontsize=7, frameon=False)
    return fig
