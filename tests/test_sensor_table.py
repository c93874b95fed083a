"""The one sensor list (``aeroguide.sensor_table.SENSORS``): the node's stream table, range
rules, timeouts and entry points, the realism's sensor models and the realistic loop's sample
queue are all derived from it; a sensor added to the list (here, in a child process, a vehicle
barometer; ``docs/conventions.md``, "How to extend: a sensor") flows through the node and the
realistic loop without an edit of any other file."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from aeroguide import Scenario
from aeroguide.realism import PoseSensor, Sensing, Sensor
from aeroguide.runtime import GuidanceNode, NodeConfig
from aeroguide.runtime import layout as L
from aeroguide.sensor_table import SENSORS, Part, SensorSpec, range_tables


def test_the_node_streams_are_the_list():
    names = tuple(s.name for s in SENSORS)
    assert L.STREAM_NAMES == names == ("wrench", "handle_pose", "odometry", "handle_velocity")
    assert tuple(NodeConfig.model_fields["timeouts"].annotation.model_fields) == names
    assert [getattr(NodeConfig().timeouts, n) for n in names] == [s.timeout for s in SENSORS]
    assert NodeConfig().required_streams == names[:3]
    assert NodeConfig(estimator={"method": "measured"}).required_streams == names
    assert [r for r in L.REASON_NAMES if r.startswith("stale:")] == [f"stale:{n}" for n in names]
    assert all(callable(getattr(GuidanceNode, f"on_{n}")) for n in names)


def test_the_realism_models_are_the_list():
    assert set(Sensing.model_fields) == {"mode", "force", "handle", "robot"}
    s = Sensing()
    assert s.force == Sensor(rate=800.0, noise_std=0.05, bias=(0.03, -0.02, 0.05), latency=0.0025)
    assert s.handle == Sensor(rate=100.0, noise_std=0.0005, bias=(0.001, 0.0, 0.0), latency=0.01)
    assert s.robot == PoseSensor(position_noise_std=0.002, velocity_noise_std=0.01)
    assert (s.robot.rate, s.robot.latency) == (100.0, 0.01)
    assert s.robot.position_bias == (0.002, -0.001, 0.0)


def test_range_rules_as_data():
    box, norm = range_tables()
    np.testing.assert_array_equal(box[:, :3], [[-1] * 3, [0, 1, 2], [0, 1, 2], [-1] * 3])
    assert (box[:, 3:] == -1).all()
    np.testing.assert_array_equal(norm, [[0, -1], [-1, -1], [-1, 1], [1, -1]])
    one_axis = SensorSpec("baro", "z", (Part("z", "m", "p_r.z", "box"),), 0.1)
    box, norm = range_tables((one_axis,))
    assert box[0].tolist() == [2, -1, -1, -1, -1, -1] and norm[0].tolist() == [-1, -1]
    with pytest.raises(ValueError, match="range rule 'near'"):
        range_tables((SensorSpec("x", "x", (Part("x", "m", "p_h", "near"),), 0.1),))
    with pytest.raises(ValueError, match="whole 3-vector"):
        range_tables((SensorSpec("x", "x", (Part("x", "m/s", "v_h.x", "speed"),), 0.1),))


def test_node_range_rules_reject_what_the_list_says():
    node = GuidanceNode(Scenario(), NodeConfig())
    node.start(0.0)
    assert node.on_measurement("wrench", 0.0, [0.0, 300.0, 0.0]) is False  # > 200 N
    assert node.on_measurement("handle_pose", 0.0, [0.0, 0.0, 60.0]) is False  # z > 50 m
    assert node.on_measurement("odometry", 0.0, [0.0, 0.0, 1.5], [11.0, 0.0, 0.0]) is False
    assert node.on_measurement("odometry", 0.001, [0.0, 0.0, 1.5], [1.0, 0.0, 0.0]) is True
    d = node.diagnostics.streams
    assert (d["wrench"].rejected_range, d["handle_pose"].rejected_range) == (1, 1)
    assert (d["odometry"].rejected_range, d["odometry"].accepted) == (1, 1)
    with pytest.raises(ValueError, match="stream must be one of"):
        node.on_measurement("lidar", 0.0, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="2 value part"):
        node.on_measurement("odometry", 0.0, [0.0, 0.0, 1.5])


# The child process adds a sensor to the list before the package is imported (an import hook
# wraps aeroguide.sensor_table; no library file changes), then runs the node and a realistic
# run. NUMBA_DISABLE_JIT: the same source runs interpreted (a compiled cache holds the
# four-sensor constants, and a fresh compilation would take a minute).
CHILD = textwrap.dedent(
    """
    import importlib.abc, importlib.machinery, json, sys
    import numpy as np

    class AddBarometer(importlib.abc.MetaPathFinder, importlib.abc.Loader):
        def find_spec(self, name, path, target=None):
            if name != "aeroguide.sensor_table":
                return None
            self.spec = importlib.machinery.PathFinder.find_spec(name, path)
            self.inner = self.spec.loader
            self.spec.loader = self
            return self.spec

        def create_module(self, spec):
            return None

        def exec_module(self, m):
            self.inner.exec_module(m)
            m.SENSORS = m.SENSORS + (m.SensorSpec(
                name="barometer",
                description="vehicle altitude z_R [m] (barometer)",
                parts=(m.Part(signal="z_baro", unit="m", truth="p_r.z", rule="box",
                              noise_std=0.05, bias=(0.0, 0.0, 0.3)),),
                timeout=0.2, required="always", model="barometer", rate=50.0, latency=0.02,
            ),)

    sys.meta_path.insert(0, AddBarometer())

    from aeroguide import Scenario
    from aeroguide.realism import Realism, Subject
    from aeroguide.runtime import GuidanceNode, NodeConfig
    from aeroguide.sim.realistic import simulate_realistic

    out = {}
    node = GuidanceNode(Scenario(), NodeConfig())
    node.start(0.0)
    out["timeout"] = NodeConfig().timeouts.barometer
    out["accepted"] = [node.on_barometer(0.0, 1.5), node.on_barometer(0.01, 70.0)]
    out["counts"] = [node.diagnostics.streams["barometer"].accepted,
                     node.diagnostics.streams["barometer"].rejected_range]
    node.on_odometry(0.0, [0, 0, 1.5], [0, 0, 0])
    out["reasons"] = list(node.step(0.0).reasons)

    s = Scenario().with_updates({"sim.duration": 0.5, "sim.dt": 0.00125,
                                 "sim.control_dt": 0.01, "robot.b_a": 40.0})
    rz = Realism(sensing={"barometer": {"rate": 100.0, "noise_std": 0.05, "latency": 0.02,
                                        "bias": (0.0, 0.0, 0.3)}})
    res = simulate_realistic(s, Subject.passive(15.0), rz, keep_samples=True)
    t, z, lat = res.samples.streams["barometer"]
    p_v = res.states["p_v"]  # the robot, recorded at every physics step
    err = z[:, 0] - p_v[np.searchsorted(res.t, t), 2]
    out["effective"] = [res.effective["barometer_period_steps"],
                        res.effective["barometer_latency_steps"]]
    out["n_samples"] = int(t.size)
    out["err_mean_std"] = [float(err.mean()), float(err.std())]
    # as available to the controller: the sample taken 16 steps (20 ms) earlier
    k = np.searchsorted(res.t, t[5] + lat)
    out["available"] = [float(res.measurements["z_baro"][k]), float(z[5, 0])]
    out["node_timeout"] = res.node_config.timeouts.barometer
    # the node waits for the barometer (required): first guiding tick after its first sample
    state = res.outputs["node_state"]
    out["first_guiding_t"] = float(res.t[np.argmax(state == 1)])

    # a GuidanceNode fed the run's samples (every stream of the list, generically) gives the
    # simulator's set-points bit for bit
    sm = res.samples
    node = GuidanceNode(res.scenario, res.node_config)
    node.start(0.0)
    ns = lambda x: round(x * 1e9)
    events = []
    for order, (name, (ts, vals, la)) in enumerate(sm.streams.items()):
        widths = [3] * (vals.shape[1] // 3) if vals.shape[1] % 3 == 0 else [vals.shape[1]]
        for ti, v in zip(ts, vals):
            parts = np.split(v, np.cumsum(widths)[:-1])
            parts = [p if p.size == 3 else float(p[0]) for p in parts]
            events.append((ns(ti) + ns(la), 0, order, ti, name, parts))
    events += [(ns(ti), 1, 0, ti, None, None) for ti in sm.t_control]
    events.sort(key=lambda e: e[:3])
    sps = []
    for _, kind, _, ti, name, parts in events:
        if kind == 0:
            node.on_measurement(name, ti, *parts)
        else:
            sps.append(node.step(ti))
    p = np.array([sp.p for sp in sps])
    out["same_setpoints"] = bool(np.array_equal(p, sm.p_ref, equal_nan=True)
                                 and np.array_equal([sp.u_a for sp in sps], sm.u_a))
    out["guided"] = float(np.nanmax(np.abs(np.diff(sm.p_ref[:, 0]))))
    out["streams"] = list(sm.streams)
    out["signals"] = list(sm.sensors()["barometer"].data)
    print(json.dumps(out))
    """
)


def test_a_sensor_added_to_the_list_flows_through_node_and_realistic_loop(tmp_path):
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    proc = subprocess.run(
        [sys.executable, "-c", CHILD], capture_output=True, text=True, env=env, cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    import json

    out = json.loads(proc.stdout.strip().splitlines()[-1])
    # the node: its timeout default, range rule (z inside the workspace box, ≤ 50 m), counts,
    # and it gates guidance ("required": always)
    assert out["timeout"] == 0.2
    assert out["accepted"] == [True, False] and out["counts"] == [1, 1]
    assert "waiting:barometer" not in out["reasons"]  # it has delivered
    # the realistic loop: 100 Hz = 8 steps, 20 ms = 16 steps; 0.5 s → 51 samples; each is
    # p_R,z + bias 0.3 m + noise of std 0.05 m (51 draws: loose bounds)
    assert out["effective"] == [8, 16] and out["n_samples"] == 51
    mean, std = out["err_mean_std"]
    assert abs(mean - 0.3) < 0.03 and 0.03 < std < 0.07
    assert out["available"][0] == out["available"][1]
    assert out["node_timeout"] == pytest.approx(0.2)  # max(0.2, 2 (10 + 20) ms)
    # the node could guide only once the barometer's first sample arrived (t = 20 ms)
    assert out["first_guiding_t"] == pytest.approx(0.02)
    assert out["same_setpoints"] and out["guided"] > 0
    assert out["streams"] == ["wrench", "handle_pose", "odometry", "barometer"]
    assert out["signals"] == ["z_baro"]
