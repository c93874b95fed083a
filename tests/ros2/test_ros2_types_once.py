"""One definition of every ROS 2 message type: the DDS structs are the typestore's.

For every type the loops put on DDS (:data:`aeroguide.ros2.dds_types.TYPES`), the Cyclone DDS
struct's fields (names, types, order) are the ROS 2 ``.msg`` definition of rosbags'
typestore, and random samples cross between the two encoders in both directions: rosbags
serialises, cyclonedds decodes the same values, and the reverse, byte for byte. A message type
of our own, registered from ``.msg`` text, gets its DDS struct the same way.
"""

from __future__ import annotations

import dataclasses
import re
import typing

import numpy as np
import pytest

pytest.importorskip("cyclonedds")
pytest.importorskip("rosbags")

from cyclonedds.idl import types as T
from hypothesis import given, settings
from hypothesis import strategies as st
from rosbags.interfaces import Nodetype
from rosbags.typesys import get_types_from_msg

from aeroguide.ros2 import dds_convert as C
from aeroguide.ros2 import dds_types as D
from aeroguide.ros2.messages import TYPESTORE
from aeroguide.ros2.topics import ROLE_TYPES

# ------------------------------------------------------------ the definitions are equal

# cyclonedds' annotation of each ROS 2 primitive, written out here independently of dds_types
_PRIMITIVE_NAMES = {
    bool: "bool",
    T.int8: "int8",
    T.uint8: "uint8",
    T.int16: "int16",
    T.uint16: "uint16",
    T.int32: "int32",
    T.uint32: "uint32",
    T.int64: "int64",
    T.uint64: "uint64",
    T.float32: "float32",
    T.float64: "float64",
    str: "string",
}


def _msg_type(ann) -> str:
    """The ``.msg`` spelling of a cyclonedds field annotation."""
    if isinstance(ann, type) and hasattr(ann, "__idl_typename__"):
        pkg, kind, dds_, name = ann.__idl_typename__.split("::")
        assert kind == "msg" and dds_ == "dds_" and name.endswith("_")
        return f"{pkg}/{name[:-1]}"
    if ann in _PRIMITIVE_NAMES:
        return _PRIMITIVE_NAMES[ann]
    holder = typing.get_args(ann)[1]
    if isinstance(holder, T.bounded_str):
        return f"string<={holder.max_length}"
    if isinstance(holder, T.array):
        return f"{_msg_type(holder.subtype)}[{holder.length}]"
    assert isinstance(holder, T.sequence), ann
    bound = f"<={holder.max_length}" if holder.max_length else ""
    return f"{_msg_type(holder.subtype)}[{bound}]"


def _dds_definition(cls) -> list[str]:
    return [f"{_msg_type(a)} {name}" for name, a in cls.__annotations__.items()]


def _ros_definition(msgtype: str) -> list[str]:
    """The type's own fields in rosbags' ROS 2 ``.msg`` text (constants, if any, dropped)."""
    text = TYPESTORE.generate_msgdef(msgtype, ros_version=2)[0].split("=" * 80)[0]
    lines = [ln.split() for ln in text.splitlines() if ln.strip()]
    # one octet on the wire each: rosidl maps ``char`` to uint8; rosbags holds ``byte`` signed
    octets = {"char": "uint8", "byte": "int8"}
    return [
        f"{re.sub('^(char|byte)', lambda m: octets[m[0]], t)} {n}" for t, n in lines if "=" not in n
    ]


def test_types_are_the_topic_types_and_all_they_contain():
    nested = {
        arg if kind == Nodetype.NAME else arg[0][1]
        for t in D.TYPES
        for _, (kind, arg) in TYPESTORE.fielddefs[t][1]
        if kind == Nodetype.NAME or (kind != Nodetype.BASE and arg[0][0] == Nodetype.NAME)
    }
    assert set(D.TYPES) == set(ROLE_TYPES.values()) | nested
    assert "std_msgs/msg/Header" in D.TYPES and "geometry_msgs/msg/Vector3" in D.TYPES


