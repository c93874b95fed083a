"""Throughput and accuracy of the compiled simulator against solve_ivp baselines.

Run from the repository root (not a pytest test)::

    python benchmarks/bench_sim.py            # full: 60 s scenario, 10,000-scenario batch
    python benchmarks/bench_sim.py --quick    # a few seconds: 10 s scenario, 1,000 scenarios

Everything runs in one process, in this order:

(e) tight reference: ``simulate_reference`` (DOP853, rtol = atol = 1e-12, exact slack/taut and
    saturation events) on the default scenario in continuous mode (the paper's ODE);
(a) baseline: ``solve_ivp(f, method="RK45", max_step=dt)`` with ``f`` a plain NumPy
    transcription of the closed loop (``benchmarks/numpy_baseline.py``): what one writes
    with SciPy alone;
(a') the same solver on aeroguide's own ``closed_loop_rhs`` (the compiled equations called
    from Python): the hardest baseline, whose cost is almost all solve_ivp's own overhead;
(b) ``solve_ivp(closed_loop_rhs, method="RK45")`` at its default tolerances;
(c) compiled ``simulate()`` (RK4, dt, trajectory at the default ``sim.record_dt``, 100 Hz),
    warm: the first call (compile or cache load) is timed and reported separately; (c0) the
    same with every physics step recorded;
(d) ``simulate_batch`` over a grid of b_h × b_a × law (shorter duration), warm;
CLI: ``aeroguide simulate --set sim.duration=1 --json`` with an empty numba cache (cold) and
    again (warm), in fresh processes; then ``aeroguide simulate --json`` for 600 s and 10 h
    (``--quick``: 60 s and 1 h), wall time and peak memory (``os.wait4``) of each process.

Throughput is physics steps of the ``dt`` grid per second (T/dt divided by the wall time), for
the batch scenario-steps per second; ratios are against (a), and also given against (a').
Repeats: (a) and (d) run ``--repeats`` times (default 3), (c) and (c0) ``KERNEL_REPEATS``
times; the ratios compare medians (wall time, and for the single run CPU time too), and each
row shows its min–max; the load average before and after is reported.
Errors are the max-abs difference of the final state from (e). Results go to
``benchmarks/results.md`` and ``results.json``.
The script only reports; the targets are printed next to the numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

import numba
import numpy as np
from machine import cpu_model, usable_cores

if TYPE_CHECKING:
    from aeroguide import Scenario

ROOT = Path(__file__).resolve().parents[1]
KERNEL_REPEATS = 21
"""Calls of (c) and (c0) per run (each ≈ 5 ms): their median is reported."""
TARGETS = {
    "single_ratio": 1500.0,  # (c) vs (a), steps/s
    "single_error": 1e-6,  # (c) final-state error
    "batch_ratio": 10000.0,  # (d) scenario-steps/s vs (a) steps/s (issue #12)
    "cli_cold_s": 5.0,
    "cli_warm_s": 1.0,
    "cli_600_ratio": 1000.0,  # aeroguide simulate --json, 600 s, vs (a)
    "cli_long_mb": 300.0,  # peak RSS of the 10 h run
    "cli_long_of_kernel": 0.5,  # its throughput / the kernel's warm throughput
}


def machine() -> dict:
    """CPU model, core counts and library versions."""
    import numba
    import scipy

    cpu, usable = cpu_model(), usable_cores()
    return {
        "cpu": cpu,
        "nproc": usable,
        "cpu_count": os.cpu_count(),
        "numba_threads": numba.config.NUMBA_NUM_THREADS,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "platform": platform.platform(),
    }


def sampled(fn, repeat: int) -> tuple[dict, object]:
    """Run ``fn`` ``repeat`` times: wall and CPU time per call [s], median, min and max (the
    comparable figure is the median; the spread shows the machine's noise), and the last
    result. CPU time is the process's (:func:`time.process_time`, all threads)."""
    walls, cpus, out = [], [], None
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    stats = {"repeats": repeat}
    for key, xs in (("wall", walls), ("cpu", cpus)):
        stats[f"{key}_s"] = float(np.median(xs))
        stats[f"{key}_min_s"], stats[f"{key}_max_s"] = float(min(xs)), float(max(xs))
    return stats, out


def timed(fn, repeat: int = 1):
    """Best wall time of ``repeat`` calls [s] and the last result."""
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_solvers(quick: bool, repeats: int) -> tuple[dict, object]:
    from scipy.integrate import solve_ivp

    from aeroguide import Scenario, simulate
    from aeroguide.sim.reference import closed_loop_rhs, simulate_reference

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from numpy_baseline import numpy_closed_loop_rhs

    duration = 10.0 if quick else 60.0
    s = Scenario().with_updates({"sim.control_mode": "continuous", "sim.duration": duration})
    dt, n = s.sim.dt, s.sim.n_steps
    t_end, x0 = n * dt, s.initial_state()
    rows: dict[str, dict] = {}

    wall, ref = timed(lambda: simulate_reference(s, rtol=1e-12, atol=1e-12, method="DOP853"))
    x_ref = ref.final_state
    rows["e"] = {
        "case": "(e) reference: simulate_reference DOP853 rtol=atol=1e-12, events",
        "wall_s": wall,
        "error": 0.0,
    }

    f_np = numpy_closed_loop_rhs(s)
    stats, sol = sampled(
        lambda: solve_ivp(f_np, (0.0, t_end), x0, method="RK45", max_step=dt), repeats
    )
    rows["a"] = {
        "case": f"(a) baseline: solve_ivp RK45 max_step=dt={dt:g}, NumPy right-hand side",
        **stats,
        "solver_steps": int(sol.t.size - 1),
        "nfev": int(sol.nfev),
        "error": float(np.abs(sol.y[:, -1] - x_ref).max()),
    }

    f = closed_loop_rhs(s)
    f(0.0, x0)  # load the compiled functions once
    wall, sol = timed(lambda: solve_ivp(f, (0.0, t_end), x0, method="RK45", max_step=dt))
    rows["a2"] = {
        "case": f"(a') solve_ivp RK45 max_step=dt={dt:g}, aeroguide's compiled right-hand side",
        "wall_s": wall,
        "solver_steps": int(sol.t.size - 1),
        "nfev": int(sol.nfev),
        "error": float(np.abs(sol.y[:, -1] - x_ref).max()),
    }

    wall, sol = timed(lambda: solve_ivp(f, (0.0, t_end), x0, method="RK45"))
    rows["b"] = {
        "case": "(b) solve_ivp RK45, default rtol=1e-3 atol=1e-6",
        "wall_s": wall,
        "solver_steps": int(sol.t.size - 1),
        "nfev": int(sol.nfev),
        "error": float(np.abs(sol.y[:, -1] - x_ref).max()),
    }

    first, _ = timed(lambda: simulate(s))
    stats, res = sampled(lambda: simulate(s), KERNEL_REPEATS)
    rows["c"] = {
        "case": f"(c) compiled simulate(), RK4 dt={dt:g}, continuous, trajectory at "
        f"sim.record_dt = {s.sim.record_every * dt:g} s (the default)",
        **stats,
        "first_call_s": first,
        "solver_steps": n,
        "stored_samples": int(res.t.size),
        "error": float(np.abs(res.final_state - x_ref).max()),
    }
    every_step = s.with_updates({"sim.record_dt": 0.0})
    stats, res = sampled(lambda: simulate(every_step), KERNEL_REPEATS)
    rows["c0"] = {
        "case": "(c0) the same, every physics step recorded (sim.record_dt = 0)",
        **stats,
        "stored_samples": int(res.t.size),
        "error": float(np.abs(res.final_state - x_ref).max()),
    }
    for r in rows.values():
        r["steps"] = n
        r["steps_per_s"] = n / r["wall_s"]
    info = {"duration_s": t_end, "dt_s": dt, "n_steps": n, "scenario": "default, continuous"}
    return {"scenario": info, "rows": rows}, s


def bench_batch(quick: bool, single: Scenario, repeats: int) -> dict:
    from aeroguide import simulate_batch
    from aeroguide.sim import scenario_grid
    from aeroguide.sim.reference import simulate_reference

    duration = 1.0 if quick else 10.0
    n_bh, n_ba = (10, 50) if quick else (50, 100)
    base = single.with_updates({"sim.duration": duration})
    axes = {
        "human.b_h": np.linspace(10.0, 60.0, n_bh).tolist(),
        "robot.b_a": np.linspace(5.0, 40.0, n_ba).tolist(),
        "controller.law": ["gamma", "gamma_h"],
    }
    build, grid = timed(lambda: scenario_grid(base, axes))
    first, _ = timed(lambda: simulate_batch(grid[:8]))
    # the grid spans b_A up to 4 b_H (unstable Γ_H members are simulated too); the gating
    # checks (aeroguide.sim.gating) are timed in bench_gating.py, not here
    run = partial(simulate_batch, allow_unstable=True, allow_coarse_step=True)
    stats, out = sampled(lambda: run(grid), repeats)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)  # the per-core cost, and how the threads scale
    try:
        wall_1, out_1 = timed(lambda: run(grid))
    finally:
        numba.set_num_threads(threads)
    steps = sum(s.sim.n_steps for s in grid)
    rng = np.random.default_rng(0)
    picks = rng.choice(len(grid), size=4, replace=False)
    err = max(
        float(
            np.abs(
                out.final_state[j] - simulate_reference(grid[j], rtol=1e-12, atol=1e-12).final_state
            ).max()
        )
        for j in picks
    )
    return {
        "case": f"(d) simulate_batch: {len(grid)} scenarios (b_h {n_bh} × b_a {n_ba} × "
        f"law 2), {duration:g} s each",
        "n_scenarios": len(grid),
        "duration_s": duration,
        "steps": steps,
        **stats,
        "first_call_s": first,
        "grid_build_s": build,
        "steps_per_s": steps / stats["wall_s"],
        "threads": threads,
        "wall_1_thread_s": wall_1,
        "steps_per_s_1_thread": steps / wall_1,
        "same_on_1_thread": bool(np.array_equal(out_1.final_state, out.final_state)),
        "error": err,
        "error_note": f"max over {picks.size} sampled scenarios",
    }


