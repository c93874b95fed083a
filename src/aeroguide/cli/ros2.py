"""ROS 2 commands of the CLI: ``aeroguide plant | node`` (live DDS), and shared helpers.

Registered on :data:`aeroguide.cli.app` by :func:`register`, with ``aeroguide evaluate`` and the
``simulate --bag`` helpers of :mod:`aeroguide.cli.bag`. They need the ``ros2`` extra
(``cyclonedds`` for ``plant``/``node``, ``rosbags`` for bags); a missing one is reported with
exit status 2, like every bad input (a message on stderr, no traceback).

Network: ``plant`` and ``node`` join DDS domain ``--domain`` (default ``$ROS_DOMAIN_ID`` or
0) with Cyclone's configuration from ``CYCLONEDDS_URI`` — by default that is multicast
discovery on the network, as a ROS 2 robot expects. ``--loopback`` instead keeps every packet
on this machine (:func:`aeroguide.ros2.dds.loopback_config`).
"""

from __future__ import annotations

import math
import os
import re
import signal
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Annotated, Any

import typer

from aeroguide.cli.common import (
    METRIC_INFO,
    console,
    emit_json,
    fail,
    fmt,
    json_safe,
    load,
    version,
)
from aeroguide.cli.live import (
    DEFAULT_FOXGLOVE,
    FoxgloveAddressOpt,
    FoxgloveOpt,
    closing_view,
    node_publisher,
    open_view,
    plant_publisher,
)
from aeroguide.cli.options import JsonOpt, ScenarioArg, SetOpt
from aeroguide.metrics_table import STEADY, help_text

__all__ = ["node", "plant", "register"]

TopicsOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--topics",
        metavar="ROLE=NAME",
        help="Topic name or frame id of a role, repeatable or comma-separated, e.g. "
        "--topics wrench=/ft/wrench --topics handle_pose=/vicon/handle; an unknown role "
        "lists the valid ones.",
        show_default=False,
    ),
]
DomainOpt = Annotated[
    int | None,
    typer.Option(
        "--domain",
        help="DDS domain id (ROS_DOMAIN_ID), 0..232; default $ROS_DOMAIN_ID or 0.",
        show_default=False,
    ),
]
LoopbackOpt = Annotated[
    bool,
    typer.Option(
        "--loopback", help="Keep all DDS traffic on 127.0.0.1 (no multicast, no network)."
    ),
]


def _faults(exc: Any, model: Any = None) -> list[str]:
    """``field: value=…: rule`` for each fault of a pydantic ValidationError of ``model``."""
    from aeroguide.io.validation_errors import format_validation_error

    return format_validation_error(exc, model)


def _topics(items: list[str] | None):
    from pydantic import ValidationError

    from aeroguide.ros2.topics import TopicMap, parse_topic_overrides

    try:
        return parse_topic_overrides(items or [])
    except ValidationError as exc:
        fail([f"aeroguide: error: --topics: {f}" for f in _faults(exc, TopicMap)])
    except ValueError as exc:
        fail([f"aeroguide: error: {exc}"])


def _need(module: str, command: str) -> None:
    """Exit 2 with one line unless ``module`` of the ros2 extra imports (see cli.extras)."""
    from aeroguide.cli.extras import require_extra

    require_extra(command, "ros2", module)


def _positive(name: str, value: float | None) -> None:
    if value is not None and not (math.isfinite(value) and value > 0):
        fail([f"aeroguide: error: {name} = {value}: must be a finite number > 0"])


def _rpy_quaternion(text: str) -> tuple[float, float, float, float]:
    """``R,P,Y`` in degrees (fixed x, y, z axes) as a quaternion ``(x, y, z, w)``."""
    try:
        rpy = [float(v) for v in text.split(",")]
    except ValueError:
        rpy = []
    if len(rpy) != 3 or not all(map(math.isfinite, rpy)):
        fail([f"aeroguide: error: --sensor-rpy {text!r}: expected three finite angles R,P,Y [deg]"])
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_euler("xyz", rpy, degrees=True).as_quat().tolist()
    return (x, y, z, w)


