"""Figures of simulation results and sweeps. Functions return a
:class:`matplotlib.figure.Figure` built without :mod:`matplotlib.pyplot` (no global state, no
window, Agg rendering); the library never calls ``show()``. Save with
``fig.savefig("run.png")``.

Examples
--------
>>> from aeroguide import Scenario, simulate
>>> fig = plot_run(simulate(Scenario().with_updates({"sim.duration": 2.0})))
>>> [ax.get_title() for ax in fig.axes]
['top view', 'planar guidance force', 'human speed', 'cable tension']
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.figure import Figure

from aeroguide.plots.adaptation import adaptation_series, damping_title, draw_adaptation
from aeroguide.plots.style import LAW_STYLE, metric_label, setting_label

if TYPE_CHECKING:
    from aeroguide.sim.result import SimResult

__all__ = ["LAW_LABELS", "LAW_STYLE", "plot_run", "plot_sweep"]

LAW_LABELS = {"gamma": r"$\Gamma$", "gamma_h": r"$\Gamma_H$"}
"""Mathtext names of the guidance laws (``eqn:controller``, ``eqn:controllerVelFeedback``)."""

_MAX_POINTS = 5000


def _decimate(n: int) -> np.ndarray:
    """Indices of at most about ``_MAX_POINTS`` evenly spaced samples, the last included."""
    idx = np.arange(0, n, max(1, -(-n // _MAX_POINTS)))
    return idx if idx.size == 0 or idx[-1] == n - 1 else np.append(idx, n - 1)


def _spans(mask: np.ndarray) -> list[tuple[int, int]]:
    """Start and end indices (inclusive) of the runs of ``True`` in ``mask``."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    d = np.diff(m.astype(np.int8))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def plot_run(
    result: SimResult, *, steady_state: Any | None = None, title: str | None = None
) -> Figure:
    """Overview of one run: paths, planar force felt vs desired, human speed, tension.

    Panels:

    1. top view (x–y) of the human and robot paths, start points and goals;
    2. planar force felt by the human ``‖f_c,xy‖`` and the desired saturated guidance force
       ``‖γ_xy‖`` (their gap is the force error of ``eqn:cableForce_posCtrlSat``);
    3. human speed ``‖v_H,xy‖``;
    4. cable tension (``eqn:cableForce``) with the slack intervals shaded;
    5. and 6., with ``human.b_h_steps`` or ``controller.adaptation``: the true b_H with the
       estimate b̂_H and its band, and b_A against Theorem 5's bound 4 b_H
       (:mod:`aeroguide.plots.adaptation`).

    The final window of the steady-state metrics is shaded grey in the time plots.

    Parameters
    ----------
    result : SimResult
    steady_state : object, optional
        A predicted steady state with attributes ``felt_force_planar`` [N], ``human_speed``
        [m/s] and ``theorem`` (e.g. :func:`aeroguide.analysis.theory.saturated_steady_state`),
        drawn as dotted lines in panels 2 and 3.
    title : str, optional
        Figure title; default: scenario name, guidance law and dampings.

    Returns
    -------
    matplotlib.figure.Figure
    """
    s = result.scenario
    t = result.t
    sl = _decimate(t.size)
    series = adaptation_series(result)  # b_H steps or adaptation: two more panels
    fig = Figure(figsize=(11.0, 11.0 if series else 7.5), layout="constrained")
    panels = fig.subplots(3 if series else 2, 2).ravel()
    ax_top, ax_f, ax_v, ax_t = panels[:4]
    law = LAW_LABELS.get(s.controller.law, s.controller.law)
    fig.suptitle(title or f"{s.name}: law {law}, {damping_title(s)}")

    # 1. top view
    p_h = result.p_h
    p_r = result.p_v if hasattr(result, "p_v") else result.p_r  # a node's run: the vehicle
    ax_top.plot(p_h[sl, 0], p_h[sl, 1], color="C0", label=r"human $\mathbf{p}_H$")
    ax_top.plot(p_r[sl, 0], p_r[sl, 1], color="C1", ls="--", label=r"robot $\mathbf{p}_R$")
    ax_top.plot(p_h[0, 0], p_h[0, 1], "o", color="C0", ms=5, label="start")
    ax_top.plot(p_h[-1, 0], p_h[-1, 1], "s", color="C0", ms=5, label="end")
    goals = s.reference.goals
    ax_top.plot(
        goals[:, 0], goals[:, 1], "x", color="C3", ms=9, mew=2, label=r"goals $\mathbf{p}_H^r$"
    )
    ax_top.set_aspect("equal", adjustable="datalim")
    ax_top.set(xlabel=r"$x$ [m]", ylabel=r"$y$ [m]", title="top view")
    ax_top.legend(loc="best", fontsize="small")

    # 2. planar force felt vs desired
    f_xy = np.hypot(result.f_c[:, 0], result.f_c[:, 1])
    g_xy = np.hypot(result.gamma[:, 0], result.gamma[:, 1])
    ax_f.plot(t[sl], g_xy[sl], color="C3", ls="--", label=r"desired $\Vert\gamma_{xy}\Vert$")
    ax_f.plot(t[sl], f_xy[sl], color="C0", label=r"felt $\Vert\mathbf{f}_{c,xy}\Vert$")
    ax_f.set(xlabel=r"$t$ [s]", ylabel="force [N]", title="planar guidance force")

    # 3. human speed
    speed = np.hypot(result.v_h[:, 0], result.v_h[:, 1])
    ax_v.plot(t[sl], speed[sl], color="C0", label=r"$\Vert\mathbf{v}_{H,xy}\Vert$")
    ax_v.set(xlabel=r"$t$ [s]", ylabel=r"speed [m/s]", title="human speed")

    if steady_state is not None:
        label = f"predicted ({steady_state.theorem})"
        ax_f.axhline(steady_state.felt_force_planar, color="k", ls=":", lw=1.2, label=label)
        ax_v.axhline(steady_state.human_speed, color="k", ls=":", lw=1.2, label=label)

    # 4. tension and slack
    ax_t.plot(t[sl], result.tension[sl], color="C2", label=r"tension $t_c$")
    slack_label = "slack"
    for i, j in _spans(result.slack):
        ax_t.axvspan(
            t[i],
            t[j] if j > i else t[i] + (t[1] - t[0] if t.size > 1 else 0.0),
            color="C3",
            alpha=0.25,
            lw=0,
            label=slack_label,
        )
        slack_label = None
    ax_t.set(xlabel=r"$t$ [s]", ylabel=r"tension [N]", title="cable tension")

    t_win = t[-1] - result.window
    for ax in (ax_f, ax_v, ax_t):
        ax.axvspan(
            t_win,
            t[-1],
            color="0.85",
            alpha=0.5,
            lw=0,
            zorder=0,
            label="metrics window" if ax is ax_f else None,
        )
        ax.set_xlim(t[0], t[-1])
        ax.set_ylim(bottom=0.0)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    ax_top.grid(True, alpha=0.3)
    if series:
        draw_adaptation(panels[4], panels[5], result, series, sl)
    return fig