def clear_numba_cache() -> int:
    """Delete the numba cache files under src/aeroguide; return how many were removed."""
    files = [
        p
        for ext in ("*.nbi", "*.nbc")
        for p in (ROOT / "src" / "aeroguide").rglob(f"__pycache__/{ext}")
    ]
    for p in files:
        p.unlink()
    return len(files)


def bench_cli(clear_cache: bool) -> dict:
    exe = shutil.which("aeroguide", path=str(Path(sys.executable).parent)) or shutil.which(
        "aeroguide"
    )
    if exe is None:
        return {"error": "aeroguide executable not found"}
    cmd = [exe, "simulate", "--set", "sim.duration=1", "--json"]
    env = dict(os.environ)
    tmp = None
    if clear_cache:
        removed = clear_numba_cache()
        how = f"deleted {removed} cache files under src/aeroguide/**/__pycache__"
    else:
        tmp = tempfile.mkdtemp(prefix="aeroguide-numba-")
        env["NUMBA_CACHE_DIR"] = tmp
        how = "empty NUMBA_CACHE_DIR (the in-tree cache is left alone)"

    def run():
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT, check=False)
        return time.perf_counter() - t0, p

    out = {"command": " ".join(["aeroguide", *cmd[1:]]), "cold_cache": how}
    try:
        for key in ("cold", "warm"):
            wall, p = run()
            out[f"{key}_s"] = wall
            if p.returncode != 0:
                out[f"{key}_error"] = f"exit {p.returncode}: {p.stderr.strip()[-300:]}"
            else:
                try:
                    json.loads(p.stdout)
                except json.JSONDecodeError:
                    out[f"{key}_error"] = "stdout is not one JSON object"
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    return out


