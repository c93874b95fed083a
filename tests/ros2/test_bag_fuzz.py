"""Fuzzing the bag reader (docs/fuzzing.md): truncated, bit-flipped, zero-length and random
MCAP files, broken ``metadata.yaml``. Property: :func:`read_bag` and :func:`bag_info` return
arrays or raise :class:`BagError` (a ``ValueError``) naming the bag, nothing else."""

from __future__ import annotations

import shutil

import pytest

pytest.importorskip("rosbags")

from fuzz_bags import examples, mcap_of, mutate, mutations, walk, write
from hypothesis import event, example, given, settings
from hypothesis import strategies as st

from aeroguide.ros2.bag import BagError, bag_info, read_bag


@pytest.fixture(scope="module")
def valid_bag(tmp_path_factory):
    return write(tmp_path_factory.mktemp("valid") / "walk", walk(20))


def _read_or_bag_error(path) -> None:
    try:
        info = bag_info(path)
        data = read_bag(path)
    except BagError as exc:
        assert str(exc)
        event("BagError")
        return
    event("read")
    assert set(data) <= set(info.topics)
    for series in data.values():
        assert len(series) == series.stamp_ns.shape[0]


def test_the_valid_bag_reads(valid_bag):
    data = read_bag(mcap_of(valid_bag))
    assert {k: len(v) for k, v in data.items()} == {t: 20 for t in data} and len(data) == 3


@settings(max_examples=examples(30))
@given(st.data())
@example(data=None)  # zero-length file
def test_mutated_mcap_reads_or_raises_bag_error(valid_bag, tmp_path_factory, data):
    raw = mcap_of(valid_bag).read_bytes()
    bad = b"" if data is None else mutate(raw, data.draw(mutations(len(raw))))
    f = tmp_path_factory.mktemp("mut") / "bag.mcap"
    f.write_bytes(bad)
    _read_or_bag_error(f)


@settings(max_examples=examples(20))
@given(st.data())
def test_mutated_bag_directory_reads_or_raises_bag_error(valid_bag, tmp_path_factory, data):
    """The same edits inside a bag directory, to its storage file or to metadata.yaml."""
    d = tmp_path_factory.mktemp("dir") / "walk"
    shutil.copytree(valid_bag, d)
    target = data.draw(st.sampled_from([mcap_of(d), d / "metadata.yaml"]))
    raw = target.read_bytes()
    target.write_bytes(mutate(raw, data.draw(mutations(len(raw)))))
    _read_or_bag_error(d)


@given(raw=st.binary(max_size=300))
@example(raw=b"\x89MCAP0\r\n")  # the magic alone
@example(raw=b"\x89MCAP0\r\n" * 2)
def test_random_bytes_as_mcap_raise_bag_error(tmp_path_factory, raw):
    f = tmp_path_factory.mktemp("rnd") / "bag.mcap"
    f.write_bytes(raw)
    _read_or_bag_error(f)
