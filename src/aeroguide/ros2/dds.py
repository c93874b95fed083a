"""ROS 2 topics over Cyclone DDS without ROS: participants, readers and writers on ``rt/...``.

A ROS 2 node on ``rmw_cyclonedds`` (the default RMW of ROS 2 Humble and Jazzy's alternative)
publishes topic ``/a/b`` as the DDS topic ``rt/a/b`` with the type ``pkg::msg::dds_::Name_``
(:mod:`aeroguide.ros2.dds_types`) in plain CDR (XCDR1). :class:`DdsBus` speaks exactly
that, so ``aeroguide node`` and ``aeroguide plant`` interoperate with ROS 2 nodes in the same
DDS domain (``ROS_DOMAIN_ID``) and with each other.

QoS (:func:`ros_qos`) is ROS 2's default profile for topics: reliable, volatile, keep-last
(depth 10 by default), plus the XCDR1 data representation ROS 2 uses.

Network: the default Cyclone configuration discovers peers by multicast on every interface.
:func:`loopback_config` gives a configuration that keeps all traffic on this machine: the
loopback interface only (``127.0.0.1``), multicast off, unicast discovery of the peer
``127.0.0.1``. Pass it to :class:`DdsBus` (``config=``) or export it as ``CYCLONEDDS_URI``
(an inline XML document is accepted there). Tests use it with a domain id of their own
(:func:`free_domain_id`), so that parallel runs do not see each other.

Examples
--------
>>> from aeroguide.ros2 import dds_types as D
>>> ros_topic("/aeroguide/force_sensor/wrench")
'rt/aeroguide/force_sensor/wrench'
>>> "<AllowMulticast>false</AllowMulticast>" in loopback_config(7)
True
>>> with DdsBus(free_domain_id(), config=loopback_config()) as bus:
...     w = bus.writer("/demo/wrench", D.WrenchStamped)
...     r = bus.reader("/demo/wrench", D.WrenchStamped)
...     _ = bus.wait_for_match([w, r], timeout=5.0)
...     w.write(D.wrench_stamped(5, "force_sensor", (0.0, 0.0, 5.0)))
...     _ = bus.wait([r], timeout=5.0)
...     [D.vec3(m.wrench.force) for m in r.take()]
[(0.0, 0.0, 5.0)]
"""

from __future__ import annotations

import atexit
import os
import socket
import time
import weakref
from collections.abc import Sequence
from typing import Any
from xml.sax.saxutils import escape

import numpy as np
from cyclonedds.core import (
    DDSException,
    InstanceState,
    ReadCondition,
    SampleState,
    ViewState,
    WaitSet,
)
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from aeroguide.ros2.dds_types import TYPES, ros_type_of
from aeroguide.ros2.topics import TopicMap

LOOPBACK = "127.0.0.1"
MAX_DOMAIN_ID = 232
"""Largest domain id whose ports fit in 16 bits with Cyclone's default port mapping (as ROS 2)."""
_PB, _DG, _D1 = 7400, 250, 10  # RTPS port mapping: base, domain gain, unicast discovery offset


def ros_topic(name: str) -> str:
    """DDS topic of a ROS 2 topic name: ``/a/b`` → ``rt/a/b`` (the ``rmw`` convention)."""
    if not name.startswith("/") or name.endswith("/") or "//" in name:
        raise ValueError(f"topic {name!r}: must be an absolute ROS 2 name like '/a/b'")
    return "rt" + name


