"""Root pytest configuration: skip the doctests of optional extras that are not installed."""

import importlib.util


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
