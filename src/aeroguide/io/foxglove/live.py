"""A Foxglove live view: a local WebSocket server (and optionally an MCAP file) fed with
:class:`~aeroguide.io.foxglove.scene.Frame` s.

Channels (:data:`TOPICS`): ``/aeroguide/scene`` (``foxglove.SceneUpdate``, protobuf),
``/aeroguide/signals`` (JSON, :data:`~aeroguide.io.foxglove.scene.SIGNAL_SCHEMA`) and
``/aeroguide/diagnostics`` (JSON, whatever the node reports). Open
``docs/foxglove/aeroguide.json`` in the Foxglove app (Layout → Import) and connect to
``ws://127.0.0.1:8765`` (Open connection → Foxglove WebSocket).

The server listens on loopback unless told otherwise; it uses its own
:class:`foxglove.Context`, so several views (or tests) do not share channels.

Examples
--------
>>> from aeroguide import Scenario, simulate
>>> res = simulate(Scenario().with_updates({"sim.duration": 1.0}))
>>> with LiveView(port=0) as view:
...     played = play(res, view, speed=1000.0)
>>> played > 0
True
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from aeroguide.io.foxglove.scene import SIGNAL_SCHEMA, Frame, scene_entities, signals

__all__ = ["DEFAULT_ADDRESS", "TOPICS", "LiveView", "frame_at", "parse_address", "play"]

DEFAULT_ADDRESS = "127.0.0.1:8765"
TOPICS = {
    "scene": "/aeroguide/scene",
    "signals": "/aeroguide/signals",
    "diagnostics": "/aeroguide/diagnostics",
}
"""Channel topics of the live view and of the Foxglove channels in bags."""


def parse_address(text: str) -> tuple[str, int]:
    """``HOST:PORT`` (or ``PORT``, or ``HOST``) → ``(host, port)``; port 0 means any free one.

    Examples
    --------
    >>> parse_address("127.0.0.1:9000"), parse_address("0"), parse_address("localhost")
    (('127.0.0.1', 9000), ('127.0.0.1', 0), ('localhost', 8765))
    """
    host, port = DEFAULT_ADDRESS.split(":")
    text = text.strip()
    if ":" in text:
        host, port = text.rsplit(":", 1)
    elif text.isdigit():
        port = text
    elif text:
        host = text
    if not port.isdigit() or not 0 <= int(port) <= 65535 or not host:
        raise ValueError(f"Foxglove address {text!r}: must be HOST:PORT with a port 0-65535")
    return host, int(port)


class LiveView:
    """Publishes frames to a Foxglove WebSocket server and/or an MCAP file.

    Parameters
    ----------
    host, port : str, int
        Where the server listens (port 0: any free port, see :attr:`port`); ``port=None``
        starts no server (e.g. MCAP only).
    mcap : path, optional
        Also write every message to this MCAP file (Foxglove schemas).
    l_c : float
        Cable rest length [m], for the slack sag.
    trail : int
        Handle positions kept for the trail.
    """

    def __init__(self, host: str = "127.0.0.1", port: int | None = 8765, *, mcap: Any = None,
                 l_c: float = 1.5, trail: int = 300):  # fmt: skip
        import foxglove
        from foxglove.channels import SceneUpdateChannel

        self.l_c = l_c
        self._trail: list[np.ndarray] = []
        self._trail_len = trail
        self._ctx = foxglove.Context()
        self._server = (
            foxglove.start_server(name="aeroguide", host=host, port=port, context=self._ctx)
            if port is not None else None
        )  # fmt: skip
        self._mcap = foxglove.open_mcap(str(mcap), context=self._ctx) if mcap else None
        self._scene = SceneUpdateChannel(TOPICS["scene"], context=self._ctx)
        self._signals = foxglove.Channel(TOPICS["signals"], schema=SIGNAL_SCHEMA,
                                         context=self._ctx)  # fmt: skip
        self._diag = foxglove.Channel(TOPICS["diagnostics"], schema={"type": "object"},
                                      context=self._ctx)  # fmt: skip
        self.host = host

    @property
    def port(self) -> int | None:
        """The port the server listens on (``None`` without a server)."""
        return None if self._server is None else int(self._server.port)

    @property
    def url(self) -> str | None:
        """``ws://HOST:PORT`` of the server."""
        return None if self._server is None else f"ws://{self.host}:{self.port}"

    def publish(self, frame: Frame, log_time: int | None = None) -> None:
        """Send the scene and the signals of ``frame`` (``log_time`` in ns; default: now)."""
        from foxglove.messages import SceneUpdate

        self._trail.append(np.asarray(frame.p_h, float))
        del self._trail[: -self._trail_len]
        if len(frame.trail) == 0 and len(self._trail) >= 2:
            from dataclasses import replace

            frame = replace(frame, trail=np.array(self._trail))
        self._scene.log(SceneUpdate(entities=scene_entities(frame, self.l_c)), log_time=log_time)
        self._signals.log(signals(frame), log_time=log_time)

    def diagnostics(self, values: dict[str, Any], log_time: int | None = None) -> None:
        """Send a JSON object of node diagnostics."""
        self._diag.log(values, log_time=log_time)

    def close(self) -> None:
        """Stop the server and finish the MCAP file."""
        if self._mcap is not None:
            self._mcap.close()
            self._mcap = None
        if self._server is not None:
            self._server.stop()
            self._server = None

    def __enter__(self) -> LiveView:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def frame_at(result: Any, k: int) -> Frame:
    """Sample ``k`` of a :class:`~aeroguide.sim.result.SimResult` (or a realistic result)."""
    s = result.scenario
    p_r = result.p_v if hasattr(result, "p_v") else result.p_r
    v_r = result.v_v if hasattr(result, "v_v") else result.v_r
    v_est = result.v_h_est[k] if hasattr(result, "v_h_est") else result.v_h[k]
    return Frame(
        t=float(result.t[k]), p_h=result.p_h[k], p_r=p_r[k], v_h=result.v_h[k],
        f_c=result.f_c[k], gamma=result.gamma[k], tension=float(result.tension[k]),
        goals=np.asarray(s.reference.goals, float), goal_index=int(result.goal_index[k]),
        v_r=v_r[k], b_a=float(s.robot.B_A[0, 0]), v_h_est=v_est,
    )  # fmt: skip


def play(
    result: Any,
    view: LiveView,
    speed: float = 1.0,
    rate: float = 30.0,
    sleep: Callable[[float], None] = time.sleep,
) -> int:
    """Play a finished run to ``view`` in real time × ``speed``, ``rate`` frames per second of
    wall time; return the number of frames sent. Messages carry the wall-clock log time, and
    the signals the run's time ``t``."""
    if not speed > 0 or not rate > 0:
        raise ValueError(f"speed = {speed} and rate = {rate} must be > 0")
    t = result.t
    start = time.monotonic()
    n = 0
    while True:
        t_run = (time.monotonic() - start) * speed
        k = min(int(np.searchsorted(t, t_run)), t.size - 1)
        view.publish(frame_at(result, k))
        n += 1
        if k == t.size - 1:
            return n
        sleep(max(0.0, start + (n / rate) - time.monotonic()))
