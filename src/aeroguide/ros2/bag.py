"""Write and read ROS 2 bags (MCAP storage) as arrays.

Bags are written with ``rosbags.rosbag2.Writer`` (bag format version 9, the one ROS 2 Jazzy
writes; 8 on request) in MCAP storage, with each type's ``ros2msg`` definition and RIHS01 hash
embedded, so ``ros2 bag info/play``, Foxglove and any MCAP reader open them. Writing follows
:mod:`aeroguide.io.outdir`: the bag is staged in a hidden folder inside the bag folder and
moved into place only once it is complete, so an error never leaves a half-written bag behind;
the bag folder must be new or empty, or (with ``overwrite=True``) hold only a bag.

Reading uses ``rosbags.highlevel.AnyReader`` with the definitions embedded in the bag; it
accepts a bag directory (``metadata.yaml`` + storage files) or a bare ``.mcap`` file.

Examples
--------
>>> import tempfile, pathlib
>>> from aeroguide.ros2.series import TopicSeries
>>> from aeroguide.ros2.topics import WRENCH_STAMPED
>>> s = TopicSeries.build(WRENCH_STAMPED, [0, 1_000_000], "force_sensor",
...                       force=[[0.0, 0.0, -5.0], [0.1, 0.0, -5.0]])
>>> out = pathlib.Path(tempfile.mkdtemp()) / "demo"
>>> _ = write_streams(out, [Stream.of_series("/wrench", s)])
>>> info = bag_info(out)
>>> info.topics, info.counts
({'/wrench': 'geometry_msgs/msg/WrenchStamped'}, {'/wrench': 2})
>>> read_bag(out)["/wrench"]["force"][1].tolist()
[0.1, 0.0, -5.0]
"""

from __future__ import annotations

import errno
import os
import struct
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import ReaderError, StoragePlugin, Writer, WriterError
from rosbags.serde import SerdeError

from aeroguide.io.outdir import Staging
from aeroguide.ros2.messages import TYPESTORE, Transform, serialize, transforms_of
from aeroguide.ros2.series import FIELDS, TopicSeries, message_at, to_series
from aeroguide.ros2.topics import TF_MESSAGE


class BagError(ValueError):
    """A bag that cannot be written, read or evaluated as asked (the message says why)."""


_DAMAGED = (
    AnyReaderError,
    ReaderError,
    SerdeError,
    struct.error,
    EOFError,
    KeyError,
    IndexError,
    TypeError,
    ValueError,  # UnicodeDecodeError among them
    OverflowError,
    MemoryError,  # a damaged size field claiming exabytes
    OSError,  # a seek to a negative offset (EINVAL)
)
"""What rosbags raises on a damaged bag, found by fuzzing (tests/ros2/test_bag_fuzz.py):
its own errors, and Python's for a truncated record, a bad size field or broken text."""


def _damaged(path: Path, doing: str, err: BaseException) -> BagError:
    """A :class:`BagError` for a damaged bag, in words (rosbags' own messages are kept)."""
    if isinstance(err, OSError) and err.errno != errno.EINVAL:
        why = err.strerror or str(err)  # e.g. permission denied: not damage
    elif isinstance(err, AnyReaderError | ReaderError | SerdeError) and str(err):
        why = str(err)
    else:
        why = "the file is damaged or not a ROS 2 bag"
    return BagError(f"{doing} bag {str(path)!r}: {why}")


_INFINITE = QosTime(9223372036, 854775807)  # RMW_DURATION_INFINITE, as ROS 2 records it


def _qos(latched: bool) -> Qos:
    """QoS offered by the recorded publisher: reliable; transient-local depth 1 if latched."""
    return Qos(
        QosHistory.KEEP_LAST,
        1 if latched else 10,
        QosReliability.RELIABLE,
        QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
        _INFINITE,
        _INFINITE,
        QosLiveliness.AUTOMATIC,
        _INFINITE,
        False,
    )


@dataclass(frozen=True, eq=False)
class Stream:
    """One topic to write: log times and a function building message ``i``.

    Attributes
    ----------
    topic, msgtype : str
    log_ns : numpy.ndarray of int64, shape (n,)
        Bag log times [ns] (ROS 2 bags store receive times; for simulated data the stamps).
    message : callable
        ``message(i)`` returns the typestore message ``i`` (built lazily while writing).
    latched : bool
        Offer transient-local QoS (as ``/tf_static`` publishers do).
    """

    topic: str
    msgtype: str
    log_ns: np.ndarray
    message: Callable[[int], Any] = field(repr=False)
    latched: bool = False

    @classmethod
    def of_series(cls, topic: str, series: TopicSeries, latched: bool = False) -> Stream:
        """Stream of a :class:`TopicSeries`, logged at its header stamps."""
        return cls(topic, series.msgtype, series.stamp_ns, partial(message_at, series), latched)

    @classmethod
    def of_messages(
        cls, topic: str, msgtype: str, log_ns: Any, messages: Sequence[Any], latched: bool = False
    ) -> Stream:
        """Stream of already built messages."""
        log = np.asarray(log_ns, dtype=np.int64).reshape(-1)
        if log.shape[0] != len(messages):
            raise BagError(f"{topic}: {log.shape[0]} log times for {len(messages)} messages")
        return cls(topic, msgtype, log, messages.__getitem__, latched)


