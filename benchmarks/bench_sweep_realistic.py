"""Throughput of ``aeroguide sweep --realistic`` end to end, as a user runs it (issue #12 item 5).

Run from the repository root (not a pytest test)::

    python benchmarks/bench_sweep_realistic.py            # warm, best of 3
    python benchmarks/bench_sweep_realistic.py --repeat 1

The command (the worked example of ``docs/scaling.md``) is ``aeroguide sweep --realistic
--set sim.duration=20 --axis realism.sensing.force.latency=0:0.02:5 --axis
realism.subject.kind=passive,reactive --axis robot.b_a=5:25:5 --seeds 4 --allow-unstable
--out DIR --force``:
200 realistic runs of 20 s at dt = 1/800 s (3.2·10⁶ physics steps with sensors, estimator,
tracking and subjects), each time in a fresh process after a first run has filled the numba
cache. Reported: wall time and the CPU time of the child (user + system, both cores; the
steadier number on a shared machine), the simulation's own wall time (``wall_s`` of
``sweep.json``) and runs per CPU second of the whole command.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
from pathlib import Path

from machine import machine_line, timed_aeroguide

ROOT = Path(__file__).resolve().parents[1]
ARGS = ["sweep", "--realistic", "--set", "sim.duration=20",
        "--axis", "realism.sensing.force.latency=0:0.02:5",
        "--axis", "realism.subject.kind=passive,reactive",
        "--axis", "robot.b_a=5:25:5", "--seeds", "4", "--allow-unstable"]  # fmt: skip


def run_once(out: Path) -> tuple[float, float, dict]:
    """Wall and CPU seconds of one command, and its ``sweep.json``."""
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    wall, cpu = timed_aeroguide([*ARGS, "--out", str(out), "--force"], env)
    return wall, cpu, json.loads((out / "sweep.json").read_text())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="warm runs (best kept)")
    args = ap.parse_args(argv)
    print(machine_line(f"load {os.getloadavg()[0]:.1f}"))
    print("aeroguide " + " ".join(ARGS) + " --out DIR --force")
    tmp = Path(tempfile.mkdtemp(prefix="aeroguide-sweep-realistic-bench-"))
    try:
        run_once(tmp)  # fill the cache
        wall, cpu, doc = min((run_once(tmp) for _ in range(args.repeat)), key=lambda r: r[1])
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    n, steps = doc["members"], doc["scenario_steps"]
    print(f"{n} runs, {steps:.3g} physics steps; warm, best of {args.repeat} by CPU time")
    print("| wall [s] | CPU [s] | simulation wall [s] | runs per CPU s | steps per CPU s |")
    print("|---:|---:|---:|---:|---:|")
    print(f"| {wall:.2f} | {cpu:.2f} | {doc['wall_s']:.2f} | {n / cpu:.0f} | {steps / cpu:.3g} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
