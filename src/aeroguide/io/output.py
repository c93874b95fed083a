"""Result files of one run: ``trajectory.npz``, ``run.json`` and ``trajectory.png``.

- ``trajectory.npz``: the named arrays of :class:`~aeroguide.sim.result.SimResult`
  (``t``, ``x``, ``u_a``, ``gamma``, ``f_c``, ``tension``, ``goal_index``), the column names
  ``state_names`` of ``x`` (:data:`aeroguide.state.STATE_NAMES`) and the ``goals`` array.
  No pickled objects: ``numpy.load(path)`` reads it with the default ``allow_pickle=False``.
- ``run.json``: strict JSON (no NaN/inf; a non-finite number is written as ``null`` and its
  name listed under ``"non_finite"``) with the scenario, metrics, window, seed, versions,
  the list of files and a ``"convergence"`` block (:func:`convergence_metadata`: which
  steady-state metrics still drift, with the ``unsettled: ...`` lines of the warnings).
- ``trajectory.png``: :func:`aeroguide.plots.plot_run`.
- ``top_side_view.gif`` (and ``top_side_view.mp4`` with ``imageio-ffmpeg``): the top and side
  view animation of :mod:`aeroguide.plots.anim`.

Writing follows :mod:`aeroguide.io.outdir`: all or nothing (every file is staged in a hidden
folder inside the output folder and moved into place once all were written, ``run.json``
last), nothing but these names is touched, and existing files of these names are replaced
only with ``overwrite=True`` (``--force``).

Examples
--------
>>> import tempfile
>>> from aeroguide import Scenario, simulate
>>> res = simulate(Scenario().with_updates({"sim.duration": 1.0}))
>>> with tempfile.TemporaryDirectory() as d:
...     paths = write_run(res, d, figure=False)
...     back = read_run(d)
>>> sorted(paths), back.x.shape, back.metrics == res.metrics
(['run', 'trajectory'], (101, 12), True)
"""

from __future__ import annotations

import json
import math
import os
import platform
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

from aeroguide import __version__
from aeroguide.io.outdir import Staging
from aeroguide.params import Scenario
from aeroguide.sim.result import SimResult
from aeroguide.state import STATE_NAMES

__all__ = [
    "FILES",
    "FORMAT",
    "convergence_metadata",
    "read_run",
    "run_metadata",
    "to_json_safe",
    "write_files",
    "write_run",
]

FORMAT = "aeroguide.run/1"
"""Identifier and version of the ``run.json`` layout."""

FILES = {
    "trajectory": "trajectory.npz",
    "figure": "trajectory.png",
    "animation": "top_side_view.gif",
    "animation_mp4": "top_side_view.mp4",
    "run": "run.json",
}
"""Keys returned by :func:`write_run` and the file names they stand for."""

ARRAYS = ("t", "x", "u_a", "gamma", "f_c", "tension", "goal_index")
"""Arrays of :class:`SimResult` stored in ``trajectory.npz``."""


def to_json_safe(obj: Any, path: str = "", non_finite: list[str] | None = None) -> Any:
    """Convert numpy scalars/arrays and tuples to JSON types; NaN and ±inf become ``None``.

    Parameters
    ----------
    obj : object
    path : str
        Dotted name of ``obj``, for the record of non-finite values.
    non_finite : list of str, optional
        Receives the dotted names of the values that were not finite.

    Examples
    --------
    >>> bad = []
    >>> to_json_safe({"a": np.float64("nan"), "b": np.arange(2)}, non_finite=bad), bad
    ({'a': None, 'b': [0, 1]}, ['a'])
    """
    if isinstance(obj, dict):
        return {
            str(k): to_json_safe(v, f"{path}.{k}" if path else str(k), non_finite)
            for k, v in obj.items()
        }
    if isinstance(obj, np.ndarray):
        obj = obj.tolist()
    if isinstance(obj, list | tuple):
        return [to_json_safe(v, f"{path}[{i}]", non_finite) for i, v in enumerate(obj)]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        if non_finite is not None:
            non_finite.append(path)
        return None
    return obj