@contextmanager
def _bus(domain: int | None, loopback: bool) -> Iterator[Any]:
    from aeroguide.ros2.dds import MAX_DOMAIN_ID, DdsBus, loopback_config

    if domain is None:
        raw = os.environ.get("ROS_DOMAIN_ID", "0") or "0"
        if not raw.isdigit():
            fail([f"aeroguide: error: ROS_DOMAIN_ID = {raw!r}: must be an integer 0..232"])
        domain = int(raw)
    if not 0 <= domain <= MAX_DOMAIN_ID:
        fail([f"aeroguide: error: --domain {domain}: must be in 0..{MAX_DOMAIN_ID}"])
    try:
        bus = DdsBus(domain, loopback_config(domain) if loopback else None)
    except Exception:  # the DDS library's own errors (a bad CYCLONEDDS_URI, ...)
        uri = os.environ.get("CYCLONEDDS_URI")
        why = (
            f"Cyclone DDS rejected its configuration CYCLONEDDS_URI={uri!r} (its own "
            "messages, if any, are above)"
            if uri and not loopback
            else "Cyclone DDS could not start on this machine's network interfaces"
            + ("" if loopback else "; --loopback keeps it on 127.0.0.1")
        )
        fail([f"aeroguide: error: cannot join DDS domain {domain}: {why}"])
    try:
        yield bus
    finally:
        bus.close()


@contextmanager
def _interruptible() -> Iterator[list[bool]]:
    """A flag set by SIGINT/SIGTERM, so that a run ends with its report."""
    flag = [False]

    def handler(signum, frame):
        flag[0] = True

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield flag
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _emit(payload: dict[str, Any]) -> None:
    emit_json(json_safe(payload))


# ------------------------------------------------------------------------------ plant


def _plant_scenario(path, sets):
    """The scenario and its walking subject: the ``[realism.subject]`` section (``--set
    realism.subject.kind=reactive``), as ``simulate --realistic`` reads it; None: passive."""
    from aeroguide.cli.realistic import load_realistic
    from aeroguide.realism import Realism

    loaded = load_realistic(path, sets, realistic=False)
    if loaded.realism is None:
        return loaded.scenario, None
    if loaded.realism.realism() != Realism():
        typer.echo(
            "aeroguide: note: plant uses only [realism.subject]; its sensors are "
            "--wrench-rate/--pose-rate and its robot --tracking",
            err=True,
        )
    return loaded.scenario, loaded.realism.subject.build(loaded.scenario)


