"""The guidance controller as a real-time runtime, independent of any transport.

:class:`GuidanceNode` takes time-stamped measurements (wrench, handle pose, odometry,
optionally handle velocity) as they arrive and returns admittance set-points at a fixed rate,
with the simulator's own law and admittance code, a state (:class:`NodeState`), fault handling
and :class:`~aeroguide.runtime.diagnostics.Diagnostics`. Semantics: :mod:`aeroguide.runtime.node`
(overview), :mod:`~aeroguide.runtime.streams` (message checks), :mod:`~aeroguide.runtime.step`
(state machine, safe outputs), :mod:`~aeroguide.runtime.admittance` (reference, limits),
:mod:`~aeroguide.runtime.pause` (own pauses vs stale sensors),
:mod:`~aeroguide.runtime.config` (settings).
"""

from aeroguide.runtime.config import (
    InputLimits,
    NodeConfig,
    OutputLimits,
    SelfPause,
    Timeouts,
)
from aeroguide.runtime.diagnostics import Diagnostics, StreamStats, TimingStats, Transition
from aeroguide.runtime.layout import REASON_NAMES, STREAM_NAMES
from aeroguide.runtime.node import GuidanceNode, Setpoint
from aeroguide.runtime.step import NodeState

__all__ = [
    "REASON_NAMES",
    "STREAM_NAMES",
    "Diagnostics",
    "GuidanceNode",
    "InputLimits",
    "NodeConfig",
    "NodeState",
    "OutputLimits",
    "SelfPause",
    "Setpoint",
    "StreamStats",
    "Timeouts",
    "TimingStats",
    "Transition",
]
