"""The Foxglove scene and signals: geometry helpers, signal values, MCAP channels with
Foxglove schemas, and the plant/node publishers."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("foxglove")

from aeroguide.cli.live import node_publisher, plant_publisher
from aeroguide.io.foxglove.live import TOPICS, LiveView, frame_at, play
from aeroguide.io.foxglove.scene import Frame, _quat_x_to, _sag, signals
from aeroguide.params import Scenario
from aeroguide.sim import simulate


@pytest.mark.parametrize("v", [[1, 0, 0], [0, 1, 0], [0, 0, -2], [-1, 0, 0], [3, -1, 2]])
def test_arrow_orientation_turns_x_onto_the_vector(v):
    from scipy.spatial.transform import Rotation

    v = np.array(v, float)
    q = _quat_x_to(v)
    np.testing.assert_allclose(Rotation.from_quat(q).apply([1.0, 0, 0]), v / np.linalg.norm(v),
                               atol=1e-12)  # fmt: skip
    assert _quat_x_to(np.zeros(3)) == (0.0, 0.0, 0.0, 1.0)


def test_slack_cable_sags_to_about_its_rest_length():
    p0, p1 = np.zeros(3), np.array([0.3, 0.0, 1.0])  # chord 1.04 m < l̄_c = 1.5 m
    pts = _sag(p0, p1, 1.5, n=200)
    arc = np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))
    np.testing.assert_allclose(pts[[0, -1]], [p0, p1])
    assert arc == pytest.approx(1.5, rel=0.1) and pts[:, 2].min() >= 0.0


def test_signals_are_the_planar_norms():
    f = Frame(t=2.0, p_h=np.zeros(3), p_r=np.ones(3), v_h=np.array([0.3, 0.4, 0.0]),
              f_c=np.array([1.0, 1.0, 5.0]), gamma=np.array([3.0, 1.0, 5.0]), tension=0.0,
              goals=np.zeros((1, 3)))  # fmt: skip
    s = signals(f)
    assert s["force_error"] == 2.0 and s["felt_force"] == pytest.approx(np.sqrt(2))
    assert s["human_speed"] == pytest.approx(0.5) and s["slack"] == 1
    assert s["b_a"] is None and s["robot_speed"] is None  # unknown: null, not NaN
    json.dumps(s, allow_nan=False)


def test_a_recorded_run_has_foxglove_channels(tmp_path):
    from mcap.reader import make_reader

    res = simulate(Scenario().with_updates({"sim.duration": 2.0}))
    path = tmp_path / "view.mcap"
    with LiveView(port=None, mcap=path, l_c=res.scenario.cable.l_c) as view:
        n = play(res, view, speed=50.0, sleep=lambda s: None)
    with path.open("rb") as f:
        reader = make_reader(f)
        schemas = {c.topic: reader.get_summary().schemas[c.schema_id].name
                   for c in reader.get_summary().channels.values()}  # fmt: skip
        sigs = [json.loads(m.data) for _, ch, m in reader.iter_messages()
                if ch.topic == TOPICS["signals"]]  # fmt: skip
    assert schemas[TOPICS["scene"]] == "foxglove.SceneUpdate"
    assert len(sigs) == n >= 2 and sigs[-1]["t"] == res.t[-1]
    last = frame_at(res, res.t.size - 1)
    assert sigs[-1]["tension"] == pytest.approx(last.tension)


class _Recorder:
    def __init__(self):
        self.frames, self.diag = [], []

    def publish(self, frame):
        self.frames.append(frame)

    def diagnostics(self, values):
        self.diag.append(values)


def test_plant_publisher_sends_the_true_state_throttled():
    view, s = _Recorder(), Scenario()
    on_pose = plant_publisher(view, s)
    step = SimpleNamespace(t=0.1, p_h=np.zeros(3), v_h=np.zeros(3), p_r=np.array([0, 0, 1.6]),
                           v_r=np.zeros(3), f_c=np.array([0.0, 0.0, 5.0]))  # fmt: skip
    for _ in range(50):  # far faster than MAX_RATE: only the first gets through
        on_pose(step)
    assert len(view.frames) == 1
    f = view.frames[0]
    assert f.tension == 5.0 and np.isnan(f.gamma).all() and f.b_a == 13.0


def test_node_publisher_shows_what_the_node_sees():
    view = _Recorder()
    on_tick = node_publisher(view, Scenario())
    sp = SimpleNamespace(t=1.0, gamma=np.array([3.0, 0, 5]), v_h_estimate=np.array([0.1, 0, 0]),
                         goal_index=0, state="GUIDING")  # fmt: skip
    node = SimpleNamespace(diagnostics=SimpleNamespace(to_dict=lambda: {"state": "GUIDING"}))
    on_tick(sp, node, {})  # nothing received yet: diagnostics only
    assert view.frames == [] and view.diag == [{"t": 1.0, "state": "GUIDING"}]
    on_tick2 = node_publisher(view, Scenario())
    latest = {"p_h": np.zeros(3), "p_r": np.array([1.0, 0, 1.2]), "v_r": np.zeros(3),
              "force": np.array([-2.0, 0.0, -5.0])}  # pull on the robot  # fmt: skip
    on_tick2(sp, node, latest)
    (f,) = view.frames
    np.testing.assert_array_equal(f.f_c, [2.0, 0.0, 5.0])
    assert f.node_state == "GUIDING" and signals(f)["force_error"] == pytest.approx(1.0)
