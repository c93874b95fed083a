"""Outputs of the reproduction: files, formats, atomic replacement, and the CLI command."""

import csv
import json

import pytest
from PIL import Image
from typer.testing import CliRunner

from aeroguide.cli import app
from aeroguide.experiments import report as R
from aeroguide.experiments.reproduce import ReproduceConfig, run_reproduction
from aeroguide.io.outdir import OutputPathError
from aeroguide.plots.anim import default_frames

SHORT = {"duration": 6.0, "window": 3.0, "n_subjects": 2, "adaptation": "none"}
RUN_KEYS = {"controller", "speed", "subject", "force_error_mean", "force_error_std",
            "human_speed_mean", "human_speed_std", "slack_fraction", "stop_and_go_cycles",
            "near_zero_force_fraction"}  # fmt: skip


@pytest.fixture(scope="module")
def short_rep():
    return run_reproduction(ReproduceConfig().with_updates(SHORT))


def test_write_outputs(short_rep, tmp_path):
    out = tmp_path / "rep"
    paths, summary = R.write_outputs(short_rep, out)
    for key in ("results", "summary", "table1_csv", "table1_md", "report", "damping",
                "time_force_vel", "all_force_vel", "animation"):  # fmt: skip
        assert paths[key].is_file(), key
    runs = json.loads(paths["results"].read_text())
    assert isinstance(runs, list) and len(runs) == 12
    assert all(RUN_KEYS <= set(r) for r in runs)
    assert {r["controller"] for r in runs} == {"gamma", "gamma_h"}
    rows = list(csv.DictReader(paths["table1_csv"].open()))
    assert [float(r["b_a"]) for r in rows] == [180.0, 100.0, 60.0]
    text = paths["report"].read_text()
    assert "tab:damping_summary" in text and "confirmed" in text
    assert "figures/all_force_vel.png" in text
    # the paper's Γ_H gains at 0.075 and 0.2 m/s do not satisfy b_A < 4 b_H: disclosed
    assert "b_A = 180 ≥ 4 b_H = 160 kg/s at 0.075 m/s" in text and "allow_unstable=True" in text
    gif = Image.open(paths["animation"])  # Γ and Γ_H side by side, the whole 6 s run
    assert gif.n_frames == default_frames(SHORT["duration"]) and gif.size[0] >= 800
    assert "figures/top_side_view.gif" in text
    assert json.loads(paths["summary"].read_text())["claims"] == json.loads(
        json.dumps(summary["claims"])
    )
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".rep.")]  # no leftovers


def test_replacement_is_atomic_and_keeps_other_files(short_rep, tmp_path, monkeypatch):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "old.txt").write_text("old")

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(R.F, "fig_all_force_vel", boom)
    with pytest.raises(OSError, match="disk full"):
        R.write_outputs(short_rep, out, animation=False)
    assert sorted(p.name for p in out.iterdir()) == ["old.txt"]  # untouched, no leftovers
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]
    monkeypatch.undo()
    paths, _ = R.write_outputs(short_rep, out, animation=False)
    assert (out / "old.txt").read_text() == "old" and (out / "report.md").is_file()
    # a second run replaces its own files only when asked to
    with pytest.raises(OutputPathError, match=r"already has figures/damping\.png") as err:
        R.write_outputs(short_rep, out, animation=False)
    assert err.value.collision
    before = paths["report"].stat().st_mtime_ns
    R.write_outputs(short_rep, out, animation=False, overwrite=True)
    assert (out / "old.txt").read_text() == "old"
    assert paths["report"].stat().st_mtime_ns >= before
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == []


def test_cli_reproduce_json(tmp_path):
    out = tmp_path / "cli"
    args = ["reproduce", "--out", str(out), "--json", "--no-sensitivity", "--no-animation",
            "--seed", "3"] + [f"--set={k}={v}" for k, v in SHORT.items()]  # fmt: skip
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["seed"] == 3 and summary["n_runs"] == 12
    assert {c["verdict"] for c in summary["claims"]} <= {"confirmed", "not confirmed"}
    assert summary["outputs"]["report"] == str(out / "report.md")
    assert (out / "results.json").is_file()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--set", "duration=-1"], "duration: value=-1: must be > 0"),
        (["--set", "realism.tracking.mode=fast"], "realism.tracking.mode: value='fast'"),
        (["--set", "population.gait_ratio=1", "--set", "foo=2"], "foo: value=2: unknown key"),
        (["--set", "nokey"], "expected KEY=VALUE"),
        (["--set", "speeds=[0.1]"], "b_a_gamma_h"),
        (["--set", "dt=0.2", "--set", "control_dt=0.2"], "--allow-coarse-step"),
    ],
)
def test_cli_reproduce_bad_input(args, message, tmp_path):
    r = CliRunner().invoke(app, ["reproduce", "--out", str(tmp_path / "x"), *args])
    assert r.exit_code == 2
    assert message in r.stderr
    assert "Traceback" not in r.stderr + r.stdout
    assert not (tmp_path / "x").exists()


def test_cli_reproduce_unwritable(tmp_path):
    f = tmp_path / "file"
    f.write_text("")
    args = ["reproduce", "--out", str(f), "--no-sensitivity", "--no-animation"] + [
        f"--set={k}={v}" for k, v in SHORT.items()
    ]
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 2 and f"--out: {f} is a file, not a folder" in r.stderr