def convergence_metadata(result: SimResult) -> dict[str, Any]:
    """The ``convergence`` block of ``run.json``: whether the steady-state metrics settled.

    From :attr:`SimResult.convergence <aeroguide.sim.result.SimResult.convergence>`
    (:func:`aeroguide.analysis.convergence.check_convergence`): ``checked`` (``False`` when the
    window is too short for the check, the reason then in ``warnings``), ``all_converged``,
    ``converged`` (``{metric: bool}``) and ``warnings`` (the ``unsettled: ...`` lines, empty
    when every metric settled). Older files have no such block.
    """
    try:
        conv = result.convergence
    except ValueError as exc:
        return {
            "checked": False,
            "all_converged": None,
            "converged": None,
            "warnings": [f"unsettled: convergence not checked: {exc}"],
        }
    return {
        "checked": True,
        "all_converged": conv.converged,
        "converged": conv.flags,
        "warnings": conv.warnings(),
    }


def environment() -> dict[str, str]:
    """Versions of Python, numpy and numba, for a run's metadata."""
    import numba

    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
    }


def run_metadata(result: SimResult, files: dict[str, str] | None = None) -> dict[str, Any]:
    """The content of ``run.json`` for a result (strict-JSON-safe).

    Examples
    --------
    >>> from aeroguide import Scenario, simulate
    >>> meta = run_metadata(simulate(Scenario().with_updates({"sim.duration": 1.0})))
    >>> meta["format"], meta["window"], meta["scenario"]["cable"]
    ('aeroguide.run/1', 0.5, {'k_c': 500.0, 'l_c': 1.5})
    """

    non_finite: list[str] = []
    meta = {
        "format": FORMAT,
        "aeroguide_version": __version__,
        "scenario": result.scenario.model_dump(mode="json"),
        "seed": int(result.seed),
        "window": float(result.window),
        "metrics": to_json_safe(dict(result.metrics), "metrics", non_finite),
        "final_state": to_json_safe(
            dict(zip(STATE_NAMES, result.final_state.tolist(), strict=True)),
            "final_state",
            non_finite,
        ),
        "n_samples": int(result.t.size),
        "arrays": {name: list(getattr(result, name).shape) for name in ARRAYS},
        "files": dict(files or {}),
        "convergence": convergence_metadata(result),
        "environment": environment(),
    }
    meta["non_finite"] = non_finite
    return meta


def _write_npz(result: SimResult, f: IO[bytes]) -> None:
    from aeroguide.sim.adaptation_result import adaptation_arrays

    arrays = {name: np.asarray(getattr(result, name)) for name in ARRAYS}
    arrays.update(adaptation_arrays(result))  # b_h with human.b_h_steps
    np.savez_compressed(
        f,
        **arrays,
        state_names=np.array(STATE_NAMES),
        goals=np.asarray(result.scenario.reference.goals, dtype=float),
    )


def _write_png(result: SimResult, f: IO[bytes], steady_state: Any = None) -> None:
    from aeroguide.plots import plot_run

    plot_run(result, steady_state=steady_state).savefig(f, format="png", dpi=120)


