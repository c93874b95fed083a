"""Foxglove live view and Foxglove channels (needs the ``viz`` extra: ``foxglove-sdk``).

- :mod:`~aeroguide.io.foxglove.scene`: :class:`Frame`, the 3-D scene and the scalar signals;
- :mod:`~aeroguide.io.foxglove.live`: :class:`LiveView` (WebSocket server and/or MCAP file)
  and :func:`play` (a finished run in real time × a factor);
- :mod:`~aeroguide.io.foxglove.layout`: the layout ``docs/foxglove/aeroguide.json``.

The layout ``docs/foxglove/aeroguide.json`` opens all of it in the Foxglove app.
"""

from aeroguide.io.foxglove.live import (
    DEFAULT_ADDRESS,
    TOPICS,
    LiveView,
    frame_at,
    parse_address,
    play,
)
from aeroguide.io.foxglove.scene import Frame, scene_entities, signals

__all__ = [
    "DEFAULT_ADDRESS",
    "TOPICS",
    "Frame",
    "LiveView",
    "frame_at",
    "parse_address",
    "play",
    "scene_entities",
    "signals",
]
