"""Output safety on the command line (issue #8, items 1 and 7): every command that writes
keeps the user's files, with and without --force; a second run into the same folder needs
--force and says so; a bad path fails before the work; `--out .` works; folders honour the
umask; the console says where bags went and how large they are."""

from __future__ import annotations

import importlib.util
import json
import os
import tempfile
from pathlib import Path

import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

import aeroguide.experiments.reproduce as reproduce_module
import aeroguide.experiments.sweep as sweep_module
import aeroguide.sim as sim_module
from aeroguide.cli import app
from aeroguide.io.outdir import format_size, tree_size

SIM = ["simulate", "--set", "sim.duration=1"]
SWEEP = ["sweep", "--set", "sim.duration=1", "-a", "robot.b_a=[13, 20]"]
REPRODUCE = ["reproduce", "--no-sensitivity", "--no-animation", "--set", "duration=3",
             "--set", "window=1.5", "--set", "n_subjects=1"]  # fmt: skip
HAS_ROSBAGS = importlib.util.find_spec("rosbags") is not None
needs_rosbags = pytest.mark.skipif(not HAS_ROSBAGS, reason="the ros2 extra is not installed")


SIM_FILES = sorted(
    ["run.json", "trajectory.npz", "trajectory.png", "top_side_view.gif"]
    + (["top_side_view.mp4"] if importlib.util.find_spec("imageio_ffmpeg") else [])
)
"""What ``simulate --out`` writes here (the MP4 only with imageio-ffmpeg)."""
BAG_FILES = sorted(
    ["bag.mcap", "metadata.yaml"]
    + (["foxglove.mcap"] if importlib.util.find_spec("foxglove") else [])
)
"""What ``simulate --bag`` writes here (the Foxglove channels only with the viz extra)."""


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def ok(res):
    assert res.exit_code == 0, (res.stdout, res.stderr)
    return res


def flat(text: str) -> str:
    """Console text with rich's line wrapping and table borders undone."""
    return " ".join(text.replace("│", " ").split())


def listing(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.fixture
def no_work(monkeypatch):
    """Make every simulation entry point fail loudly: a refused path must stop before it."""

    def ran(*a, **k):
        raise AssertionError("the work started before the output path was checked")

    monkeypatch.setattr(sim_module, "simulate", ran)
    monkeypatch.setattr(sweep_module, "run_sweep", ran)
    monkeypatch.setattr(reproduce_module, "run_reproduction", ran)


def unwritable_folder(tmp_path: Path) -> Path:
    """A folder this process cannot create entries in (as root: /sys, if it refuses)."""
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o555)
        return ro
    try:
        os.rmdir(tempfile.mkdtemp(dir="/sys"))
    except OSError:
        return Path("/sys")
    pytest.skip("no unwritable folder for root here")


# -------------------------------------------------------------- the data loss


