"""The aeroguide command line: outputs, exit codes, error messages, the stability gate."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

import aeroguide
from aeroguide.cli import app
from aeroguide.io.scenario_file import load_scenario
from aeroguide.params import Scenario
from aeroguide.sim import METRIC_NAMES, simulate

SHORT = ["--set", "sim.duration=2"]
UNSTABLE = ["--set", "controller.law=gamma_h", "--set", "robot.b_a=150"]  # b_A > 4 b_H = 120

HAS_ANALYSIS = all(
    importlib.util.find_spec(m) is not None
    for m in ("aeroguide.analysis.theory", "aeroguide.analysis.stability")
)
needs_analysis = pytest.mark.skipif(not HAS_ANALYSIS, reason="aeroguide.analysis not present")


def run(*args: str):
    return CliRunner().invoke(app, list(args))


def strict_json(text: str):
    def no_constant(name):
        raise AssertionError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=no_constant)


# ----------------------------------------------------------------------- basics


def test_version():
    res = run("--version")
    assert res.exit_code == 0 and res.stdout.strip() == f"aeroguide {aeroguide.__version__}"


def test_help_lists_commands():
    res = run("--help")
    assert res.exit_code == 0
    for cmd in ("simulate", "analyze", "scenario"):
        assert cmd in res.stdout


# --------------------------------------------------------------------- simulate


def test_simulate_json_is_one_object_with_the_metrics():
    res = run("simulate", *SHORT, "--set", "human.b_h=15", "--json")
    assert res.exit_code == 0, res.stderr
    payload = strict_json(res.stdout)  # the whole of stdout is one JSON object
    assert {"scenario", "metrics", "window", "warnings", "outputs"} <= set(payload)
    assert set(payload["metrics"]) == set(METRIC_NAMES)
    scenario = Scenario.model_validate(payload["scenario"])
    assert scenario == Scenario().with_updates({"sim.duration": 2.0, "human.b_h": 15.0})
    assert payload["window"] == 1.0 and payload["outputs"] == {}
    # 2 s are mid-transient (τ ≈ 3 s): every warning is a convergence warning
    assert payload["warnings"] and all(w.startswith("unsettled: ") for w in payload["warnings"])
    # the same numbers as the library call
    assert payload["metrics"] == pytest.approx(simulate(scenario).metrics, rel=0, abs=0)


@needs_analysis
def test_simulate_json_predicted_steady_state():
    """Default Γ: v* = γ_xy/(b_A + b_H) = 3/43 m/s and ‖f_c,xy‖ = 3 − 13·3/43 N
    (eqn:equilibria:positionControllerSat:velocity, eqn:cableForce_posCtrlSat)."""
    payload = strict_json(run("simulate", *SHORT, "--json").stdout)
    pred = payload["predicted"]
    assert pred["theorem"] == "thm:stability:posCtrlSat"
    assert pred["metrics"]["human_speed_mean"] == pytest.approx(3 / 43)
    assert pred["metrics"]["cable_force_planar_mean"] == pytest.approx(3 - 13 * 3 / 43)
    assert pred["metrics"]["force_error_mean"] == pytest.approx(13 * 3 / 43)


def test_simulate_human_summary():
    res = run("simulate", *SHORT)
    assert res.exit_code == 0, res.stderr
    for name in METRIC_NAMES:
        assert name in res.stdout
    assert "final 1 s window" in res.stdout and "Γ" in res.stdout
    if HAS_ANALYSIS:
        assert "thm:stability:posCtrlSat" in res.stdout


def test_simulate_out_writes_files(tmp_path):
    out = tmp_path / "aeroguide-out"
    res = run("simulate", *SHORT, "--out", str(out))
    assert res.exit_code == 0, res.stderr
    assert str(out) in res.stdout
    from aeroguide.plots.anim import mp4_available

    mp4 = ["top_side_view.mp4"] if mp4_available() else []
    assert sorted(os.listdir(out)) == sorted(
        ["run.json", "top_side_view.gif", "trajectory.npz", "trajectory.png", *mp4]
    )
    res = run("simulate", *SHORT, "--out", str(out / "j"), "--json")
    outputs = strict_json(res.stdout)["outputs"]
    assert set(outputs) == {"trajectory", "figure", "animation", "run"} | (
        {"animation_mp4"} if mp4 else set()
    )
    assert all(Path(p).is_file() for p in outputs.values())


def test_simulate_out_unwritable(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert_bad_input(run("simulate", *SHORT, "--out", str(blocker)), f"{blocker} is a file")


def test_scenario_show_is_runnable(tmp_path):
    res = run("scenario", "show")
    assert res.exit_code == 0
    f = tmp_path / "my.toml"
    f.write_text(res.stdout)
    assert load_scenario(f) == Scenario()
    res = run("simulate", str(f), *SHORT, "--json")
    assert res.exit_code == 0 and strict_json(res.stdout)["scenario"]["name"] == "default"


def test_scenario_show_with_overrides_round_trips(tmp_path):
    res = run("scenario", "show", "--set", "human.b_h=[10, 20, 30]", "--set", "name=mine")
    f = tmp_path / "mine.toml"
    f.write_text(res.stdout)
    assert load_scenario(f) == Scenario().with_updates(
        {"human.b_h": (10.0, 20.0, 30.0), "name": "mine"}
    )


def test_scenario_check():
    assert run("scenario", "check", "--set", "human.b_h=15").exit_code == 0
    assert_bad_input(run("scenario", "check", "--set", "human.b_h=0"), "human.b_h")


# ------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("override", "line"),
    [
        ("human.m_h=-1", "human.m_h: value=-1: must be > 0"),
        ("human.m_h=0", "human.m_h: value=0: must be > 0"),
        ("human.m_h=nan", "human.m_h: value=nan: must be a finite number (not NaN or inf)"),
        ("human.m_h=inf", "human.m_h: value=inf: must be a finite number (not NaN or inf)"),
        ("human.mass=70", "human.mass: value=70: unknown key"),
        ("sim.control_dt=0.0015", "sim.control_dt: value=0.0015: must be an integer multiple"),
        ("controller.f_z=0", "controller.f_z: value=0.0: must satisfy 0 < f_z < human.m_h * g"),
        ("controller.f_z=700", "controller.f_z: value=700.0: must satisfy 0 < f_z"),
        ("human.m_h", "--set 'human.m_h': expected KEY=VALUE"),
    ],
)
@pytest.mark.parametrize("fmt", [[], ["--json"]])
def test_bad_input_exit_2_with_message(override, line, fmt):
    assert_bad_input(run("simulate", "--set", override, *fmt), line)


def test_all_faults_in_one_run():
    res = run(
        "simulate",
        "--set",
        "human.m_h=-1",
        "--set",
        "human.b_h=nan",
        "--set",
        "cable.length=2",
        "--set",
        "sim.control_dt=0.0015",
        "--set",
        "oops",
    )
    assert_bad_input(
        res,
        "5 errors",
        "human.m_h: value=-1: must be > 0",
        "human.b_h: value=nan: must be a finite number",
        "cable.length: value=2: unknown key",
        "sim.control_dt: value=0.0015",
        "--set 'oops'",
    )


def test_missing_file(tmp_path):
    f = tmp_path / "nope.toml"
    assert_bad_input(run("simulate", str(f)), f"{f}: no such file")


def test_toml_syntax_error(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[human]\nm_h = 70\nb_h = [1, 2\n")
    assert_bad_input(run("analyze", str(f)), f"{f}:3:", "invalid TOML")


def test_unknown_option_is_usage_error():
    res = run("simulate", "--frobnicate")
    assert res.exit_code == 2 and "Traceback" not in res.output


# -------------------------------------------------------------- stability gate


@needs_analysis
def test_unstable_scenario_is_refused():
    """Γ_H with b_A = 150 > 4 b_H = 120 violates thm:stability:velFeedback."""
    assert_bad_input(
        run("simulate", *SHORT, *UNSTABLE),
        "stability conditions",
        "thm:stability:velFeedback",
        "--allow-unstable",
    )


@needs_analysis
def test_allow_unstable_runs_with_warnings():
    res = run("simulate", *SHORT, *UNSTABLE, "--allow-unstable", "--json")
    assert res.exit_code == 0, res.stderr
    warnings = strict_json(res.stdout)["warnings"]
    assert warnings and all(w.startswith("unstable: ") for w in warnings[:2])
    assert any("thm:stability:velFeedback" in w for w in warnings)
    res = run("simulate", *SHORT, *UNSTABLE, "--allow-unstable")
    assert res.exit_code == 0 and "warning: unstable:" in res.stderr
    assert "warning" not in res.stdout


# --------------------------------------------------------------------- analyze


@needs_analysis
def test_analyze_json_default():
    res = run("analyze", "--json")
    assert res.exit_code == 0, res.stderr
    a = strict_json(res.stdout)
    assert a["stable"] is True and a["unstable_reasons"] == []
    names = {c["name"]: c for c in a["conditions"]}
    assert names["0 < f_z < m_H g"]["theorem"] == "thm:stability"
    assert all(c["holds"] for c in a["conditions"] if c["required"])
    ss = a["saturated_steady_state"]
    assert ss["theorem"] == "thm:stability:posCtrlSat"
    assert ss["human_speed"] == pytest.approx(3 / 43)
    reg = a["regulation_equilibrium"]
    # eqn:regulation:pRRef: p_R^r = p_H^r + f_z z_W (1/k_c + l̄_c/f_z) -> z = 1.5 + 5/500
    assert reg["p_h"] == [10.0, 0.0, 0.0] and reg["p_r"] == pytest.approx([10.0, 0.0, 1.51])


@needs_analysis
def test_analyze_gamma_h_and_unstable():
    """Γ_H: v* = γ_xy / b_H = 0.1 m/s and f_c = γ (eqn:cableForce_posCtrlHVelSat)."""
    a = strict_json(run("analyze", "--set", "controller.law=gamma_h", "--json").stdout)
    ss = a["saturated_steady_state"]
    assert ss["theorem"] == "thm:stability:posCtrlSat:Hvel"
    assert ss["human_speed"] == pytest.approx(0.1) and ss["force_error"] == pytest.approx(0.0)
    assert any(c["theorem"] == "thm:stability:velFeedback:diagonalDamping" for c in a["conditions"])
    res = run("analyze", *UNSTABLE, "--json")
    assert res.exit_code == 1  # a required condition fails: the check failed, the report stands
    bad = strict_json(res.stdout)
    assert bad["stable"] is False and bad["unstable_reasons"]


@needs_analysis
def test_analyze_human_output_names_theorems():
    res = run("analyze", *UNSTABLE)
    assert res.exit_code == 1, res.stderr
    for label in (
        "thm:stability",
        "thm:stability:velFeedback:diagonalDamping",
        "thm:stability:posCtrlSat:Hvel",
        "eqn:regulation:pRRef",
        "NOT certified",
    ):
        assert label in res.stdout


# ---------------------------------------------------------- the installed script


def _script() -> Path:
    exe = Path(sys.executable).parent / "aeroguide"
    if not exe.exists():
        pytest.skip("the aeroguide console script is not installed next to the interpreter")
    return exe


def test_installed_script_exit_codes():
    exe = _script()
    ok = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0 and ok.stdout.strip() == f"aeroguide {aeroguide.__version__}"
    bad = subprocess.run(
        [exe, "simulate", "--set", "human.m_h=-1", "--set", "human.b_h=nan"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2
    assert "human.m_h: value=-1: must be > 0" in bad.stderr
    assert "human.b_h: value=nan" in bad.stderr
    assert "Traceback" not in bad.stderr and bad.stdout == ""
    good = subprocess.run(
        [exe, "simulate", "--set", "sim.duration=1", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert good.returncode == 0, good.stderr
    assert set(strict_json(good.stdout)["metrics"]) == set(METRIC_NAMES)
