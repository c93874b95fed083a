"""End-to-end time of ``aeroguide sweep`` with 10,000 members, as a user runs it.

Run from the repository root (not a pytest test)::

    python benchmarks/bench_sweep.py                      # warm (best of 3) and cold
    python benchmarks/bench_sweep.py --before /path/src   # also another source tree, same run

The command is ``aeroguide sweep --axis human.b_h=10:60:100 --axis robot.b_a=5:40:100 --set
sim.duration=10 --out DIR --force`` (10,000 members of 10 s, 10⁸ scenario-steps, the files
written), each time in a fresh process. *Warm*: the numba cache is filled by a first run,
then the best of ``--repeat`` runs is reported. *Cold*: ``NUMBA_CACHE_DIR`` points at a new
empty folder (the in-tree cache is left alone), so everything the command runs is compiled.
With ``--before SRC`` the same command runs on the source tree ``SRC`` (``PYTHONPATH=SRC``,
e.g. a ``git archive`` of the base commit), alternating with this tree, so that both see the
same machine load; the ratios before/after are printed. Wall time and the CPU time of the
child (user + system, both cores) are reported: on a shared machine the CPU time is the
steadier number. Target: warm ≤ 3 s wall on 2 cores.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
from pathlib import Path

from machine import machine_line, timed_aeroguide

ROOT = Path(__file__).resolve().parents[1]
TARGET_S = 3.0
ARGS = ["sweep", "--axis", "human.b_h=10:60:100", "--axis", "robot.b_a=5:40:100",
        "--set", "sim.duration=10"]  # fmt: skip


def run_once(src: Path, out: Path, cache_dir: Path | None = None) -> tuple[float, float]:
    """Wall and CPU seconds of one ``aeroguide sweep`` on the sources ``src``."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = str(cache_dir)
    return timed_aeroguide([*ARGS, "--out", str(out), "--force"], env)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--before", type=Path, help="another source tree (its src folder)")
    ap.add_argument("--repeat", type=int, default=3, help="warm runs per tree (best kept)")
    ap.add_argument("--no-cold", action="store_true", help="skip the cold-cache runs")
    args = ap.parse_args(argv)
    trees = {"after": ROOT / "src"}
    if args.before is not None:
        trees = {"before": args.before.resolve(), **trees}
    load = os.getloadavg()[0]
    print(machine_line(f"load {load:.1f}"))
    print("aeroguide " + " ".join(ARGS) + " --out DIR --force")
    tmp = Path(tempfile.mkdtemp(prefix="aeroguide-sweep-bench-"))
    try:
        for name, src in trees.items():
            run_once(src, tmp / name)  # fill the cache
        warm: dict[str, list[tuple[float, float]]] = {name: [] for name in trees}
        for _ in range(args.repeat):
            for name, src in trees.items():
                warm[name].append(run_once(src, tmp / name))
        cold = {}
        if not args.no_cold:
            for name, src in trees.items():
                cold[name] = run_once(src, tmp / name, cache_dir=tmp / f"cache-{name}")
        print(f"{'tree':8s} {'warm wall [s]':>14s} {'warm CPU [s]':>13s} "
              f"{'cold wall [s]':>14s} {'cold CPU [s]':>13s}")  # fmt: skip
        best = {}
        for name in trees:
            wall = min(w for w, _ in warm[name])
            cpu = min(c for _, c in warm[name])
            best[name] = (wall, cpu)
            cw, cc = cold.get(name, (float("nan"), float("nan")))
            print(f"{name:8s} {wall:14.2f} {cpu:13.2f} {cw:14.2f} {cc:13.2f}")
        if "before" in best:
            (bw, bc), (aw, ac) = best["before"], best["after"]
            print(f"before/after, warm: {bw / aw:.2f}× wall, {bc / ac:.2f}× CPU")
            if cold:
                print(
                    f"before/after, cold: {cold['before'][0] / cold['after'][0]:.2f}× wall, "
                    f"{cold['before'][1] / cold['after'][1]:.2f}× CPU"
                )
        verdict = "meets" if best["after"][0] <= TARGET_S else "misses"
        print(f"warm wall {best['after'][0]:.2f} s ({verdict} the {TARGET_S:g} s target; "
              f"load average {load:.1f} at the start)")  # fmt: skip
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
