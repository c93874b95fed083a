"""Stop-and-go under Γ (issue 10, item 6): the figure and numbers of docs/stability.md.

The exact lifted node loop with the reproduction's realism and a reactive subject
(:mod:`aeroguide.analysis.stop_go`) over instructed speed v̄_H × b_A for Γ and Γ_H, and over
reaction delay × speed-keeping time constant under Γ at Table I's 0.2 m/s: the damping ratio of
the least damped oscillatory mode, the points with no steady walk (felt force below the stop
threshold), and the lightly damped contour ζ = 0.1. Writes ``docs/figures/stop_go_map.png`` and
``benchmarks/stop_go_map.json``.

Run: ``PYTHONPATH=src python benchmarks/stop_go_map.py`` (``--plot``: redraw from the JSON;
``--sim``: redo only the simulations).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from aeroguide.analysis.stop_go import ZETA_LIGHT, subject_modes
from aeroguide.experiments.reproduce import ReproduceConfig
from aeroguide.realism import Subject

ROOT = Path(__file__).resolve().parents[1]
CFG = ReproduceConfig()


def nominal(v: float, delay: float = 0.2, tau_keep: float = 1.5) -> Subject:
    """The reproduction's nominal subject (every trait factor 1) at v̄_H = ``v``."""
    p = CFG.population
    return Subject(
        m_h=p.m_h, b_h=CFG.gamma_xy / v, v_target=v, tau_keep=tau_keep, tau_oral=p.tau_oral,
        reaction_delay=delay, f_perceive=p.f_perceive, f_follow=p.f_follow, gait_ratio=0.0,
    )  # fmt: skip


def grid_speed_ba(law: str, speeds, b_as):
    base = CFG.base_scenario().with_updates({"controller.law": law})
    sc, sub = [], []
    for b in b_as:
        for v in speeds:
            sc.append(base.with_updates({"robot.b_a": float(b)}))
            sub.append(nominal(float(v)))
    m = subject_modes(sc, CFG.realism, sub)
    return {k: np.asarray(m[k]).reshape(len(b_as), len(speeds)) for k in m if k != "why"}


def grid_delay_keep(delays, keeps, v=0.2, b_a=None):
    base = CFG.base_scenario().with_updates(
        {"controller.law": "gamma", "robot.b_a": b_a or CFG.b_a_gamma}
    )
    sub = [nominal(v, float(d), float(k)) for k in keeps for d in delays]
    m = subject_modes([base] * len(sub), CFG.realism, sub)
    return {k: np.asarray(m[k]).reshape(len(keeps), len(delays)) for k in m if k != "why"}


def simulate_grid(speeds, b_as) -> dict:
    """Γ over the same grid in the realistic simulator with the nominal subject: gate switches
    (stop/go decisions) in the 80 s window, ``stop_and_go_cycles`` and ``slack_fraction``, for
    the full subject (gait ripple 0.2, oscillation detector on) and the linear one (both off)."""
    from aeroguide.sim.realistic import simulate_realistic_batch
    from aeroguide.sim.realistic_result import RealisticRun

    base = CFG.base_scenario().with_updates({"controller.law": "gamma"})
    out = {}
    for name, upd in (("full", {"gait_ratio": 0.2}),
                      ("linear", {"stiffening": 0.0, "slowing": 0.0})):  # fmt: skip
        runs = [
            RealisticRun(base.with_updates({"robot.b_a": float(b)}),
                         nominal(float(v)).model_copy(update=upd), CFG.realism)
            for b in b_as for v in speeds
        ]  # fmt: skip
        res = simulate_realistic_batch(runs, record_every=8)
        sw, cyc, slack = [], [], []
        for r in res:
            k = r.t >= r.t[-1] - CFG.window
            sw.append(int(np.sum(np.abs(np.diff(r.signal("cue_gate")[k])) > 0)))
            cyc.append(int(r.metrics["stop_and_go_cycles"]))
            slack.append(float(r.metrics["slack_fraction"]))
        shape = (len(b_as), len(speeds))
        out[name] = {"switches": np.reshape(sw, shape).tolist(),
                     "cycles": np.reshape(cyc, shape).tolist(),
                     "slack": np.reshape(slack, shape).tolist()}  # fmt: skip
    return out


def overlay(ax, x, y, sim) -> None:
    """Mark the grid points where the simulated subject stops and goes (gate switches)."""
    yy, xx = np.meshgrid(y, x, indexing="ij")
    full = np.array(sim["full"]["switches"]) > 0
    lin = np.array(sim["linear"]["switches"]) > 0
    ax.plot(
        xx[full],
        yy[full],
        "o",
        mfc="none",
        mec="w",
        ms=11,
        label="Γ simulated: the subject stops and goes (gait ripple, oscillation detector)",
    )
    ax.plot(xx[lin], yy[lin], "k.", ms=6,
            label="Γ simulated: stops and goes without them (the linear model's)")  # fmt: skip


