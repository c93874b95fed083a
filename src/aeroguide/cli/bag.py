"""``aeroguide evaluate BAG`` and the bag of ``aeroguide simulate --bag``.

Default bag rates of ``simulate --bag`` (:func:`default_bag_rates`): the force topics and the
set-point (``wrench``, ``guidance_force``, ``admittance_input``, ``setpoint``,
``gt_cable_wrench``) at the recorded rate up to 1 kHz — the paper's sensor runs at 800 Hz,
which does not divide the simulator's default 1 kHz grid — and the motion-capture-like topics
(poses, odometry, velocity estimate, goal, ground truth, ``/tf``) at up to 100 Hz; each the
highest rate not above its target that divides the recorded rate ``1 / (sim.dt ·
sim.record_every)``. ``--bag-rate ROLE=HZ`` overrides one role. With ``sim.record_dt`` unset
the run records at the fastest of these rates (:func:`bag_recording`), not at the default
100 Hz of a trajectory.

Every bad input (a missing bag or topic, a topic of another type, an empty window, an
impossible rate) ends with exit status 2 and a message on stderr, never a traceback.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from aeroguide.cli.common import METRIC_INFO, console, fail, fmt, version
from aeroguide.cli.live import add_foxglove_channels
from aeroguide.cli.options import JsonOpt
from aeroguide.cli.outputs import WRITE_ERRORS, refuse
from aeroguide.cli.ros2 import TopicsOpt, _emit, _faults, _need, _topics

if TYPE_CHECKING:
    from aeroguide.params import Scenario
    from aeroguide.sim.result import SimResult

__all__ = ["default_bag_rates", "evaluate", "write_sim_bag"]

FAST_ROLES = ("wrench", "guidance_force", "admittance_input", "setpoint", "gt_cable_wrench")
FAST_RATE, SLOW_RATE = 1000.0, 100.0
"""Target rates [Hz] of :func:`default_bag_rates`: force topics, the others."""


def _pair(text: str, what: str) -> tuple[float, float]:
    parts = [p.strip() for p in text.split(",")]
    try:
        a, b = (float(p) for p in parts)
    except ValueError:
        fail([f"aeroguide: error: {what} {text!r}: expected two numbers 'A,B'"])
    return a, b


def evaluate(
    bag: Annotated[
        Path, typer.Argument(metavar="BAG", help="ROS 2 bag: a directory or an .mcap file.")
    ],
    topics: TopicsOpt = None,
    window: Annotated[
        str | None,
        typer.Option(
            metavar="W|A,B",
            help="Final window length (s), or 'A,B' (s) from the first stamp; default: the "
            "bag's aeroguide.metrics_window, else half the span.",
            show_default=False,
        ),
    ] = None,
    gamma_max: Annotated[
        float | None,
        typer.Option(
            help="Desired ‖γ_xy‖ (N) for a bag without the guidance_force topic; without "
            "--direction, γ is taken along the felt force (a norm error)."
        ),
    ] = None,
    direction: Annotated[
        str | None,
        typer.Option(metavar="X,Y", help="Direction of a constant γ_xy (with --gamma-max)."),
    ] = None,
    slack_tension: Annotated[
        float | None, typer.Option(help="Slack if tension ≤ this (N); default 0.1.")
    ] = None,
    speed_topic: Annotated[
        str | None, typer.Option(help="TwistStamped topic for v_H instead of the pose.")
    ] = None,
    speed_window: Annotated[
        float | None, typer.Option(help="Savitzky–Golay window of the speed (s); 0: central.")
    ] = None,
    stamps: Annotated[str, typer.Option(help="'header' stamps or bag 'log' times.")] = "header",
    wrench_axes: Annotated[
        str, typer.Option(help="'auto', 'world' or 'sensor' (rotate by odometry, tf_static).")
    ] = "auto",
    json_out: JsonOpt = False,
) -> None:
    """The paper's metrics from a ROS 2 bag with a wrench and a handle pose topic.

    Force error, human speed, slack fraction and stop-and-go cycles over a final window,
    with the field names of `aeroguide simulate` (aeroguide.ros2.evaluate). Works on bags
    of `aeroguide simulate --bag` and on bags recorded on a real robot: a role missing under
    its default name takes the only topic of its type (the output says which); with two
    candidates, name one with --topics ROLE=NAME. The force error needs the desired force
    (a guidance_force topic, or --gamma-max); the other metrics do not.
    """
    _need("rosbags", "evaluate")
    from pydantic import ValidationError

    from aeroguide.ros2 import BagError, EvalOptions, evaluate_bag
    from aeroguide.ros2.topic_choice import AmbiguousTopicError

    tm = _topics(topics)
    win: float | tuple[float, float] | None = None
    if window is not None:
        if "," in window:
            win = _pair(window, "--window")
        else:
            try:
                win = float(window)
            except ValueError:
                fail([f"aeroguide: error: --window {window!r}: expected a length W or 'A,B' [s]"])
    opts: dict[str, Any] = {"stamps": stamps, "wrench_axes": wrench_axes}
    if gamma_max is not None:
        opts["gamma_max"] = gamma_max
    if direction is not None:
        opts["direction"] = _pair(direction, "--direction")
    for key, v in (
        ("slack_tension", slack_tension),
        ("speed_topic", speed_topic),
        ("speed_window", speed_window),
    ):
        if v is not None:
            opts[key] = v
    try:
        options = EvalOptions(**opts)
    except ValidationError as exc:
        fail(["aeroguide: error: invalid options:"] + [f"  {f}" for f in _faults(exc)])
    if not bag.exists():
        fail([f"aeroguide: error: no bag at {bag}"])
    try:
        m = evaluate_bag(bag, tm, win, options)
    except AmbiguousTopicError as exc:
        fail([f"aeroguide: error: {exc.summary}", f"  choose one with --topics {exc.role}=NAME"])
    except (BagError, ValueError, KeyError) as exc:
        fail([f"aeroguide: error: {exc}"])
    except OSError as exc:
        fail([f"aeroguide: error: cannot read {bag}: {exc.strerror or exc}"])
    if json_out:
        _emit({"aeroguide_version": version(), **m.to_dict()})
        return

    con = console()
    con.print(f"bag {bag}: window [{m.window[0]:.6g}, {m.window[1]:.6g}] s, samples {m.n_samples}")
    for k, v in m.metrics.items():
        unit, meaning = METRIC_INFO.get(k, ("1", "stop-and-go cycles"))
        con.print(f"  {k:24s} {fmt(v, unit):>12s}  {meaning}")
    for k in m.unavailable:
        con.print(f"  {k:24s} {'—':>12s}  not computed: needs the desired force γ")
    if m.unavailable:
        con.print(
            "  (the bag has no guidance-force topic: give --gamma-max N with --direction X,Y"
            " for a constant γ, or --gamma-max alone for γ along the felt force)"
        )
    for role, c in m.topics.items():
        con.print(f"  topic {role}: {c['topic'] or 'none'} ({c['chosen']})")
    for k, v in m.sources.items():
        con.print(f"  {k}: {v}")
    con.print(adaptation_line(m.adaptation))


def adaptation_line(a: dict[str, Any]) -> str:
    """One line on the adaptation of b_A of an evaluated bag (``BagMetrics.adaptation``)."""
    if not a.get("messages"):
        return f"adaptation: {a.get('note', 'none')}"
    f = a["final"]
    return (
        f"adaptation ({a['method']}, {a['topic']}): final b̂_H {fmt(f['b_h_estimate'], 'kg/s')}"
        f" ± {fmt(f['b_h_sd'], 'kg/s')}, b_A {fmt(f['b_a'], 'kg/s')}; fallback "
        f"{a['fallback_s']:.3g} s of {a['guiding_s']:.3g} s guiding; tank min "
        f"{fmt(a['tank_min'], 'J')}"
    )


# ------------------------------------------------------------------------ simulate --bag


def default_bag_rates(result: SimResult) -> dict[str, float]:
    """Publishing rate of each role for ``simulate --bag`` (see the module notes).

    Examples
    --------
    >>> from aeroguide import Scenario, simulate
    >>> every_step = Scenario().with_updates({"sim.duration": 0.1, "sim.record_dt": 0.0})
    >>> r = default_bag_rates(simulate(every_step))
    >>> r["wrench"], r["handle_pose"], r["tf"]
    (1000.0, 100.0, 100.0)
    """
    from aeroguide.ros2.record import RATE_ROLES

    s = result.scenario.sim
    f_rec = 1.0 / (s.dt * s.record_every)

    def below(target: float) -> float:
        return f_rec / max(1, math.ceil(f_rec / target - 1e-9))

    return {r: below(FAST_RATE if r in FAST_ROLES else SLOW_RATE) for r in RATE_ROLES}


def bag_recording(scenario: Scenario, bag: Path | None, items: list[str] | None) -> Scenario:
    """The scenario ``simulate --bag`` runs: with ``sim.record_dt`` unset, it records at
    the fastest topic's rate (:data:`FAST_RATE`, or a faster ``--bag-rate``; every physics
    step at most), not at the default 100 Hz; otherwise ``scenario`` itself.

    Examples
    --------
    >>> from aeroguide import Scenario
    >>> bag_recording(Scenario(), Path("run_bag"), None).sim.record_dt
    0.001
    >>> bag_recording(Scenario(), None, None).sim.record_dt is None
    True
    """
    if bag is None or scenario.sim.record_dt is not None:
        return scenario
    fastest = max([FAST_RATE, *parse_bag_rates(items).values()])
    dt = scenario.sim.dt
    every = max(1, math.floor(1.0 / (fastest * dt) + 1e-9))
    return scenario.with_updates({"sim.record_dt": every * dt})


def parse_bag_rates(items: list[str] | None) -> dict[str, float]:
    """``--bag-rate ROLE=HZ`` options as ``{role: Hz}``; exit 2 on a malformed one."""
    rates = {}
    for item in items or []:
        role, sep, value = item.partition("=")
        try:
            hz = float(value)
        except ValueError:
            hz = math.nan
        if not sep or not math.isfinite(hz):
            fail([f"aeroguide: error: --bag-rate {item!r}: expected ROLE=HZ, e.g. wrench=500"])
        rates[role.strip()] = hz
    return rates


def write_sim_bag(
    result: SimResult, path: Path, rate_items: list[str] | None = None, *, force: bool = False
) -> str:
    """Write ``result`` as a bag at ``path`` for ``simulate --bag``; exit 2 on bad input.

    ``force`` replaces a bag already in ``path`` (see :mod:`aeroguide.io.outdir`)."""
    _need("rosbags", "simulate --bag")
    from aeroguide.ros2 import BagError, write_bag

    rates = default_bag_rates(result) | parse_bag_rates(rate_items)
    try:
        bag = write_bag(result, path, rates=rates, overwrite=force)
        add_foxglove_channels(result, bag)  # the live view's scene and signals, with viz
        return str(bag)
    except WRITE_ERRORS as exc:
        refuse("--bag", path, exc)
    except BagError as exc:
        fail([f"aeroguide: error: --bag: {exc}"])
    return ""  # unreachable
