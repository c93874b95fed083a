"""Diagnostics: timing statistics over a window, and a JSON-friendly snapshot."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from aeroguide import Scenario
from aeroguide.runtime import GuidanceNode, NodeConfig, NodeState
from aeroguide.runtime.diagnostics import TimingBuffer


def test_timing_buffer_statistics_over_the_window():
    rng = np.random.default_rng(0)
    x = rng.exponential(1e-5, size=10_000)
    b = TimingBuffer(capacity=4096)
    for v in x:
        b.add(float(v))
    s = b.stats()
    window = x[-4096:]
    assert (s.count, s.total, s.last) == (4096, 10_000, x[-1])
    assert s.median == pytest.approx(np.median(window))
    assert s.p99 == pytest.approx(np.percentile(window, 99))
    assert s.max == window.max()


def test_timing_buffer_empty_and_bad_capacity():
    s = TimingBuffer().stats()
    assert s.count == 0 and math.isnan(s.median) and math.isnan(s.p99)
    with pytest.raises(ValueError, match="capacity"):
        TimingBuffer(capacity=0)


def test_snapshot_is_frozen_and_serialisable(make_feeder):
    f = make_feeder(Scenario())
    f.run(0.2)
    f.node.on_wrench(f.t, [math.nan, 0.0, 0.0])
    d = f.node.diagnostics
    assert d.state is NodeState.GUIDING and d.steps == 160
    w = d.streams["wrench"]
    assert (w.accepted, w.rejected, w.received) == (160, 1, 161)
    assert d.step_time.count == 160 and d.message_time.total == 160 + 2 * 20 + 1
    with pytest.raises(TypeError):
        d.streams["wrench"] = w  # type: ignore[index]
    out = d.to_dict()
    assert out["state"] == "guiding" and out["transitions"][0]["to"] == "guiding"
    json.dumps(out)  # plain types only
    f.run(0.3)
    assert d.steps == 160  # a snapshot does not change


def test_overruns_count_steps_slower_than_a_period():
    # a 1 ns period: every step's processing takes longer
    node = GuidanceNode(Scenario(), NodeConfig(rate_hz=1e9))
    for k in range(3):
        node.step(k * 1e-9)
    assert node.diagnostics.overruns == 3