def _check_name(path: Path) -> None:
    if path.suffix == ".mcap":
        raise BagError(
            f"bag path {str(path)!r}: a ROS 2 bag is a directory; give its name "
            f"without '.mcap' (the storage file inside is named <name>.mcap)"
        )


def write_streams(
    path: str | os.PathLike[str],
    streams: Iterable[Stream],
    *,
    custom_data: Mapping[str, str] | None = None,
    overwrite: bool = False,
    version: int = 9,
) -> Path:
    """Write streams into a new ROS 2 bag directory (MCAP storage), atomically.

    Messages of all streams are written in non-decreasing log time (ties in stream order).

    Parameters
    ----------
    path : path-like
        Bag folder: new (created with missing parents), empty, or holding a bag (replaced
        with ``overwrite``).
    streams : iterable of Stream
        Distinct topics.
    custom_data : mapping of str to str, optional
        Stored in ``metadata.yaml`` ``custom_data`` (and the MCAP's rosbag2 metadata record).
    overwrite : bool
        Replace a bag already in ``path`` (only once the new one is complete); a folder
        holding anything but ``metadata.yaml`` and ``*.mcap`` files is always refused.
    version : {9, 8}
        rosbag2 metadata version.

    Returns
    -------
    pathlib.Path
        The bag directory.

    Raises
    ------
    aeroguide.io.outdir.OutputPathError
        A file in the way, a bag already there (without ``overwrite``), or a folder holding
        other files.
    BagError
        ``path`` ends in ``.mcap``, duplicate topics, negative log times, or a writer error.
    """
    path = Path(path)
    streams = list(streams)
    _check_name(path)
    if version not in (8, 9):
        raise BagError(f"version = {version}: rosbag2 format must be 8 or 9")
    if dup := sorted({s.topic for s in streams if [t.topic for t in streams].count(s.topic) > 1}):
        raise BagError(f"duplicate topics {dup}")
    for s in streams:
        if s.log_ns.size and s.log_ns.min() < 0:
            raise BagError(f"{s.topic}: log times must be >= 0 ns, got {int(s.log_ns.min())}")
    try:
        with (
            Staging(path, bags=["."], overwrite=overwrite) as stage,
            Writer(stage.bag("."), version=version, storage_plugin=StoragePlugin.MCAP) as writer,
        ):
            for key, value in (custom_data or {}).items():
                writer.set_custom_data(key, value)
            conns = [
                writer.add_connection(
                    s.topic, s.msgtype, typestore=TYPESTORE, offered_qos_profiles=[_qos(s.latched)]
                )
                for s in streams
            ]
            log = np.concatenate([s.log_ns for s in streams] or [np.zeros(0, np.int64)])
            sid = np.concatenate(
                [np.full(s.log_ns.shape[0], j) for j, s in enumerate(streams)] or [np.zeros(0, int)]
            )
            idx = np.concatenate(
                [np.arange(s.log_ns.shape[0]) for s in streams] or [np.zeros(0, int)]
            )
            for k in np.lexsort((idx, sid, log)).tolist():
                j = int(sid[k])
                writer.write(conns[j], int(log[k]), serialize(streams[j].message(int(idx[k]))))
    except WriterError as err:
        raise BagError(f"writing {str(path)!r}: {err}") from err
    return path


@dataclass(frozen=True)
class BagInfo:
    """What a bag holds: topic types, message counts, custom data and time span [ns]."""

    path: Path
    topics: dict[str, str]
    counts: dict[str, int]
    custom_data: dict[str, str]
    start_ns: int
    end_ns: int

    def describe(self) -> str:
        """One ``topic (type, count)`` per line, for error messages."""
        return (
            "\n".join(
                f"  {t} ({m}, {self.counts.get(t, 0)} msgs)" for t, m in sorted(self.topics.items())
            )
            or "  (no topics)"
        )


def _open(path: Path) -> AnyReader:
    if not path.exists():
        raise BagError(f"bag {str(path)!r} does not exist")
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise BagError(
            f"{str(path)!r} is not a ROS 2 bag: a bag directory has a metadata.yaml "
            "(or pass the .mcap file itself)"
        )
    try:
        reader = AnyReader([path])
        reader.open()
    except _DAMAGED as err:
        raise _damaged(path, "cannot open", err) from err
    return reader


