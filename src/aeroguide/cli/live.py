"""Options and glue of the Foxglove live view (``simulate --live``, ``plant --foxglove``,
``node --foxglove``); the view itself is :mod:`aeroguide.io.foxglove`.

Everything is checked before any computation: the address (``HOST:PORT``, port 0 = any free
one) and that ``foxglove-sdk`` is installed (the ``viz`` extra), else one line and exit 2.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Annotated, Any

import typer

from aeroguide.cli.common import fail
from aeroguide.cli.extras import require_extra

__all__ = [
    "DEFAULT_FOXGLOVE",
    "FoxgloveAddressOpt",
    "FoxgloveOpt",
    "LiveOpt",
    "SpeedOpt",
    "add_foxglove_channels",
    "closing_view",
    "live_player",
    "node_publisher",
    "open_view",
    "plant_publisher",
]

DEFAULT_FOXGLOVE = "127.0.0.1:8765"
"""Default ``--foxglove-address``."""

MAX_RATE = 30.0
"""Scene and signal updates per second of wall time sent by ``plant`` and ``node``."""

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


def _check(address: str, command: str) -> tuple[str, int]:
    require_extra(command, "viz", "foxglove")
    from aeroguide.io.foxglove.live import parse_address

    try:
        return parse_address(address)
    except ValueError as exc:
        fail([f"aeroguide: error: --foxglove-address: {exc}"])


def open_view(address: str, l_c: float = 1.5, command: str = "simulate --live") -> Any:
    """Start a :class:`~aeroguide.io.foxglove.live.LiveView` at ``address`` and say where
    (stderr), or exit 2 with one line."""
    host, port = _check(address, command)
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


@contextmanager
def closing_view(view: Any) -> Iterator[Any]:
    """Close ``view`` (if any) when the block ends."""
    try:
        yield view
    finally:
        if view is not None:
            view.close()


def live_player(live: bool, speed: float, address: str) -> Callable[[Any], None] | None:
    """For ``simulate --live``: check the options now, return ``play(result)`` (or ``None``
    without ``--live``) that serves the view, plays the run and stops the server."""
    if not live:
        return None
    if not speed > 0:
        fail([f"aeroguide: error: --speed = {speed:g}: must be > 0"])
    _check(address, "simulate --live")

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


def _throttle(rate: float) -> Callable[[], bool]:
    """A gate that opens at most ``rate`` times per second of wall time."""
    import time

    last = [-math.inf]

    def due() -> bool:
        now = time.monotonic()
        if now - last[0] < 1.0 / rate:
            return False
        last[0] = now
        return True

    return due


def plant_publisher(view: Any, scenario: Any) -> Callable[[Any], None]:
    """``on_pose`` of :func:`~aeroguide.ros2.plant_loop.run_plant`: the plant's true
    state to ``view`` at :data:`MAX_RATE` (γ is the node's: not shown; no current goal)."""
    import numpy as np

    from aeroguide.io.foxglove.scene import Frame

    goals = np.asarray(scenario.reference.goals, float)
    b_a = float(scenario.robot.B_A[0, 0])
    due = _throttle(MAX_RATE)
    nan3 = np.full(3, np.nan)

    def on_pose(s: Any) -> None:
        if due():
            view.publish(Frame(
                t=s.t, p_h=s.p_h, p_r=s.p_r, v_h=s.v_h, f_c=s.f_c, gamma=nan3,
                tension=float(np.linalg.norm(s.f_c)), goals=goals, goal_index=-1, v_r=s.v_r,
                b_a=b_a,
            ))  # fmt: skip

    return on_pose


def node_publisher(view: Any, scenario: Any) -> Callable[[Any, Any, dict], None]:
    """``on_tick`` of :func:`~aeroguide.ros2.node_loop.run_node`: what the node sees
    (the newest handle pose, odometry and wrench; its γ, velocity estimate and state) to
    ``view`` at :data:`MAX_RATE`, and its diagnostics once a second. The velocity arrow is the
    node's estimate (the node has no true v_H)."""
    import numpy as np

    from aeroguide.io.foxglove.scene import Frame

    goals = np.asarray(scenario.reference.goals, float)
    b_a = float(scenario.robot.B_A[0, 0])
    due, diag_due = _throttle(MAX_RATE), _throttle(1.0)

    def on_tick(sp: Any, node: Any, latest: dict) -> None:
        if diag_due():
            view.diagnostics({"t": float(sp.t), **node.diagnostics.to_dict()})
        if not due() or not {"p_h", "p_r", "force"} <= set(latest):
            return
        f_c = -np.asarray(latest["force"], float)  # the wrench is the cable's pull on the robot
        view.publish(Frame(
            t=float(sp.t), p_h=latest["p_h"], p_r=latest["p_r"], v_h=sp.v_h_estimate,
            f_c=f_c, gamma=sp.gamma, tension=float(np.linalg.norm(f_c)), goals=goals,
            goal_index=int(sp.goal_index), v_r=latest["v_r"], b_a=b_a,
            v_h_est=sp.v_h_estimate, node_state=str(sp.state),
        ))  # fmt: skip

    return on_tick


def add_foxglove_channels(result: Any, bag_dir: Any) -> None:
    """With ``foxglove-sdk`` installed, write the live view's channels of ``result`` into the
    bag directory as ``foxglove.mcap`` (:mod:`aeroguide.io.foxglove.record`); without it,
    nothing (the bag is complete without them)."""
    if importlib.util.find_spec("foxglove") is None:
        return
    from pathlib import Path

    from aeroguide.io.foxglove.record import FILE_NAME, write_foxglove_mcap

    write_foxglove_mcap(result, Path(bag_dir) / FILE_NAME)
