"""ROS 2 interop without ROS: messages (CDR), bags in MCAP storage, and bag evaluation.

Needs the ``ros2`` extra (``rosbags``; ``mcap`` and ``mcap-ros2-support`` for the tests).

- :mod:`~aeroguide.ros2.topics`: topic names, message types and frame ids (:class:`TopicMap`).
- :mod:`~aeroguide.ros2.messages`: messages from NumPy values, CDR (de)serialisation.
- :mod:`~aeroguide.ros2.series`: streams of messages as arrays (:class:`TopicSeries`).
- :mod:`~aeroguide.ros2.bag`: atomic bag writing, reading topics into arrays.
- :mod:`~aeroguide.ros2.record`: a simulated run as a bag (:func:`write_bag`).
- :mod:`~aeroguide.ros2.evaluate`: the paper's metrics from any bag (:func:`evaluate_bag`).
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
