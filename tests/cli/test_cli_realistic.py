"""``aeroguide simulate --realistic`` and the ``[realism]`` section of a scenario file."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from aeroguide.cli import app
from aeroguide.io.scenario_file import ScenarioError, load_scenario, load_scenario_file

SHORT = ["--set", "sim.duration=2"]


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def test_json_matches_the_api_run_with_the_same_settings():
    from aeroguide.sim.realistic import simulate_realistic

    res = run("simulate", "--realistic", *SHORT, "--json")
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    f = load_scenario_file(None, ["sim.duration=2"], realistic=True)
    api = simulate_realistic(f.scenario, None, f.realism.realism())
    assert d["metrics"] == pytest.approx(api.metrics, rel=0, abs=0)
    assert d["realistic"] and d["subject"]["v_target"] is None  # passive: the [human]
    assert d["scenario"]["sim"]["dt"] == 0.00125 and d["scenario"]["sim"]["control_dt"] == 0.01
    assert d["predicted"]["theorem"] == "thm:stability:posCtrlSat"


def test_realism_section_and_set_change_the_run(tmp_path):
    toml = tmp_path / "r.toml"
    toml.write_text(
        '[realism.estimator]\nmethod = "finite_difference"\n'
        '[realism.subject]\nkind = "reactive"\nspeed = 0.2\n'
    )
    res = run("simulate", toml, "--realistic", *SHORT, "--set", "realism.sensing.force.rate=400",
              "--json")  # fmt: skip
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["realism"]["estimator"]["method"] == "finite_difference"
    assert d["realism"]["sensing"]["force"]["rate"] == 400.0
    assert d["realism"]["sensing"]["force"]["noise_std"] == 0.05  # the other defaults kept
    assert d["subject"]["v_target"] == 0.2 and d["predicted"] is None
    # the subject is the reproduction's first one at that speed
    from aeroguide.experiments.reproduce import ReproduceConfig, build_runs

    info, runs = build_runs(ReproduceConfig(speeds=(0.2,), b_a_gamma_h=(60.0,)))
    assert d["subject"]["b_h"] == runs[0].subject.b_h and info[0]["subject"] == 1


def test_without_realistic_a_realism_section_is_checked_and_ignored(tmp_path):
    toml = tmp_path / "r.toml"
    toml.write_text("[realism.tracking]\nmode = 'ideal'\n")
    plain = run("simulate", *SHORT, "--json")
    res = run("simulate", toml, *SHORT, "--json")
    assert res.exit_code == 0 and "used only by simulate --realistic" in res.stderr
    assert json.loads(res.stdout)["metrics"] == json.loads(plain.stdout)["metrics"]
    toml.write_text("[realism.tracking]\nmode = 'perfect'\n")
    bad = run("simulate", toml, *SHORT)
    assert bad.exit_code == 2 and "realism.tracking.mode: value='perfect'" in bad.stderr


@pytest.mark.parametrize(
    "override, line",
    [
        ("realism.sensing.force.rate=-1", "realism.sensing.force.rate: value=-1: must be > 0"),
        ("realism.subjct.kind=reactive", "did you mean realism.subject.kind?"),
        ("realism.subject.index=0", "realism.subject.index: value=0: must be >= 1"),
        ("realism.estimator.order=20", "must be < window"),
    ],
)
def test_realism_errors_name_field_value_and_rule(override, line):
    with pytest.raises(ScenarioError) as err:
        load_scenario(None, [override])
    assert any(line in e for e in err.value.errors), err.value.errors
    res = run("simulate", "--realistic", "--set", override)
    assert res.exit_code == 2 and line in res.stderr and "Traceback" not in res.stderr


def test_out_files_and_force(tmp_path):
    out = tmp_path / "o"
    res = run("simulate", "--realistic", *SHORT, "-o", out)
    assert res.exit_code == 0, res.stderr
    meta = json.loads((out / "run.json").read_text())
    assert meta["format"] == "aeroguide.realistic_run/1"
    with np.load(out / "trajectory.npz") as z:
        assert z["t"].shape == z["p_v"].shape[:1] and "v_h_est" in z.files
    assert (out / "trajectory.png").is_file() and (out / "top_side_view.gif").is_file()
    again = run("simulate", "--realistic", *SHORT, "-o", out)
    assert again.exit_code == 2 and "--force" in again.stderr
    assert run("simulate", "--realistic", *SHORT, "-o", out, "--force").exit_code == 0


def test_bag_has_every_topic_at_its_sensors_rate(tmp_path):
    pytest.importorskip("rosbags")
    from aeroguide.ros2 import bag_info

    bag = tmp_path / "b"
    res = run("simulate", "--realistic", *SHORT, "--bag", bag, "--json")
    assert res.exit_code == 0, res.stderr
    info = bag_info(bag)
    counts = {t.rsplit("/", 1)[-1]: n for t, n in info.counts.items()}
    assert counts["wrench"] == 1601 and counts["handle_pose"] == 201  # 800 Hz and 100 Hz
    assert counts["setpoint"] == 201 and counts["odometry"] == 201
    assert info.custom_data["aeroguide.start_ns"] == "0"


def test_gating_and_refused_options():
    res = run("simulate", "--realistic", *SHORT, "--set", "controller.law=gamma_h",
              "--set", "robot.b_a=200")  # fmt: skip
    assert res.exit_code == 2 and "--allow-unstable" in res.stderr
    ok = run("simulate", "--realistic", *SHORT, "--set", "controller.law=gamma_h",
             "--set", "robot.b_a=200", "--allow-unstable", "--json")  # fmt: skip
    assert ok.exit_code == 0 and any("unstable" in w for w in json.loads(ok.stdout)["warnings"])
    for flag in ("--until-settled", "--live"):
        r = run("simulate", "--realistic", *SHORT, flag)
        assert r.exit_code == 2 and "not available with --realistic" in r.stderr
    grid = run("simulate", "--realistic", *SHORT, "--set", "sim.dt=0.001")
    assert grid.exit_code == 2 and "whole number" in grid.stderr


def test_scenario_check_and_show_include_the_section(tmp_path):
    toml = tmp_path / "r.toml"
    toml.write_text("[realism.subject]\nkind = 'reactive'\n")
    shown = run("scenario", "show", toml)
    assert shown.exit_code == 0 and "[realism.subject]" in shown.stdout
    back = tmp_path / "back.toml"
    back.write_text(shown.stdout)
    assert load_scenario_file(back).realism == load_scenario_file(toml).realism
    assert "[realism.sensing.force]" in run("scenario", "show", "--realistic").stdout
    assert run("scenario", "check", "--realistic", toml).exit_code == 0
    # Γ_H at b_A = 100 is within 4 b_H for the scenario's b_H = 30 kg/s ...
    gamma_h = ["--set", "controller.law=gamma_h", "--set", "robot.b_a=100"]
    assert run("scenario", "check", *gamma_h).exit_code == 0
    # ... not for the reactive subject at 0.2 m/s, whose b_H ≈ 3 N / 0.2 m/s is its own
    fast = ["--set", "realism.subject.speed=0.2"]
    res = run("scenario", "check", "--realistic", toml, *gamma_h, *fast)
    assert res.exit_code == 1 and "b_A < 4 b_H" in res.stderr


def test_gait_ekf_is_selectable_and_its_bad_settings_are_refused():
    """``realism.estimator.method = "gait_ekf"`` runs (its linearised delay reported like the
    other estimators'); a band setting it refuses names the field, exit status 2."""
    from aeroguide.estimation import GaitEKF

    gait = ["--set", "realism.estimator.method=gait_ekf"]
    res = run("simulate", "--realistic", *SHORT, *gait, "--json")
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["realism"]["estimator"]["method"] == "gait_ekf"
    assert d["effective"]["estimator_delay"] == GaitEKF().delay(0.01, 0.0005**2) > 0.05
    bad = run("simulate", "--realistic", *gait, "--set", "realism.estimator.f_init=3")
    assert bad.exit_code == 2 and "Traceback" not in bad.stderr
    rule = "must lie in the step band [f_min, f_max] = [1.3, 2.4] Hz"
    assert f"realism.estimator.f_init: value=3.0: {rule}" in bad.stderr
