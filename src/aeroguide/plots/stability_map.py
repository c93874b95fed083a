"""The figure of a stability map (:mod:`aeroguide.experiments.stability_map`): one panel per
law, first axis horizontal, second vertical.

- Every grid point is a cell whose edges lie at the midpoints between neighbouring values in
  the axis' own scale (geometric midpoints on a log axis) and, at the ends, at the first and
  last value: no cell reaches beyond the data, so a coarse grid does not stretch a verdict
  into a range that was not computed. A one-value axis is drawn as a band of ±5 % around it.
- Colour: the settling time of the linear model (log scale) where exactly stable; grey where
  exactly unstable; the exact boundary black along the cell edges between the two; white
  settling-time contours.
- The paper's sufficient bound (Γ_H: ``B_H,xy − B_A,xy/4 ≻ 0``, isotropic: ``b_A < 4 b_H``)
  as its closed form, dashed red (:func:`paper_bound`), not as a contour of the grid: the line
  ``b_A = 4 b_H`` over a b_H × b_A map, ``b_A = 4 λ_min(B_H,xy)`` or ``b_H = λ_max(B_A,xy)/4``
  when one of the two is an axis; with neither, or for Γ (no bound on the gains), the
  subtitle says whether the conditions hold at every point.
- The simulated points as markers: ok, oscillating, growing, diverged.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import ListedColormap, LogNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from aeroguide.plots import LAW_LABELS
from aeroguide.plots.style import setting_label

__all__ = ["cell_edges", "paper_bound", "plot_stability_map"]

B_A, B_H = "robot.b_a", "human.b_h"
MARKERS = (
    ("ok", ".", "white", "sim ok"),
    ("oscillating", "^", "tab:orange", "sim oscillates"),
    ("growing", "v", "magenta", "sim grows"),
    ("diverged", "x", "tab:red", "sim diverges"),
)


def _log_axis(v: np.ndarray) -> bool:
    return bool(v.min() > 0 and v.max() / v.min() > 20)


def cell_edges(v: np.ndarray, log: bool) -> np.ndarray:
    """Cell edges (n + 1,) of the increasing values ``v`` (module notes).

    >>> cell_edges(np.array([1.0, 4.0, 16.0]), log=True).tolist()
    [1.0, 2.0, 8.0, 16.0]
    >>> cell_edges(np.array([0.0, 1.0, 3.0]), log=False).tolist()
    [0.0, 0.5, 2.0, 3.0]
    """
    v = np.asarray(v, dtype=float)
    if v.size == 1:
        w = 0.05 * abs(v[0]) or 0.05
        return np.array([v[0] - w, v[0] + w]) if not log else v[0] * np.array([0.95, 1.05])
    mid = np.sqrt(v[1:] * v[:-1]) if log else 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0]], mid, [v[-1]]])


def paper_bound(smap: Any, law: str) -> tuple[str, np.ndarray, np.ndarray] | None:
    """The paper's sufficient bound of ``law`` in the map's coordinates as a line
    ``(label, x, y)`` over the axes' range (module notes), or ``None`` when it is no line."""
    if law != "gamma_h":
        return None
    k0, k1 = smap.axes
    lo_hi = {k: (min(v), max(v)) for k, v in smap.axes.items()}
    h = smap.base.human.B_H[:2, :2]
    a = smap.base.robot.B_A[:2, :2]
    if {k0, k1} == {B_A, B_H}:
        b_h = np.array(lo_hi[B_H])
        pts = {B_H: b_h, B_A: 4.0 * b_h}
        label = "paper: b_A = 4 b_H"
    elif B_A in (k0, k1):
        other = k1 if k0 == B_A else k0
        lim = 4.0 * float(np.linalg.eigvalsh(h).min())
        pts = {other: np.array(lo_hi[other]), B_A: np.array([lim, lim])}
        label = f"paper: b_A = 4 λ_min(B_H) = {lim:.4g} kg/s"
    elif B_H in (k0, k1):
        other = k1 if k0 == B_H else k0
        lim = float(np.linalg.eigvalsh(a).max()) / 4.0
        pts = {other: np.array(lo_hi[other]), B_H: np.array([lim, lim])}
        label = f"paper: b_H = λ_max(B_A)/4 = {lim:.4g} kg/s"
    else:
        return None
    return label, pts[k0], pts[k1]