def plant(
    scenario_file: ScenarioArg = None,
    set_: SetOpt = None,
    duration: Annotated[
        float | None,
        typer.Option(help="Real time to run (s); default sim.duration.", show_default=False),
    ] = None,
    topics: TopicsOpt = None,
    domain: DomainOpt = None,
    loopback: LoopbackOpt = False,
    wrench_rate: Annotated[float, typer.Option(help="Force sensor rate (Hz).")] = 800.0,
    pose_rate: Annotated[
        float, typer.Option(help="Handle pose, odometry and ground-truth rate (Hz).")
    ] = 100.0,
    tracking: Annotated[
        str, typer.Option(help="Robot on set-points: 'extrapolate' (p + v τ + a τ²/2) or 'hold'.")
    ] = "extrapolate",
    setpoint_timeout: Annotated[
        float, typer.Option(help="The robot stops after this long without set-points (s).")
    ] = 0.1,
    window: Annotated[
        float | None,
        typer.Option(help="Metrics window (s); default sim.metrics_window, else half the run."),
    ] = None,
    wait_for_setpoint: Annotated[
        float | None,
        typer.Option(
            metavar="S",
            help="Hold the initial state until the first set-point (at most S s), then start "
            "the clock; default: start at once.",
            show_default=False,
        ),
    ] = None,
    sensor_rpy: Annotated[
        str,
        typer.Option(
            metavar="R,P,Y",
            help="Force sensor orientation in the body: roll, pitch, yaw \\[deg] about fixed x, "
            "y, z (REP 103), on /tf_static; the wrench is in the sensor's axes.",
        ),
    ] = "0,0,0",
    json_out: JsonOpt = False,
    foxglove: FoxgloveOpt = False,
    foxglove_address: FoxgloveAddressOpt = DEFAULT_FOXGLOVE,
) -> None:
    """Run the simulated system in real time: publish sensors, follow received set-points.

    Publishes the wrench (the cable's force on the robot, -f_c) at --wrench-rate, the handle
    pose, the robot odometry and the ground truth at --pose-rate, integrates the human and
    the cable with the model, and moves the robot along the set-points it receives.
    Without set-points the robot holds. The human is the scenario's \\[realism.subject], as
    in `simulate --realistic` (e.g. --set realism.subject.kind=reactive: speed keeping, gait,
    reactions); default the scenario's \\[human]. At the end it prints
    the steady-state metrics over the final window (the names of `aeroguide simulate`).
    """

    _need("cyclonedds", "plant")
    scenario, subject = _plant_scenario(scenario_file, set_)
    tm = _topics(topics)
    for name, v in (
        ("--duration", duration),
        ("--window", window),
        ("--wait-for-setpoint", wait_for_setpoint),
    ):
        _positive(name, v)
    sensor_rotation = _rpy_quaternion(sensor_rpy)
    t_run = scenario.sim.duration if duration is None else duration
    from aeroguide.sim.plant import SimulatedPlant

    try:  # check the options before joining the network
        SimulatedPlant(
            scenario,
            wrench_rate=wrench_rate,
            pose_rate=pose_rate,
            setpoint_timeout=setpoint_timeout,
            tracking=tracking,  # type: ignore[arg-type]
            subject=subject,
        )
    except ValueError as exc:  # name the options, not the constructor's parameters
        names = r"\b(wrench_rate|pose_rate|setpoint_timeout|tracking)\b"
        msg = re.sub(names, lambda m: "--" + m[1].replace("_", "-"), str(exc))
        fail([f"aeroguide: error: {msg}"])
    from aeroguide.ros2.plant_loop import run_plant

    view = open_view(foxglove_address, scenario.cable.l_c, "plant --foxglove") if foxglove else None
    with _bus(domain, loopback) as bus, _interruptible() as stop, closing_view(view):
        try:
            report = run_plant(
                scenario, bus, tm, duration=t_run, wrench_rate=wrench_rate,
                pose_rate=pose_rate, setpoint_timeout=setpoint_timeout, tracking=tracking,
                window=window, wait_for_setpoint=wait_for_setpoint,
                sensor_rotation=sensor_rotation, stop=lambda: stop[0],
                on_pose=plant_publisher(view, scenario) if view else None, subject=subject,
            )  # fmt: skip
        except TimeoutError as exc:
            fail([f"aeroguide: error: {exc}"], code=1)
    payload = {"aeroguide_version": version(), **report.to_dict()}
    if json_out:
        _emit(payload)
        return

    con = console()
    con.print(
        f"plant ran {report.duration:.3f} s ({report.ticks} ticks, {report.late_ticks} late, "
        f"max lag {report.max_lag_ms:.2f} ms); set-points: {report.setpoints_accepted} "
        f"accepted, {report.setpoints_rejected} rejected; first at "
        f"{fmt(report.first_setpoint_t, 's') if report.first_setpoint_t is not None else '—'}"
    )
    con.print(f"metrics over the final {report.window:g} s:")
    for k, v in report.metrics.items():
        unit, meaning = METRIC_INFO.get(k, ("", ""))
        con.print(f"  {k:24s} {fmt(v, unit):>12s}  {meaning}")


# ------------------------------------------------------------------------------- node