def panel(ax, x, y, g, title, xl, yl, key="zeta", marks=()):
    walk = g["walk"]
    z = np.where(walk, np.nan_to_num(g[key], nan=1.0), np.nan)  # NaN: no lingering mode
    pc = ax.pcolormesh(x, y, z, shading="nearest", cmap="viridis", vmin=-0.1, vmax=0.5)
    ax.pcolormesh(x, y, np.where(walk, np.nan, 1.0), shading="nearest", cmap="Greys",
                  vmin=0, vmax=2)  # fmt: skip
    if np.isfinite(z).sum() > 3 and np.nanmin(z) < ZETA_LIGHT < np.nanmax(z):
        ax.contour(x, y, z, [ZETA_LIGHT], colors="r")
    yy, xx = np.meshgrid(y, x, indexing="ij")
    un = walk & (g["radius"] >= 1)
    ax.plot(xx[un], yy[un], "rx", ms=8, zorder=5)
    for mx, my in marks:
        ax.plot(mx, my, "w*", ms=12, mec="k")
    ax.set(title=title, xlabel=xl, ylabel=yl)
    return pc


def compute() -> dict:
    t0 = time.perf_counter()
    speeds = np.array([0.05, 0.075, 0.1, 0.125, 0.15, 0.2, 0.25, 0.3])
    ba_g = np.geomspace(5.0, 40.0, 10)
    ba_h = np.geomspace(5.0, 200.0, 8)
    g = grid_speed_ba("gamma", speeds, ba_g)
    h = grid_speed_ba("gamma_h", speeds, ba_h)
    delays = np.array([0.0, 0.1, 0.2, 0.3, 0.5])
    keeps = np.array([0.5, 1.0, 1.5, 2.5, 4.0])
    d = grid_delay_keep(delays, keeps)
    sim = simulate_grid(speeds, ba_g)

    def js(grid):
        return {k: np.where(np.isfinite(v), v, None).tolist() if v.dtype.kind == "f"
                else v.tolist() for k, v in grid.items()}  # fmt: skip

    return {
        "speeds": speeds.tolist(), "b_a_gamma": ba_g.tolist(), "b_a_gamma_h": ba_h.tolist(),
        "delays": delays.tolist(), "tau_keep": keeps.tolist(), "zeta_light": ZETA_LIGHT,
        "gamma": js(g), "gamma_h": js(h), "delay_keep": js(d), "gamma_sim": sim,
        "seconds": time.perf_counter() - t0,
    }  # fmt: skip


def plot(data: dict, out: Path) -> None:
    def arr(grid):
        return {k: np.array(v, dtype=bool if k == "walk" else float) for k, v in grid.items()}

    g, h, d = arr(data["gamma"]), arr(data["gamma_h"]), arr(data["delay_keep"])
    speeds, ba_g, ba_h = (np.array(data[k]) for k in ("speeds", "b_a_gamma", "b_a_gamma_h"))
    delays, keeps = np.array(data["delays"]), np.array(data["tau_keep"])
    fig, axs = plt.subplots(1, 4, figsize=(19, 4.8), constrained_layout=True)
    vs, sp = "v̄_H [m/s]", "b_A [kg/s]"
    table = [(v, CFG.b_a_gamma) for v in CFG.speeds]
    marks_h = list(zip(CFG.speeds, CFG.b_a_gamma_h, strict=True))
    panel(axs[0], speeds, ba_g, g, "Γ: least damped mode (all)", vs, sp, marks=table)
    panel(axs[1], speeds, ba_h, h, "Γ_H: least damped mode (all)", vs, sp, marks=marks_h)
    panel(axs[2], speeds, ba_g, g, "Γ: least damped lateral mode", vs, sp, "lat_zeta", table)
    if "gamma_sim" in data:
        for ax in axs[0], axs[2]:
            overlay(ax, speeds, ba_g, data["gamma_sim"])
        fig.legend(
            *axs[0].get_legend_handles_labels(), loc="outside lower center", ncol=2, facecolor="0.6"
        )
    pc = panel(axs[3], delays, keeps, d, f"Γ lateral, b_A = {CFG.b_a_gamma:g} kg/s, 0.2 m/s",
               "reaction delay [s]", "τ_keep [s]", "lat_zeta", [(0.2, 1.5)])  # fmt: skip
    for ax in axs[:3]:
        ax.set_yscale("log")
    fig.colorbar(pc, ax=axs, label="damping ratio ζ (top colour: ≥ 0.5 or no lingering mode)")
    fig.suptitle(
        "grey: no steady walk (felt force ≤ f_perceive: stop-and-go from the force level); "
        f"red contour ζ = {ZETA_LIGHT:g}; ×: unstable (any mode); ★: the paper's gains"
    )
    fig.savefig(out, dpi=100)


def main() -> None:
    js = ROOT / "benchmarks" / "stop_go_map.json"
    if "--plot" in sys.argv:  # redraw from the stored numbers
        data = json.loads(js.read_text())
    elif "--sim" in sys.argv:  # only the simulations again
        data = json.loads(js.read_text())
        data["gamma_sim"] = simulate_grid(np.array(data["speeds"]), np.array(data["b_a_gamma"]))
        js.write_text(json.dumps(data))
    else:
        data = compute()
        js.write_text(json.dumps(data))
    out = ROOT / "docs" / "figures" / "stop_go_map.png"
    plot(data, out)
    print(f"{out}; map computed in {data['seconds']:.0f} s")


if __name__ == "__main__":
    main()
