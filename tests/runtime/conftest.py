"""Shared fixtures of the runtime tests: a synthetic sensor feed at the paper's rates."""

from __future__ import annotations

import numpy as np
import pytest

from aeroguide import Scenario
from aeroguide.runtime import GuidanceNode, NodeConfig

RATE = 800.0  # set-points and wrench (force sensor, sec:experimental_validation)
EVERY = 8  # handle pose and odometry every 8th tick: 100 Hz

# The robot hovers straight above the human at the taut height, cable holding f_z = 5 N
# (eqn:regulation:pRRef): the force on the robot is −f_c = (0, 0, −5) N.
P_H = (0.0, 0.0, 0.0)
P_R = (0.0, 0.0, 1.51)
WRENCH = (0.0, 0.0, -5.0)


class Feeder:
    """Steps a node at 800 Hz from tick ``k`` on, feeding the enabled streams on their grids.

    Stream values are constants (``P_H``, ``P_R``, zero velocity, ``WRENCH``) unless changed
    in ``values``. ``run`` returns the set-points.
    """

    RATE = RATE
    EVERY = EVERY
    P_R = P_R
    WRENCH = WRENCH

    def __init__(self, node: GuidanceNode) -> None:
        self.node = node
        self.k = 0
        self.values = {"p_h": P_H, "p_r": P_R, "v_r": (0.0, 0.0, 0.0), "wrench": WRENCH}

    @property
    def t(self) -> float:
        return self.k / RATE

    def feed(self, wrench=True, pose=True, odom=True, hvel=False) -> None:
        t, v, node = self.t, self.values, self.node
        if odom and self.k % EVERY == 0:
            assert node.on_odometry(t, v["p_r"], v["v_r"])
        if pose and self.k % EVERY == 0:
            assert node.on_handle_pose(t, v["p_h"])
        if hvel and self.k % EVERY == 0:
            assert node.on_handle_velocity(t, (0.0, 0.0, 0.0))
        if wrench:
            assert node.on_wrench(t, v["wrench"])

    @staticmethod
    def stack(setpoints, field: str) -> np.ndarray:
        """One field of a list of set-points as an array."""
        return np.array([getattr(sp, field) for sp in setpoints])

    def run(self, until: float, **streams) -> list:
        out = []
        while self.t < until - 1e-12:
            self.feed(**streams)
            out.append(self.node.step(self.t))
            self.k += 1
        return out


@pytest.fixture
def make_feeder():
    def make(scenario: Scenario | None = None, config: NodeConfig | None = None, start=True):
        node = GuidanceNode(Scenario() if scenario is None else scenario, config)
        if start:
            node.start(0.0)
        return Feeder(node)

    return make
