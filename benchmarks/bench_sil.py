"""Software-in-the-loop latency: ``aeroguide plant`` and ``aeroguide node`` over DDS on loopback.

Run from the repository root (not a pytest test)::

    python benchmarks/bench_sil.py                  # 15 s per configuration
    python benchmarks/bench_sil.py --duration 30 --rates 800

Two processes on this machine, Cyclone DDS pinned to 127.0.0.1 in a domain of their own
(:func:`aeroguide.ros2.dds.loopback_config`): the plant publishes the wrench at 800 Hz and
the handle pose and odometry at 100 Hz, the node publishes set-points at ``--rates``. The
scenario is the SIL test's (``tests/test_sil.py``: law Γ, f_z = 15 N). Reported per node rate:

- latency, from the node's report (``aeroguide.ros2.node_loop``): newest input taken
  off DDS → set-point written (``input_to_setpoint``), wrench stamp → set-point written
  (``sensor_to_setpoint``, includes the transport and the wait for the tick), wrench stamp →
  taken (``transport``), and the ``node.step`` call;
- missed deadlines (set-point ticks published more than one period late) and the node's
  stale-stream events;
- the plant's late ticks and its largest lag behind the wall clock;
- the plant's steady-state metrics against the offline ``simulate`` of the same scenario.

The first configuration uses the flight defaults of ``NodeConfig`` (timeouts 50/100 ms); the
machine's scheduler stalls (measured first, with a bare 800 Hz sleep loop) show up there as
stale streams. Results go to ``benchmarks/sil_results.md``.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
from machine import machine_line

ROOT = Path(__file__).resolve().parents[1]
SIL = {"controller.f_z": 15.0, "sim.metrics_window": 4.0}
RELAXED = ["timeouts.wrench=0.25", "timeouts.handle_pose=0.3", "timeouts.odometry=0.3"]


NOTES = """## Notes

- The machine itself pauses processes: a bare sleep-paced loop doing nothing wakes up tens of
  ms late now and then (baseline above). Both processes see these stalls; the plant catches
  up without skipping physics, the node skips the ticks it missed (counted as missed
  deadlines).
- With the flight defaults (wrench timeout 50 ms, pose and odometry 100 ms) a stall longer
  than a timeout is reported as a stale stream: the node goes DEGRADED, brakes and holds
  (no guidance force) and resumes after ``recovery_time``, which is what a flight needs but
  shows up in the steady-state metrics. With the timeouts of the SIL test (0.25–0.3 s) the
  same stalls pass unnoticed and the metrics match the offline run to a few 0.1 %.
- ``sensor_to_setpoint`` includes the wait for the next tick (up to one set-point period,
  1.25 ms at 800 Hz, 5 ms at 200 Hz).
- Since the self-pause rule (``aeroguide.runtime.pause``) a pause of the node's own process no
  longer reads as stale streams; a pause of the plant (its sensor data really late) still
  does. The figures above were measured before that rule; the node under load, with the rule
  on and off, is measured by ``benchmarks/bench_sil_load.py`` (``sil_load_results.md``).
