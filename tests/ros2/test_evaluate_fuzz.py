"""Fuzzing ``evaluate_bag`` and ``aeroguide evaluate`` (docs/fuzzing.md).

Bags written with the package's writer from random stamps (out of order, repeated, negative,
huge) and random values (NaN, inf, huge), with the right topic names but other types, or a
bag's own definition of a type that differs from ROS 2's; and byte-mutated copies of a valid
bag. Property: metrics that are all finite, or :class:`BagError` (a ``ValueError``); at the
command line exit status 0 or 2 with a one-line ``aeroguide: error:`` and no traceback.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("rosbags")

from fuzz_bags import TM, examples, mcap_of, mutate, mutations, streams, walk, write
from hypothesis import event, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from typer.testing import CliRunner

from aeroguide.cli import app
from aeroguide.ros2 import messages as M
from aeroguide.ros2.bag import BagError, Stream, write_streams
from aeroguide.ros2.evaluate import evaluate_bag
from aeroguide.ros2.topics import POSE_STAMPED, TWIST_STAMPED, WRENCH_STAMPED


def _evaluate_or_bag_error(path) -> None:
    try:
        m = evaluate_bag(path)
    except BagError as exc:
        assert str(exc)
        event("BagError")
        return
    assert all(math.isfinite(v) for v in m.metrics.values()), m.metrics
    event("evaluated: finite metrics")


def _cli(path) -> None:
    res = CliRunner().invoke(app, ["evaluate", str(path), "--json"])
    assert res.exit_code in (0, 2), (res.exit_code, res.exception, res.output)
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    if res.exit_code == 2:
        assert res.stderr.startswith("aeroguide: error:") and "Traceback" not in res.stderr


# ------------------------------------------------------------------ semantic fuzzing

stamps_ns = st.integers(-(2**40), 2**40) | st.sampled_from(
    [0, 1, (2**31 - 1) * 10**9, -(2**31) * 10**9]
)
floats = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([1e308, -1e308, 0.0])


@st.composite
def role_data(draw, role: str):
    """Stamps and values of one role: mostly the clean walk with a few values replaced and
    maybe two stamps swapped (out of order); else random stamps and values."""
    if draw(st.integers(0, 3)):
        t, v = walk(draw(st.integers(0, 40)))[role]
        t, v, n = t.copy(), v.copy(), t.size
        for _ in range(draw(st.integers(0, 2)) if n else 0):
            v[draw(st.integers(0, n - 1)), draw(st.integers(0, 2))] = draw(floats)
        if n >= 2 and draw(st.booleans()):
            i, j = draw(st.integers(0, n - 1)), draw(st.integers(0, n - 1))
            t[[i, j]] = t[[j, i]]
        return t, v
    n = draw(st.integers(0, 12))
    t = np.array(draw(st.lists(stamps_ns, min_size=n, max_size=n)), dtype=np.int64)
    v = draw(hnp.arrays(np.float64, (n, 3), elements=floats))
    return t, v


@st.composite
def semantic_bags(draw):
    """Role → (stamps, values) and role → message type for a bag at default topic names."""
    data = {role: draw(role_data(role)) for role in ("wrench", "handle_pose", "guidance_force")}
    types = {}
    if draw(st.integers(0, 3)) == 0:  # right names, other types
        role = draw(st.sampled_from(sorted(data)))
        types[role] = draw(st.sampled_from([WRENCH_STAMPED, POSE_STAMPED, TWIST_STAMPED]))
    return data, types


@settings(max_examples=examples(20))
@given(bag=semantic_bags())
@example(bag=(walk(), {}))  # the clean walk evaluates
@example(bag=(walk(), {"wrench": POSE_STAMPED}))
@example(bag=(walk(), {"handle_pose": WRENCH_STAMPED}))
@example(bag=(dict(walk(), handle_pose=(walk()["handle_pose"][0][::-1], walk()["wrench"][1])), {}))
def test_random_bags_evaluate_or_raise_bag_error(tmp_path_factory, bag):
    data, types = bag
    path = write(tmp_path_factory.mktemp("sem") / "bag", data, types)
    _evaluate_or_bag_error(path)


def test_clean_walk_gives_the_known_answer(tmp_path):
    """The generator is not vacuous: its clean bag evaluates to 0.5 m/s and 3 N felt."""
    m = evaluate_bag(write(tmp_path / "walk", walk()))
    assert m["human_speed_mean"] == pytest.approx(0.5)
    assert m["cable_force_planar_mean"] == pytest.approx(3.0)
    assert m["force_error_mean"] == pytest.approx(0.0, abs=1e-12)


@settings(max_examples=examples(10))
@given(bag=semantic_bags())
def test_cli_evaluate_exits_0_or_2(tmp_path_factory, bag):
    data, types = bag
    _cli(write(tmp_path_factory.mktemp("cli") / "bag", data, types))


# ------------------------------------------------------------------ byte-level fuzzing


@pytest.fixture(scope="module")
def valid_bag(tmp_path_factory):
    return write(tmp_path_factory.mktemp("valid") / "walk", walk(20))


@settings(max_examples=examples(20))
@given(st.data())
@example(data=None)
def test_mutated_bag_evaluates_or_exits_2(valid_bag, tmp_path_factory, data):
    raw = mcap_of(valid_bag).read_bytes()
    bad = b"" if data is None else mutate(raw, data.draw(mutations(len(raw))))
    f = tmp_path_factory.mktemp("mut") / "bag.mcap"
    f.write_bytes(bad)
    _evaluate_or_bag_error(f)
    _cli(f)


# ---------------------------------------------------------------- regression examples


def _foreign_wrench_bag(path):
    """A bag whose own definition of geometry_msgs/msg/WrenchStamped has no wrench."""
    ts = get_typestore(Stores.EMPTY)
    defs = {
        "builtin_interfaces/msg/Time": "int32 sec\nuint32 nanosec",
        "std_msgs/msg/Header": "builtin_interfaces/Time stamp\nstring frame_id",
        WRENCH_STAMPED: "std_msgs/Header header\nstring note",
    }
    for name, text in defs.items():
        ts.register(get_types_from_msg(text, name))
    T = ts.types
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection(TM.wrench, WRENCH_STAMPED, typestore=ts)
        for k in range(3):
            stamp = T["builtin_interfaces/msg/Time"](sec=k, nanosec=0)
            msg = T[WRENCH_STAMPED](header=T["std_msgs/msg/Header"](stamp, "world"), note="x")
            w.write(conn, k, bytes(ts.serialize_cdr(msg, WRENCH_STAMPED)))
    return path


def test_regression_foreign_type_definition_is_a_bag_error(tmp_path):
    """Found by fuzzing (a flipped byte in the embedded definition): AttributeError."""
    from aeroguide.ros2.bag import read_bag

    bag = _foreign_wrench_bag(tmp_path / "foreign")
    with pytest.raises(BagError, match="definition of the type differs"):
        read_bag(bag, [TM.wrench])


@pytest.mark.parametrize(
    "raw",
    [b"", b"\x89MCAP0\r\n", b"\x89MCAP0\r\n" * 2],
    ids=["zero-length", "magic", "magic-twice"],
)
def test_regression_empty_and_magic_only_mcap(tmp_path, raw):
    """Found by fuzzing: TypeError / struct.error from the MCAP parser."""
    f = tmp_path / "bag.mcap"
    f.write_bytes(raw)
    with pytest.raises(BagError, match="bag"):
        evaluate_bag(f)
    _cli(f)


def test_regression_non_utf8_metadata(valid_bag, tmp_path):
    """Found by fuzzing: UnicodeDecodeError from a metadata.yaml that is not UTF-8."""
    import shutil

    d = tmp_path / "walk"
    shutil.copytree(valid_bag, d)
    (d / "metadata.yaml").write_bytes(b"\x80")
    with pytest.raises(BagError, match="damaged or not a ROS 2 bag"):
        evaluate_bag(d)


def test_regression_overflowing_force_error(tmp_path):
    """Found by fuzzing: finite but huge forces gave force_error_mean = inf, exit 0."""
    data = walk()
    t = data["wrench"][0]
    data["wrench"] = (t, np.tile([1e308, 0.0, -5.0], (t.size, 1)))
    data["guidance_force"] = (t, np.tile([1e308, 0.0, 5.0], (t.size, 1)))
    bag = write(tmp_path / "huge", data)
    with pytest.raises(BagError, match=r"force_error_mean.* overflow"):
        evaluate_bag(bag)
    res = CliRunner().invoke(app, ["evaluate", str(bag)])
    assert res.exit_code == 2 and "overflow" in res.stderr


def test_regression_topic_with_two_frames_is_a_bag_error(tmp_path):
    """Found by the long fuzzing run (one flipped byte made a frame 'world\\x00'): the
    series' ValueError escaped evaluate_bag instead of a BagError."""
    data = walk()
    t, g = data.pop("guidance_force")
    frames = ["world" if k % 2 else "world\x00" for k in range(t.size)]
    msgs = [M.wrench_stamped(int(ns), f, row) for ns, f, row in zip(t, frames, g, strict=True)]
    bag = write_streams(
        tmp_path / "two_frames",
        [*streams(data), Stream.of_messages(TM.guidance_force, WRENCH_STAMPED, t, msgs)],
    )
    with pytest.raises(BagError, match="frame ids"):
        evaluate_bag(bag)
