"""Root pytest configuration: skip the doctests of optional extras that are not installed."""

import importlib.util

collect_ignore_glob = [] if importlib.util.find_spec("rosbags") else ["src/aeroguide/io/ros2/*"]