def plot_sweep(
    rows: Sequence[Mapping[str, Any]],
    axes: Mapping[str, Sequence[Any]],
    metric: str = "cable_force_planar_mean",
) -> Figure:
    """A metric across a parameter sweep (:mod:`aeroguide.experiments.sweep`), simulated next
    to the theorem's prediction where there is one.

    With one numeric axis (more than one number): the metric against it, markers for the
    simulation and dashed lines for ``predicted_<metric>``, one curve per combination of the
    other axes (e.g. the law). With two numeric axes: one heat map of the simulated metric per
    combination of the other axes.

    Parameters
    ----------
    rows : sequence of mapping
        :meth:`Sweep.rows <aeroguide.experiments.sweep.Sweep.rows>`.
    axes : mapping of str to sequence
        The sweep's axes (:attr:`Sweep.axes <aeroguide.experiments.sweep.Sweep.axes>`).
    metric : str
        A column of ``rows``, e.g. ``"cable_force_planar_mean"`` (the felt force, N).

    Raises
    ------
    ValueError
        An unknown metric, not one or two numeric axes, or more than 6 combinations of the
        other axes.
    """
    if not rows or metric not in rows[0]:
        known = ", ".join(k for k in (rows[0] if rows else {}) if not k.startswith("predicted_"))
        raise ValueError(f"plot metric {metric!r}: must be a column of the sweep ({known})")
    numeric = [k for k, v in axes.items() if len(v) > 1 and all(map(_is_number, v))]
    others = [k for k, v in axes.items() if k not in numeric and len(v) > 1]
    if not 1 <= len(numeric) <= 2:
        raise ValueError(
            f"a sweep plot needs one or two numeric axes with several values; got "
            f"{len(numeric)} ({', '.join(numeric) or 'none'})"
        )
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for row in rows:
        label = ", ".join(f"{k}={LAW_LABELS.get(row[k], row[k])}" for k in others)
        groups.setdefault(label, []).append(row)
    if len(groups) > 6:
        raise ValueError(
            f"a sweep plot shows at most 6 combinations of {others}, got {len(groups)}"
        )
    predicted = f"predicted_{metric}"
    if len(numeric) == 1:
        (key,) = numeric
        fig = Figure(figsize=(7.0, 4.5), layout="constrained")
        ax = fig.subplots()
        for i, (label, rs) in enumerate(groups.items()):
            x = np.array([r[key] for r in rs], dtype=float)
            order = np.argsort(x)
            y = np.array([r[metric] for r in rs], dtype=float)[order]
            style = _group_style(rs, others, i)
            ax.plot(x[order], y, marker=style["marker"], ls="none", color=style["color"],
                    label=f"{label or metric} simulated")  # fmt: skip
            if predicted in rs[0]:
                p = np.array([r[predicted] for r in rs], dtype=float)[order]
                ax.plot(x[order], p, ls=style["ls"], color=style["color"],
                        label=f"{label or metric} predicted")  # fmt: skip
        ax.set_xlabel(setting_label(key))
        ax.set_ylabel(metric_label(metric))
        ax.grid(alpha=0.3)
        fig.legend(loc="outside upper center", ncols=2, fontsize="small")
        return fig
    kx, ky = numeric
    xs, ys = sorted(set(map(float, axes[kx]))), sorted(set(map(float, axes[ky])))
    fig = Figure(figsize=(4.6 * len(groups) + 1.2, 4.2), layout="constrained")
    panels = np.atleast_1d(fig.subplots(1, len(groups), sharey=True))
    values = np.array([r[metric] for r in rows], dtype=float)
    finite = values[np.isfinite(values)]
    lo, hi = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
    for ax, (label, rs) in zip(panels, groups.items(), strict=True):
        z = np.full((len(ys), len(xs)), np.nan)
        for r in rs:
            z[ys.index(float(r[ky])), xs.index(float(r[kx]))] = r[metric]
        mesh = ax.pcolormesh(xs, ys, z, shading="nearest", vmin=lo, vmax=hi, cmap="viridis")
        ax.set_xlabel(setting_label(kx))
        ax.set_title(label or metric)
    panels[0].set_ylabel(setting_label(ky))
    fig.colorbar(mesh, ax=list(panels), label=metric_label(metric))  # one shared scale
    return fig


def _group_style(rows: Sequence[Mapping[str, Any]], others: Sequence[str], i: int) -> dict:
    """The law's style when a group is one law (``controller.law`` swept), else cycle colours."""
    law = rows[0].get("controller.law") if "controller.law" in others else None
    if law in LAW_STYLE:
        return LAW_STYLE[law]
    return {"color": f"C{i}", "ls": ("-", "--", ":", "-.")[i % 4], "marker": "os^vDP"[i % 6]}


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float | np.number) and not isinstance(v, bool)
