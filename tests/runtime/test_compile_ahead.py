"""At a first run the node's ``node_step`` compiles in a child process into the compile cache,
which this process then loads; with the machine code cached no child is started."""

import os
import subprocess
import sys
from typing import ClassVar

import pytest

from aeroguide.runtime import compile_ahead as CA

_CHECK = (
    "from aeroguide.runtime.compile_ahead import _arguments, _in_cache;"
    "from aeroguide.runtime.step import node_step;"
    "print(_in_cache(node_step, _arguments()[1]))"
)


def _run(args, cache):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    done = subprocess.run([sys.executable, *args], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_the_child_fills_the_cache_the_parent_loads(tmp_path):
    assert _run(["-c", _CHECK], tmp_path) == "False"  # an empty cache
    _run(CA.child_command()[1:], tmp_path)  # the child
    assert _run(["-c", _CHECK], tmp_path) == "True"


class _Child:
    """Stands for ``subprocess.Popen``: records the command and whether it was waited for."""

    started: ClassVar[list] = []

    def __init__(self, cmd, **kw):
        self.cmd, self.waited = cmd, False
        _Child.started.append(self)

    def wait(self):
        self.waited = True


@pytest.fixture
def fake_child(monkeypatch):
    _Child.started = []
    monkeypatch.setattr(CA.subprocess, "Popen", _Child)
    monkeypatch.setattr(CA, "_prepared", False)
    monkeypatch.delenv("AEROGUIDE_COMPILE_AHEAD", raising=False)
    return _Child.started


def test_no_child_once_node_step_is_compiled(fake_child):
    step = CA._arguments()[1]
    CA.node_step(*step)  # loaded or compiled in this process
    assert CA._in_cache(CA.node_step, step)
    CA.prepare_node()
    assert fake_child == []


def test_a_missing_node_step_starts_one_child_and_waits_for_it(fake_child, monkeypatch):
    monkeypatch.setattr(CA, "_in_cache", lambda d, a: False)
    monkeypatch.setattr(CA.os, "cpu_count", lambda: 2)
    CA.prepare_node()
    CA.prepare_node()  # once a process
    assert len(fake_child) == 1
    assert fake_child[0].cmd == CA.child_command()
    assert fake_child[0].waited


@pytest.mark.parametrize("env, cores", [("0", 2), ("1", 1)])
def test_no_child_when_disabled_or_on_one_core(fake_child, monkeypatch, env, cores):
    monkeypatch.setattr(CA, "_in_cache", lambda d, a: False)
    monkeypatch.setattr(CA.os, "cpu_count", lambda: cores)
    monkeypatch.setenv("AEROGUIDE_COMPILE_AHEAD", env)
    CA.prepare_node()
    assert fake_child == []