def loopback_config(
    domain_id: int | None = None,
    *,
    max_participants: int = 16,
    trace_file: str | os.PathLike[str] | None = None,
    trace_verbosity: str = "config",
) -> str:
    """Cyclone DDS configuration (XML) that keeps every packet on the loopback interface.

    Parameters
    ----------
    domain_id : int, optional
        Domain the configuration applies to; default any domain. A participant in another
        domain would fall back to Cyclone's defaults (multicast), so :class:`DdsBus` passes
        the configuration together with its domain id.
    max_participants : int
        Participants per domain on this machine that unicast discovery probes
        (``MaxAutoParticipantIndex + 1``).
    trace_file : path-like, optional
        Write Cyclone's trace (at ``trace_verbosity``) there, e.g. to check the interfaces.

    Returns
    -------
    str
        A ``<CycloneDDS>`` document: interface ``127.0.0.1`` only, ``AllowMulticast``
        false, the peer ``127.0.0.1``, automatic participant indices.
    """
    if domain_id is not None and not 0 <= int(domain_id) <= MAX_DOMAIN_ID:
        raise ValueError(f"domain_id = {domain_id}: must be in 0..{MAX_DOMAIN_ID}")
    if not 1 <= max_participants <= 100:
        raise ValueError(f"max_participants = {max_participants}: must be in 1..100")
    dom = "any" if domain_id is None else str(int(domain_id))
    tracing = ""
    if trace_file is not None:
        tracing = (
            f"<Tracing><Verbosity>{escape(trace_verbosity)}</Verbosity>"
            f"<OutputFile>{escape(os.fspath(trace_file))}</OutputFile></Tracing>"
        )
    return (
        '<CycloneDDS xmlns="https://cdds.io/config">'
        f'<Domain Id="{dom}">'
        "<General>"
        f'<Interfaces><NetworkInterface address="{LOOPBACK}" multicast="false"/></Interfaces>'
        "<AllowMulticast>false</AllowMulticast>"
        "<DontRoute>true</DontRoute>"
        "</General>"
        "<Discovery>"
        "<ParticipantIndex>auto</ParticipantIndex>"
        f"<MaxAutoParticipantIndex>{max_participants - 1}</MaxAutoParticipantIndex>"
        f'<Peers><Peer address="{LOOPBACK}"/></Peers>'
        "</Discovery>"
        f"{tracing}"
        "</Domain>"
        "</CycloneDDS>"
    )


def _port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind((LOOPBACK, port))
        except OSError:
            return False
    return True


def free_domain_id(
    rng: np.random.Generator | None = None, low: int = 100, high: int = MAX_DOMAIN_ID
) -> int:
    """A domain id in ``low..high`` whose first discovery port on ``127.0.0.1`` is unused.

    Random (``rng``, default a fresh generator), so that concurrent test runs on one machine
    rarely pick the same domain; the port probe skips domains already in use here.
    """
    rng = np.random.default_rng() if rng is None else rng
    ids = rng.permutation(np.arange(low, high + 1))
    for d in ids:
        if _port_free(_PB + _DG * int(d) + _D1):
            return int(d)
    raise RuntimeError(f"no free DDS domain in {low}..{high} on {LOOPBACK}")


_DOMAINS: dict[int, list[Any]] = {}
"""Domains created here with a configuration: ``[Domain, config, open buses]``."""
_OPEN: weakref.WeakSet[DdsBus] = weakref.WeakSet()


def _configure(domain_id: int, config: str) -> None:
    """Create domain ``domain_id`` with ``config`` once per process (Cyclone allows one)."""
    known = _DOMAINS.get(domain_id)
    if known is not None:
        if known[1] != config:
            raise ValueError(
                f"DDS domain {domain_id} already runs in this process with another configuration"
            )
        known[2] += 1
        return
    try:
        _DOMAINS[domain_id] = [Domain(domain_id, config), config, 1]
    except DDSException as exc:
        raise ValueError(
            f"cannot configure DDS domain {domain_id} (already created in this process "
            f"without this configuration, or an invalid configuration): {exc}"
        ) from exc


def _release(domain_id: int) -> None:
    known = _DOMAINS.get(domain_id)
    if known is not None:
        known[2] -= 1
        if known[2] <= 0:
            del _DOMAINS[domain_id]
            known[0].__del__()  # dds_delete now


