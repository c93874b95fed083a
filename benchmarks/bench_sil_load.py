"""The node under load: ``aeroguide plant`` and ``aeroguide node`` beside CPU hogs, with the
self-pause rule on and off.

Run from the repository root (not a pytest test)::

    python benchmarks/bench_sil_load.py                 # 0 and 2 hogs, 200 Hz, 8 s, 2 pairs
    python benchmarks/bench_sil_load.py --hogs 1 --rates 800 --repeat 3

Per run (:func:`aeroguide.experiments.sil.run_sil`): the scenario of ``tests/test_sil.py``
(law Γ, f_z = 15 N), the node with the flight timeouts of ``NodeConfig`` (wrench 50 ms,
handle pose and odometry 100 ms), ``--hogs`` busy-loop processes beside plant and node, DDS
on 127.0.0.1. Each pair runs the rule on (``self_pause.enabled = true``, this release) and
off (``false``: every stream judged by its wall-clock age, release 0.1) back to back, so both
see about the same load. Reported: missed deadlines (the node loop's count), own pauses of
the node (bridged episodes and steps, longest, beyond the bound), stale events, the share of
ticks spent DEGRADED, the plant's largest lag behind the wall clock, and the plant's mean
walking speed over the final 4 s against the offline :func:`aeroguide.simulate`. Results go
to ``benchmarks/sil_load_results.md``.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
from bench_sil import SIL, machine, scheduler_stalls

ROOT = Path(__file__).resolve().parents[1]


def run(duration: float, rate: float, hogs: int, enabled: bool) -> dict:
    from aeroguide.experiments.sil import offline_metrics, run_sil

    sets = [f"{k}={v}" for k, v in SIL.items()]
    node_args = ["--rate", f"{rate:g}", "--node-set", f"self_pause.enabled={str(enabled).lower()}"]
    load = os.getloadavg()[0]
    r = run_sil(sets, node_args=node_args, duration=duration, hogs=hogs, budget=4 * duration)
    d, n, p = r.node["diagnostics"], r.node, r.plant
    ref = offline_metrics(r.plant)["human_speed_mean"]
    speed = p["metrics"]["human_speed_mean"]
    ticks = n["ticks"] + n["missed_deadlines"]
    return {
        "enabled": enabled,
        "load": load,
        "missed": n["missed_deadlines"] / max(1, ticks),
        "self_pauses": d["self_pauses"],
        "self_pause_steps": d["self_pause_steps"],
        "self_pause_max_ms": 1e3 * d["self_pause_max_s"],
        "long_pauses": d["long_pauses"],
        "stale": sum(s["stale_events"] for s in d["streams"].values() if s["required"]),
        "degraded": r.degraded_share,
        "plant_lag_ms": p["max_lag_ms"],
        "ran": p["duration"],
        "speed": speed,
        "offline": ref,
        "diff": (speed - ref) / ref,
    }


HEAD = [
    "| rule | load avg | missed deadlines | own pauses bridged (steps) | longest own pause "
    "[ms] | beyond bound | stale events | ticks DEGRADED | plant max lag [ms] | plant ran [s] "
    "| speed [m/s] | vs offline |",
    "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
]


def row(r: dict) -> str:
    return (
        f"| {'on' if r['enabled'] else 'off (0.1)'} | {r['load']:.1f} | {r['missed']:.1%} | "
        f"{r['self_pauses']} ({r['self_pause_steps']}) | {r['self_pause_max_ms']:.1f} | "
        f"{r['long_pauses']} | {r['stale']} | {r['degraded']:.1%} | {r['plant_lag_ms']:.0f} | "
        f"{r['ran']:.1f} | {r['speed']:.4f} | {r['diff']:+.1%} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=8.0, help="plant run time [s]")
    ap.add_argument("--rates", type=float, nargs="+", default=[200.0], help="node rates [Hz]")
    ap.add_argument("--hogs", type=int, nargs="+", default=[0, 2], help="busy-loop processes")
    ap.add_argument("--repeat", type=int, default=2, help="on/off pairs per rate")
    args = ap.parse_args()
    stalls = scheduler_stalls()
    lines = [
        "# The node under load: SIL beside CPU hogs, self-pause rule on and off",
        "",
        f"`python benchmarks/bench_sil_load.py --duration {args.duration:g} --hogs "
        f"{' '.join(map(str, args.hogs))} --rates {' '.join(f'{r:g}' for r in args.rates)} "
        f"--repeat {args.repeat}` on {time.strftime('%Y-%m-%d %H:%M:%S', time.gmtime())} "
        f"UTC: {machine()}.",
        "",
        "Busy-loop processes (`hogs`, started when the plant's clock starts) beside `aeroguide "
        "plant` and `aeroguide node` (DDS on 127.0.0.1), node with the flight timeouts "
        "(wrench 50 ms, pose and odometry 100 ms), "
        f"scenario of `tests/test_sil.py`, {args.duration:g} s of plant time per run; the "
        "speed is the plant's mean over its final 4 s against the offline run of the same "
        "length. Each on/off pair runs back to back. `load avg` is the machine's 1-min load "
        "average at the start of the run (other work on the machine included).",
        "",
        f"Scheduler baseline before the runs (bare 800 Hz sleep loop, 5 s, no hogs): lateness "
        f"p50 {stalls['p50']:.3f} ms, p99 {stalls['p99']:.3f} ms, max {stalls['max']:.1f} ms.",
        "",
    ]
    for rate, hogs in ((r, h) for r in args.rates for h in args.hogs):
        results = []
        for _ in range(args.repeat):
            for enabled in (True, False):
                results.append(run(args.duration, rate, hogs, enabled))
                print(row(results[-1]), flush=True)
        lines += [f"## node at {rate:g} Hz, {hogs} hogs", "", *HEAD, *map(row, results), ""]
        for enabled in (True, False):
            rs = [r for r in results if r["enabled"] == enabled]
            lines.append(
                f"- rule {'on' if enabled else 'off'}, mean of {len(rs)}: speed "
                f"{np.mean([r['diff'] for r in rs]):+.1%} vs offline, "
                f"{np.mean([r['degraded'] for r in rs]):.1%} of ticks DEGRADED, "
                f"{np.mean([r['missed'] for r in rs]):.1%} deadlines missed, "
                f"{np.mean([r['self_pauses'] for r in rs]):.1f} own pauses bridged per run."
            )
        lines.append("")
    text = "\n".join(lines) + "\n"
    print(text)
    (ROOT / "benchmarks" / "sil_load_results.md").write_text(text)


if __name__ == "__main__":
    main()