def _boundary(ex: np.ndarray, xe: np.ndarray, ye: np.ndarray) -> list:
    """Segments along the cell edges between exactly stable and unstable neighbours."""
    seg = []
    for i, j in zip(*np.nonzero(ex[1:, :] != ex[:-1, :]), strict=True):
        seg.append([(xe[i + 1], ye[j]), (xe[i + 1], ye[j + 1])])
    for i, j in zip(*np.nonzero(ex[:, 1:] != ex[:, :-1]), strict=True):
        seg.append([(xe[i], ye[j + 1]), (xe[i + 1], ye[j + 1])])
    return seg


def plot_stability_map(smap: Any) -> Figure:
    """A :class:`~matplotlib.figure.Figure` of ``smap`` (module notes)."""
    k0, k1 = smap.axes
    x, y = (np.asarray(smap.axes[k], float) for k in (k0, k1))
    ix, iy = np.argsort(x, kind="stable"), np.argsort(y, kind="stable")
    x, y = x[ix], y[iy]
    logx, logy = _log_axis(x), _log_axis(y)
    xe, ye = cell_edges(x, logx), cell_edges(y, logy)

    def grid(a):
        return np.asarray(a)[np.ix_(ix, iy)]

    n = len(smap.laws)
    fig = Figure(figsize=(5.2 * n + 1.2, 4.8), layout="constrained")
    axs = fig.subplots(1, n, squeeze=False)[0]
    st_all = np.concatenate([smap.settling_time_s[law].ravel() for law in smap.laws])
    good = st_all[np.isfinite(st_all) & (st_all > 0)]
    # colour range: up to the 98th percentile (next to the boundary τ → ∞ would squash it)
    top = float(np.percentile(good, 98)) if good.size else 0.0
    norm = LogNorm(good.min(), max(top, good.min() * 1.01)) if good.size else None
    X, Y = np.meshgrid(x, y, indexing="ij")
    grey = ListedColormap(["0.62"])
    mesh = None
    for ax, law in zip(axs, smap.laws, strict=True):
        ex = grid(smap.exact_stable[law]).astype(bool)
        st = np.where(ex, grid(smap.settling_time_s[law]), np.nan)
        st = np.where(st > 0, st, np.nan)
        ax.pcolormesh(xe, ye, np.where(ex, np.nan, 1.0).T, cmap=grey, shading="flat")
        if norm is not None:
            mesh = ax.pcolormesh(xe, ye, st.T, cmap="viridis", norm=norm, shading="flat")
            if np.isfinite(st).sum() > 3 and min(st.shape) > 1:
                lv = [v for v in (1, 2, 5, 10, 20, 50, 100, 200, 500) if norm.vmin < v < norm.vmax]
                if lv:
                    cs = ax.contour(X, Y, st, levels=lv, colors="white", linewidths=0.7)
                    ax.clabel(cs, fmt="%g s", fontsize=7)
        seg = _boundary(ex, xe, ye)
        if seg:
            ax.add_collection(LineCollection(seg, colors="black", linewidths=1.8, zorder=2))
        bound = paper_bound(smap, law)
        note = ""
        if bound is not None:
            ax.plot(bound[1], bound[2], color="tab:red", lw=1.6, ls="--", zorder=2)
        else:
            ps = smap.paper_stable[law]
            note = (
                "\npaper's conditions hold at every point"
                if ps.all()
                else "\npaper's conditions hold nowhere"
                if not ps.any()
                else ""
            )
        s = grid(smap.sim_status[law])
        for status, mk, col, _ in MARKERS:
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
        if logx:
            ax.set_xscale("log")
        if logy:
            ax.set_yscale("log")
        ax.set_xlim(xe[0], xe[-1])
        ax.set_ylim(ye[0], ye[-1])
        ax.set_xlabel(setting_label(k0))
        ax.set_ylabel(setting_label(k1))
        title = f"{LAW_LABELS.get(law, law)}: {smap.model} model, {smap.operating_point}"
        if bound is not None:
            title += f"\n{bound[0]}"
        ax.set_title(title + note, fontsize=9)
    if mesh is not None:
        fig.colorbar(mesh, ax=list(axs), label="settling time (5 %, linear) [s]", extend="max")
    handles = [
        Patch(color="0.62", label="exactly unstable"),
        Line2D([], [], color="black", lw=1.8, label="exact boundary"),
        Line2D([], [], color="tab:red", lw=1.6, ls="--", label="paper's sufficient bound"),
    ] + [
        Line2D([], [], marker=mk, ls="", color=col, mec="0.3" if mk != "x" else None, label=lab)
        for _, mk, col, lab in MARKERS
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=4, fontsize=7, frameon=False)
    return fig