@atexit.register
def _close_all() -> None:
    """Delete every DDS entity while the interpreter is fully alive.

    Left to the garbage collection at interpreter shutdown, ``dds_delete`` can wait for a
    Cyclone thread that waits for the GIL, which a finalising interpreter never gives: the
    process hangs on exit.
    """
    for bus in list(_OPEN):
        bus.close()
    for domain_id in list(_DOMAINS):
        _DOMAINS[domain_id][2] = 0
        _release(domain_id)


def ros_qos(depth: int = 10, latched: bool = False) -> Qos:
    """ROS 2's default topic QoS: reliable, volatile, keep-last ``depth``; XCDR1 data.

    ``latched``: transient-local durability instead, as ROS 2 uses for ``/tf_static``: a
    reader that joins later still gets the writer's last ``depth`` samples.
    """
    return Qos(
        Policy.Reliability.Reliable(max_blocking_time=100_000_000),
        Policy.Durability.TransientLocal if latched else Policy.Durability.Volatile,
        Policy.History.KeepLast(depth),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )


class Writer:
    """Writes samples of one DDS type on one ROS 2 topic (see :meth:`DdsBus.writer`)."""

    def __init__(self, writer: DataWriter, topic: str, msgtype: str) -> None:
        self._w, self.topic, self.msgtype = writer, topic, msgtype

    def write(self, sample: Any) -> None:
        """Publish one sample (its source timestamp is the writer's wall clock)."""
        self._w.write(sample)

    def matched(self) -> int:
        """Number of readers currently matched."""
        return self._w.get_publication_matched_status().current_count

    @property
    def entity(self) -> DataWriter:
        return self._w


class Reader:
    """Takes samples of one DDS type from one ROS 2 topic (see :meth:`DdsBus.reader`)."""

    def __init__(self, reader: DataReader, topic: str, msgtype: str) -> None:
        self._r, self.topic, self.msgtype = reader, topic, msgtype
        mask = SampleState.NotRead | ViewState.Any | InstanceState.Any
        self.condition = ReadCondition(reader, mask)

    def take(self, n: int = 256) -> list[Any]:
        """Remove and return up to ``n`` received samples (oldest first); never blocks.

        Each sample has ``sample_info.source_timestamp`` [ns, Unix epoch], the writer's
        clock at the write.
        """
        return [s for s in self._r.take(N=n) if getattr(s.sample_info, "valid_data", False)]

    def matched(self) -> int:
        """Number of writers currently matched."""
        return self._r.get_subscription_matched_status().current_count

    @property
    def entity(self) -> DataReader:
        return self._r


