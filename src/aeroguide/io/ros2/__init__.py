"""ROS 2 interop without ROS: messages (CDR), bags in MCAP storage, and bag evaluation.

Needs the ``ros2`` extra (``rosbags``; ``mcap`` and ``mcap-ros2-support`` for the tests).

- :mod:`~aeroguide.io.ros2.topics`: topic names, message types and frame ids (:class:`TopicMap`).
- :mod:`~aeroguide.io.ros2.messages`: messages from NumPy values, CDR (de)serialisation.
- :mod:`~aeroguide.io.ros2.series`: streams of messages as arrays (:class:`TopicSeries`).
- :mod:`~aeroguide.io.ros2.bag`: atomic bag writing, reading topics into arrays.
- :mod:`~aeroguide.io.ros2.record`: a simulated run as a bag (:func:`write_bag`).
- :mod:`~aeroguide.io.ros2.evaluate`: the paper's metrics from any bag (:func:`evaluate_bag`).
"""

from aeroguide.io.ros2.bag import BagError, BagInfo, Stream, bag_info, read_bag, write_streams
from aeroguide.io.ros2.evaluate import METRICS, BagMetrics, EvalOptions, evaluate_bag
from aeroguide.io.ros2.messages import deserialize, serialize
from aeroguide.io.ros2.record import write_bag
from aeroguide.io.ros2.series import TopicSeries
from aeroguide.io.ros2.topics import ROLE_TYPES, TopicMap, parse_topic_overrides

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
