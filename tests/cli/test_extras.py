"""Commands that need an optional extra, run where the extra is missing.

The extra's modules are hidden in a fresh interpreter by an import hook (the same
``ModuleNotFoundError`` as in an environment without them); every command must end with one
line on stderr naming the command, the extra and a quoted pip command, exit status 2 and no
traceback. :func:`aeroguide.cli.extras.install_command` is checked for each way of installing.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from aeroguide.cli.extras import EXTRA_MODULES, extra_of, install_command

SRC = Path(__file__).resolve().parents[2] / "src"

# A fresh interpreter in which the listed modules cannot be imported; it runs each command
# line through the console script's entry point and prints its exit status and output.
SCRIPT = r"""
import contextlib, io, json, sys

HIDDEN = set(sys.argv[1].split(","))

class Hide:
    def find_spec(self, name, path=None, target=None):
        if name in HIDDEN or name.partition(".")[0] in HIDDEN:
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)

sys.meta_path.insert(0, Hide())
from aeroguide.cli import main

out = []
for argv in json.loads(sys.argv[2]):
    err, std = io.StringIO(), io.StringIO()
    code = 0
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(std):
        try:
            main(argv)
        except SystemExit as exc:
            code = exc.code
        except BaseException as exc:
            import traceback
            traceback.print_exc(file=err)
            code = "exception"
    out.append({"argv": argv, "code": code, "stderr": err.getvalue(), "stdout": std.getvalue()})
print(json.dumps(out))
"""

HINT = re.compile(r'install it with: pip install (-e )?"[^"]*\[ros2\][^"]*"$')


def run_hidden(tmp_path: Path, hidden: str, commands: list[list[str]]) -> list[dict]:
    env = {"PYTHONPATH": str(SRC), "PATH": "/usr/bin:/bin", "COLUMNS": "80"}
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT, hidden, json.dumps(commands)],
        capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


COMMANDS = [
    (["node", "--duration", "0.1"], "node", "cyclonedds"),
    (["plant", "--duration", "0.1"], "plant", "cyclonedds"),
    (["evaluate", "some.mcap"], "evaluate", "rosbags"),
    (["simulate", "--set", "sim.duration=1", "--bag", "b"], "simulate --bag", "rosbags"),
    (["reproduce", "--out", "r", "--bag", "b"], "reproduce --bag", "rosbags"),
]


def test_every_command_without_the_ros2_extra_says_so_in_one_line(tmp_path):
    hidden = ",".join(EXTRA_MODULES["ros2"])
    results = run_hidden(tmp_path, hidden, [argv for argv, _, _ in COMMANDS])
    for r, (_, command, module) in zip(results, COMMANDS, strict=True):
        lines = r["stderr"].splitlines()
        assert r["code"] == 2, r
        assert len(lines) == 1 and "Traceback" not in r["stderr"], r
        assert lines[0].startswith(f"aeroguide: error: `aeroguide {command}` needs the optional "
                                   f"ros2 extra ({module} is not installed)"), lines  # fmt: skip
        assert HINT.search(lines[0]), lines[0]
        assert r["stdout"] == ""
    # checked before any work: nothing was written
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_an_unchecked_import_of_an_extra_still_ends_in_one_line(tmp_path):
    # cyclonedds itself imports; one of its submodules does not (a broken or partial install)
    (r,) = run_hidden(tmp_path, "cyclonedds.idl", [["node", "--duration", "0.1"]])
    assert r["code"] == 2, r
    (line,) = r["stderr"].splitlines()
    assert "`aeroguide node` needs the optional ros2 extra (cyclonedds is not installed)" in line
    assert HINT.search(line), line


@pytest.mark.parametrize(
    ("direct_url", "cwd", "expected"),
    [
        (None, "/tmp", 'pip install "aeroguide[ros2]"'),
        ({"url": "file:///src/ag", "dir_info": {"editable": True}}, "/src/ag",
         'pip install -e ".[ros2]"'),
        ({"url": "file:///src/ag", "dir_info": {"editable": True}}, "/tmp",
         'pip install -e "/src/ag[ros2]"'),
        ({"url": "file:///src/ag", "dir_info": {}}, "/src/ag", 'pip install ".[ros2]"'),
        ({"url": "file:///my%20code/ag", "dir_info": {}}, "/tmp",
         'pip install "/my code/ag[ros2]"'),
        ({"url": "file:///src/it's$x", "dir_info": {}}, "/tmp",
         "pip install '/src/it'\"'\"'s$x[ros2]'"),
        ({"url": "file:///gone/aeroguide-0.1.0-py3-none-any.whl", "archive_info": {}}, "/tmp",
         'pip install "aeroguide[ros2]"'),
    ],
)  # fmt: skip
def test_install_command_fits_the_installation(direct_url, cwd, expected):
    assert install_command("ros2", direct_url, cwd=cwd) == expected


def test_install_command_of_an_existing_wheel_names_the_wheel(tmp_path):
    wheel = tmp_path / "aeroguide-0.1.0-py3-none-any.whl"
    wheel.write_bytes(b"")
    url = {"url": wheel.as_uri(), "archive_info": {}}
    assert install_command("ros2", url, cwd="/") == f'pip install "{wheel}[ros2]"'


def test_the_all_extra_and_the_module_table_match_pyproject():
    import tomllib

    pyproject = tomllib.loads((SRC.parent / "pyproject.toml").read_text())
    extras = pyproject["project"]["optional-dependencies"]
    assert extras["all"] == [f"aeroguide[{e}]" for e in EXTRA_MODULES]
    names = {re.split(r"[<>=\[; ]", r)[0].replace("-support", "").replace("-", "_")
             for r in extras["ros2"]}  # fmt: skip
    assert names == set(EXTRA_MODULES["ros2"])
    assert extra_of("rosbags.highlevel") == "ros2" and extra_of("scipy") is None