@pytest.mark.parametrize("msgtype", sorted(D.TYPES))
def test_dds_struct_is_the_msg_definition(msgtype):
    cls = D.TYPES[msgtype]
    pkg, kind, name = msgtype.split("/")
    assert cls.__idl_typename__ == f"{pkg}::{kind}::dds_::{name}_"
    assert [f.name for f in dataclasses.fields(cls)] == list(cls.__annotations__)
    assert _dds_definition(cls) == _ros_definition(msgtype)
    assert D.dds_struct(msgtype) is cls


def test_odometry_definition_spelled_out():
    # the rendering above on a known case: ROS 2 Jazzy nav_msgs/Odometry.msg
    assert _dds_definition(D.Odometry) == [
        "std_msgs/Header header",
        "string child_frame_id",
        "geometry_msgs/PoseWithCovariance pose",
        "geometry_msgs/TwistWithCovariance twist",
    ]
    assert _dds_definition(D.PoseWithCovariance)[1] == "float64[36] covariance"
    assert _dds_definition(D.MultiDOFJointTrajectory)[1] == "string[] joint_names"


# --------------------------------------------------------- samples cross both encoders

_NUMBER = {
    "bool": (st.booleans(), np.bool_),
    "byte": (st.integers(-128, 127), np.int8),  # rosbags holds a byte as a signed octet
    "char": (st.integers(0, 255), np.uint8),
    "float32": (st.floats(allow_nan=False, width=32), np.float32),
    "float64": (st.floats(allow_nan=False), np.float64),
    **{
        f"{u}int{n}": (
            st.integers(0, 2**n - 1) if u else st.integers(-(2 ** (n - 1)), 2 ** (n - 1) - 1),
            np.dtype(f"{u}int{n}"),
        )
        for u in ("", "u")
        for n in (8, 16, 32, 64)
    },
}
_TEXT = st.characters(exclude_categories=("Cs",), exclude_characters="\x00")


def _base(arg):
    name, bound = arg
    if name == "string":
        return st.text(_TEXT, max_size=bound or 8).filter(
            lambda s: not bound or len(s.encode()) <= bound
        )
    return _NUMBER[name][0]


def _values(msgtype: str):
    """Strategy of a message's values as nested dicts and lists, from the typestore."""
    fields = {}
    for name, (kind, arg) in TYPESTORE.fielddefs[msgtype][1]:
        if kind == Nodetype.BASE:
            fields[name] = _base(arg)
            continue
        if kind == Nodetype.NAME:
            fields[name] = _values(arg)
            continue
        (sub_kind, sub), n = arg
        elem = _values(sub) if sub_kind == Nodetype.NAME else _base(sub)
        size = {"min_size": n, "max_size": n} if kind == Nodetype.ARRAY else {"max_size": n or 3}
        fields[name] = st.lists(elem, **size)
    return st.fixed_dictionaries(fields)


def _build(msgtype: str, values: dict, dds: bool):
    """A rosbags message (``dds=False``) or a DDS sample of ``values``, field by field."""
    out = {}
    for name, (kind, arg) in TYPESTORE.fielddefs[msgtype][1]:
        v = values[name]
        if kind == Nodetype.NAME:
            v = _build(arg, v, dds)
        elif kind != Nodetype.BASE:
            sub_kind, sub = arg[0]
            if sub_kind == Nodetype.NAME:
                v = [_build(sub, e, dds) for e in v]
            elif sub[0] != "string":
                v = np.array(v, dtype=_NUMBER[sub[0]][1])
                if dds:  # lists, and ``bytes`` for fixed arrays of uint8
                    octets = kind == Nodetype.ARRAY and v.dtype == np.uint8
                    v = v.tobytes() if octets else v.tolist()
        out[name] = v
    cls = D.dds_struct(msgtype) if dds else TYPESTORE.types[msgtype]
    return cls(**out)