_MEASURE = """
import json, resource, subprocess, sys, time
t0 = time.perf_counter()
p = subprocess.run(sys.argv[2:], capture_output=True)
wall = time.perf_counter() - t0
u = resource.getrusage(resource.RUSAGE_CHILDREN)
with open(sys.argv[1], "w") as f:
    json.dump({"wall": wall, "cpu": u.ru_utime + u.ru_stime, "maxrss_kib": u.ru_maxrss,
               "rc": p.returncode, "stderr": p.stderr.decode()[-300:]}, f)
"""


def _measured(cmd: list[str]) -> dict:
    """Wall time [s], CPU time [s] and peak resident memory [MB] of ``cmd``, run by a small
    fresh Python process that reports its child's resource usage (``getrusage``
    ``RUSAGE_CHILDREN``: the command alone, not this large process it would be forked from)."""
    with tempfile.TemporaryDirectory() as tmp:
        report = Path(tmp) / "usage.json"
        subprocess.run([sys.executable, "-c", _MEASURE, str(report), *cmd], cwd=ROOT, check=True)
        u = json.loads(report.read_text())
    out = {"wall_s": u["wall"], "cpu_s": u["cpu"], "peak_rss_mb": u["maxrss_kib"] / 1024.0}
    if u["rc"] != 0:
        out["error"] = f"exit {u['rc']}: {u['stderr'].strip()}"
    return out


