"""Result files: content, strict JSON, read-back, atomicity."""

from __future__ import annotations

import dataclasses
import json
import math
import os

import numpy as np
import pytest

from aeroguide import __version__
from aeroguide.io import output
from aeroguide.io.outdir import OutputPathError
from aeroguide.io.output import FILES, read_run, to_json_safe, write_files, write_run
from aeroguide.params import Scenario
from aeroguide.sim import METRIC_NAMES, simulate
from aeroguide.state import STATE_NAMES


@pytest.fixture(scope="module")
def result():
    s = Scenario().with_updates(
        {"sim.duration": 2.0, "sim.record_every": 10, "reference.waypoints": [[0.1, 0.1, 0.0]]}
    )
    return simulate(s)


def _strict_json(path):
    def no_constant(name):
        raise AssertionError(f"non-strict JSON constant {name}")

    return json.loads(path.read_text("utf-8"), parse_constant=no_constant)


def test_writes_exactly_the_listed_files(tmp_path, result):
    from aeroguide.plots.anim import mp4_available

    paths = write_run(result, tmp_path / "run")
    expected = {k: v for k, v in FILES.items() if k != "animation_mp4" or mp4_available()}
    assert {k: p.name for k, p in paths.items()} == expected
    assert sorted(os.listdir(tmp_path / "run")) == sorted(expected.values())  # no temp files
    assert paths["figure"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert paths["animation"].read_bytes()[:6] == b"GIF89a"


def test_npz_holds_named_arrays(tmp_path, result):
    paths = write_run(result, tmp_path, figure=False)
    with np.load(paths["trajectory"]) as z:  # allow_pickle=False by default
        for name in ("t", "x", "u_a", "gamma", "f_c", "tension", "goal_index"):
            np.testing.assert_array_equal(z[name], getattr(result, name))
        assert tuple(z["state_names"]) == STATE_NAMES
        np.testing.assert_array_equal(z["goals"], result.scenario.reference.goals)
        assert z["x"].shape == (result.t.size, len(STATE_NAMES))


def test_run_json_is_strict_and_complete(tmp_path, result):
    paths = write_run(result, tmp_path, figure=False)
    meta = _strict_json(paths["run"])
    assert meta["format"] == output.FORMAT and meta["aeroguide_version"] == __version__
    assert meta["scenario"] == result.scenario.model_dump(mode="json")
    assert Scenario.model_validate(meta["scenario"]) == result.scenario
    assert meta["metrics"] == result.metrics and set(meta["metrics"]) == set(METRIC_NAMES)
    assert meta["seed"] == result.seed and meta["window"] == result.window == 1.0
    assert meta["files"] == {"trajectory": "trajectory.npz", "run": "run.json"}
    assert list(meta["final_state"]) == list(STATE_NAMES)
    assert meta["final_state"]["p_h_x"] == result.final_state[0]
    assert meta["non_finite"] == []


def test_non_finite_metrics_become_null(tmp_path, result):
    bad = dataclasses.replace(result, metrics={**result.metrics, "force_error_mean": math.nan})
    meta = _strict_json(write_run(bad, tmp_path, figure=False)["run"])
    assert meta["metrics"]["force_error_mean"] is None
    assert meta["non_finite"] == ["metrics.force_error_mean"]
    assert math.isnan(read_run(tmp_path).metrics["force_error_mean"])


def test_read_run_round_trip(tmp_path, result):
    write_run(result, tmp_path, figure=False)
    back = read_run(tmp_path)
    assert back.scenario == result.scenario and back.metrics == result.metrics
    for name in ("t", "x", "u_a", "gamma", "f_c", "tension", "goal_index", "final_state"):
        np.testing.assert_array_equal(getattr(back, name), getattr(result, name))
    assert back.goal_index.max() == 1  # within arrival_radius: the goal advanced


def test_to_json_safe():
    bad: list[str] = []
    got = to_json_safe({"a": (np.float64(1.5), np.inf), "b": np.arange(3)}, non_finite=bad)
    assert got == {"a": [1.5, None], "b": [0, 1, 2]} and bad == ["a[1]"]
    json.dumps(got, allow_nan=False)


def test_a_previous_run_is_replaced_only_with_overwrite(tmp_path, result):
    write_run(result, tmp_path, figure=False)
    other = dataclasses.replace(result, seed=99)
    with pytest.raises(OutputPathError, match=r"already has trajectory\.npz, run\.json") as err:
        write_run(other, tmp_path, figure=False)
    assert err.value.collision and _strict_json(tmp_path / "run.json")["seed"] == result.seed
    write_run(other, tmp_path, figure=False, overwrite=True)
    assert _strict_json(tmp_path / "run.json")["seed"] == 99


@pytest.mark.parametrize("stage", ["figure", "json"])
def test_failure_leaves_no_files(tmp_path, result, monkeypatch, stage):
    """An error while writing leaves neither new nor temporary files, and an earlier run's
    files untouched."""
    out = tmp_path / "out"
    write_run(result, out, figure=False)
    before = {p: (out / p).read_bytes() for p in os.listdir(out)}

    def boom(*args, **kwargs):
        raise RuntimeError("disk on fire")

    if stage == "figure":
        monkeypatch.setattr(output, "_write_png", boom)
    else:
        monkeypatch.setattr(output, "run_metadata", boom)
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_run(dataclasses.replace(result, seed=5), out, figure=True, overwrite=True)
    assert {p: (out / p).read_bytes() for p in os.listdir(out)} == before


def test_failure_in_a_fresh_directory_leaves_it_empty(tmp_path, result, monkeypatch):
    def boom(*args, **kwargs):
        raise OSError("no space left")

    monkeypatch.setattr(output, "_write_png", boom)
    with pytest.raises(OSError):
        write_run(result, tmp_path / "fresh")
    assert os.listdir(tmp_path) == []  # the folder this run created is gone too


def test_a_file_in_the_way_is_refused(tmp_path, result):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(OutputPathError, match="is a file, not a folder"):
        write_run(result, blocker, figure=False)
    assert blocker.read_text() == "not a directory"


def test_files_get_the_usual_permissions(tmp_path, result):
    paths = write_run(result, tmp_path, figure=False)
    umask = os.umask(0)
    os.umask(umask)
    for p in paths.values():
        assert p.stat().st_mode & 0o777 == 0o666 & ~umask


def test_write_files_is_all_or_nothing_when_a_writer_fails(tmp_path):
    (tmp_path / "a.txt").write_text("old")

    def broken(f):
        f.write(b"half")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        write_files(tmp_path, {"a.txt": lambda f: f.write(b"new"), "b.txt": broken}, overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]  # no temporary file left
    assert (tmp_path / "a.txt").read_text() == "old"
    writers = {"a.txt": lambda f: f.write(b"new"), "b.txt": lambda f: None}
    paths = write_files(tmp_path, writers, overwrite=True)
    assert (paths["a.txt"].read_text(), paths["b.txt"].read_text()) == ("new", "")