def node(
    scenario_file: ScenarioArg = None,
    set_: SetOpt = None,
    duration: Annotated[
        float | None,
        typer.Option(help="Real time to run (s); default until Ctrl-C.", show_default=False),
    ] = None,
    topics: TopicsOpt = None,
    domain: DomainOpt = None,
    loopback: LoopbackOpt = False,
    rate: Annotated[
        float | None,
        typer.Option(
            help="Set-point rate (Hz); default 800, the force sensor's rate.", show_default=False
        ),
    ] = None,
    node_set: Annotated[
        list[str] | None,
        typer.Option(
            "--node-set",
            metavar="KEY=VALUE",
            help="Change a node setting by dotted path (TOML value), repeatable, e.g. "
            "--node-set timeouts.wrench=0.1; a wrong key gets the closest valid one.",
            show_default=False,
        ),
    ] = None,
    wrench_axes: Annotated[
        str,
        typer.Option(
            help="Wrench frame to world axes: 'auto' (world frames as is, else /tf_static and "
            "the odometry attitude), 'sensor' (/tf_static to the body, then the attitude), "
            "'body' (the attitude only), 'world' (as is)."
        ),
    ] = "auto",
    handle_velocity_topic: Annotated[
        str | None,
        typer.Option(
            metavar="TOPIC",
            help="TwistStamped topic of a measured handle velocity (world axes), read with "
            "--node-set estimator.method=measured; same as --topics handle_velocity=TOPIC.",
            show_default=False,
        ),
    ] = None,
    json_out: JsonOpt = False,
    foxglove: FoxgloveOpt = False,
    foxglove_address: FoxgloveAddressOpt = DEFAULT_FOXGLOVE,
) -> None:
    """Run the guidance controller on live ROS 2 topics.

    Subscribes to the wrench, the handle pose and the robot odometry; publishes at the node
    rate the set-point (trajectory_msgs/msg/MultiDOFJointTrajectory: one point with
    transform = p, velocity = v, acceleration = a), the velocity estimate (TwistStamped), γ
    and u_A (WrenchStamped), and with controller.adaptation the adaptation's report
    (DiagnosticArray: b̂_H, its sd, b_A, the tank, the gate) up to 100 Hz. Ctrl-C or
    --duration ends it with a report: latency (message in → set-point out, p50/p99), missed
    deadlines, message counts and the node's diagnostics.
    """
    _need("cyclonedds", "node")
    from aeroguide.io.settings import SettingsError, apply_overrides
    from aeroguide.ros2.frames import MODES
    from aeroguide.runtime import NodeConfig

    scenario = load(scenario_file, set_)
    tm = _topics(topics)
    _positive("--duration", duration)
    _positive("--rate", rate)
    if wrench_axes not in MODES:
        modes = ", ".join(MODES)
        fail([f"aeroguide: error: --wrench-axes {wrench_axes!r}: must be one of {modes}"])
    items = [*(node_set or []), *([f"rate_hz={rate!r}"] if rate is not None else [])]
    try:
        config = apply_overrides(NodeConfig(), items, "--node-set", "timeouts.wrench=0.1")
    except SettingsError as exc:
        fail(
            ["aeroguide: error: invalid node settings (--node-set, --rate):"]
            + [f"  {f}" for f in exc.errors]
        )
    if handle_velocity_topic is not None:  # an alias of --topics handle_velocity=TOPIC
        if config.estimator.method != "measured":
            fail(
                [
                    "aeroguide: error: --handle-velocity-topic is read only with --node-set "
                    "estimator.method=measured (the law's v_H is then that topic)"
                ]
            )
        try:  # the same name rules as --topics
            tm = tm.model_validate({**tm.model_dump(), "handle_velocity": handle_velocity_topic})
        except ValueError:
            fail(
                [
                    f"aeroguide: error: --handle-velocity-topic {handle_velocity_topic!r}: must "
                    "be an absolute ROS 2 name like '/a/b', distinct from the other topics"
                ]
            )
    from aeroguide.ros2.node_loop import run_node

    view = open_view(foxglove_address, scenario.cable.l_c, "node --foxglove") if foxglove else None
    with _bus(domain, loopback) as bus, _interruptible() as stop, closing_view(view):
        report = run_node(
            scenario, bus, tm, config, duration=duration, wrench_axes=wrench_axes,
            stop=lambda: stop[0],
            on_tick=node_publisher(view, scenario) if view else None,
        )  # fmt: skip
    payload = {"aeroguide_version": version(), **report.to_dict()}
    if json_out:
        _emit(payload)
        return

    con = console()
    d = report.to_dict()
    con.print(
        f"node ran {report.duration:.3f} s at {report.rate_hz:g} Hz: {report.ticks} ticks, "
        f"{report.setpoints_sent} set-points, {report.missed_deadlines} missed deadlines; "
        f"final state {report.diagnostics['state']}"
    )
    con.print("received: " + ", ".join(f"{k} {v}" for k, v in report.received.items()))
    dg = report.diagnostics
    con.print(
        f"own pauses: {dg['self_pauses']} bridged ({dg['self_pause_steps']} steps), longest "
        f"{1e3 * dg['self_pause_max_s']:.1f} ms, {dg['long_pauses']} beyond self_pause.max_pause"
    )
    if "adaptation" in report.published:
        con.print(f"adaptation: {report.published['adaptation']} reports on {tm.adaptation}")
    for note in report.wrench_frames.values():
        con.print(f"wrench frame: {note}")
    for name, s in d["latency_ms"].items():
        if s["count"]:
            con.print(
                f"  {name:20s} p50 {s['p50']:.3f} ms  p99 {s['p99']:.3f} ms  "
                f"max {s['max']:.3f} ms  (n = {s['count']})"
            )


def register(app: typer.Typer) -> None:
    """Add ``plant``, ``node`` and ``evaluate`` (:mod:`aeroguide.cli.bag`) to the app."""
    from aeroguide.cli.bag import evaluate

    app.command()(plant)
    app.command()(node)
    app.command(epilog=help_text((*STEADY, "stop_and_go_cycles")))(evaluate)