class DdsBus:
    """One DDS participant in one domain, with ROS 2 named readers and writers.

    Parameters
    ----------
    domain_id : int
        DDS domain (``ROS_DOMAIN_ID``), 0..232.
    config : str, optional
        Cyclone configuration (XML or a ``file://`` URI), e.g. :func:`loopback_config`; it is
        applied to ``domain_id``. Default: Cyclone's own lookup (``CYCLONEDDS_URI``, then its
        built-in defaults, which use multicast on the network).
    depth : int
        Keep-last depth of :func:`ros_qos`.
    """

    def __init__(self, domain_id: int = 0, config: str | None = None, depth: int = 10) -> None:
        if not 0 <= int(domain_id) <= MAX_DOMAIN_ID:
            raise ValueError(f"domain_id = {domain_id}: must be in 0..{MAX_DOMAIN_ID}")
        self.domain_id = int(domain_id)
        self._configured = config is not None
        if config is not None:
            _configure(self.domain_id, config)
        self.participant = DomainParticipant(self.domain_id)
        self._depth = depth
        self._qos = ros_qos(depth)
        self._topics: dict[str, Topic] = {}
        self._waitset = WaitSet(self.participant)
        self._attached: set[int] = set()
        _OPEN.add(self)

    def _topic(self, name: str, cls: type) -> Topic:
        dds_name = ros_topic(name)
        topic = self._topics.get(dds_name)
        if topic is None:
            topic = self._topics[dds_name] = Topic(self.participant, dds_name, cls, qos=self._qos)
        elif topic.data_type is not cls:
            raise ValueError(
                f"topic {name!r} is already used with type {ros_type_of(topic.data_type)}"
            )
        return topic

    @staticmethod
    def _cls(msgtype: str | type) -> type:
        if isinstance(msgtype, type):
            return msgtype
        if msgtype not in TYPES:
            raise ValueError(f"unknown message type {msgtype!r}; known: {', '.join(TYPES)}")
        return TYPES[msgtype]

    def writer(self, topic: str, msgtype: str | type, *, latched: bool = False) -> Writer:
        """A writer of ``msgtype`` (a ROS 2 type name or a class of ``dds_types``) on
        ``topic``; ``latched``: transient-local (:func:`ros_qos`)."""
        cls = self._cls(msgtype)
        qos = ros_qos(self._depth, latched=True) if latched else self._qos
        w = DataWriter(self.participant, self._topic(topic, cls), qos=qos)
        return Writer(w, topic, ros_type_of(cls))

    def reader(self, topic: str, msgtype: str | type, *, latched: bool = False) -> Reader:
        """A reader of ``msgtype`` on ``topic``; ``latched``: transient-local."""
        cls = self._cls(msgtype)
        qos = ros_qos(self._depth, latched=True) if latched else self._qos
        r = DataReader(self.participant, self._topic(topic, cls), qos=qos)
        return Reader(r, topic, ros_type_of(cls))

    def role_writer(self, topics: TopicMap, role: str) -> Writer:
        """A writer on the topic of ``role`` in ``topics`` with the role's message type
        (latched for ``tf_static``, as in ROS 2)."""
        from aeroguide.ros2.topics import ROLE_TYPES

        return self.writer(getattr(topics, role), ROLE_TYPES[role], latched=role == "tf_static")

    def role_reader(self, topics: TopicMap, role: str) -> Reader:
        """A reader on the topic of ``role`` in ``topics`` with the role's message type
        (latched for ``tf_static``)."""
        from aeroguide.ros2.topics import ROLE_TYPES

        return self.reader(getattr(topics, role), ROLE_TYPES[role], latched=role == "tf_static")

    def wait(self, readers: Sequence[Reader], timeout: float) -> bool:
        """Block until one of ``readers`` has unread data or ``timeout`` [s] passes.

        Returns whether data arrived.
        """
        for r in readers:
            if id(r.condition) not in self._attached:
                self._waitset.attach(r.condition)
                self._attached.add(id(r.condition))
        return self._waitset.wait(max(int(timeout * 1e9), 0)) > 0

    @staticmethod
    def wait_for_match(endpoints: Sequence[Writer | Reader], timeout: float) -> bool:
        """Wait until every writer/reader has at least one match, or ``timeout`` [s]."""
        end = time.monotonic() + timeout
        while True:
            if all(e.matched() > 0 for e in endpoints):
                return True
            if time.monotonic() >= end:
                return False
            time.sleep(0.005)

    def close(self) -> None:
        """Delete the participant and everything it owns (readers, writers, topics)."""
        if self.participant is None:
            return
        self._attached.clear()
        self._topics.clear()
        for entity in (self._waitset, self.participant):
            entity.__del__()  # dds_delete now, not at garbage collection; idempotent
        self._waitset = self.participant = None  # type: ignore[assignment]
        _OPEN.discard(self)
        if self._configured:
            _release(self.domain_id)

    def __enter__(self) -> DdsBus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


__all__ = [
    "LOOPBACK",
    "MAX_DOMAIN_ID",
    "DdsBus",
    "Reader",
    "Writer",
    "free_domain_id",
    "loopback_config",
    "ros_qos",
    "ros_topic",
]