"""


def machine() -> str:
    from importlib.metadata import version

    return machine_line(
        f"cyclonedds {version('cyclonedds')}", f"load average {os.getloadavg()[0]:.2f}"
    )


def scheduler_stalls(seconds: float = 5.0, period: float = 1 / 800) -> dict[str, float]:
    """Lateness of a bare ``time.sleep``-paced loop (no work): what the OS adds."""
    late = []
    c0 = time.perf_counter()
    for k in range(round(seconds / period)):
        due = c0 + (k + 1) * period
        now = time.perf_counter()
        if now < due:
            time.sleep(due - now)
        late.append(time.perf_counter() - due)
    a = np.asarray(late) * 1e3
    return {
        "p50": float(np.percentile(a, 50)),
        "p99": float(np.percentile(a, 99)),
        "max": float(a.max()),
        "over_10ms": int(np.sum(a > 10)),
    }


def run_once(duration: float, rate: float, relaxed: bool) -> dict:
    from aeroguide.experiments.sil import run_sil

    sets = [f"{k}={v}" for k, v in SIL.items()]
    extra = [a for t in RELAXED for a in ("--node-set", t)] if relaxed else []
    r = run_sil(sets, node_args=["--rate", str(rate), *extra], duration=duration)
    return {"plant": r.plant, "node": r.node}


def section(rate: float, relaxed: bool, r: dict) -> list[str]:
    from aeroguide.experiments.sil import offline_metrics

    p, n = r["plant"], r["node"]
    ref = offline_metrics(p)
    lat = n["latency_ms"]
    streams = n["diagnostics"]["streams"]
    stale = {k: v["stale_events"] for k, v in streams.items() if v["required"]}
    title = "relaxed timeouts (the SIL test's)" if relaxed else "flight defaults of NodeConfig"
    lines = [
        f"## node at {rate:g} Hz, {title}",
        "",
        "| latency | samples | p50 [ms] | p99 [ms] | max [ms] |",
        "|---|---:|---:|---:|---:|",
    ]
    names = {
        "input_to_setpoint": "newest input taken → set-point written",
        "sensor_to_setpoint": "wrench stamp → set-point written",
        "transport": "wrench stamp → taken by the node (DDS)",
        "step": "`node.step` call",
    }
    for key, label in names.items():
        s = lat[key]
        lines.append(
            f"| {label} | {s['count']} | {s['p50']:.3f} | {s['p99']:.3f} | {s['max']:.1f} |"
        )
    ticks = n["ticks"]
    lines += [
        "",
        f"Deadlines: {n['missed_deadlines']} missed of {ticks + n['missed_deadlines']} ticks "
        f"({100 * n['missed_deadlines'] / max(1, ticks + n['missed_deadlines']):.1f} %); "
        f"node's own count {n['diagnostics']['deadline_misses']}, overruns "
        f"{n['diagnostics']['overruns']}. States (ticks): {n['states']}. "
        f"Stale events per stream: {stale}.",
        "",
        f"Plant: {p['late_ticks']} of {p['ticks']} sensor ticks late by more than one period, "
        f"largest lag {p['max_lag_ms']:.1f} ms; {p['setpoints']['accepted']} set-points "
        f"accepted, first at {p['first_setpoint_t']} s.",
        "",
        "| metric (final 4 s) | SIL | offline | difference |",
        "|---|---:|---:|---:|",
    ]
    for k, v in p["metrics"].items():
        if k.endswith("_std") or not ref[k]:  # near 0 at steady state: absolute
            d = f"{v - ref[k]:+.2g}"
        else:
            d = f"{(v - ref[k]) / ref[k]:+.2%}"
        lines.append(f"| {k} | {v:.5g} | {ref[k]:.5g} | {d} |")
    return [*lines, ""]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=15.0, help="plant run time [s]")
    ap.add_argument("--rates", type=float, nargs="+", default=[800.0, 200.0])
    args = ap.parse_args()
    stalls = scheduler_stalls()
    lines = [
        "# Software-in-the-loop benchmark results",
        "",
        f"`python benchmarks/bench_sil.py --duration {args.duration:g}` on "
        f"{time.strftime('%Y-%m-%d %H:%M:%S', time.gmtime())} UTC: {machine()}.",
        "",
        "`aeroguide plant` (wrench 800 Hz, pose and odometry 100 Hz) and `aeroguide node` as two "
        "processes over Cyclone DDS on 127.0.0.1; scenario of `tests/test_sil.py` (law Γ, "
        f"f_z = 15 N), {args.duration:g} s of real time per configuration.",
        "",
        f"Scheduler baseline (bare 800 Hz sleep loop, 5 s, no work): lateness p50 "
        f"{stalls['p50']:.3f} ms, p99 {stalls['p99']:.3f} ms, max {stalls['max']:.1f} ms, "
        f"{stalls['over_10ms']} wake-ups more than 10 ms late.",
        "",
    ]
    configs = [(args.rates[0], False)] + [(r, True) for r in args.rates]
    for rate, relaxed in configs:
        lines += section(rate, relaxed, run_once(args.duration, rate, relaxed))
    text = "\n".join(lines) + "\n" + NOTES
    print(text)
    (ROOT / "benchmarks" / "sil_results.md").write_text(text)


if __name__ == "__main__":
    main()
