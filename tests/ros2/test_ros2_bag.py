"""Low-level bag writing and reading: round trip, atomicity, ordering, errors."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rosbags")
pytest.importorskip("mcap_ros2")

from mcap.reader import make_reader
from ruamel.yaml import YAML  # a dependency of rosbags

from aeroguide.io.outdir import OutputPathError
from aeroguide.ros2 import messages as M
from aeroguide.ros2 import series as S
from aeroguide.ros2.bag import (
    BagError,
    Stream,
    bag_info,
    read_bag,
    read_transforms,
    write_streams,
)
from aeroguide.ros2.topics import POSE_STAMPED, TF_MESSAGE, WRENCH_STAMPED


def load_metadata(bag):
    return YAML(typ="safe").load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


def two_streams():
    w = S.TopicSeries.build(
        WRENCH_STAMPED, [0, 30, 10], "sensor", force=[[1.0, 0, 0], [3.0, 0, 0], [2.0, 0, 0]]
    )
    p = S.TopicSeries.build(
        POSE_STAMPED, [5, 10, 25], "world", position=[[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]]
    )
    tf = Stream.of_messages(
        "/tf_static",
        TF_MESSAGE,
        [0],
        [M.tf_message([M.Transform("base_link", "sensor")])],
        latched=True,
    )
    return [Stream.of_series("/w", w), Stream.of_series("/p", p), tf]


def test_round_trip_and_info(tmp_path):
    bag = write_streams(tmp_path / "b", two_streams(), custom_data={"k": "v"})
    info = bag_info(bag)
    assert info.topics == {"/w": WRENCH_STAMPED, "/p": POSE_STAMPED, "/tf_static": TF_MESSAGE}
    assert info.counts == {"/w": 3, "/p": 3, "/tf_static": 1}
    assert info.custom_data == {"k": "v"}
    data = read_bag(bag)
    assert set(data) == {"/w", "/p"}  # TFMessage has no array form: skipped by default
    w = data["/w"]
    # read back in log-time order; stamps and values stay paired
    assert w.stamp_ns.tolist() == [0, 10, 30] and w.log_ns.tolist() == [0, 10, 30]
    assert w["force"][:, 0].tolist() == [1.0, 2.0, 3.0] and w.frame_id == "sensor"
    assert read_transforms(bag) == [M.Transform("base_link", "sensor")]
    assert read_transforms(bag, "/nothing") == []
    # a bare .mcap file is read as well
    assert read_bag(bag / "b.mcap", ["/p"])["/p"]["position"][:, 0].tolist() == [0.0, 1.0, 2.0]


def test_metadata_is_rosbag2_v9_mcap_with_qos(tmp_path):
    bag = write_streams(tmp_path / "b", two_streams())
    meta = load_metadata(bag)
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["b.mcap"] and meta["message_count"] == 7
    qos = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"][0]
        for t in meta["topics_with_message_count"]
    }
    assert qos["/tf_static"]["durability"] == "transient_local" and qos["/tf_static"]["depth"] == 1
    assert qos["/w"]["durability"] == "volatile" and qos["/w"]["reliability"] == "reliable"
    hashes = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["type_description_hash"]
        for t in meta["topics_with_message_count"]
    }
    assert hashes["/w"] == M.message_definition(WRENCH_STAMPED)[1]
    v8 = write_streams(tmp_path / "b8", two_streams(), version=8)
    assert load_metadata(v8)["version"] == 8


def test_messages_are_in_log_time_order_in_the_file(tmp_path):
    bag = write_streams(tmp_path / "b", two_streams())
    with open(bag / "b.mcap", "rb") as f:
        stored = [
            (ch.topic, m.log_time)
            for _, ch, m in make_reader(f).iter_messages(log_time_order=False)
        ]
    times = [t for _, t in stored]
    assert times == sorted(times)
    assert stored[:3] == [("/w", 0), ("/tf_static", 0), ("/p", 5)]  # ties in stream order


def test_write_is_atomic_on_error(tmp_path):
    def boom(i):
        if i == 2:
            raise RuntimeError("builder failed")
        return M.wrench_stamped(i, "s", (0, 0, 0))

    bad = Stream("/w", WRENCH_STAMPED, np.arange(4, dtype=np.int64), boom)
    with pytest.raises(RuntimeError, match=r"builder failed"):
        write_streams(tmp_path / "b", [bad])
    assert list(tmp_path.iterdir()) == []  # neither the bag nor the staging directory


def test_overwrite_replaces_only_a_bag(tmp_path):
    bag = write_streams(tmp_path / "b", two_streams())
    with pytest.raises(OutputPathError, match=r"already has a bag") as err:
        write_streams(bag, two_streams())
    assert err.value.collision
    s = S.TopicSeries.build(WRENCH_STAMPED, [1], "s")
    write_streams(bag, [Stream.of_series("/only", s)], overwrite=True)
    assert bag_info(bag).topics == {"/only": WRENCH_STAMPED}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b"]
    assert sorted(p.name for p in bag.iterdir()) == ["b.mcap", "metadata.yaml"]
    # a folder holding anything else is never a bag to replace; the foreign file is named
    (bag / "notes.txt").write_text("mine")
    with pytest.raises(OutputPathError, match=r"holds notes.txt, which a ROS 2 bag writer"):
        write_streams(bag, two_streams(), overwrite=True)
    assert (bag / "notes.txt").read_text() == "mine" and bag_info(bag).topics


def test_an_empty_folder_takes_a_bag_and_keeps_its_mode(tmp_path):
    (tmp_path / "empty").mkdir(mode=0o750)
    (tmp_path / "empty").chmod(0o750)
    bag = write_streams(tmp_path / "empty", two_streams())
    assert sorted(p.name for p in bag.iterdir()) == ["empty.mcap", "metadata.yaml"]
    assert bag.stat().st_mode & 0o777 == 0o750


def test_write_errors(tmp_path):
    with pytest.raises(BagError, match=r"without '.mcap'"):
        write_streams(tmp_path / "x.mcap", two_streams())
    with pytest.raises(BagError, match=r"duplicate topics"):
        write_streams(tmp_path / "d", two_streams() + two_streams()[:1])
    neg = S.TopicSeries.build(WRENCH_STAMPED, [-1], "s")
    with pytest.raises(BagError, match=r">= 0 ns"):
        write_streams(tmp_path / "n", [Stream.of_series("/w", neg)])
    with pytest.raises(BagError, match=r"version"):
        write_streams(tmp_path / "v", two_streams(), version=5)
    with pytest.raises(BagError, match=r"2 log times for 1 messages"):
        Stream.of_messages("/t", TF_MESSAGE, [0, 1], [M.tf_message([])])
    assert not any(tmp_path.iterdir())


def test_read_errors_name_the_problem(tmp_path):
    bag = write_streams(tmp_path / "b", two_streams())
    with pytest.raises(BagError, match=r"no topic '/x'.*\n  /p \(geometry_msgs/msg/PoseStamped"):
        read_bag(bag, ["/x"])
    with pytest.raises(BagError, match=r"'/tf_static' has type 'tf2_msgs/msg/TFMessage'"):
        read_bag(bag, ["/tf_static"])
    with pytest.raises(BagError, match=r"does not exist"):
        read_bag(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match=r"metadata.yaml"):
        bag_info(tmp_path / "empty")
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file")
    with pytest.raises(BagError, match=r"cannot open"):
        read_bag(tmp_path / "junk.mcap")
