"""Shared fixtures of the ROS 2 tests: a short simulated run and its bag."""

from __future__ import annotations

import pytest

from aeroguide import Scenario, simulate

SHORT = {"sim.duration": 2.0, "sim.record_every": 10}
"""The brief's short run: 2 s at dt = 1 ms, recorded every 10 ms (201 samples)."""


@pytest.fixture(scope="session")
def sim_result():
    return simulate(Scenario().with_updates(SHORT))


@pytest.fixture(scope="session")
def sim_bag(sim_result, tmp_path_factory):
    pytest.importorskip("rosbags")
    from aeroguide.ros2.record import write_bag

    return write_bag(sim_result, tmp_path_factory.mktemp("bags") / "short_run")
