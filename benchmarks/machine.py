"""What the benchmark scripts say about the machine they ran on, and how they time a call."""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path


def cpu_model() -> str:
    """The CPU model from ``/proc/cpuinfo`` (else ``platform.processor()``)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def usable_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def machine_line(*extra: str) -> str:
    """One line: CPU, cores, Python, then ``extra`` items (library versions, load)."""
    return ", ".join([cpu_model(), f"nproc {usable_cores()}",
                      f"Python {platform.python_version()}", *extra])  # fmt: skip


def best(fn, repeat: int = 3) -> float:
    """The shortest wall time [s] of ``repeat`` calls of ``fn()``."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def timed_aeroguide(args: list[str], env: dict) -> tuple[float, float]:
    """Wall and CPU seconds (its own and its children's) of ``aeroguide ARGS`` in a fresh
    process with ``env``; a failure raises with the end of its stderr."""
    import resource
    import shutil
    import subprocess
    import sys

    exe = shutil.which("aeroguide", path=str(Path(sys.executable).parent)) or "aeroguide"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run([exe, *args], capture_output=True, text=True, env=env, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise RuntimeError(f"exit {p.returncode}: {p.stderr.strip()[-400:]}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
