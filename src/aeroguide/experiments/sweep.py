"""Parameter sweeps: a grid of scenarios simulated in one batch, each simulated steady-state
metric next to the value the paper's theorem predicts for it.

:func:`run_sweep` builds every combination of the axes over a base scenario
(:func:`aeroguide.params.dotted_grid`), checks the paper's stability conditions and the
step size (:mod:`aeroguide.sim.gating`) for each member, simulates them all with
:func:`aeroguide.sim.simulate_batch` (vectorised over scenarios, parallel threads) and
evaluates Theorem 2 or 5 (:func:`aeroguide.analysis.theory.saturated_steady_state`) for each.
Each member's metrics carry the batch convergence check (the two halves of its window
compared, :mod:`aeroguide.sim.halves`), reported as the ``settled`` column.
:func:`write_sweep` writes ``sweep.csv`` (one row per member), optionally ``sweep.png``
(:func:`aeroguide.plots.plot_sweep`), and ``sweep.json`` (the base scenario, the axes and the
same rows), all or nothing.

Examples
--------
>>> from aeroguide import Scenario
>>> base = Scenario().with_updates({"sim.duration": 60.0})
>>> sw = run_sweep(base, {"controller.law": ["gamma", "gamma_h"]})
>>> [round(r["cable_force_planar_mean"], 2) for r in sw.rows()]  # Γ: less than the 3 N
[2.09, 3.0]
>>> [round(r["predicted_cable_force_planar_mean"], 2) for r in sw.rows()]
[2.09, 3.0]
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from aeroguide import __version__
from aeroguide.analysis.theory import _LABELS, saturated_steady_state, v_h_weight
from aeroguide.experiments.engine import Engine, run_chunks
from aeroguide.io.output import to_json_safe, write_files
from aeroguide.params import Scenario, dotted_grid
from aeroguide.sim import simulate_batch
from aeroguide.sim.gating import (
    CoarseStepError,
    UnstableScenarioError,
    coarse_reasons_of,
    unstable_reasons_of,
)
from aeroguide.sim.result import BatchResult
from aeroguide.state import METRIC_NAMES, P_R

if TYPE_CHECKING:
    from aeroguide.sim.halves import HalvesCheck

__all__ = [
    "FORMAT",
    "MAX_MEMBERS",
    "PREDICTED",
    "Sweep",
    "UnstableSweepError",
    "check_plot_metric",
    "refuse_members",
    "run_sweep",
    "write_sweep",
]

FORMAT = "aeroguide.sweep/1"
"""Identifier and version of the ``sweep.json`` layout."""

MAX_MEMBERS = 1_000_000
"""Largest sweep accepted (each member is a validated scenario held in memory)."""

PREDICTED = {
    "human_speed_mean": "human_speed",
    "cable_force_planar_mean": "felt_force_planar",
    "force_error_mean": "force_error",
}
"""Metrics with a closed-form prediction, and the :class:`~aeroguide.analysis.theory.
SteadyState` attribute that predicts them (reported as ``predicted_<metric>``)."""


class UnstableSweepError(UnstableScenarioError):
    """Members of a sweep fail a required stability condition of the paper."""


@dataclass(frozen=True, eq=False)
class Sweep:
    """The members of a sweep and their results, in grid order (last axis fastest).

    Attributes
    ----------
    base : Scenario
    axes : dict of str to list
        Dotted path to the values it takes.
    scenarios : tuple of Scenario
    metrics : dict of str to numpy.ndarray
        Simulated :data:`aeroguide.state.METRIC_NAMES`, shape (m,), over each member's window.
    predicted : dict of str to numpy.ndarray
        The theorem's value of each metric of :data:`PREDICTED`, NaN where no saturated steady
        state exists (e.g. the goal is reached before the input saturates).
    theorem : tuple of str
        The theorem that gives the prediction, per member ("" where none).
    saturated_at_end : numpy.ndarray of bool, shape (m,)
        Whether the law is still saturated at the final state, ``k_H ‖p_H^r,xy − p_R,xy‖ >
        gamma_max`` with the final goal (``eqn:controller``): the predictions are those of the
        saturated regime, so where this is false the member reached its goal and the
        simulated metrics are not expected to match them.
    unstable : tuple of tuple of str
        The failing stability conditions per member (empty if certified stable).
    wall_s : float
        Wall time of the batch simulation [s].
    scenario_steps : int
        Physics steps summed over the members.
    coarse : tuple of tuple of str
        The failed step-size rules per member (:mod:`aeroguide.analysis.step_size`; empty
        where the step is fine).
    convergence : aeroguide.sim.halves.HalvesCheck or None
        The batch convergence check of the members' metrics (``settled`` in :meth:`rows`).
    """

    base: Scenario
    axes: dict[str, list[Any]]
    scenarios: tuple[Scenario, ...]
    metrics: dict[str, np.ndarray]
    predicted: dict[str, np.ndarray]
    theorem: tuple[str, ...]
    saturated_at_end: np.ndarray
    unstable: tuple[tuple[str, ...], ...]
    wall_s: float
    scenario_steps: int
    coarse: tuple[tuple[str, ...], ...] = ()
    convergence: HalvesCheck | None = None

    def __len__(self) -> int:
        return len(self.scenarios)

    def label(self, j: int) -> str:
        """Member ``j`` by its axis values, ``"key=value, ..."``."""
        return ", ".join(f"{k}={self._value(j, k)!r}" for k in self.axes)

    def _value(self, j: int, key: str) -> Any:
        """Member ``j``'s value of the axis ``key``."""
        return _value_at(self.scenarios[j], key)

    def _metric_columns(self) -> dict[str, list[Any]]:
        """The simulated metrics' columns of :meth:`rows`."""
        return {m: np.asarray(self.metrics[m], float).tolist() for m in METRIC_NAMES}

    def rows(self) -> list[dict[str, Any]]:
        """One dict per member: the axis values, ``stable``, the metrics, the predictions,
        ``settled`` (every metric passed the batch convergence check).

        Built column by column once per sweep (the CSV, the JSON and the CLI's table read the
        same rows); each call returns fresh dicts.
        """
        if "_rows" not in self.__dict__:  # a frozen dataclass: cache beside the fields
            self.__dict__["_rows"] = self._build_rows()
        return [dict(row) for row in self.__dict__["_rows"]]

    def _build_rows(self) -> list[dict[str, Any]]:
        columns: dict[str, list[Any]] = {
            k: [self._value(j, k) for j in range(len(self))] for k in self.axes
        }
        columns["stable"] = [not u for u in self.unstable]
        columns.update(self._metric_columns())
        columns.update(
            {f"predicted_{m}": np.asarray(self.predicted[m], float).tolist() for m in PREDICTED}
        )
        columns["theorem"] = list(self.theorem)
        columns["saturated_at_end"] = np.asarray(self.saturated_at_end, bool).tolist()
        if self.convergence is not None:
            columns["settled"] = np.asarray(self.convergence.converged, bool).tolist()
        names = list(columns)
        members = zip(*columns.values(), strict=True)
        return [dict(zip(names, values, strict=True)) for values in members]

    def to_csv(self) -> str:
        """The rows as CSV (a list-valued axis as JSON in its cell, NaN as empty)."""
        rows = self.rows()
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(list(rows[0]))
        writer.writerows([_csv_cell(v) for v in row.values()] for row in rows)
        return buf.getvalue()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (non-finite numbers become ``null``)."""
        steps_per_s = self.scenario_steps / self.wall_s if self.wall_s > 0 else None
        head = to_json_safe(
            {
                "format": FORMAT,
                "aeroguide_version": __version__,
                "base_scenario": self.base.model_dump(mode="json"),
                "axes": self.axes,
                "members": len(self),
                "unstable_members": sum(1 for u in self.unstable if u),
                "unsettled_members": (
                    None if self.convergence is None else int((~self.convergence.converged).sum())
                ),
                "wall_s": self.wall_s,
                "scenario_steps": self.scenario_steps,
                "scenario_steps_per_s": steps_per_s,
            }
        )
        return {**head, "rows": [_json_row(row) for row in self.rows()]}

    def to_json(self, **extra: Any) -> str:
        """:meth:`to_dict` (and the ``extra`` entries) as JSON text: the header indented, one
        row per line (a fraction of the time of indenting every row)."""
        payload = {**self.to_dict(), **to_json_safe(extra)}
        rows = payload.pop("rows")
        head = json.dumps({**payload, "rows": []}, indent=2, allow_nan=False, ensure_ascii=False)
        before, _, after = head.rpartition('"rows": []')
        body = ",\n".join("    " + json.dumps(r, allow_nan=False, ensure_ascii=False) for r in rows)
        return f'{before}"rows": [\n{body}\n  ]{after}\n'


def _value_at(s: Scenario, key: str) -> Any:
    node: Any = s
    for part in key.split("."):
        node = node[part] if isinstance(node, Mapping) else getattr(node, part)
    return node.model_dump(mode="json") if hasattr(node, "model_dump") else node


def _label(s: Scenario, axes: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={_value_at(s, k)!r}" for k in axes)


def _json_row(row: dict[str, Any]) -> dict[str, Any]:
    """A row with its non-finite floats as ``None`` (axis values of lists or dicts through
    :func:`~aeroguide.io.output.to_json_safe`)."""
    out = {}
    for k, v in row.items():
        if isinstance(v, float):
            out[k] = v if math.isfinite(v) else None
        elif isinstance(v, list | tuple | dict | np.generic | np.ndarray):
            out[k] = to_json_safe(v)
        else:
            out[k] = v
    return out


def _csv_cell(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return ""
    if isinstance(v, list | tuple | dict):
        return json.dumps(v)
    return v


def _prediction(s: Scenario):
    try:
        return saturated_steady_state(s)
    except ValueError:
        return None


def _predictions(scenarios: Sequence[Scenario]) -> tuple[dict[str, np.ndarray], list[str]]:
    """:data:`PREDICTED` of :func:`~aeroguide.analysis.theory.saturated_steady_state` for
    every member, and its theorem ("" where none), computed across members.

    The same operations as the per-member function on stacked arrays (element by element, one
    2×2 solve per member). Members off its regular path (no default direction, a goal off
    the ground, a vanishing steady force, non-finite numbers, a law the paper does not
    treat) go through the per-member function itself (:func:`_prediction`), so every value
    is the one it gives.
    """
    m = len(scenarios)
    w = np.array([v_h_weight(s) for s in scenarios])
    c = 1.0 - w
    goal = np.array([s.reference.p_h for s in scenarios], dtype=float)
    start = np.array([s.initial.p_h[:2] for s in scenarios], dtype=float)
    ctrl = np.array([(s.controller.gamma_max, s.controller.f_z) for s in scenarios])
    b_h = np.array([s.human.B_H for s in scenarios])
    b_a = np.array([s.robot.B_A for s in scenarios])
    u_h = np.array([s.human.u_h for s in scenarios], dtype=float)
    delta = np.array([s.robot.delta for s in scenarios], dtype=float)
    d = goal[:, :2] - start
    n = np.hypot(d[:, 0], d[:, 1])
    known = np.array([s.controller.law in _LABELS for s in scenarios])
    regular = (n > 0) & (goal[:, 2] == 0.0) & known
    n = np.where(regular, n, 1.0)
    gamma = np.column_stack([ctrl[:, :1] * d / n[:, None], ctrl[:, 1]])
    a = b_h[:, :2, :2] + c[:, None, None] * b_a[:, :2, :2]
    a[~regular] = np.eye(2)
    v = np.zeros((m, 3))
    rhs = gamma[:, :2] + delta[:, :2] + u_h[:, :2]
    v[:, :2] = np.linalg.solve(a, rhs[:, :, None])[:, :, 0]
    f_c = gamma + delta - c[:, None] * np.matmul(b_a, v[:, :, None])[:, :, 0]
    values = {
        "human_speed": np.hypot(v[:, 0], v[:, 1]),
        "felt_force_planar": np.hypot(f_c[:, 0], f_c[:, 1]),
        "force_error": np.hypot(gamma[:, 0] - f_c[:, 0], gamma[:, 1] - f_c[:, 1]),
    }
    finite = np.all(np.isfinite(f_c), axis=1) & np.all(np.isfinite(v), axis=1)
    regular &= finite & (np.abs(f_c).max(axis=1) > 1e-100)  # else the per-member path
    predicted = {metric: values[attr].copy() for metric, attr in PREDICTED.items()}
    theorem = [_LABELS.get(s.controller.law, ("",))[0] for s in scenarios]
    for j in np.flatnonzero(~regular):
        ss = _prediction(scenarios[j])
        theorem[j] = "" if ss is None else ss.theorem
        for metric, attr in PREDICTED.items():
            predicted[metric][j] = math.nan if ss is None else getattr(ss, attr)
    return predicted, theorem


def run_sweep(
    base: Scenario,
    axes: Mapping[str, Sequence[Any]],
    *,
    allow_unstable: bool = False,
    allow_coarse_step: bool = False,
    engine: Engine | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Sweep:
    """Simulate every combination of ``axes`` over ``base``; see the module notes.

    Parameters
    ----------
    base : Scenario
    axes : mapping of str to sequence
        Dotted path (as ``Scenario.with_updates``) to the values it takes, e.g.
        ``{"human.b_h": [15, 30], "controller.law": ["gamma", "gamma_h"]}``.
    allow_unstable : bool
        Simulate members that fail a required stability condition (otherwise refused).
    allow_coarse_step : bool
        Simulate members whose step is too coarse for their fastest modes (otherwise
        refused; :mod:`aeroguide.analysis.step_size`).
    engine : Engine, optional
        Where the batch runs (:mod:`aeroguide.experiments.engine`): default one batch in this
        process; chunks on a Dask cluster give the same members bit for bit.
    progress : callable ``(done, total)``, optional
        Members simulated, after each chunk.

    Raises
    ------
    ValueError
        An empty axis, more than :data:`MAX_MEMBERS` members, or an invalid member
        (pydantic's ``ValidationError``, naming the dotted path).
    UnstableSweepError
        Unstable members without ``allow_unstable``; the message lists the first of them.
    aeroguide.sim.CoarseStepError
        Members with a too coarse step without ``allow_coarse_step`` (listed likewise).
    """
    axes = {k: list(v) for k, v in axes.items()}
    for key, values in axes.items():
        if not values:
            raise ValueError(f"axis {key!r} has no values")
    n = math.prod(len(v) for v in axes.values())
    if n > MAX_MEMBERS:
        raise ValueError(f"the sweep has {n} members; at most {MAX_MEMBERS} are allowed")
    scenarios = tuple(dotted_grid(base, axes))
    unstable = tuple(unstable_reasons_of(scenarios))
    coarse = coarse_reasons_of(scenarios)
    refuse_members(
        (unstable, allow_unstable, "fail the paper's stability conditions"),
        (coarse, allow_coarse_step),
        lambda j: _label(scenarios[j], axes),
    )
    t0 = time.perf_counter()
    _, parts = run_chunks(_simulate_chunk, scenarios, engine, warm=_warm, progress=progress)
    batch = parts[0] if len(parts) == 1 else BatchResult.concat(parts)
    wall = time.perf_counter() - t0
    predicted, theorem = _predictions(scenarios)
    goal = np.array([s.reference.p_h[:2] for s in scenarios])
    gain = np.array([[s.controller.k_h, s.controller.gamma_max] for s in scenarios])
    distance = np.hypot(*(goal - batch.final_state[:, P_R][:, :2]).T)
    return Sweep(
        base=base,
        axes=axes,
        scenarios=scenarios,
        metrics=batch.metrics,
        predicted=predicted,
        theorem=tuple(theorem),
        saturated_at_end=gain[:, 0] * distance > gain[:, 1],
        unstable=unstable,
        wall_s=wall,
        scenario_steps=sum(s.sim.n_steps for s in scenarios),
        coarse=tuple(coarse),
        convergence=batch.convergence,
    )


def refuse_members(
    unstable: tuple[Sequence[tuple[str, ...]], bool, str],
    coarse: tuple[Sequence[tuple[str, ...]], bool],
    label: Callable[[int], str],
) -> None:
    """Raise :class:`UnstableSweepError` (first) or :class:`~aeroguide.sim.CoarseStepError`
    listing the first five refused members by ``label(j)`` and their reasons, unless allowed.

    Parameters
    ----------
    unstable : (reasons, allowed, what)
        The failed stability conditions per member, ``allow_unstable``, what they fail.
    coarse : (reasons, allowed)
        The failed step-size rules per member, ``allow_coarse_step``.
    label : callable
        Member index → ``"key=value, ..."``.
    """
    checks = (
        (*unstable, UnstableSweepError, "Pass allow_unstable=True to simulate them."),
        (*coarse, "have a step too coarse for their fastest modes", CoarseStepError,
         "Lower sim.dt / sim.control_dt, or pass allow_coarse_step=True."),
    )  # fmt: skip
    for reasons, allowed, what, error, hint in checks:
        bad = [j for j, u in enumerate(reasons) if u]
        if bad and not allowed:
            lines = [f"{len(bad)} of {len(reasons)} members {what}:"]
            lines += [f"  member {j} ({label(j)}): {'; '.join(reasons[j])}" for j in bad[:5]]
            if len(bad) > 5:
                lines.append(f"  ... and {len(bad) - 5} more")
            raise error("\n".join(lines), hint, bad, list(reasons))


def _simulate_chunk(scenarios: Sequence[Scenario]) -> BatchResult:
    """One batch of already checked members (the unit of work of an engine)."""
    return simulate_batch(scenarios, allow_unstable=True, allow_coarse_step=True)


def _warm() -> None:
    """Compile (or load from the cache) the batch kernel on a worker."""
    simulate_batch([Scenario().with_updates({"sim.duration": 0.1})])


def check_plot_metric(metric: str) -> None:
    """Raise :class:`ValueError` unless ``metric`` is one a sweep plot can draw (one of
    :data:`aeroguide.state.METRIC_NAMES`), naming the closest one and the valid ones.

    Examples
    --------
    >>> check_plot_metric("cable_force_planar_mean")
    >>> check_plot_metric("cable_force")
    Traceback (most recent call last):
    ...
    ValueError: not a metric of the sweep; did you mean cable_force_planar_mean? (metrics: ...)
    """
    if metric in METRIC_NAMES:
        return
    import difflib

    close = difflib.get_close_matches(metric, METRIC_NAMES, n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]}?" if close else ""
    raise ValueError(f"not a metric of the sweep{hint} (metrics: {', '.join(METRIC_NAMES)})")


def write_sweep(
    sweep: Sweep, out_dir: str | Path, *, plot_metric: str | None = None, overwrite: bool = False
) -> dict[str, Path]:
    """Write ``sweep.csv``, with ``plot_metric`` the figure ``sweep.png``
    (:func:`aeroguide.plots.plot_sweep`), and last ``sweep.json`` into ``out_dir``, all or
    nothing (a plot that cannot be drawn raises :class:`ValueError` before any file is
    written); files of these names are replaced only with ``overwrite``
    (:func:`aeroguide.io.output.write_files`)."""
    if plot_metric is not None:
        check_plot_metric(plot_metric)
    files: dict[str, Callable[[IO[bytes]], object]] = {}
    csv_text = sweep.to_csv()
    files["sweep.csv"] = lambda f: f.write(csv_text.encode())
    if plot_metric is not None:
        from aeroguide.plots import plot_sweep

        png = io.BytesIO()
        plot_sweep(sweep.rows(), sweep.axes, plot_metric).savefig(png, format="png", dpi=110)
        files["sweep.png"] = lambda f: f.write(png.getvalue())
    json_text = sweep.to_json()
    files["sweep.json"] = lambda f: f.write(json_text.encode())
    paths = write_files(out_dir, files, overwrite=overwrite)
    keys = {"sweep.csv": "csv", "sweep.png": "figure", "sweep.json": "json"}
    return {keys[name]: path for name, path in paths.items()}
