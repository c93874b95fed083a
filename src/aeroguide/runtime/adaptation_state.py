"""What the adaptation of b_A reports at each set-point: one table of fields, one writer.

The node's adaptation (:mod:`aeroguide.runtime.adaptation`) keeps its state in the node state
``ns`` and writes part of it into the set-point ``out``. :data:`FIELDS` names what is reported
about it at every set-point (the ROS 2 topic of :mod:`aeroguide.ros2.adaptation_topic`, the
realistic simulator's control-tick samples, :class:`~aeroguide.runtime.diagnostics.
AdaptationState`), and :func:`adaptation_row` copies those values, in that order, out of
``ns`` and ``out``: the compiled realistic loop calls it at each control tick,
:class:`~aeroguide.runtime.GuidanceNode` calls the same function (its Python form) after a
step, so the simulator's and the node's reports are the same numbers.

Examples
--------
>>> import numpy as np
>>> from aeroguide import Scenario
>>> from aeroguide.runtime import GuidanceNode
>>> s = Scenario().with_updates({"controller.law": "gamma_h", "controller.adaptation": "rls"})
>>> node = GuidanceNode(s)
>>> _ = node.step(0.0)
>>> dict(zip(NAMES, node.adaptation_values().tolist()))["b_a"] == node.adaptation.b_a
True
>>> FIELDS[0]
('b_h_estimate', 'kg/s', 'estimate of the human damping b̂_H')
"""

from __future__ import annotations

from aeroguide._jit import inner
from aeroguide.runtime import layout as L

__all__ = ["COUNTERS", "FIELDS", "FLAGS", "NAMES", "N_FIELDS", "adaptation_row"]

FIELDS: tuple[tuple[str, str, str], ...] = (
    ("b_h_estimate", "kg/s", "estimate of the human damping b̂_H"),
    ("b_h_sd", "kg/s", "its standard deviation (the confidence; sqrt(P · max(1, NIS)))"),
    ("b_a", "kg/s", "planar b_A in use at this set-point (admittance and Γ_H)"),
    ("tank", "J", "energy in the passivity tank"),
    ("trusted", "1", "1 if the schedule uses the estimate, 0: fallback b_A"),
    ("gate_open", "1", "1 if the estimator's gate was open (taut cable, v_H warm, moving)"),
    ("updates", "1", "gated estimator updates so far"),
    ("resets", "1", "estimator resets on (re-)engagement so far"),
    ("guarded_steps", "1", "steps at which the tank limited a change of b_A so far"),
)
"""``(name, unit, meaning)`` of each reported value, in the order of :func:`adaptation_row`."""
NAMES = tuple(f[0] for f in FIELDS)
N_FIELDS = len(FIELDS)
FLAGS = ("trusted", "gate_open")
"""The fields that are booleans (0 or 1)."""
COUNTERS = ("updates", "resets", "guarded_steps")
"""The fields that are counts since the node started."""


@inner
def adaptation_row(ns, out, dst):
    """Write the :data:`FIELDS` of the node's last step into ``dst[0:N_FIELDS]``, from its
    state ``ns`` and set-point ``out`` (NaN estimates with ``controller.adaptation="none"``)."""
    dst[0] = out[L.O_B_H_EST]
    dst[1] = out[L.O_B_H_SD]
    dst[2] = out[L.O_B_A]
    dst[3] = out[L.O_TANK]
    dst[4] = out[L.O_TRUSTED]
    dst[5] = ns[L.NS_AD_OPEN]
    dst[6] = ns[L.NS_AD_UPDATES]
    dst[7] = ns[L.NS_AD_RESETS]
    dst[8] = ns[L.NS_AD_GUARDED]
