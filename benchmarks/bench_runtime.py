"""Per-message processing cost of the controller runtime (``aeroguide.runtime``) from Python.

Run from the repository root (not a pytest test)::

    python benchmarks/bench_runtime.py             # 20,000 set-point ticks (25 s at 800 Hz)
    python benchmarks/bench_runtime.py --ticks 4000

The node is fed a simulated run of the default scenario under Γ_H (b_A = 60 kg/s,
b_H = 15 kg/s) at the paper's rates (section ``sec:experimental_validation``): the wrench and a
set-point at every 800 Hz tick, the handle pose and the odometry at every 8th tick (100 Hz).
Each call is timed on its own with ``time.perf_counter_ns`` (its overhead, ~50 ns, included),
warm (compiled code loaded before timing), garbage collector on as in a real process. The
"wrench + step" row is the work per 800 Hz tick without the 100 Hz streams; the "tick" row adds
them on the ticks where they arrive. The target is p99 < 100 µs per message. Results go to
``benchmarks/runtime_results.md``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from machine import machine_line

ROOT = Path(__file__).resolve().parents[1]
TARGET_P99_US = 100.0
RATE = 800.0
EVERY = 8


def machine() -> str:
    import numba
    import scipy

    return machine_line(
        f"numpy {np.__version__}", f"scipy {scipy.__version__}", f"numba {numba.__version__}"
    )


def feed(ticks: int, source: str, adaptation: str = "none") -> dict[str, np.ndarray]:
    """Time every call of a node fed a simulated run; durations in µs per call kind
    (``adaptation``: ``controller.adaptation`` of the node, issue #11)."""
    from aeroguide import Scenario, simulate
    from aeroguide.runtime import GuidanceNode, NodeConfig, NodeState

    s = Scenario().with_updates(
        {
            "controller.law": "gamma_h",
            "robot.b_a": 60.0,
            "human.b_h": 15.0,
            "sim.duration": ticks / RATE,
            "sim.dt": 0.5 / RATE,
            "sim.control_dt": 1.0 / RATE,
            "sim.record_every": 2,
        }
    )
    res = simulate(s, allow_unstable=True)  # b_A = 60 = 4 b_H: the paper's gain, on the bound
    s = s.with_updates({"controller.adaptation": adaptation})
    node = GuidanceNode(s, NodeConfig(estimator={"method": source}))
    node.start(0.0)
    t_all, x_all, w_all = res.t, res.x, -res.f_c
    n = min(ticks, t_all.size)
    ns = time.perf_counter_ns
    out = {k: np.empty(n) for k in ("wrench", "step", "wrench+step", "tick")}
    pose, odom, report = [], [], []
    build = report_builder(adaptation)
    guiding = 0
    for k in range(n):
        t, x, w = float(t_all[k]), x_all[k], w_all[k]
        extra = 0
        if k % EVERY == 0:
            c0 = ns()
            node.on_handle_pose(t, x[0:3])
            c1 = ns()
            node.on_odometry(t, x[6:9], x[9:12])
            c2 = ns()
            pose.append(c1 - c0)
            odom.append(c2 - c1)
            extra = c2 - c0
        c0 = ns()
        node.on_wrench(t, w)
        c1 = ns()
        sp = node.step(t)
        c2 = ns()
        guiding += sp.state is NodeState.GUIDING
        if build is not None and k % EVERY == 0:  # aeroguide node: ≤ 100 Hz, after the step
            c0 = ns()
            build(k, str(sp.state), node.adaptation_values())
            report.append(ns() - c0)
        out["wrench"][k] = c1 - c0
        out["step"][k] = c2 - c1
        out["wrench+step"][k] = c2 - c0
        out["tick"][k] = c2 - c0 + extra
    out["handle_pose"] = np.array(pose, dtype=float)
    out["odometry"] = np.array(odom, dtype=float)
    if report:
        out["_report"] = np.array(report, dtype=float) / 1e3
    d = node.diagnostics
    # GUIDING from the first v_H estimate (second handle pose, t = 10 ms) to the end
    assert guiding == n - EVERY, f"unexpected states: {d.transitions}"
    out["_node_step_p99"] = np.array([d.step_time.p99 * 1e6])
    out["_latency"] = np.array([d.latency.median * 1e6, d.latency.p99 * 1e6])
    return {k: v / 1e3 if not k.startswith("_") else v for k, v in out.items()}


def report_builder(adaptation: str):
    """The work ``aeroguide node`` adds per adaptation report (issue #11): the values, the
    ``DiagnosticArray`` and its CDR bytes (the DDS sample when cyclonedds is installed, else
    the bag's typestore message); None without adaptation."""
    if adaptation == "none":
        return None
    from aeroguide.ros2 import adaptation_topic as A

    try:
        import cyclonedds  # noqa: F401

        return lambda k, state, row: A.adaptation_sample(k, adaptation, state, row).serialize(
            use_version_2=False
        )
    except ImportError:
        from aeroguide.ros2.messages import serialize

        return lambda k, state, row: serialize(A.adaptation_message(k, adaptation, state, row))


def row(name: str, x: np.ndarray) -> str:
    med, p99 = np.percentile(x, [50, 99])
    ok = "met" if p99 < TARGET_P99_US else "NOT met"
    return (
        f"| {name} | {x.size} | {med:.2f} | {p99:.2f} | {np.percentile(x, 99.9):.2f} | "
        f"{x.max():.1f} | {ok} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=20_000, help="set-point ticks at 800 Hz")
    args = ap.parse_args()
    lines = [
        "# Runtime benchmark results",
        "",
        f"`python benchmarks/bench_runtime.py --ticks {args.ticks}` on "
        f"{time.strftime('%Y-%m-%d %H:%M:%S', time.gmtime())} UTC: {machine()}.",
        "",
        "Per-call processing cost from Python of `GuidanceNode` fed a simulated Γ_H run "
        "(wrench + set-point at 800 Hz, handle pose + odometry at 100 Hz), warm, GC on. "
        f"Target: p99 < {TARGET_P99_US:.0f} µs per message.",
        "",
    ]
    header = [
        "| call | calls | median [µs] | p99 [µs] | p99.9 [µs] | max [µs] | p99 target |",
        "|---|---:|---:|---:|---:|---:|---|",
    ]
    cases = [(s, "none") for s in ("savgol", "kalman", "finite_difference", "gait_ekf")]
    cases += [("savgol", "rls"), ("savgol", "kalman")]
    for source, adaptation in cases:
        r = feed(args.ticks, source, adaptation)
        title = f"## velocity_source = `{source}`"
        if adaptation != "none":
            title += f", controller.adaptation = `{adaptation}`"
        lines += [title, "", *header]
        names = {
            "wrench": "`on_wrench`",
            "step": "`step`",
            "wrench+step": "`on_wrench` + `step` (one 800 Hz tick)",
            "handle_pose": f"`on_handle_pose` (with the {source} update)",
            "odometry": "`on_odometry`",
            "tick": "whole tick (incl. 100 Hz pose + odometry when due)",
        }
        lines += [row(label, r[key]) for key, label in names.items()]
        lat = r["_latency"]
        lines += [
            "",
            f"Node's own diagnostics: step processing p99 {r['_node_step_p99'][0]:.2f} µs; "
            f"message-in → set-point-out latency median {lat[0]:.2f} µs, p99 {lat[1]:.2f} µs "
            "(in-process, no transport).",
            "",
        ]
        if "_report" in r:
            q = np.percentile(r["_report"], [50, 99])
            lines += [
                f"Adaptation report (`adaptation_values` + `DiagnosticArray` + CDR bytes), "
                f"which `aeroguide node` builds after the set-point at ≤ 100 Hz (every "
                f"{EVERY}th tick here): median {q[0]:.2f} µs, p99 {q[1]:.2f} µs over "
                f"{r['_report'].size} reports; not in the set-point's path or latency.",
                "",
            ]
    text = "\n".join(lines)
    print(text)
    (ROOT / "benchmarks" / "runtime_results.md").write_text(text)


if __name__ == "__main__":
    main()
