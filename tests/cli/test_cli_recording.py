"""``aeroguide simulate`` records what its outputs need: nothing without --out/--bag, the
trajectory at sim.record_dt with --out, the bag's rates with --bag."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

from aeroguide.cli import app

SHORT = ["--set", "sim.duration=2"]


def run(*args) -> object:
    return CliRunner().invoke(app, [str(a) for a in args])


def test_json_without_outputs_reports_what_a_run_with_a_trajectory_reports(tmp_path):
    bare = run("simulate", *SHORT, "--json")
    full = run("simulate", *SHORT, "--json", "--out", tmp_path / "o")
    assert bare.exit_code == 0 and full.exit_code == 0, bare.stderr + full.stderr
    a, b = json.loads(bare.stdout), json.loads(full.stdout)
    for key in ("metrics", "convergence", "predicted", "warnings", "window"):
        assert a[key] == b[key], key
    t = np.load(tmp_path / "o" / "trajectory.npz")["t"]
    assert t.size == 201  # 2 s at the default 100 Hz
    np.testing.assert_allclose(np.diff(t), 0.01, rtol=1e-9)


def test_record_dt_zero_writes_every_physics_step(tmp_path):
    res = run("simulate", *SHORT, "--set", "sim.record_dt=0", "--out", tmp_path / "o")
    assert res.exit_code == 0, res.stderr
    assert np.load(tmp_path / "o" / "trajectory.npz")["t"].size == 2001


@pytest.mark.parametrize(
    ("value", "needles"),
    [
        ("sim.record_dt=0.0015", ["sim.record_dt", "must be 0 (every step) or an integer"]),
        ("sim.record_every=0", ["sim.record_every", "must be an integer ≥ 1", "sim.record_dt"]),
    ],
)
def test_bad_recording_settings_exit_2(value, needles):
    assert_bad_input(run("simulate", *SHORT, "--set", value), *needles)


def test_bag_with_an_explicit_record_dt_is_limited_by_it(tmp_path):
    pytest.importorskip("rosbags")
    from aeroguide.ros2 import bag_info

    slow = ["--set", "sim.record_dt=0.01"]
    res = run("simulate", *SHORT, *slow, "--bag", tmp_path / "b", "--json")
    assert res.exit_code == 0, res.stderr
    assert bag_info(tmp_path / "b").counts["/aeroguide/force_sensor/wrench"] == 201  # 100 Hz
    res = run("simulate", *SHORT, *slow, "--bag", tmp_path / "c", "--bag-rate", "wrench=1000")
    assert_bad_input(res, "exceeds the recorded rate 100 Hz", "lower sim.record_dt")
