"""ROS 2 without ROS: messages, DDS topics, bags, the node and plant loops, bag evaluation.

Tier 7 (above :mod:`aeroguide.io`, below :mod:`aeroguide.experiments` and the CLI). Needs the
``ros2`` extra: ``rosbags`` (messages, CDR, bags), ``cyclonedds`` (live topics), ``mcap`` and
``mcap-ros2-support`` (the tests read bags with them too).

Messages, defined once
    - :mod:`~aeroguide.ros2.topics`: topic names, message types and frame ids
      (:class:`TopicMap`, :data:`ROLE_TYPES`).
    - :mod:`~aeroguide.ros2.messages`: the message definitions (rosbags' typestore of
      ROS 2 Jazzy, :data:`~aeroguide.ros2.messages.TYPESTORE`), messages from NumPy values,
      CDR (de)serialisation.
    - :mod:`~aeroguide.ros2.series`: streams of messages as arrays (:class:`TopicSeries`).

DDS (live topics, as ``rmw_cyclonedds`` puts them on the wire)
    - :mod:`~aeroguide.ros2.dds_types`: Cyclone DDS structs generated from the typestore's
      definitions, and the builders the real-time loops use.
    - :mod:`~aeroguide.ros2.dds_convert`: typestore message ↔ DDS sample.
    - :mod:`~aeroguide.ros2.dds`: participants, readers and writers (``DdsBus``), ROS 2 QoS
      and topic names, a loopback-only configuration.

Bags (MCAP storage)
    - :mod:`~aeroguide.ros2.bag`: atomic bag writing, reading topics into arrays.
    - :mod:`~aeroguide.ros2.record`: a simulated run as a bag (:func:`write_bag`).
    - :mod:`~aeroguide.ros2.evaluate`: the paper's metrics from any bag (:func:`evaluate_bag`),
      with :mod:`~aeroguide.ros2.topic_choice` and :mod:`~aeroguide.ros2.bag_signals`.

Real-time loops (on the wall clock, over DDS)
    - :mod:`~aeroguide.ros2.node_loop`: ``aeroguide node``, the controller
      (:class:`~aeroguide.runtime.GuidanceNode`) on live topics.
    - :mod:`~aeroguide.ros2.plant_loop`: ``aeroguide plant``, the simulated system
      (:class:`~aeroguide.sim.plant.SimulatedPlant`) on live topics.
    - :mod:`~aeroguide.ros2.realtime` (time base, timing summaries) and
      :mod:`~aeroguide.ros2.frames` (a wrench's sensor axes to world axes).

The names below are importable from ``aeroguide.ros2`` itself, each loaded on first use.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

# Public names and their modules, imported on first use: ``aeroguide node`` and ``plant``
# need the topics and messages, not the bag evaluator (which loads SciPy's signal module).
_EXPORTS = {
    "BagError": "bag",
    "BagInfo": "bag",
    "Stream": "bag",
    "bag_info": "bag",
    "read_bag": "bag",
    "write_streams": "bag",
    "METRICS": "evaluate",
    "BagMetrics": "evaluate",
    "EvalOptions": "evaluate",
    "evaluate_bag": "evaluate",
    "deserialize": "messages",
    "serialize": "messages",
    "write_bag": "record",
    "TopicSeries": "series",
    "ROLE_TYPES": "topics",
    "TopicMap": "topics",
    "parse_topic_overrides": "topics",
}

if TYPE_CHECKING:
    from aeroguide.ros2.bag import BagError, BagInfo, Stream, bag_info, read_bag, write_streams
    from aeroguide.ros2.evaluate import METRICS, BagMetrics, EvalOptions, evaluate_bag
    from aeroguide.ros2.messages import deserialize, serialize
    from aeroguide.ros2.record import write_bag
    from aeroguide.ros2.series import TopicSeries
    from aeroguide.ros2.topics import ROLE_TYPES, TopicMap, parse_topic_overrides

__all__ = [
    "METRICS",
    "ROLE_TYPES",
    "BagError",
    "BagInfo",
    "BagMetrics",
    "EvalOptions",
    "Stream",
    "TopicMap",
    "TopicSeries",
    "bag_info",
    "deserialize",
    "evaluate_bag",
    "parse_topic_overrides",
    "read_bag",
    "serialize",
    "write_bag",
    "write_streams",
]


def __getattr__(name: str):
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'aeroguide.ros2' has no attribute {name!r}") from None
    value = getattr(import_module(f"aeroguide.ros2.{module}"), name)
    globals()[name] = value
    return value
