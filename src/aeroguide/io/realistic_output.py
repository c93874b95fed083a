"""Result files of one realistic run (``aeroguide simulate --realistic --out DIR``).

The names of :data:`aeroguide.io.output.FILES` (``trajectory.npz``, ``run.json``,
``trajectory.png``, ``top_side_view.gif`` and ``.mp4`` with the video extra), written all or
nothing by :func:`aeroguide.io.output.write_files`:

- ``trajectory.npz``: the arrays of :class:`~aeroguide.sim.response.SimResult`
  (:data:`ARRAYS`: true states, the vehicle, the admittance reference, the measurements as
  available, the estimate, the subject's signals) and the ``goals``; no pickled objects;
- ``run.json`` (format :data:`FORMAT`): scenario, realism settings, subject, metrics
  (:data:`~aeroguide.sim.realistic_result.REALISTIC_METRIC_NAMES`), window, seed, the
  effective step counts, the convergence block, versions; strict JSON (non-finite as
  ``null``, listed under ``non_finite``);
- ``trajectory.png``: :func:`aeroguide.plots.plot_run` with the vehicle as the robot.

Examples
--------
>>> import tempfile, json, pathlib
>>> from aeroguide import Scenario
>>> from aeroguide.sim.realistic import simulate_realistic
>>> s = Scenario().with_updates({"sim.duration": 1.0, "sim.dt": 0.00125, "sim.control_dt": 0.01})
>>> with tempfile.TemporaryDirectory() as d:
...     paths = write_realistic_run(simulate_realistic(s), d, figure=False)
...     meta = json.loads(pathlib.Path(d, "run.json").read_text())
>>> sorted(paths), meta["format"], meta["subject"]["v_target"]
(['run', 'trajectory'], 'aeroguide.realistic_run/1', None)
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import IO, Any

import numpy as np

from aeroguide import __version__
from aeroguide.io.output import FILES, environment, to_json_safe, write_files
from aeroguide.sim.response import SimResult

__all__ = ["ARRAYS", "FORMAT", "convergence_of", "realistic_metadata", "write_realistic_run"]

FORMAT = "aeroguide.realistic_run/1"
"""Identifier and version of the ``run.json`` layout of a realistic run."""

ARRAYS = (
    "t", "p_h", "v_h", "p_v", "v_v", "p_ref", "v_ref", "u_a", "gamma", "f_c", "tension",
    "f_meas", "p_h_meas", "p_r_meas", "v_r_meas", "v_h_est", "u_h", "extra_damping",
    "target_speed", "cue_gate", "force_rms", "est_status", "goal_index",
)  # fmt: skip
"""Arrays of :class:`SimResult` stored in ``trajectory.npz`` (its attribute names)."""


def convergence_of(result: SimResult) -> tuple[Any, str | None]:
    """The drift test of :mod:`aeroguide.analysis.convergence` on the run's window, or
    ``(None, reason)`` when the window is too short for it."""
    try:
        return result.convergence, None
    except ValueError as exc:
        return None, f"unsettled: convergence not checked: {exc}"


def realistic_metadata(result: SimResult, files: dict[str, str] | None = None) -> dict:
    """The content of ``run.json`` (strict-JSON-safe)."""

    conv, why = convergence_of(result)
    non_finite: list[str] = []
    meta = {
        "format": FORMAT,
        "aeroguide_version": __version__,
        "scenario": result.scenario.model_dump(mode="json"),
        "realism": result.realism.model_dump(mode="json"),
        "subject": result.subject.model_dump(mode="json"),
        "seed": int(result.seed),
        "window": float(result.window),
        "metrics": to_json_safe(dict(result.metrics), "metrics", non_finite),
        "effective": to_json_safe(dict(result.effective), "effective", non_finite),
        "n_samples": int(result.t.size),
        "arrays": {name: list(getattr(result, name).shape) for name in ARRAYS},
        "files": dict(files or {}),
        "convergence": {
            "checked": conv is not None,
            "all_converged": None if conv is None else conv.converged,
            "converged": None if conv is None else conv.flags,
            "warnings": [why] if conv is None else conv.warnings(),
        },
        "environment": environment(),
    }
    meta["non_finite"] = non_finite
    return meta


def _plottable(result: SimResult) -> Any:
    """The attributes :func:`aeroguide.plots.plot_run` reads, the vehicle as the robot."""
    return SimpleNamespace(
        scenario=result.scenario, t=result.t, p_h=result.p_h, p_r=result.p_v, v_h=result.v_h,
        f_c=result.f_c, gamma=result.gamma, tension=result.tension,
        slack=result.tension <= 0.0, window=result.window,
        states=result.states, estimates=result.estimates,  # b_H steps, adaptation
    )  # fmt: skip


def write_realistic_run(
    result: SimResult,
    out_dir: str | os.PathLike,
    *,
    figure: bool = True,
    steady_state: Any | None = None,
    overwrite: bool = False,
    animation: bool = True,
) -> dict[str, Path]:
    """Write the files of one realistic run into ``out_dir``, atomically (module notes).

    Parameters and errors as :func:`aeroguide.io.output.write_run`.
    """
    writers: dict[str, Callable[[IO[bytes]], None]] = {}

    def npz(f: IO[bytes]) -> None:
        from aeroguide.sim.adaptation_result import adaptation_arrays

        arrays = {name: np.asarray(getattr(result, name)) for name in ARRAYS}
        arrays.update(adaptation_arrays(result))  # b_h steps, b̂_H, its sd, b_A, the tank
        goals = np.asarray(result.scenario.reference.goals, dtype=float)
        np.savez_compressed(f, **arrays, goals=goals)

    writers["trajectory"] = npz
    if figure:
        from aeroguide.plots import plot_run

        def png(f: IO[bytes]) -> None:
            fig = plot_run(_plottable(result), steady_state=steady_state)  # type: ignore[arg-type]
            fig.savefig(f, format="png", dpi=120)

        writers["figure"] = png
        if animation:
            from aeroguide.plots.anim import Track, animation_writers

            writers.update(animation_writers([Track.from_result(result)]))
    names = {key: FILES[key] for key in [*writers, "run"]}
    files = {names[key]: w for key, w in writers.items()}
    text = json.dumps(realistic_metadata(result, names), indent=2, allow_nan=False) + "\n"
    files[names["run"]] = lambda f: f.write(text.encode())
    write_files(out_dir, files, overwrite=overwrite)
    return {key: Path(out_dir) / name for key, name in names.items()}
