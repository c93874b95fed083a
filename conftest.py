"""Root pytest configuration: hypothesis profiles; skip the doctests of optional extras that
are not installed.

Hypothesis profiles (``HYPOTHESIS_PROFILE``, see docs/fuzzing.md): ``ci`` (default) runs a
bounded, derandomized number of examples so that every run explores the same cases; ``long``
runs many more, from a fresh random seed each time, for a fuzzing session.
"""

import importlib.util
import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci",
    max_examples=60,
    deadline=None,
    derandomize=True,
    database=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "long",
    max_examples=3000,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def _missing(module: str) -> bool:
    return importlib.util.find_spec(module) is None


collect_ignore_glob = []
if _missing("rosbags"):
    collect_ignore_glob += [
        "src/aeroguide/io/ros2/*",
        "src/aeroguide/experiments/realtime.py",
        "src/aeroguide/experiments/plant_loop.py",
        "src/aeroguide/experiments/node_loop.py",
        "src/aeroguide/cli/ros2.py",
        "src/aeroguide/cli/bag.py",
    ]
if _missing("cyclonedds"):
    collect_ignore_glob += [
        "src/aeroguide/io/ros2/dds*.py",
        "src/aeroguide/experiments/realtime.py",
        "src/aeroguide/experiments/plant_loop.py",
        "src/aeroguide/experiments/node_loop.py",
    ]
if _missing("foxglove"):
    collect_ignore_glob += ["src/aeroguide/io/foxglove/*", "src/aeroguide/cli/live.py"]