def bench_cli_long(quick: bool, baseline: dict) -> dict:
    """``aeroguide simulate --json`` over long durations (no trajectory is kept without
    --out/--bag): wall and CPU time, peak memory, throughput against the baseline (a) end to
    end and net of a 1 s run's start-up (the simulation's share of the command), and against
    the kernel's warm throughput on the same (default, zoh) scenario in this process.

    On a shared machine wall times stretch with the load; the CPU-time ratios (each
    throughput in steps per CPU second, the baseline's too) are the comparable ones."""
    from aeroguide import Scenario, simulate

    exe = shutil.which("aeroguide", path=str(Path(sys.executable).parent)) or shutil.which(
        "aeroguide"
    )
    if exe is None:
        return {"error": "aeroguide executable not found"}
    warm_s = Scenario().with_updates({"sim.duration": 60.0})
    simulate(warm_s, trajectory=False)
    cpu = time.process_time()
    wall, _ = timed(lambda: simulate(warm_s, trajectory=False), repeat=5)
    kernel = warm_s.sim.n_steps / wall
    kernel_cpu = 5 * warm_s.sim.n_steps / (time.process_time() - cpu)  # mean of the 5
    base_wall = baseline["steps"] / baseline["wall_s"]
    base_cpu = baseline["steps"] / baseline["cpu_s"]

    def cli(duration: float, repeat: int = 1) -> dict:
        """The run of least CPU time of ``repeat`` (start-up varies by ±0.1 s CPU)."""
        cmd = [exe, "simulate", "--json", "--set", f"sim.duration={duration:g}"]
        steps = Scenario().with_updates({"sim.duration": duration}).sim.n_steps
        best = min((_measured(cmd) for _ in range(repeat)), key=lambda m: m["cpu_s"])
        return {"command": " ".join(["aeroguide", *cmd[1:]]), "duration_s": duration,
                "steps": steps, "repeat": repeat, **best}  # fmt: skip

    start = cli(1.0, repeat=3)
    out: dict = {"kernel_steps_per_s": kernel, "kernel_steps_per_cpu_s": kernel_cpu,
                 "baseline_steps_per_cpu_s": base_cpu, "startup": start, "runs": []}  # fmt: skip
    for duration in (60.0, 3600.0) if quick else (600.0, 36000.0):
        run = cli(duration, repeat=3 if duration < 3600.0 else 1)
        extra = run["steps"] - start["steps"]
        run["steps_per_s"] = run["steps"] / run["wall_s"]
        run["x_baseline"] = run["steps_per_s"] / base_wall
        run["steps_per_cpu_s"] = run["steps"] / run["cpu_s"]
        run["net_steps_per_cpu_s"] = extra / max(run["cpu_s"] - start["cpu_s"], 1e-9)
        run["net_x_baseline"] = run["net_steps_per_cpu_s"] / base_cpu
        run["of_kernel"] = run["steps_per_cpu_s"] / kernel_cpu
        out["runs"].append(run)
    return out