def test_reproduce_keeps_the_users_files_in_out_and_bag(tmp_path, monkeypatch):
    """mkdir -p project/code; echo 'print(1)' > project/code/analysis.py;
    aeroguide reproduce --out project [--bag project/code]: analysis.py survives, without and
    with --force, and a second run without --force is refused before the work."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "project" / "code").mkdir(parents=True)
    mine = tmp_path / "project" / "code" / "analysis.py"
    mine.write_text("print(1)\n")
    bag = ["--bag", "project/code"] if HAS_ROSBAGS else []
    res = ok(run(*REPRODUCE, "--out", "project", *bag))
    assert mine.read_text() == "print(1)\n"
    first = listing(tmp_path / "project")
    assert {"report.md", "summary.json", "figures/damping.png", "code/analysis.py"} <= set(first)
    if HAS_ROSBAGS:
        bags = [p for p in first if p.endswith("/metadata.yaml")]
        assert len(bags) == 9  # 1 subject x 3 speeds x 3 arms (Γ, Γ_H, Γ_H adaptive)
        size = sum(tree_size(tmp_path / "project" / Path(p).parent) for p in bags)
        assert f"9 bags written to project/code/ ({format_size(size)})" in flat(res.stdout)

    again = run(*REPRODUCE, "--out", "project", *bag)
    assert_bad_input(again, "--out: project already has figures/damping.png", "--force")
    assert listing(tmp_path / "project") == first
    if HAS_ROSBAGS:  # the bags alone collide too
        assert_bad_input(run(*REPRODUCE, "--out", "elsewhere", *bag), "--bag:", "--force")
        assert not (tmp_path / "elsewhere").exists()

    ok(run(*REPRODUCE, "--out", "project", *bag, "--force"))
    assert mine.read_text() == "print(1)\n" and listing(tmp_path / "project") == first


@needs_rosbags
def test_force_never_replaces_a_bag_folder_holding_other_files(tmp_path, no_work):
    folder = tmp_path / "bags" / "gamma_v0.1_s1"
    folder.mkdir(parents=True)
    (folder / "metadata.yaml").write_text("")
    (folder / "notes.txt").write_text("mine")
    res = run(*REPRODUCE, "--out", tmp_path / "rep", "--bag", tmp_path / "bags", "--force")
    assert_bad_input(res, "--bag:", "gamma_v0.1_s1 holds notes.txt, which a ROS 2 bag writer")
    assert listing(tmp_path) == ["bags", "bags/gamma_v0.1_s1", "bags/gamma_v0.1_s1/metadata.yaml",
                                 "bags/gamma_v0.1_s1/notes.txt"]  # fmt: skip


# ------------------------------------------------------- simulate and sweep, same rule


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (SIM, SIM_FILES),
        (SWEEP, ["sweep.csv", "sweep.json"]),
    ],
)
def test_simulate_and_sweep_keep_the_users_files(tmp_path, args, names):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    ok(run(*args, "--out", out))
    assert listing(out) == sorted(["notes.txt", *names])
    res = run(*args, "--out", out)
    assert_bad_input(res, f"--out: {out} already has", "(from an earlier run?)", "--force")
    ok(run(*args, "--out", out, "--force"))
    assert listing(out) == sorted(["notes.txt", *names])
    assert (out / "notes.txt").read_text() == "mine"


@needs_rosbags
def test_simulate_bag_rule_and_size(tmp_path):
    bag = tmp_path / "bag"
    res = ok(run(*SIM, "--bag", bag))
    size = tree_size(bag)
    assert listing(bag) == BAG_FILES and size > 0
    assert f"bag written to {bag} ({format_size(size)})" in flat(res.stdout)
    assert_bad_input(run(*SIM, "--bag", bag), f"--bag: {bag} already has a bag", "--force")
    payload = json.loads(ok(run(*SIM, "--bag", bag, "--force", "--json")).stdout)
    assert payload["outputs"] == {"bag": str(bag), "bag_bytes": tree_size(bag)}
    (bag / "notes.txt").write_text("mine")
    res = run(*SIM, "--bag", bag, "--force")
    assert_bad_input(res, "holds notes.txt, which a ROS 2 bag writer does not write")
    assert (bag / "notes.txt").read_text() == "mine"


# ------------------------------------------------------------ checked before the work


@pytest.mark.parametrize(
    "args",
    [SIM, SWEEP, REPRODUCE],
    ids=["simulate", "sweep", "reproduce"],
)
def test_a_file_or_an_unwritable_folder_fails_before_the_work(tmp_path, no_work, args):
    blocker = tmp_path / "file"
    blocker.write_text("mine")
    assert_bad_input(run(*args, "--out", blocker), f"--out: {blocker} is a file, not a folder")
    assert_bad_input(
        run(*args, "--out", blocker / "sub"), f"cannot create {blocker}/sub: {blocker} is a file"
    )
    assert blocker.read_text() == "mine"
    ro = unwritable_folder(tmp_path)
    try:
        res = run(*args, "--out", ro / "new")
    finally:
        ro.chmod(0o755) if ro.is_relative_to(tmp_path) else None
    assert_bad_input(res, f"--out: cannot write into {ro}: the folder is not writable (")
    assert ".aeroguide" not in res.stderr and "Errno" not in res.stderr


def test_a_second_run_is_refused_before_the_work(tmp_path, monkeypatch):
    out = tmp_path / "out"
    ok(run(*SIM, "--out", out))

    def ran(*a, **k):
        raise AssertionError("simulated before refusing the path")

    monkeypatch.setattr(sim_module, "simulate", ran)
    assert_bad_input(run(*SIM, "--out", out), "--force")


@needs_rosbags
def test_simulate_bag_and_out_in_one_folder_fail_before_the_work(tmp_path, no_work):
    res = run(*SIM, "--out", tmp_path / "x", "--bag", tmp_path / "x")
    assert_bad_input(res, "--bag:", "a bag needs a folder of its own")
    assert listing(tmp_path) == []


# ---------------------------------------------------------- --out . and the umask


def test_out_dot_writes_into_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.txt").write_text("mine")
    ok(run(*SIM, "--out", "."))
    ok(run(*SWEEP, "--out", "."))
    assert listing(tmp_path) == sorted(["mine.txt", "sweep.csv", "sweep.json", *SIM_FILES])
    res = run(*SIM, "--out", ".")
    assert_bad_input(res, f"--out: {tmp_path} already has trajectory.npz", "--force")
    ok(run(*SIM, "--out", ".", "--force"))
    assert (tmp_path / "mine.txt").read_text() == "mine"


def test_reproduce_out_dot(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.txt").write_text("mine")
    ok(run(*REPRODUCE, "--out", "."))
    assert {"mine.txt", "report.md", "figures/damping.png"} <= set(listing(tmp_path))
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".")]  # no staging left


@pytest.fixture
def umask002():
    old = os.umask(0o002)
    yield
    os.umask(old)


def test_new_folders_and_files_honour_the_umask(tmp_path, umask002):
    ok(run(*SIM, "--out", tmp_path / "a" / "out"))
    for folder in (tmp_path / "a", tmp_path / "a" / "out"):
        assert folder.stat().st_mode & 0o777 == 0o775
    for f in (tmp_path / "a" / "out").iterdir():
        assert f.stat().st_mode & 0o777 == 0o664
    if HAS_ROSBAGS:
        ok(run(*SIM, "--bag", tmp_path / "b" / "bag"))
        for p in (tmp_path / "b", tmp_path / "b" / "bag"):
            assert p.stat().st_mode & 0o777 == 0o775
        assert all(f.stat().st_mode & 0o777 == 0o664 for f in (tmp_path / "b/bag").iterdir())


def test_every_writing_command_documents_force():
    for cmd in ("simulate", "sweep", "reproduce"):
        text = flat(run(cmd, "--help").stdout)
        assert "--force" in text and "nothing else is touched" in text, cmd


@pytest.mark.parametrize(
    "args",
    [
        [*SIM, "--out", ""],
        [*SIM, "-o", ""],
        [*SIM, "--bag", ""],
        [*SWEEP, "--out", ""],
        [*REPRODUCE, "--out", ""],
        [*REPRODUCE, "--bag", ""],
    ],
    ids=["simulate-out", "simulate-o", "simulate-bag", "sweep-out", "reproduce-out", "repr-bag"],
)
def test_empty_output_path_is_refused(tmp_path, monkeypatch, args):
    """`--out "$UNSET"` is not the current folder: one line, exit 2, nothing written."""
    monkeypatch.chdir(tmp_path)
    option = args[-2] if args[-2] != "-o" else "--out"
    res = run(*args)
    assert_bad_input(res, f"aeroguide: error: {option}: the path is empty")
    assert len(res.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs Linux's /proc")
def test_existing_folder_refusing_new_entries_is_not_writable(no_work):
    """/proc exists but takes no new entries (ENOENT): not "a folder does not exist"."""
    res = run(*SIM, "--out", "/proc/x")
    assert_bad_input(
        res,
        "--out: cannot write into /proc: the folder is not writable (it accepts no new entries)",
    )
    assert "does not exist" not in res.stderr
