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
