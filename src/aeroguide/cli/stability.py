"""``aeroguide stability``: a stability map over two parameters
(:mod:`aeroguide.experiments.stability_map`).

Two ``--axis KEY=VALUES`` (the syntax of ``aeroguide sweep``: ``robot.b_a=2:40:50``, a TOML
array or ``v1,v2``); with ``--realistic`` also ``realism.*`` and ``realism.subject.*`` keys
such as ``realism.sensing.force.latency=0.0025:0.02:8`` or ``realism.subject.speed=0.1,0.3``.
For each point: the exact linear verdict, the paper's sufficient conditions, the settling time
of the linear model and, on a sub-grid of at most ``--sim-points`` values per axis, a
simulation's verdict (ok, oscillating, growing, diverged). ``--out DIR`` writes ``map.csv``,
``map.png`` and ``map.json``. Registered on :data:`aeroguide.cli.app` by :func:`register`.

Examples
--------
>>> from typer.testing import CliRunner
>>> from aeroguide.cli import app
>>> r = CliRunner().invoke(app, ["stability", "--axis", "robot.b_a=5:50:3"])
>>> r.exit_code, "two" in r.stderr
(2, True)
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from aeroguide.cli.common import console, emit_json, fail
from aeroguide.cli.options import JsonOpt, ScenarioArg, SetOpt, force_opt, out_dir_opt
from aeroguide.cli.outputs import WRITE_ERRORS, preflight, refuse

__all__ = ["register", "stability"]

OutOpt = out_dir_opt("Write map.csv, map.png and map.json into DIR.")
ForceOpt = force_opt(
    "Replace map.csv, map.png and map.json in the --out folder left by an earlier run; nothing "
    "else is touched."
)


def stability(
    axis: Annotated[
        list[str],
        typer.Option(
            "--axis",
            "-a",
            metavar="KEY=VALUES",
            help="One of the two map axes: KEY=START:STOP:COUNT, a TOML array KEY=\\[v1, v2] "
            "or KEY=v1,v2; realism.* and realism.subject.* keys with --realistic.",
            show_default=False,
        ),
    ],
    scenario_file: ScenarioArg = None,
    set_: SetOpt = None,
    realistic: Annotated[
        bool,
        typer.Option(
            "--realistic",
            help="The guidance node's sampled loop with the scenario's \\[realism] (sensors, "
            "estimator, tracking) and realistic simulations (needs a sim.dt that fits the "
            "sensors, as simulate --realistic).",
        ),
    ] = False,
    law: Annotated[
        str,
        typer.Option("--law", help="gamma, gamma_h, both, or scenario (the scenario's law)."),
    ] = "scenario",
    sim_points: Annotated[
        int,
        typer.Option(
            "--sim-points",
            help="Simulate at most this many values per axis (every n-th); 0: no simulation.",
        ),
    ] = 20,
    json_out: JsonOpt = False,
    out: OutOpt = None,
    force: ForceOpt = False,
) -> None:
    """Map the exact stable region, the paper's bound, simulation and settling over 2 axes."""
    from pydantic import ValidationError

    from aeroguide.cli.common import load
    from aeroguide.experiments.stability_map import FILES, stability_map, write_map
    from aeroguide.io.scenario_file import parse_axis
    from aeroguide.io.validation_errors import format_validation_error

    laws = {"gamma": ["gamma"], "gamma_h": ["gamma_h"], "both": ["gamma", "gamma_h"]}
    if law not in (*laws, "scenario"):
        fail([f"aeroguide: error: --law {law!r}: must be gamma, gamma_h, both or scenario"])
    if sim_points < 0:
        fail([f"aeroguide: error: --sim-points {sim_points}: must be >= 0"])
    if len(axis) != 2:
        fail([f"aeroguide: error: --axis: a stability map needs two axes, got {len(axis)}"])
    settings = None
    if realistic:
        from aeroguide.cli.realistic import load_realistic

        loaded = load_realistic(scenario_file, set_)
        base, settings = loaded.scenario, loaded.realism
    else:
        base = load(scenario_file, set_, realism_note="stability --realistic")
    if out is not None:
        preflight("--out", out, files=list(FILES), force=force)
    axes: dict[str, list[Any]] = {}
    for text in axis:
        try:
            key, values = parse_axis(text)
        except ValueError as exc:
            fail([f"aeroguide: error: {exc}"])
        if key in axes:
            fail([f"aeroguide: error: --axis {text!r}: {key} is already an axis"])
        axes[key] = values
    try:
        smap = stability_map(base, axes, settings, laws=laws.get(law), sim_points=sim_points)
    except ValidationError as exc:
        lines = format_validation_error(exc)
        fail(["aeroguide: error: invalid map point:", *(f"  {line}" for line in lines)])
    except ValueError as exc:
        fail([f"aeroguide: error: {exc}"])
    outputs: dict[str, str] = {}
    if out is not None:
        try:
            outputs = {k: str(p) for k, p in write_map(smap, out, overwrite=force).items()}
        except WRITE_ERRORS as exc:
            refuse("--out", out, exc)
    if json_out:
        d = smap.to_dict()
        d.pop("base_scenario")
        emit_json({**d, "outputs": outputs})
        return
    _print(smap, outputs)


def _print(smap: Any, outputs: dict[str, str]) -> None:
    con = console()
    k0, k1 = smap.axes
    n0, n1 = smap.shape
    con.print(f"{n0} × {n1} map of {k0} × {k1}")
    con.print(
        f"  {smap.model} model about the {smap.operating_point} point, {smap.wall_linear_s:.3g} s"
    )
    if smap.sim_runs:
        con.print(
            f"  {smap.sim_runs} runs simulated (every {smap.stride[0]} × {smap.stride[1]} "
            f"point) in {smap.wall_sim_s:.3g} s"
        )
    for law, s in smap.summary().items():
        n = s["points"]
        con.print(f"{law}: exactly stable {s['exact_stable']}/{n}")
        con.print(
            f"  paper's conditions hold at {s['paper_stable']}/{n}, "
            f"{s['paper_stable_but_exact_unstable']} of them exactly unstable"
        )
        if s["simulated"]:
            con.print(
                f"  simulated {s['simulated']}: {s['sim_oscillating']} oscillate, "
                f"{s['sim_growing']} grow, {s['sim_diverged']} diverge, "
                f"{s['sim_disagrees']} disagree"
            )
        st = smap.settling_time_s[law]
        if (st == st).any():
            lo, hi = float(st[st == st].min()), float(st[st == st].max())
            con.print(f"  settling (5 %, linear) {lo:.3g} – {hi:.3g} s where stable")
    if outputs:
        con.print(f"results written to {Path(outputs['map.json']).parent}/:")
        con.print("  " + ", ".join(Path(p).name for p in outputs.values()))


def register(app: typer.Typer) -> None:
    """Add the ``stability`` command to ``app``."""
    app.command()(stability)
