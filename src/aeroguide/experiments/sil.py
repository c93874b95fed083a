"""Software in the loop as a user runs it: ``aeroguide plant`` and ``aeroguide node`` as two
processes over Cyclone DDS on loopback, optionally beside CPU-hogging processes.

:func:`run_sil` starts the node, then the plant (``--wait-for-setpoint``: its clock starts at
the node's first set-point), in a DDS domain of their own pinned to ``127.0.0.1``
(:func:`aeroguide.ros2.dds.loopback_config`; no packet leaves the machine), waits for the
plant to finish, stops the node with SIGINT and returns both JSON reports. With ``hogs=n`` it
runs ``n`` busy-loop Python processes beside them for the plant's run (:func:`cpu_hogs`),
so that the scheduler pauses plant and node as a loaded computer does. Everything ends by
itself: the hogs stop after their time even if this process dies, the plant after its
duration (or at ``budget``, on SIGINT, with a report of the time it ran), the node on SIGINT
(killed if it does not stop), each within a bounded time.

Used by ``tests/test_sil.py``, ``benchmarks/bench_sil.py`` and ``benchmarks/bench_sil_load.py``.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["SilRun", "cpu_hogs", "offline_metrics", "run_sil"]

_CLI = "import sys; from aeroguide.cli import main; main()"
_HOG = "\n".join(
    [
        "import sys, time",
        "end = time.monotonic() + float(sys.argv[1])",
        "while time.monotonic() < end:",
        "    pass",
    ]
)


@dataclass(frozen=True)
class SilRun:
    """The JSON reports of ``aeroguide plant`` and ``aeroguide node`` (their ``--json``)."""

    plant: dict[str, Any]
    node: dict[str, Any]

    @property
    def degraded_share(self) -> float:
        """Share of the node's ticks spent DEGRADED (0 when it never ticked)."""
        states = self.node["states"]
        return states.get("degraded", 0) / max(1, sum(states.values()))


def cli(*args: str) -> list[str]:
    """The command line of ``aeroguide ARGS`` with this interpreter."""
    return [sys.executable, "-c", _CLI, *args]


@contextlib.contextmanager
def cpu_hogs(n: int, seconds: float) -> Iterator[list[subprocess.Popen]]:
    """``n`` processes that busy-loop for at most ``seconds`` [s]; terminated at exit."""
    procs = [subprocess.Popen([sys.executable, "-c", _HOG, repr(float(seconds))]) for _ in range(n)]
    try:
        yield procs
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait()


def run_sil(
    sets: Sequence[str] = (),
    *,
    node_args: Sequence[str] = (),
    plant_args: Sequence[str] = (),
    duration: float,
    hogs: int = 0,
    wait_for_setpoint: float = 60.0,
    budget: float | None = None,
    workdir: str | os.PathLike[str] | None = None,
) -> SilRun:
    """Run plant and node over DDS on loopback for ``duration`` [s] of plant time.

    Parameters
    ----------
    sets : sequence of str
        ``KEY=VALUE`` scenario overrides for both (``--set``); ``sim.duration`` is set to
        ``duration``.
    node_args, plant_args : sequence of str
        Further options of ``aeroguide node`` / ``aeroguide plant``.
    hogs : int
        Busy-loop processes beside them while the plant runs (0: none).
    wait_for_setpoint : float
        The plant's ``--wait-for-setpoint`` [s] (start-up of the node).
    budget : float, optional
        Wall-clock time [s] after which the plant is interrupted (SIGINT: it stops and
        reports the time it ran, ``plant["duration"]``); an overloaded machine runs the plant
        slower than real time. Counted from the node's first set-point when ``hogs`` (the
        hogs start then), else from the start. Default: ``duration + wait_for_setpoint + 30``.
    workdir : path, optional
        Where the node's output goes (default a temporary folder, removed after).

    Raises
    ------
    RuntimeError
        If either process fails, with its standard error.
    """
    from aeroguide.ros2.dds import free_domain_id, loopback_config

    env = {k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"}
    env["CYCLONEDDS_URI"] = loopback_config()
    common = [*(a for s in (*sets, f"sim.duration={duration}") for a in ("--set", s))]
    domain = free_domain_id()
    common += ["--domain", str(domain), "--loopback", "--json"]
    limit = duration + wait_for_setpoint + 30.0 if budget is None else budget
    with contextlib.ExitStack() as stack:
        tmp = Path(workdir or stack.enter_context(tempfile.TemporaryDirectory()))
        out = stack.enter_context(open(tmp / "node.out", "w+"))
        err = stack.enter_context(open(tmp / "node.err", "w+"))
        node = subprocess.Popen(cli("node", *common, *node_args), stdout=out, stderr=err, env=env)
        plant_cmd = cli("plant", *common, "--wait-for-setpoint", f"{wait_for_setpoint:g}",
                        *plant_args)  # fmt: skip
        plant = subprocess.Popen(
            plant_cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
        )
        try:
            if hogs:  # load the run, not the start-up: wait for the plant's clock to start
                _first_setpoint(domain, wait_for_setpoint)
            with cpu_hogs(hogs, limit):
                try:
                    plant_stdout, plant_stderr = plant.communicate(timeout=limit)
                except subprocess.TimeoutExpired:
                    plant_stdout, plant_stderr = _interrupt(plant)
        finally:
            _interrupt(plant)
            _interrupt(node)
        out.seek(0)
        err.seek(0)
        node_stdout, node_stderr = out.read(), err.read()
    if plant.returncode != 0 or node.returncode != 0:
        raise RuntimeError(
            f"plant exited {plant.returncode}: {plant_stderr}\n"
            f"node exited {node.returncode}: {node_stderr}"
        )
    return SilRun(json.loads(plant_stdout), json.loads(node_stdout))


def _interrupt(proc: subprocess.Popen, grace: float = 15.0) -> tuple[str, str]:
    """SIGINT (the CLI stops and reports), then SIGKILL after ``grace`` [s]; its output
    (empty if already read)."""
    if proc.returncode is not None:
        return "", ""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        return proc.communicate(timeout=grace)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.communicate()


def _first_setpoint(domain: int, timeout: float) -> bool:
    """Wait until a set-point of the node is on the bus (the plant starts its clock then)."""
    from aeroguide.ros2.dds import DdsBus, loopback_config
    from aeroguide.ros2.topics import TopicMap

    end = time.monotonic() + timeout
    with DdsBus(domain, config=loopback_config(domain)) as bus:
        reader = bus.role_reader(TopicMap(), "setpoint")
        while time.monotonic() < end:
            if bus.wait([reader], 0.2) and reader.take():
                return True
    return False


def offline_metrics(plant: dict[str, Any]) -> dict[str, float]:
    """Metrics of the offline :func:`aeroguide.simulate` of the scenario of a plant report
    (:attr:`SilRun.plant`), over the time the plant ran after the node's first set-point."""
    from aeroguide.params import Scenario
    from aeroguide.sim import simulate

    s = Scenario.model_validate(plant["scenario"])
    ran = plant["duration"] - (plant["first_setpoint_t"] or 0.0)
    return simulate(s.with_updates({"sim.duration": round(ran, 3)})).metrics
