"""SIGTERM during a write: the command exits 143 and leaves no staging folder behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import aeroguide

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")

SRC = str(Path(aeroguide.__file__).parents[1])


def test_sigterm_while_writing_removes_the_staging_folder(tmp_path):
    out = tmp_path / "x"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    env = {**os.environ, "PYTHONPATH": SRC}
    cmd = [sys.executable, "-c", "from aeroguide.cli import main; main()"]
    args = ["simulate", "-o", str(out), "--set", "sim.duration=600"]
    proc = subprocess.Popen([*cmd, *args], env=env, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120  # bound, not a timing assertion
        while not list(out.glob(".aeroguide-staging-*/new/trajectory.npz")):
            assert proc.poll() is None, proc.communicate()[1]
            assert time.monotonic() < deadline, "the run never started writing"
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 143, err
    assert "stopped by SIGTERM" in err and "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    assert (out / "notes.txt").read_text() == "mine"
