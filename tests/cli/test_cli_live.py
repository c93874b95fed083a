"""``aeroguide simulate --live``: a plain WebSocket client (subprotocol ``foxglove.sdk.v1``)
connects to the running command, subscribes, and receives a plausible scene and signals.
Loopback only (port 0: a free port the command prints), bounded in time."""

from __future__ import annotations

import asyncio
import itertools
import json
import os
import re
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from aeroguide.cli import app

pytest.importorskip("foxglove")
websockets = pytest.importorskip("websockets")

SRC = Path(__file__).resolve().parents[2] / "src"


def _start():
    env = {**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    cmd = [sys.executable, "-c", "from aeroguide.cli import main; main()", "simulate",
           "--set", "sim.duration=200", "--live", "--speed", "20",
           "--foxglove-address", "127.0.0.1:0"]  # fmt: skip
    return subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)  # fmt: skip


def _wait_for_url(proc, timeout=120.0) -> str:
    deadline = time.monotonic() + timeout
    lines = []
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        if m := re.search(r"ws://127\.0\.0\.1:(\d+)", line):
            return m.group(0)
    raise AssertionError(f"no live-view address printed: {''.join(lines)}")


async def _listen(url: str, want: int = 20, timeout: float = 8.0):
    async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"]) as ws:
        info = json.loads(await ws.recv())
        assert info["op"] == "serverInfo"
        channels = {}
        while not {"/aeroguide/scene", "/aeroguide/signals"} <= set(channels):
            msg = json.loads(await asyncio.wait_for(ws.recv(), timeout))
            if msg["op"] == "advertise":
                channels.update({c["topic"]: c for c in msg["channels"]})
        subs = {1: "/aeroguide/scene", 2: "/aeroguide/signals"}
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": i, "channelId": channels[t]["id"]} for i, t in subs.items()]}))  # fmt: skip
        got = {t: [] for t in subs.values()}
        deadline = time.monotonic() + timeout
        while min(map(len, got.values())) < want and time.monotonic() < deadline:
            data = await asyncio.wait_for(ws.recv(), timeout)
            if isinstance(data, bytes) and data[0] == 0x01:  # MessageData
                sub, _stamp = struct.unpack_from("<IQ", data, 1)
                got[subs[sub]].append(data[13:])
        return channels, got


def test_simulate_live_serves_scene_and_signals():
    proc = _start()
    try:
        url = _wait_for_url(proc)
        channels, got = asyncio.run(_listen(url))
    finally:
        proc.terminate()
        proc.wait(timeout=30)
    assert channels["/aeroguide/scene"]["schemaName"] == "foxglove.SceneUpdate"
    assert channels["/aeroguide/signals"]["encoding"] == "json"
    scenes, sigs = got["/aeroguide/scene"], [json.loads(b) for b in got["/aeroguide/signals"]]
    assert len(scenes) >= 20 and len(sigs) >= 20
    for payload in scenes:  # protobuf: the entity ids and the frame appear as strings
        assert all(n in payload for n in (b"human", b"drone", b"cable", b"gamma", b"world"))
    t = [s["t"] for s in sigs]
    assert all(b > a for a, b in itertools.pairwise(t))  # the run moves forward...
    assert (t[-1] - t[0]) / max(1, len(t) - 1) > 0.3  # ... about 20 x 1/30 s per frame
    late = [s for s in sigs if s["t"] > 30.0] or sigs[-1:]
    for s in late:  # the default scenario's steady state (Γ, b_A = 13, b_H = 30 kg/s)
        assert s["gamma_xy"] == pytest.approx(3.0, abs=1e-6)
        assert 0.0 < s["felt_force"] < 3.0 and s["tension"] > 0 and s["slack"] == 0
        assert s["human_speed"] == pytest.approx(3.0 / 43.0, rel=0.05)  # eqn:cableForce_posCtrlSat
        assert s["b_a"] == 13.0


@pytest.mark.parametrize(("args", "match"), [
    (["--speed", "0"], "--speed = 0: must be > 0"),
    (["--foxglove-address", "host:99999"], "port 0-65535"),
])  # fmt: skip
def test_live_options_are_checked_before_the_run(args, match):
    res = CliRunner().invoke(app, ["simulate", "--live", *args])
    assert res.exit_code == 2 and match in res.stderr and "Traceback" not in res.stderr


def test_simulate_bag_carries_the_live_views_channels(tmp_path):
    pytest.importorskip("rosbags")
    from mcap.reader import make_reader

    bag = tmp_path / "bag"
    res = CliRunner().invoke(app, ["simulate", "--set", "sim.duration=2", "--bag", str(bag)])
    assert res.exit_code == 0, res.stderr

    def summary(path):
        with path.open("rb") as f:
            return make_reader(f).get_summary()

    fox, ros = summary(bag / "foxglove.mcap"), summary(bag / "bag.mcap")
    names = {c.topic: fox.schemas[c.schema_id].name for c in fox.channels.values()}
    assert names == {"/aeroguide/scene": "foxglove.SceneUpdate",
                     "/aeroguide/signals": "aeroguide.Signals"}  # fmt: skip
    # stamped like the bag: the same run time, 0 to 2 s
    assert fox.statistics.message_start_time == ros.statistics.message_start_time == 0
    assert fox.statistics.message_end_time == ros.statistics.message_end_time == 2_000_000_000
    counts = {fox.channels[c].topic: n for c, n in fox.statistics.channel_message_counts.items()}
    assert counts == dict.fromkeys(names, 61)  # 30 Hz of run time, both ends
