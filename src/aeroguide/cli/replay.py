"""``aeroguide replay BAG``: feed a bag's measurements through the guidance node.

Registered on :data:`aeroguide.cli.app` by :func:`register`; the logic is
:func:`aeroguide.ros2.replay.replay_bag` (timing, topics, frames, settings). With ``--out DIR``
the produced set-points are written as a bag into DIR (checked before the replay, replaced
only with ``--force``, never the input bag). Bad input (no bag, not a bag, a missing or
ambiguous topic, invalid settings) ends with exit status 2 and a message, no traceback.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from aeroguide.cli.common import console, fail, fmt, load, version
from aeroguide.cli.options import JsonOpt, SetOpt, force_opt, out_dir_opt
from aeroguide.cli.outputs import WRITE_ERRORS, bags_line, preflight, refuse, tree_size
from aeroguide.cli.ros2 import TopicsOpt, _emit, _need, _topics

__all__ = ["register", "replay"]

OutOpt = out_dir_opt(
    "Write the produced set-points (with γ, u_A and the v_H estimate) as a ROS 2 bag into "
    "the folder DIR (new or empty)."
)
ForceOpt = force_opt("Replace a bag in the --out folder left by an earlier run.")


def _node_settings(items: list[str] | None) -> dict[str, Any]:
    """The ``--node-set`` items as dotted updates, checked against NodeConfig, or exit 2."""
    from aeroguide.io.scenario_file import parse_override
    from aeroguide.io.settings import SettingsError, apply_overrides
    from aeroguide.runtime import NodeConfig

    try:
        apply_overrides(NodeConfig(), items or [], "--node-set", "timeouts.wrench=0.1")
    except SettingsError as exc:
        fail(
            ["aeroguide: error: invalid node settings (--node-set):"]
            + [f"  {f}" for f in exc.errors]
        )
    return dict(parse_override(t, "--node-set") for t in items or [])


def replay(
    bag: Annotated[
        Path, typer.Argument(metavar="BAG", help="ROS 2 bag: a directory or an .mcap file.")
    ],
    json_out: JsonOpt = False,
    out: OutOpt = None,
    node_set: Annotated[
        list[str] | None,
        typer.Option(
            "--node-set",
            metavar="KEY=VALUE",
            help="Change a node setting by dotted path (TOML value), repeatable, e.g. "
            "--node-set limits.max_speed=1.0 (as `aeroguide node`).",
            show_default=False,
        ),
    ] = None,
    scenario_file: Annotated[
        Path | None,
        typer.Option(
            "--scenario",
            metavar="FILE",
            help="Scenario (law, gains, goals) instead of the one the bag holds (bags of "
            "aeroguide hold theirs).",
            show_default=False,
        ),
    ] = None,
    set_: SetOpt = None,
    topics: TopicsOpt = None,
    wrench_axes: Annotated[
        str,
        typer.Option(help="Wrench frame to world axes: 'auto', 'sensor', 'body' or 'world'."),
    ] = "auto",
    handle_velocity_topic: Annotated[
        str | None,
        typer.Option(
            metavar="TOPIC",
            help="TwistStamped topic of a measured handle velocity (world axes), read with "
            "estimator.method=measured (the bag's node settings or --node-set); same as "
            "--topics handle_velocity=TOPIC.",
            show_default=False,
        ),
    ] = None,
    sim_clock: Annotated[
        bool,
        typer.Option(
            "--sim-clock",
            help="Node times on the simulator's clock k · sim.dt (a bag of aeroguide's "
            "simulator, every stamp on that grid): the replay is then bit for bit the "
            "simulated node, set-points and b_A alike.",
        ),
    ] = False,
    force: ForceOpt = False,
) -> None:
    """Feed a bag's wrench, handle pose and odometry through the guidance node.

    Messages go in at their bag log times with their header stamps as times; the node steps
    at the bag's set-point stamps (else at its rate). When the bag holds set-points, the
    produced ones are compared: setpoints_compared and setpoint_max_abs_diff (position m,
    velocity m/s, and when). Node settings: the bag's (else the defaults, at the bag's
    set-point rate) with --node-set; scenario: the bag's, or --scenario, with --set.
    """
    _need("rosbags", "replay")
    from pydantic import ValidationError

    from aeroguide.ros2.bag import BagError
    from aeroguide.ros2.replay import replay_bag, write_setpoints
    from aeroguide.ros2.topic_choice import AmbiguousTopicError

    tm = _topics(topics)
    updates = _node_settings(node_set)
    if not bag.exists():
        fail([f"aeroguide: error: no bag at {bag}"])
    scenario = load(scenario_file, set_) if scenario_file is not None else None
    if out is not None:
        if str(out) and Path(out).absolute() in (b := bag.absolute(), *b.parents):
            fail([f"aeroguide: error: --out {out}: would replace or hold the input bag {bag}"])
        if str(out) and b in Path(out).absolute().parents:
            fail([f"aeroguide: error: --out {out}: is inside the input bag {bag}"])
        preflight("--out", out, bags=["."], force=force)
    try:
        if scenario is None and set_:
            from aeroguide.io.settings import SettingsError, apply_overrides
            from aeroguide.ros2.replay import bag_scenario

            try:
                scenario = apply_overrides(bag_scenario(bag), set_)
            except SettingsError as exc:
                lines = [f"  {e}" for e in exc.errors]
                fail(["aeroguide: error: invalid scenario (--set):", *lines])
        result = replay_bag(
            bag, topics=tm, scenario=scenario, node_set=updates, wrench_axes=wrench_axes,
            handle_velocity_topic=handle_velocity_topic, sim_clock=sim_clock,
        )  # fmt: skip
    except AmbiguousTopicError as exc:
        fail([f"aeroguide: error: {exc.summary}", f"  choose one with --topics {exc.role}=NAME"])
    except ValidationError as exc:
        from aeroguide.io.validation_errors import format_validation_error
        from aeroguide.runtime import NodeConfig

        fail(["aeroguide: error: invalid node settings:"]
             + [f"  {f}" for f in format_validation_error(exc, NodeConfig)])  # fmt: skip
    except (BagError, ValueError, KeyError) as exc:
        fail([f"aeroguide: error: {exc}"])
    except OSError as exc:
        fail([f"aeroguide: error: cannot read {bag}: {exc.strerror or exc}"])
    outputs: dict[str, Any] = {}
    if out is not None:
        try:
            outputs["bag"] = str(write_setpoints(result, out, tm, overwrite=force))
        except WRITE_ERRORS as exc:
            refuse("--out", out, exc)
        except BagError as exc:
            fail([f"aeroguide: error: --out: {exc}"])
        outputs["bag_bytes"] = tree_size(out)
    summary = result.to_dict()
    if json_out:
        _emit({"aeroguide_version": version(), **summary, "outputs": outputs})
        return
    for w in summary["warnings"]:
        typer.echo(f"aeroguide: warning: {w}", err=True)
    _print(summary, outputs)


def _print(d: dict[str, Any], outputs: dict[str, Any]) -> None:
    con = console()
    con.print(
        f"bag {d['bag']}: {d['steps']} node steps, {d['setpoints_produced']} set-points "
        f"produced; states " + ", ".join(f"{k} {v}" for k, v in d["states"].items())
    )
    for role, c in d["topics"].items():
        con.print(f"  topic {role}: {c['topic'] or 'none'} ({c['chosen']})")
    for k, v in d["sources"].items():
        con.print(f"  {k}: {v}")
    counts = [f"{k} {c['accepted']}/{c['read']}" for k, c in d["messages"].items() if c["read"]]
    con.print("  messages accepted: " + "; ".join(counts))
    if d["setpoint_max_abs_diff"] is not None:
        diff, at = d["setpoint_max_abs_diff"], d["setpoint_max_abs_diff_at"]
        con.print(
            f"compared with the bag's set-points ({d['setpoints_compared']} of "
            f"{d['setpoints_recorded']}): max |Δp| = {fmt(diff['position'], 'm')} at "
            f"t = {at['position']:.6g} s, max |Δv| = {fmt(diff['velocity'], 'm/s')} at "
            f"t = {at['velocity']:.6g} s"
        )
    elif d["setpoints_recorded"]:
        con.print(f"no set-point compared (of {d['setpoints_recorded']} in the bag)")
    else:
        con.print("the bag holds no set-points: nothing to compare")
    ad = d["adaptation"]
    if ad.get("compared"):
        diff = ad["max_abs_diff"]
        con.print(
            f"compared with the bag's adaptation reports ({ad['compared']} of "
            f"{ad['recorded']}): max |Δb_A| = {fmt(diff['b_a'], 'kg/s')}, max |Δb̂_H| = "
            f"{fmt(diff['b_h_estimate'], 'kg/s')}"
        )
    elif "note" in ad:
        con.print(f"adaptation: {ad['note']}")
    if "bag" in outputs:
        con.print(bags_line(outputs["bag"], outputs["bag_bytes"]))


def register(app: typer.Typer) -> None:
    """Add the ``replay`` command to ``app``."""
    app.command()(replay)
