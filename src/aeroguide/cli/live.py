"""Options and glue of the Foxglove live view (``simulate --live``, ``plant --foxglove``,
``node --foxglove``); the view itself is :mod:`aeroguide.io.foxglove`.

Everything is checked before any computation: the address (``HOST:PORT``, port 0 = any free
one) and that ``foxglove-sdk`` is installed (the ``viz`` extra), else one line and exit 2.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from typing import Annotated, Any

import typer

from aeroguide.cli.common import fail

__all__ = [
    "FoxgloveAddressOpt",
    "FoxgloveOpt",
    "LiveOpt",
    "SpeedOpt",
    "live_player",
    "open_view",
]

LiveOpt = Annotated[
    bool,
    typer.Option(
        "--live",
        help="After the run, play it back in real time (x --speed) to a Foxglove live view "
        "(a local WebSocket server, see --foxglove-address; needs the viz extra).",
    ),
]
FoxgloveOpt = Annotated[
    bool,
    typer.Option(
        "--foxglove",
        help="Publish a Foxglove live view (3-D scene, signals, diagnostics) while running "
        "(see --foxglove-address; needs the viz extra).",
    ),
]
SpeedOpt = Annotated[
    float,
    typer.Option(
        "--speed", metavar="FACTOR", help="Playback speed of --live (2 = twice real time)."
    ),
]
FoxgloveAddressOpt = Annotated[
    str,
    typer.Option(
        "--foxglove-address",
        metavar="HOST:PORT",
        help="Where the Foxglove WebSocket server listens (port 0: any free port).",
    ),
]


def _check(address: str) -> tuple[str, int]:
    if importlib.util.find_spec("foxglove") is None:
        fail(["aeroguide: error: the live view needs foxglove-sdk: pip install 'aeroguide[viz]'"])
    from aeroguide.io.foxglove.live import parse_address

    try:
        return parse_address(address)
    except ValueError as exc:
        fail([f"aeroguide: error: --foxglove-address: {exc}"])


def open_view(address: str, l_c: float = 1.5) -> Any:
    """Start a :class:`~aeroguide.io.foxglove.live.LiveView` at ``address`` and say where
    (stderr), or exit 2 with one line."""
    host, port = _check(address)
    from aeroguide.io.foxglove.live import LiveView

    try:
        view = LiveView(host, port, l_c=l_c)
    except Exception as exc:  # the SDK raises its own error types (address in use, ...)
        fail([f"aeroguide: error: cannot start the Foxglove server on {host}:{port}: {exc}"])
    typer.echo(
        f"aeroguide: Foxglove live view on {view.url} (Foxglove app: Open connection → "
        "Foxglove WebSocket; layout docs/foxglove/aeroguide.json)",
        err=True,
    )
    return view


def live_player(live: bool, speed: float, address: str) -> Callable[[Any], None] | None:
    """For ``simulate --live``: check the options now, return ``play(result)`` (or ``None``
    without ``--live``) that serves the view, plays the run and stops the server."""
    if not live:
        return None
    if not speed > 0:
        fail([f"aeroguide: error: --speed = {speed:g}: must be > 0"])
    _check(address)

    def play_result(result: Any) -> None:
        from aeroguide.io.foxglove.live import play

        view = open_view(address, l_c=result.scenario.cable.l_c)
        run_s = float(result.t[-1])
        typer.echo(f"aeroguide: playing {run_s:g} s of run at {speed:g}x real time", err=True)
        try:
            n = play(result, view, speed=speed)
        except KeyboardInterrupt:
            n = -1
        finally:
            view.close()
        typer.echo(f"aeroguide: live view done ({n} frames)" if n >= 0 else "stopped", err=True)

    return play_result