class Bag:
    """A bag open for reading; use as a context manager (opening parses all metadata once).

    Parameters
    ----------
    path : path-like
        Bag directory or ``.mcap`` file.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._reader = _open(self.path)
        r = self._reader
        custom: dict[str, str] = {}
        for sub in r.readers:
            meta = getattr(getattr(sub, "storage", sub), "metadata", None)
            custom.update(getattr(meta, "custom", None) or {})
        self.info = BagInfo(
            self.path,
            {t: i.msgtype or "" for t, i in r.topics.items()},
            {t: i.msgcount for t, i in r.topics.items()},
            custom,
            r.start_time,
            r.end_time,
        )

    def __enter__(self) -> Bag:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the underlying reader."""
        if self._reader.stack is not None:
            self._reader.close()

    def _select(self, topics: Iterable[str] | None) -> list[str]:
        have = self.info.topics
        if topics is None:
            return [t for t, m in have.items() if m in FIELDS]
        wanted = list(dict.fromkeys(topics))
        if missing := [t for t in wanted if t not in have]:
            raise BagError(
                f"bag {str(self.path)!r} has no topic "
                f"{', '.join(map(repr, missing))}; it has:\n{self.info.describe()}"
            )
        if bad := [t for t in wanted if have[t] not in FIELDS]:
            raise BagError(
                f"bag {str(self.path)!r}: topic {bad[0]!r} has type {have[bad[0]]!r}, which "
                f"cannot be read as arrays; readable types: {', '.join(sorted(FIELDS))}"
            )
        return wanted

    def read(self, topics: Iterable[str] | None = None) -> dict[str, TopicSeries]:
        """Topics as arrays; see :func:`read_bag`."""
        wanted = self._select(topics)
        r = self._reader
        msgs: dict[str, list[Any]] = {t: [] for t in wanted}
        logs: dict[str, list[int]] = {t: [] for t in wanted}
        try:
            conns = [c for c in r.connections if c.topic in msgs]
            if conns:
                for conn, log_ns, raw in r.messages(connections=conns):
                    msgs[conn.topic].append(r.deserialize(raw, conn.msgtype))
                    logs[conn.topic].append(log_ns)
        except _DAMAGED as err:
            raise _damaged(self.path, "reading", err) from err
        out = {}
        for t in wanted:
            try:
                out[t] = to_series(self.info.topics[t], msgs[t], logs[t], topic=t)
            except ValueError as err:
                raise BagError(f"topic {t!r}: {err}") from err
        return out

    def messages(self, topic: str) -> list[tuple[int, Any]]:
        """``(log_ns, message)`` of every message of ``topic``, in the bag's order, of any
        type (for types :meth:`read` cannot hold as arrays, e.g. key-value diagnostics)."""
        if topic not in self.info.topics:
            raise BagError(
                f"bag {str(self.path)!r} has no topic {topic!r}; it has:\n{self.info.describe()}"
            )
        r = self._reader
        try:
            conns = [c for c in r.connections if c.topic == topic]
            return [
                (log_ns, r.deserialize(raw, conn.msgtype))
                for conn, log_ns, raw in r.messages(connections=conns)
            ]
        except _DAMAGED as err:
            raise _damaged(self.path, "reading", err) from err

    def require(self, topic: str, msgtype: str, what: str, hint: str = "") -> None:
        """Raise :class:`BagError` unless ``topic`` exists with type ``msgtype``."""
        have = self.info.topics
        if topic not in have:
            raise BagError(
                f"no {what} topic {topic!r} in the bag{hint}; it has:\n{self.info.describe()}"
            )
        if have[topic] != msgtype:
            raise BagError(f"{what} topic {topic!r} has type {have[topic]!r}, expected {msgtype!r}")

    def transforms(self, topic: str = "/tf_static") -> list[Transform]:
        """All transforms on a ``tf2_msgs/msg/TFMessage`` topic (empty if absent)."""
        r = self._reader
        conns = [c for c in r.connections if c.topic == topic and c.msgtype == TF_MESSAGE]
        if not conns:
            return []
        try:
            return [
                tr
                for conn, _, raw in r.messages(connections=conns)
                for tr in transforms_of(r.deserialize(raw, conn.msgtype))
            ]
        except _DAMAGED as err:
            raise _damaged(self.path, "reading", err) from err


def bag_info(path: str | os.PathLike[str]) -> BagInfo:
    """Topics (name → type), counts, ``custom_data`` and log-time span of a bag.

    ``custom_data`` is read from ``metadata.yaml``; a bare ``.mcap`` file gives ``{}``.
    """
    with Bag(path) as bag:
        return bag.info


def read_bag(
    path: str | os.PathLike[str],
    topics: Iterable[str] | None = None,
) -> dict[str, TopicSeries]:
    """Read topics of a bag into arrays, one :class:`TopicSeries` per topic.

    Parameters
    ----------
    path : path-like
        Bag directory or ``.mcap`` file.
    topics : iterable of str, optional
        Topics to read; default every topic of a type in
        :data:`aeroguide.ros2.series.FIELDS` (others, e.g. ``/tf``, are skipped).

    Returns
    -------
    dict of str to TopicSeries
        In bag log-time order (header stamps in ``stamp_ns``, log times in ``log_ns``).

    Raises
    ------
    BagError
        Unreadable bag, a missing topic (the message lists the bag's topics), or a topic whose
        type has no array form.
    """
    with Bag(path) as bag:
        return bag.read(topics)


def read_transforms(path: str | os.PathLike[str], topic: str = "/tf_static") -> list[Transform]:
    """All transforms published on a ``tf2_msgs/msg/TFMessage`` topic (empty if absent)."""
    with Bag(path) as bag:
        return bag.transforms(topic)
