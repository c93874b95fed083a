"""Fuzzing the CDR decoders (docs/fuzzing.md): random bytes, truncated and bit-flipped valid
messages of every type the package reads or writes.

Properties: :func:`aeroguide.ros2.messages.deserialize` returns a message or raises
:class:`~aeroguide.ros2.messages.CdrError` (a ``ValueError``); a decoded message becomes a
:class:`~aeroguide.ros2.series.TopicSeries` or a ``ValueError``; and whatever the typestore
decodes, the Cyclone DDS sample of it (:func:`~aeroguide.ros2.dds_convert.from_typestore`)
serialises to the same bytes as the typestore does, so bags and live topics agree on it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("rosbags")

from fuzz_bags import mutate, mutations
from hypothesis import event, example, given
from hypothesis import strategies as st

from aeroguide.ros2 import messages as M
from aeroguide.ros2.series import FIELDS, to_series
from aeroguide.ros2.topics import (
    MULTI_DOF_TRAJECTORY,
    ODOMETRY,
    POSE_STAMPED,
    TF_MESSAGE,
    TWIST_STAMPED,
    WRENCH_STAMPED,
)

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
vec3 = st.tuples(floats, floats, floats)
quat = st.tuples(floats, floats, floats, floats)
stamps = st.integers(-(2**31) * 10**9, (2**31 - 1) * 10**9 + 999_999_999)
frames = st.text(max_size=12)

BUILDERS = {
    WRENCH_STAMPED: st.builds(M.wrench_stamped, stamps, frames, vec3, vec3),
    POSE_STAMPED: st.builds(M.pose_stamped, stamps, frames, vec3, quat),
    TWIST_STAMPED: st.builds(M.twist_stamped, stamps, frames, vec3, vec3),
    ODOMETRY: st.builds(M.odometry, stamps, frames, frames, vec3, vec3, quat, vec3),
    MULTI_DOF_TRAJECTORY: st.builds(
        M.multi_dof_setpoint, stamps, frames, frames, vec3, vec3, vec3, quat
    ),
    TF_MESSAGE: st.builds(
        M.tf_message,
        st.lists(st.builds(M.Transform, frames, frames, vec3, quat, stamps), max_size=3),
    ),
}
TYPES = sorted(BUILDERS)


def _decode(data: bytes, msgtype: str):
    try:
        return M.deserialize(data, msgtype)
    except M.CdrError as exc:
        assert msgtype in str(exc)
        return None


def _check_decoded(msg, msgtype: str) -> None:
    event("CdrError" if msg is None else "decoded")
    if msg is None:
        return
    if msgtype in FIELDS:
        try:
            series = to_series(msgtype, [msg])
        except ValueError:
            pass
        else:
            assert len(series) == 1
    pytest.importorskip("cyclonedds")
    from aeroguide.ros2.dds_convert import from_typestore

    assert from_typestore(msg).serialize() == M.serialize(msg)


@given(st.data(), st.sampled_from(TYPES))
def test_mutated_valid_messages_decode_or_raise_cdr_error(data, msgtype):
    raw = M.serialize(data.draw(BUILDERS[msgtype]))
    assert M.deserialize(raw, msgtype).__msgtype__ == msgtype
    bad = mutate(raw, data.draw(mutations(len(raw))))
    _check_decoded(_decode(bad, msgtype), msgtype)


@given(st.binary(max_size=200), st.sampled_from(TYPES))
@example(b"", WRENCH_STAMPED)
@example(b"\x00\x01\x00\x00", WRENCH_STAMPED)  # the encapsulation header alone
@example(b"\x00\x01\x00\x00" + b"\xff" * 60, MULTI_DOF_TRAJECTORY)  # huge sequence length
def test_random_bytes_decode_or_raise_cdr_error(raw, msgtype):
    _check_decoded(_decode(raw, msgtype), msgtype)


@given(st.data(), st.sampled_from(TYPES), st.sampled_from(TYPES))
def test_a_message_read_as_another_type(data, written, read):
    """A bag topic of another type than it claims: decoded garbage or a CdrError."""
    raw = M.serialize(data.draw(BUILDERS[written]))
    _check_decoded(_decode(raw, read), read)


def test_decoded_non_finite_values_survive_to_the_arrays():
    """NaN and inf are values, not decoding errors: the bag reader passes them on and
    evaluate rejects them by name (test_evaluate_fuzz.py)."""
    raw = M.serialize(M.wrench_stamped(0, "f", (math.nan, math.inf, -math.inf)))
    force = to_series(WRENCH_STAMPED, [M.deserialize(raw, WRENCH_STAMPED)])["force"]
    assert np.isnan(force[0, 0]) and force[0, 1] == math.inf and force[0, 2] == -math.inf


def test_regression_truncated_message_is_a_cdr_error():
    """SerdeError (not a ValueError) escaped deserialize before fuzzing."""
    raw = M.serialize(M.wrench_stamped(0, "force_sensor", (0.0, 0.0, 5.0)))
    with pytest.raises(M.CdrError, match="not a CDR geometry_msgs/msg/WrenchStamped"):
        M.deserialize(raw[:-1], WRENCH_STAMPED)
    with pytest.raises(ValueError, match="unknown message type"):
        M.deserialize(raw, "geometry_msgs/msg/Nope")