def write_run(
    result: SimResult,
    out_dir: str | os.PathLike,
    *,
    figure: bool = True,
    steady_state: Any | None = None,
    overwrite: bool = False,
    animation: bool = True,
) -> dict:
    """Write the result files of one run into ``out_dir`` (created if needed), atomically.

    Parameters
    ----------
    result : SimResult
    out_dir : str or path-like
        Output folder; other files in it are left alone.
    figure : bool
        Whether to render ``trajectory.png`` (the slowest part).
    steady_state : object, optional
        Predicted steady state drawn in the figure (see :func:`aeroguide.plots.plot_run`).
    overwrite : bool
        Replace existing files of these names (otherwise refused).
    animation : bool
        Whether to render, with ``figure``, the top and side view animation
        ``top_side_view.gif`` (and ``.mp4`` with ``imageio-ffmpeg``;
        :mod:`aeroguide.plots.anim`).

    Returns
    -------
    dict of str to pathlib.Path
        ``{"trajectory": .../trajectory.npz, "figure": .../trajectory.png,
        "animation": .../top_side_view.gif, "animation_mp4": .../top_side_view.mp4,
        "run": .../run.json}`` (without ``"figure"`` and the animations when
        ``figure=False``, without ``"animation_mp4"`` when ``imageio-ffmpeg`` is missing).

    Raises
    ------
    aeroguide.io.outdir.OutputPathError
        A file in the way of the folder, or files of these names without ``overwrite``.
    OSError
        If the folder cannot be created or written; nothing is left half-written.
    """
    writers: dict[str, Callable[[SimResult, IO[bytes]], None]] = {"trajectory": _write_npz}
    if figure:
        writers["figure"] = lambda r, f: _write_png(r, f, steady_state)
    if figure and animation:
        from aeroguide.plots.anim import Track, animation_writers

        anim = animation_writers([Track.from_result(result)])
        writers.update({key: (lambda r, f, w=w: w(f)) for key, w in anim.items()})
    names = {key: FILES[key] for key in [*writers, "run"]}
    files: dict[str, Callable[[IO[bytes]], object]] = {
        names[key]: (lambda f, w=write: w(result, f)) for key, write in writers.items()
    }
    text = json.dumps(run_metadata(result, names), indent=2, allow_nan=False) + "\n"
    files[names["run"]] = lambda f: f.write(text.encode())
    write_files(out_dir, files, overwrite=overwrite)
    return {key: Path(out_dir) / name for key, name in names.items()}


def write_files(
    out_dir: str | os.PathLike,
    files: Mapping[str, Callable[[IO[bytes]], object]],
    *,
    overwrite: bool = False,
) -> dict[str, Path]:
    """Write several files into ``out_dir`` (created if needed), all or nothing.

    Each writer gets a binary file object. The files are staged and moved into place in order
    (:class:`aeroguide.io.outdir.Staging`), so the last one (a metadata file) appearing means
    the others are complete; if a writer fails, the folder keeps what it had.

    Parameters
    ----------
    out_dir : path-like
    files : mapping of str to callable
        File name (may contain ``/``) to its writer.
    overwrite : bool
        Replace existing files of these names (otherwise
        :class:`~aeroguide.io.outdir.OutputPathError`, before anything is written).

    Returns
    -------
    dict of str to pathlib.Path
        File name to its path.
    """
    with Staging(out_dir, files=list(files), overwrite=overwrite) as stage:
        for name, write in files.items():
            with open(stage.file(name), "wb") as f:
                write(f)
                f.flush()
                os.fsync(f.fileno())
    return stage.paths


def read_run(out_dir: str | os.PathLike) -> SimResult:
    """Read the files of :func:`write_run` back into a :class:`SimResult`.

    The scenario is re-validated from ``run.json``; metrics written as ``null`` (non-finite)
    come back as NaN. Files with and without the ``convergence`` block (older files) are read
    alike; the convergence is recomputed from the arrays.
    """
    out = Path(out_dir)
    meta = json.loads((out / FILES["run"]).read_text("utf-8"))
    if meta.get("format") != FORMAT:
        raise ValueError(f"{out / FILES['run']}: format {meta.get('format')!r} != {FORMAT!r}")
    with np.load(out / FILES["trajectory"]) as z:
        arrays = {name: z[name] for name in ARRAYS}
    x = arrays["x"]
    return SimResult.ideal(
        scenario=Scenario.model_validate(meta["scenario"]),
        **arrays,
        final_state=x[-1].copy(),
        metrics={k: (math.nan if v is None else float(v)) for k, v in meta["metrics"].items()},
        seed=int(meta["seed"]),
    )
