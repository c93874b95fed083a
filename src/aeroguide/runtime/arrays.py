"""The arrays of one guidance node, built in one place for every caller of the compiled node.

:class:`~aeroguide.runtime.node.GuidanceNode` and the realistic simulator
(:mod:`aeroguide.sim.realistic`, which runs the node's compiled functions inside its loop) build
the node's arrays here, so that both run the same controller on the same numbers:
:func:`pack` (read-only parameters from a scenario and a :class:`~aeroguide.runtime.config.
NodeConfig`), :func:`fresh_state` (the state of a node that has seen nothing) and :func:`arm`
(what ``start(t)`` does to the state).

Examples
--------
>>> from aeroguide import Scenario
>>> from aeroguide.runtime.config import NodeConfig
>>> p = pack(Scenario(), NodeConfig())
>>> streams, ns, est_state, out = fresh_state(NodeConfig().estimator.method, p.est_par)
>>> arm(ns, 0.0)
>>> streams.shape, int(ns[L.NS_ARMED]), p.goals.shape
((4, 15), 1, (1, 3))
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from aeroguide.control.guidance import pack_controllers
from aeroguide.model.system import pack_plant
from aeroguide.params import Scenario
from aeroguide.runtime import layout as L
from aeroguide.runtime.config import NodeConfig, estimator_params, pack_goals, pack_node
from aeroguide.runtime.streams import estimator_state, new_streams

__all__ = ["NodeParams", "arm", "fresh_state", "pack"]


class NodeParams(NamedTuple):
    """The node's read-only arrays (the arguments of ``ingest`` and ``node_step`` that no call
    changes): ``par`` (``PAR_*``), ``ipar`` (``IP_*``, int64: codes, flags, the law code),
    ``ctheta`` (the law's real parameters, ``control.guidance.CTHETA``), ``theta``
    (admittance M_A, B_A; the B_A of Γ_H), ``goals`` (n, 3) and ``est_par`` (estimator)."""

    par: np.ndarray
    ipar: np.ndarray
    ctheta: np.ndarray
    theta: np.ndarray
    goals: np.ndarray
    est_par: np.ndarray


def pack(scenario: Scenario, config: NodeConfig, est_par: np.ndarray | None = None) -> NodeParams:
    """The node's parameters for ``scenario`` (law, admittance, goals) run as ``config``;
    ``est_par``: the estimator's parameters if already built for ``config`` (read-only)."""
    par, ipar = pack_node(config, scenario)
    ctheta, _ = pack_controllers([scenario])  # the law code is ipar's
    return NodeParams(
        par,
        ipar,
        ctheta[0],
        pack_plant(scenario),
        pack_goals(scenario),
        estimator_params(config) if est_par is None else est_par,
    )


def fresh_state(
    velocity_source: str, est_par: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(streams, ns, est_state, out)`` of a node that has seen nothing: IDLE, not started,
    no messages, counters zero, no estimate (NaN), no pauses remembered."""
    ns = np.zeros(L.N_NS)
    # pauses: none; ad_b_a: the adaptation starts at the first step (runtime.adaptation.start)
    for field in ("clock", "fresh_since", "start_t", "p", "v", "vh", "pauses", "ad_b_a"):
        ns[L.NS.slice(field)] = math.nan
    ns[L.NS_EST_STATUS] = -1.0
    est_state = estimator_state(velocity_source, est_par)
    return new_streams(), ns, est_state, np.full(L.N_OUT, math.nan)


def arm(ns: np.ndarray, t: float) -> None:
    """Arm the node state ``ns`` at time ``t`` [s] in place (``GuidanceNode.start``): state
    IDLE, the reference re-initialised from the newest odometry when it leaves IDLE."""
    ns[L.NS_ARMED] = 1.0
    ns[L.NS_STOPPED] = 0.0
    ns[L.NS_REF_INIT] = 0.0
    ns[L.NS_MODE] = L.MODE_HOLD
    ns[L.NS_FRESH_SINCE] = math.nan
    ns[L.NS_START_T] = float(t)
    ns[L.NS_STATE] = 0.0  # IDLE (aeroguide.runtime.step)