def _plain(msgtype: str, x) -> dict:
    """Nested dicts and lists of a rosbags message or a DDS sample, by the field definitions."""
    out = {}
    for name, (kind, arg) in TYPESTORE.fielddefs[msgtype][1]:
        v = getattr(x, name)
        if kind == Nodetype.NAME:
            v = _plain(arg, v)
        elif kind != Nodetype.BASE:
            sub_kind, sub = arg[0]
            if sub_kind == Nodetype.NAME:
                v = [_plain(sub, e) for e in v]
            elif sub[0] != "string":
                dtype = _NUMBER[sub[0]][1]
                v = (np.frombuffer(v, dtype) if isinstance(v, bytes) else np.asarray(v)).tolist()
        out[name] = v
    return out


def _cdr(sample) -> bytes:
    return sample.serialize(use_version_2=False)  # XCDR1, as ros_qos() sets on the writers


def _crosses(msgtype: str, values: dict) -> None:
    msg, sample = _build(msgtype, values, dds=False), _build(msgtype, values, dds=True)
    rosbags_bytes = bytes(TYPESTORE.serialize_cdr(msg, msgtype))
    dds_bytes = _cdr(sample)
    assert dds_bytes == rosbags_bytes
    cls = D.dds_struct(msgtype)
    assert _plain(msgtype, cls.deserialize(rosbags_bytes)) == values  # rosbags → cyclonedds
    assert _plain(msgtype, TYPESTORE.deserialize_cdr(dds_bytes, msgtype)) == values  # and back


@pytest.mark.parametrize("msgtype", sorted(D.TYPES))
@settings(max_examples=20, deadline=None)
@given(data=st.data())
def test_random_samples_cross_between_rosbags_and_cyclonedds(msgtype, data):
    values = data.draw(_values(msgtype))
    _crosses(msgtype, values)
    msg = _build(msgtype, values, dds=False)
    assert C.from_typestore(msg) == _build(msgtype, values, dds=True)
    assert _plain(msgtype, C.to_typestore(C.from_typestore(msg))) == values


# ------------------------------------------------------------- a message of our own

SAMPLE_MSG = """
# every ROS 2 primitive, bounded strings and sequences, fixed arrays, a nested message
uint8 MODE_IDLE=0
bool flag
byte b
char c
int8 i8
uint8 u8
int16 i16
uint16 u16
int32 i32
uint32 u32
int64 i64
uint64 u64
float32 f32
float64 f64
string s
string<=6 short
int16[3] triple
float32[<=4] few
uint8[] blob
uint8[4] quad
byte[2] bb
char[3] ccc
bool[2] bools
string[] names
geometry_msgs/Vector3[2] pair
"""
SAMPLE = "aeroguide_test_msgs/msg/Sample"


@pytest.fixture(scope="module")
def sample_type():
    if SAMPLE not in TYPESTORE.types:
        TYPESTORE.register(get_types_from_msg(SAMPLE_MSG, SAMPLE))
    return D.dds_struct(SAMPLE)


def test_own_message_type_gets_its_dds_struct_from_msg_text(sample_type):
    assert sample_type.__idl_typename__ == "aeroguide_test_msgs::msg::dds_::Sample_"
    assert _dds_definition(sample_type) == _ros_definition(SAMPLE)
    assert SAMPLE not in D.TYPES  # only the topics' types are on the bus
    default = sample_type()
    assert default.pair == [D.Vector3(), D.Vector3()] and default.triple == [0, 0, 0]
    assert _cdr(default) == bytes(
        TYPESTORE.serialize_cdr(_build(SAMPLE, _plain(SAMPLE, default), False), SAMPLE)
    )


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_own_message_samples_cross_both_encoders(sample_type, data):
    _crosses(SAMPLE, data.draw(_values(SAMPLE)))


def test_unknown_types_are_reported():
    with pytest.raises(ValueError, match="unknown message type 'std_msgs/msg/Nope'"):
        D.dds_struct("std_msgs/msg/Nope")
