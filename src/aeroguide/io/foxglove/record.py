"""The live view's channels of a finished run in an MCAP file (Foxglove schemas), stamped like
the run's ROS 2 bag, so a recorded run looks like a live one: ``simulate --bag DIR`` writes it
as ``DIR/foxglove.mcap`` beside the bag's own MCAP file (open both in the Foxglove app, with the
layout ``docs/foxglove/aeroguide.json``).

Examples
--------
>>> import tempfile, pathlib
>>> from aeroguide import Scenario, simulate
>>> res = simulate(Scenario().with_updates({"sim.duration": 1.0}))
>>> path = write_foxglove_mcap(res, pathlib.Path(tempfile.mkdtemp()) / "foxglove.mcap")
>>> path.stat().st_size > 0
True
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from aeroguide.io.foxglove.live import LiveView, frame_at
from aeroguide.io.outdir import umask

__all__ = ["FILE_NAME", "write_foxglove_mcap"]

FILE_NAME = "foxglove.mcap"
"""Name of the Foxglove channels' file inside a bag directory."""


def write_foxglove_mcap(
    result: Any, path: str | os.PathLike[str], rate: float = 30.0, start_ns: int = 0
) -> Path:
    """Write the scene and the signals of ``result`` at ``rate`` [Hz] of run time to a new MCAP
    file ``path`` (atomically: a temporary file in the same folder, renamed at the end).

    Log times are ``start_ns + t`` [ns], as :func:`aeroguide.ros2.write_bag` stamps the
    bag's messages. An existing ``path`` is refused (:class:`FileExistsError`).
    """
    if not rate > 0:
        raise ValueError(f"rate = {rate}: must be > 0 Hz")
    path = Path(path)
    if path.exists():
        raise FileExistsError(f"{path} exists")
    t = result.t
    n = max(2, int(np.floor(t[-1] * rate)) + 1)
    ks = np.unique(np.minimum(np.searchsorted(t, np.arange(n) / rate), t.size - 1))
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    os.unlink(tmp)  # the SDK creates the file itself
    try:
        with LiveView(port=None, mcap=tmp, l_c=result.scenario.cable.l_c) as view:
            for k in ks.tolist():
                view.publish(frame_at(result, k), log_time=start_ns + round(float(t[k]) * 1e9))
        os.chmod(tmp, 0o666 & ~umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