def _wall(r: dict) -> str:
    """A row's wall time [s]: the median of its repeats with their range, or the one run."""
    if r.get("repeats", 1) > 1:
        return f"{r['wall_s']:.4g} ({r['wall_min_s']:.4g}–{r['wall_max_s']:.4g}, n={r['repeats']})"
    return f"{r['wall_s']:.4g}"


def _fmt(v, spec):
    return "–" if v is None else format(v, spec)


def table(report: dict) -> str:
    rows = report["single"]["rows"]
    base = rows["a"]["steps_per_s"]
    batch = report["batch"]
    lines = [
        "| case | wall [s]: median (min–max, repeats) | steps | throughput [steps/s] | "
        "× baseline (a) | × (a') | "
        "final-state error vs (e) | target |",
        "|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    base2 = rows["a2"]["steps_per_s"]
    targets = {
        "a": "–",
        "a2": "–",
        "b": "(c) faster",
        "c": f"≥ {TARGETS['single_ratio']:.0f}×, error < {TARGETS['single_error']:g}",
        "c0": "–",
        "e": "–",
    }
    for key in ("a", "a2", "b", "c", "c0", "e"):
        r = rows[key]
        solver = (
            f" ({r['solver_steps']} solver steps)"
            if "solver_steps" in r and key not in ("c", "c0")
            else ""
        )
        lines.append(
            f"| {r['case']}{solver} | {_wall(r)} | {r['steps']} | "
            f"{r['steps_per_s']:.4g} | {r['steps_per_s'] / base:.4g} | "
            f"{r['steps_per_s'] / base2:.4g} | {r['error']:.2e} | {targets[key]} |"
        )
    lines.append(
        f"| {batch['case']} | {_wall(batch)} | {batch['steps']} | "
        f"{batch['steps_per_s']:.4g} (scenario-steps/s) | {batch['steps_per_s'] / base:.4g} | "
        f"{batch['steps_per_s'] / base2:.4g} | {batch['error']:.2e} ({batch['error_note']}) | "
        f"≥ {TARGETS['batch_ratio']:.0f}× |"
    )
    same = "bitwise equal to" if batch["same_on_1_thread"] else "DIFFERENT from"
    lines.append(
        f"| (d) on 1 thread instead of {batch['threads']} (final states {same} (d)) | "
        f"{batch['wall_1_thread_s']:.4g} | {batch['steps']} | "
        f"{batch['steps_per_s_1_thread']:.4g} (scenario-steps/s) | "
        f"{batch['steps_per_s_1_thread'] / base:.4g} | {batch['steps_per_s_1_thread'] / base2:.4g} "
        "| – | – |"
    )
    cli = report["cli"]
    lines += [
        "",
        "| startup | wall [s] | target |",
        "|---|---:|---|",
        f"| compiled simulate(), first call in the process | {rows['c']['first_call_s']:.3g} | – |",
        f"| simulate_batch, first call (8 scenarios) | {batch['first_call_s']:.3g} | – |",
        f"| building the batch grid ({batch['n_scenarios']} Scenario objects) | "
        f"{batch['grid_build_s']:.3g} | – |",
        f"| CLI cold: `{cli.get('command', '?')}`, {cli.get('cold_cache', '')} | "
        f"{_fmt(cli.get('cold_s'), '.3g')} {cli.get('cold_error', '')} | "
        f"≤ {TARGETS['cli_cold_s']:g} s |",
        f"| CLI warm (second run) | {_fmt(cli.get('warm_s'), '.3g')} "
        f"{cli.get('warm_error', '')} | ≤ {TARGETS['cli_warm_s']:g} s |",
    ]
    c, a = rows["c"], rows["a"]
    base_cpu = a["steps"] / a["cpu_s"]
    lines += [
        "",
        f"(c) in CPU time (the machines are shared), medians: {c['steps'] / c['cpu_s']:.4g} "
        f"steps per CPU s, {c['steps'] / c['cpu_s'] / base_cpu:.4g}× (a)'s {base_cpu:.4g} "
        f"steps per CPU s. Range of the wall-time ratio over the repeats (slowest (c) against "
        f"fastest (a), fastest (c) against slowest (a)): "
        f"{a['wall_min_s'] / c['wall_max_s']:.4g}–{a['wall_max_s'] / c['wall_min_s']:.4g}×; "
        f"batch (d): {a['wall_min_s'] / a['steps'] * batch['steps'] / batch['wall_max_s']:.4g}"
        f"–{a['wall_max_s'] / a['steps'] * batch['steps'] / batch['wall_min_s']:.4g}×. "
        f"(d) in CPU time (all threads): {batch['steps'] / batch['cpu_s']:.4g} scenario-steps "
        f"per CPU s, {batch['steps'] / batch['cpu_s'] / base_cpu:.4g}× (a) per CPU s (per "
        f"core: {batch['threads']} idle cores give up to {batch['threads']}× this by wall time). "
        f"Load average (1 min) before and after the run: {report['load'][0]:.2f}, "
        f"{report['load'][1]:.2f}.",
    ]
    long = report["cli_long"]
    st = long.get("startup", {})
    lines += [
        "",
        "Long runs through the CLI (no trajectory without --out/--bag; fresh processes, "
        "warm cache; the 1 s and 600 s runs: the least CPU time of 3). End to end: steps over "
        "the command's wall time, against (a)'s wall "
        "time. Net: the steps beyond a 1 s run over the CPU time beyond it, against (a)'s "
        f"CPU time ({_fmt(long.get('baseline_steps_per_cpu_s'), '.4g')} steps per CPU s); "
        f"start-up `{st.get('command', '?')}`: {_fmt(st.get('wall_s'), '.3g')} s wall, "
        f"{_fmt(st.get('cpu_s'), '.3g')} s CPU, {_fmt(st.get('peak_rss_mb'), '.0f')} MB. "
        "× kernel: the command's steps per CPU second over those of `simulate(s, "
        "trajectory=False)` on the default 60 s scenario in this process "
        f"({_fmt(long.get('kernel_steps_per_cpu_s'), '.4g')} steps per CPU s, "
        f"{_fmt(long.get('kernel_steps_per_s'), '.4g')} per wall s).",
        "",
        "| command | wall [s] | CPU [s] | steps | end to end [steps/s] | × (a) | "
        "net [steps/CPU s] | net × (a) | × kernel | peak RSS [MB] | target |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in long.get("runs", []):
        lines.append(
            f"| `{r['command']}` {r.get('error', '')} | {r['wall_s']:.3g} | {r['cpu_s']:.3g} | "
            f"{r['steps']} | {r['steps_per_s']:.4g} | {r['x_baseline']:.4g} | "
            f"{r['net_steps_per_cpu_s']:.4g} | {r['net_x_baseline']:.4g} | "
            f"{r['of_kernel']:.3g} | {r['peak_rss_mb']:.0f} | {_long_target(r)} |"
        )
    return "\n".join(lines)


def _long_target(r: dict) -> str:
    if r["duration_s"] >= 3600.0:
        return f"≤ {TARGETS['cli_long_mb']:g} MB, ≥ {TARGETS['cli_long_of_kernel']:g} × kernel"
    return f"net ≥ {TARGETS['cli_600_ratio']:.0f}×"


def verdicts(report: dict) -> list[str]:
    rows, batch, cli = report["single"]["rows"], report["batch"], report["cli"]
    base = rows["a"]["steps_per_s"]
    checks = [
        (
            f"single ≥ {TARGETS['single_ratio']:.0f}× baseline",
            rows["c"]["steps_per_s"] / base >= TARGETS["single_ratio"],
        ),
        ("single error < 1e-6", rows["c"]["error"] < TARGETS["single_error"]),
        ("single faster than adaptive RK45 (b)", rows["c"]["wall_s"] < rows["b"]["wall_s"]),
        (
            f"batch ≥ {TARGETS['batch_ratio']:.0f}× baseline",
            batch["steps_per_s"] / base >= TARGETS["batch_ratio"],
        ),
        (
            "CLI cold ≤ 5 s",
            cli.get("cold_s", np.inf) <= TARGETS["cli_cold_s"] and "cold_error" not in cli,
        ),
        (
            "CLI warm ≤ 1 s",
            cli.get("warm_s", np.inf) <= TARGETS["cli_warm_s"] and "warm_error" not in cli,
        ),
    ]
    for r in report["cli_long"].get("runs", []):
        ok = "error" not in r
        if r["duration_s"] >= 3600.0:
            name = (
                f"CLI {r['duration_s']:g} s ≤ {TARGETS['cli_long_mb']:g} MB and ≥ "
                f"{TARGETS['cli_long_of_kernel']:g} × kernel throughput"
            )
            ok = ok and r["peak_rss_mb"] <= TARGETS["cli_long_mb"]
            ok = ok and r["of_kernel"] >= TARGETS["cli_long_of_kernel"]
        else:
            name = f"CLI {r['duration_s']:g} s net ≥ {TARGETS['cli_600_ratio']:.0f}× baseline"
            ok = ok and r["net_x_baseline"] >= TARGETS["cli_600_ratio"]
        checks.append((name, ok))
    return [f"- {'met' if ok else 'NOT met'}: {name}" for name, ok in checks]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="10 s scenario, 1,000-scenario batch")
    ap.add_argument(
        "--repeats",
        type=int,
        default=3,
        help="runs of the baseline (a) and of the batch (d); their medians are compared "
        f"(the single run (c) is repeated {KERNEL_REPEATS} times)",
    )
    ap.add_argument(
        "--clear-cache",
        action="store_true",
        help="for the cold CLI run, delete the in-tree numba cache instead of "
        "pointing NUMBA_CACHE_DIR at an empty directory",
    )
    ap.add_argument(
        "--out",
        type=Path,
        default=ROOT / "benchmarks",
        help="directory for results.md and results.json",
    )
    args = ap.parse_args(argv)

    report = {
        "machine": machine(),
        "quick": args.quick,
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
    }
    load0 = os.getloadavg()[0]
    single, scenario = bench_solvers(args.quick, args.repeats)
    report["single"] = single
    report["batch"] = bench_batch(args.quick, scenario, args.repeats)
    report["load"] = (load0, os.getloadavg()[0])
    report["cli"] = bench_cli(args.clear_cache)
    report["cli_long"] = bench_cli_long(args.quick, single["rows"]["a"])
    report["targets"] = TARGETS

    m = report["machine"]
    sc = single["scenario"]
    md = "\n".join(
        [
            "# Simulator benchmark results",
            "",
            f"`python benchmarks/bench_sim.py{' --quick' if args.quick else ''}` on "
            f"{report['date']}: {m['cpu']}, nproc {m['nproc']} (numba threads "
            f"{m['numba_threads']}), Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, "
            f"numba {m['numba']}.",
            "",
            f"Single scenario: {sc['scenario']}, T = {sc['duration_s']:g} s, dt = {sc['dt_s']:g} s "
            f"({sc['n_steps']} steps).",
            "",
            table(report),
            "",
            *verdicts(report),
            "",
        ]
    )
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "results.md").write_text(md)
    (args.out / "results.json").write_text(json.dumps(report, indent=2, default=float) + "\n")
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
