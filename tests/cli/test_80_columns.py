"""Every help page and one typical output of every command, in a terminal 80 columns wide.

No line wider than 80 characters, nothing cut to ``…`` (tables wrap, help texts are
rewrapped by the terminal, not by the docstring), and flags without a ``<bool>`` placeholder
(they take no value). The command list is read from the app, so a new command is checked too
(and needs a typical output in :data:`OUTPUTS`).
"""

from __future__ import annotations

import io

import pytest
from rich.cells import cell_len
from typer.main import get_command
from typer.testing import CliRunner

from aeroguide.cli import app

WIDTH = 80
ENV = {"COLUMNS": str(WIDTH), "LINES": "50", "TERMINAL_WIDTH": "", "NO_COLOR": "1"}


def command_paths(group=None, prefix=()):
    """Every command of the app as a tuple of words, groups included."""
    group = group or get_command(app)
    out = [prefix]
    for name, cmd in group.commands.items():
        if hasattr(cmd, "commands"):
            out += command_paths(cmd, (*prefix, name))
        else:
            out.append((*prefix, name))
    return out


def run(*args: str, **kw):
    return CliRunner().invoke(app, [str(a) for a in args], env=ENV, **kw)


def check_fits(text: str, where: str, width: int = WIDTH) -> None:
    assert text.strip(), where
    for line in text.splitlines():
        assert cell_len(line) <= width, f"{where}: {cell_len(line)} columns: {line!r}"
    assert "…" not in text, f"{where}: cut with …:\n{text}"


PATHS = command_paths()


@pytest.mark.parametrize("path", PATHS, ids=lambda p: " ".join(p) or "aeroguide")
def test_help_fits_80_columns(path):
    res = run(*path, "--help")
    assert res.exit_code == 0, res.stderr
    check_fits(res.stdout, f"aeroguide {' '.join(path)} --help")
    assert "<bool>" not in res.stdout


def test_help_paragraphs_are_rewrapped_not_hard_wrapped():
    # the node's docstring is hard-wrapped at 100 columns; at 80 it must not leave stubs
    lines = run("node", "--help").stdout.splitlines()
    prose = [ln for ln in lines if ln.startswith(" ") and not ln.startswith(("│", "╭", "╰"))]
    short = [ln for ln in prose[1:-1] if 0 < len(ln.strip()) < 20]
    assert not short, short


SHORT = ["--set", "sim.duration=2"]
SWEEP_AXES = ["--axis", "human.b_h=10,40", "--axis", "controller.law=gamma,gamma_h"]
REPRO = ["--no-sensitivity", "--no-animation", "--set", "duration=2", "--set", "window=1",
         "--set", "n_subjects=1"]  # fmt: skip


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    pytest.importorskip("rosbags")
    path = tmp_path_factory.mktemp("cols") / "run"
    assert run("simulate", *SHORT, "--bag", path).exit_code == 0
    return path


@pytest.fixture
def domain(monkeypatch):
    pytest.importorskip("cyclonedds")
    from aeroguide.ros2.dds import free_domain_id, loopback_config

    monkeypatch.setenv("CYCLONEDDS_URI", loopback_config())
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    return str(free_domain_id())


OUTPUTS = {
    "simulate": lambda c: run("simulate", *SHORT),
    "analyze": lambda c: run("analyze", "--set", "controller.law=gamma_h"),
    "sweep": lambda c: run("sweep", *SHORT, *SWEEP_AXES),
    "scenario check": lambda c: run("scenario", "check"),
    "reproduce": lambda c: run("reproduce", "--out", c["tmp"] / "r", *REPRO),
    "reproduce --show-config": lambda c: run("reproduce", "--show-config"),
    "evaluate": lambda c: run("evaluate", c["bag"]),
    "replay": lambda c: run("replay", c["bag"]),
    "simulate --realistic": lambda c: run("simulate", "--realistic", *SHORT),
    "plant": lambda c: run("plant", "--loopback", "--domain", c["domain"], "--duration", "0.05"),
    "node": lambda c: run("node", "--loopback", "--domain", c["domain"], "--duration", "0.05"),
    "stability": lambda c: run(
        "stability",
        *SHORT,
        "--axis",
        "human.b_h=20,40",
        "--axis",
        "robot.b_a=60,150",
        "--set",
        "controller.law=gamma_h",
        "--sim-points",
        "2",
        "--out",
        c["tmp"] / "m",
    ),
}
"""One typical text output of each command (``scenario show`` prints a scenario file: its
lines are the file's)."""

NOT_CHECKED = {"scenario show"}


def test_every_command_has_a_typical_output_here():
    commands = {" ".join(p) for p in PATHS if p and p != ("scenario",)}
    assert commands - NOT_CHECKED <= {k.split(" --")[0] for k in OUTPUTS}


@pytest.mark.parametrize("name", list(OUTPUTS))
def test_typical_output_fits_80_columns(name, tmp_path, request):
    ctx = {"tmp": tmp_path}
    if name in ("evaluate", "replay"):
        ctx["bag"] = request.getfixturevalue("bag")
    if name in ("plant", "node"):
        ctx["domain"] = request.getfixturevalue("domain")
    res = OUTPUTS[name](ctx)
    assert res.exit_code == 0, res.stderr
    check_fits(res.stdout, name)
    for word in WHOLE.get(name, ()):
        assert word in res.stdout, (word, res.stdout)


WHOLE = {
    "sweep": ("human.b_h", "controller.law", "gamma_h"),
    "analyze": ("thm:stability:velFeedback:diagonalDamping", "thm:stability:posCtrlSat:Hvel"),
}
"""Names and numbers that fit side by side at 80 columns, so that no cell may fold them."""


@pytest.mark.parametrize("width", [40, 60, 100])
def test_fit_table_keeps_words_whole_when_they_fit_and_folds_otherwise(width):
    from rich.console import Console
    from rich.table import Table

    from aeroguide.cli.layout import fit_tables

    names = ["controller.law", "cable_force_planar_mean", "thm:stability:velFeedback", "note"]
    table = Table(title="t")
    for name in names:
        table.add_column(name, no_wrap=True)  # as the commands declare them
    note = "the law is no longer saturated at the end: the prediction is the saturated one"
    table.add_row("gamma_h", "0.8464 / 3.000001", "eqn:cableForce_posCtrlHVelSat", note)
    con = fit_tables(Console(width=width, record=True, file=io.StringIO()))
    con.print(table)
    text = con.export_text()
    check_fits(text, f"width {width}", width)  # narrower than the words: folded, never cut
    if width >= 100:  # the longest words fit side by side (89 columns): each stays whole
        assert all(name in text for name in names) and "3.000001" in text
