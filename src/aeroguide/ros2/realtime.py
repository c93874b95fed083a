"""What the real-time processes behind ``aeroguide plant``
(:mod:`aeroguide.ros2.plant_loop`) and ``aeroguide node``
(:mod:`aeroguide.ros2.node_loop`) share: the time base, timing summaries and the
garbage-collector set-up (frames: :mod:`aeroguide.ros2.frames`).

Both run on the wall clock of this machine. Every message is stamped with the time its
content refers to (``header.stamp``, Unix epoch nanoseconds, as ROS 2 time), and both sides
convert stamps to seconds since their own start, so plant and node share one time base when
they run on one machine (or on machines with synchronised clocks).
"""

from __future__ import annotations

import gc

__all__ = ["NS", "Samples", "never", "quiet_gc"]

NS = 1_000_000_000


class Samples:
    """Durations [s] of a run, summarised in milliseconds over the most recent ``capacity``."""

    def __init__(self, capacity: int = 1 << 17) -> None:
        from aeroguide.runtime.diagnostics import TimingBuffer

        self._buf = TimingBuffer(capacity)
        self.add = self._buf.add

    def summary(self) -> dict[str, float | int | None]:
        """``count``, ``p50``, ``p99``, ``max`` in ms (None without samples)."""
        s = self._buf.stats()
        if s.count == 0:
            return {"count": 0, "p50": None, "p99": None, "max": None}
        return {"count": s.count, "p50": s.median * 1e3, "p99": s.p99 * 1e3, "max": s.max * 1e3}


def never() -> bool:
    return False


def quiet_gc() -> None:
    """Move everything allocated so far out of the collector's view (``gc.freeze``).

    The loops allocate only short-lived, acyclic messages; without this a full collection
    walks every object of numpy, numba and pydantic and stalls the loop for tens of ms.
    """
    gc.collect()
    gc.freeze()
