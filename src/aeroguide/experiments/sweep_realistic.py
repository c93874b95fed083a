"""Realistic sweeps: a grid over scenario, realism and subject keys, simulated with sensing,
estimation, vehicle tracking and walking subjects (``aeroguide sweep --realistic``).

:func:`run_realistic_sweep` takes a base scenario, its realism settings
(:class:`~aeroguide.realism.settings.RealismSettings`, the ``[realism]`` section) and axes whose
keys are scenario keys (``controller.b_a``, ``human.b_h``, ``sim.seed``, ...) or realism keys
``realism.*`` (``realism.sensing.force.latency``, ``realism.estimator.method``,
``realism.subject.kind``, ``realism.subject.speed``, ...). Every combination is one member,
in grid order (last axis fastest): its scenario and its realism (each distinct realism
validated once; a bad value names the axis, the value and the rule). The members run as
:func:`aeroguide.sim.realistic.simulate_realistic_batch` batches (the compiled loop, parallel
over the runs: one batch per time grid and window, so a chunk's runs never depend on the
other runs of the chunk) without a trajectory, on an :class:`~aeroguide.experiments.engine.
Engine`; each member's metrics are those ``aeroguide simulate --realistic --json`` gives for
its scenario and realism, bit for bit.

**Seeds.** Without ``seeds`` every member draws its sensor noise from the scenario's
``sim.seed`` (common random numbers: two members differ by their axes only). ``seeds=N``
repeats every grid point ``N`` times, as a last axis ``sim.seed`` whose values are
``SeedSequence(sim.seed).spawn(N)[r].generate_state(1)[0]``, ``r = 0 .. N-1`` (replicate
``r`` has the same noise seed at every grid point); the seed of each row is in its
``sim.seed`` column, so ``simulate --realistic --set sim.seed=...`` reruns it. The seeds are
drawn before the members are cut into chunks, so no engine or chunking changes them.

**Gating** (the ``stable`` column; a member that fails is refused unless
``allow_unstable``), as ``simulate --realistic`` gates one run: the paper's required
conditions on the scenario with the subject's m_H and b_H (every b_H step, adaptation at its
fallback b_A), and **the loop as it flies**: the guidance node's sampled loop with the
member's sensors, estimator and tracking, linearised about its operating point, must be
exactly stable (:func:`aeroguide.analysis.node_loop.node_spectrum`, one vectorised call per
realism). There a reactive subject is its m_H and b_H as the mass–damper, as in ``aeroguide
stability --realistic`` (``simulate --realistic`` puts the subject's cues in the loop too,
:mod:`aeroguide.analysis.subject_loop`, at ≈ 0.2 s per run). The step-size rules include the
tracking model's modes (``allow_coarse_step``).

**Columns** (:meth:`RealisticSweep.rows`): the axes; ``stable`` (the gating above); the
realistic metrics
(:data:`aeroguide.sim.realistic_result.REALISTIC_METRIC_NAMES`, the adaptation metrics when
a member adapts), ``node_rejected`` (messages the guidance node refused as out of its input
limits); the theorem's ``predicted_*`` values for an ideal-sensing passive human
(NaN for a reactive subject, whose speed keeping is not the paper's mass–damper);
``theorem``; ``saturated_at_end``; ``settled`` (every metric passed the single-run drift test
of :mod:`aeroguide.analysis.convergence` on the window's samples, as ``simulate
--realistic`` checks it).

Examples
--------
>>> from aeroguide import Scenario
>>> from aeroguide.realism.settings import RealismSettings
>>> base = Scenario().with_updates(
...     {"sim.duration": 4.0, "sim.dt": 0.00125, "sim.control_dt": 0.01, "robot.b_a": 25.0})
>>> sw = run_realistic_sweep(base, RealismSettings(),
...     {"realism.sensing.force.latency": [0.0025, 0.02]}, seeds=2)
>>> [(r["realism.sensing.force.latency"], r["sim.seed"]) for r in sw.rows()][:2]
[(0.0025, 3757552657), (0.0025, 673228719)]
>>> check_axes({"realism.subject.kind": ["reactive"]}, realistic=False)
Traceback (most recent call last):
...
ValueError: --axis realism.subject.kind: value 'reactive': a realism key needs --realistic
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from aeroguide.experiments.engine import Engine, map_chunks
from aeroguide.experiments.stability_map import _realism
from aeroguide.experiments.sweep import (
    MAX_MEMBERS,
    Sweep,
    _predictions,
    _value_at,
    refuse_members,
)
from aeroguide.io.output import to_json_safe
from aeroguide.params import Scenario, dotted_grid
from aeroguide.sim import realistic_layout as RL
from aeroguide.sim.adaptation_result import gated_scenarios
from aeroguide.sim.gating import coarse_reasons_of, unstable_reasons_of
from aeroguide.sim.realistic_result import RealisticRun
from aeroguide.sim.recording import CHECK_SAMPLES
from aeroguide.state import METRIC_NAMES

__all__ = [
    "PREFIX",
    "RealisticSweep",
    "RunsCheck",
    "check_axes",
    "run_realistic_sweep",
    "spawned_seeds",
]

BATCH_BYTES = 64 * 2**20
"""About the most memory a batch's sensor noise and window records take [bytes]."""

PREFIX = "realism."
"""Axis keys with this prefix set the member's realism (``[realism]``), the others its
scenario."""


def check_axes(axes: Mapping[str, Sequence[Any]], *, realistic: bool) -> None:
    """Raise :class:`ValueError` naming the first ``realism.*`` axis, its first value and the
    rule, unless ``realistic`` (an ideal sweep has no realism)."""
    if realistic:
        return
    for key, values in axes.items():
        if key == "realism" or key.startswith(PREFIX):
            first = next(iter(values), None)
            raise ValueError(f"--axis {key}: value {first!r}: a realism key needs --realistic")


def spawned_seeds(seed: int, n: int) -> list[int]:
    """The ``n`` noise seeds of the replicates (module notes), each a function of ``(seed,
    r)`` alone.

    Examples
    --------
    >>> spawned_seeds(0, 3)[:2] == spawned_seeds(0, 2)
    True
    """
    if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
        raise ValueError(f"--seeds {n!r}: must be a whole number >= 1")
    return [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(seed).spawn(n)]


@dataclass(frozen=True, eq=False)
class RunsCheck:
    """The single-run convergence check of every member (``Sweep.convergence`` of a
    realistic sweep; the ideal one's :class:`~aeroguide.sim.halves.HalvesCheck` shape).

    Attributes
    ----------
    flags : dict of str to numpy.ndarray of bool
        Every metric of :data:`aeroguide.state.METRIC_NAMES`: settled, shape (m,).
    lines : tuple of tuple of str
        Per member, why its unsettled metrics are unsettled (empty when settled).
    test : str
        What was checked (in the CLI's warning).
    """

    flags: dict[str, np.ndarray]
    lines: tuple[tuple[str, ...], ...]
    test: str = "the drift test of each run on its window's samples"

    @property
    def converged(self) -> np.ndarray:
        """Whether every metric of a member passed, shape (m,)."""
        return np.logical_and.reduce([self.flags[m] for m in METRIC_NAMES])

    def describe(self, j: int) -> list[str]:
        """One line per unsettled metric of member ``j``."""
        return list(self.lines[j])


@dataclass(frozen=True, eq=False)
class RealisticSweep(Sweep):
    """A :class:`~aeroguide.experiments.sweep.Sweep` of realistic runs (module notes).

    Attributes
    ----------
    base_realism : RealismSettings or None
        The base ``[realism]``.
    realisms : tuple of RealismSettings
        Each member's realism (shared objects where equal).
    extra : dict of str to numpy.ndarray
        The metrics beyond :data:`aeroguide.state.METRIC_NAMES`, shape (m,), NaN where a
        member has none (adaptation metrics of a member that does not adapt).
    seeds : int or None
        Replicates per grid point (``--seeds``); ``None``: every member at ``sim.seed``.
    """

    base_realism: Any = None
    realisms: tuple[Any, ...] = ()
    extra: dict[str, np.ndarray] | None = None
    seeds: int | None = None

    def _value(self, j: int, key: str) -> Any:
        if key.startswith(PREFIX):
            return _value_at(self.realisms[j], key[len(PREFIX) :])
        return _value_at(self.scenarios[j], key)

    def _metric_columns(self) -> dict[str, list[Any]]:
        columns = super()._metric_columns()
        for name, v in (self.extra or {}).items():
            columns[name] = [int(x) if name in _COUNTS else x for x in np.asarray(v).tolist()]
        return columns

    def idle_axes(self) -> list[str]:
        """Warnings for the ``realism.subject.*`` axes that change no member: every member's
        subject is passive (the scenario's human), which reads only ``kind``."""
        if any(r.subject.kind != "passive" for r in self.realisms):
            return []
        return [
            f"{k}: changes nothing, every member's subject is passive (realism.subject.kind "
            "= 'passive': the scenario's human)"
            for k in self.axes
            if k.startswith(PREFIX + "subject.") and k != PREFIX + "subject.kind"
        ]

    def to_dict(self) -> dict[str, Any]:
        """:meth:`Sweep.to_dict` with ``realistic``, the base ``realism`` and ``seeds``."""
        d = super().to_dict()
        rows = d.pop("rows")
        realism = None if self.base_realism is None else self.base_realism.model_dump(mode="json")
        head = to_json_safe({"realistic": True, "realism": realism, "seeds": self.seeds})
        return {**d, **head, "rows": rows}


_COUNTS = ("stop_and_go_cycles", "gate_stops", "node_rejected")
"""Whole-number columns (written as integers)."""


def run_realistic_sweep(
    base: Scenario,
    settings: Any,
    axes: Mapping[str, Sequence[Any]],
    *,
    seeds: int | None = None,
    allow_unstable: bool = False,
    allow_coarse_step: bool = False,
    engine: Engine | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> RealisticSweep:
    """Simulate every combination of ``axes`` over ``base`` and ``settings`` (module notes).

    Parameters
    ----------
    base : Scenario
    settings : aeroguide.realism.settings.RealismSettings
        The base realism; ``realism.*`` axes change it.
    axes : mapping of str to sequence
        Dotted keys to their values (scenario keys, ``realism.*`` keys).
    seeds : int, optional
        Replicates per grid point with spawned noise seeds (module notes).
    allow_unstable, allow_coarse_step, engine, progress
        As :func:`aeroguide.experiments.sweep.run_sweep`.

    Raises
    ------
    ValueError
        An empty axis, too many members, an invalid member (pydantic's error names the
        path), a bad realism value (naming the axis), ``seeds`` with a ``sim.seed`` axis, or
        a member the realistic simulator rejects (e.g. a latency not a whole number of steps).
    UnstableSweepError, aeroguide.sim.CoarseStepError
        As :func:`~aeroguide.experiments.sweep.run_sweep`, with the subjects' m_H and b_H and
        the loop as it flies (module notes, "Gating").
    """
    axes = {k: list(v) for k, v in axes.items()}
    for key, values in axes.items():
        if not values:
            raise ValueError(f"axis {key!r} has no values")
    if seeds is not None:
        if "sim.seed" in axes:
            raise ValueError(f"--seeds {seeds}: sim.seed is already an axis")
        axes["sim.seed"] = spawned_seeds(base.sim.seed, seeds)
    n = math.prod(len(v) for v in axes.values())
    if n > MAX_MEMBERS:
        raise ValueError(f"the sweep has {n} members; at most {MAX_MEMBERS} are allowed")
    scenarios, realisms = _members(base, settings, axes)
    runs = _runs(scenarios, realisms)
    unstable, coarse = _reasons(runs)
    refuse_members(
        (unstable, allow_unstable, "are not certified stable (the paper's conditions with the "
         "subject's m_H and b_H, the loop as it flies)"),
        (coarse, allow_coarse_step),
        lambda j: ", ".join(f"{k}={v!r}" for k, v in _axis_values(axes, j).items()),
    )  # fmt: skip
    t0 = time.perf_counter()
    out = map_chunks(_simulate_chunk, runs, engine, warm=_warm, progress=progress)
    wall = time.perf_counter() - t0
    names = list(dict.fromkeys(k for o in out for k in o[0]))
    metric = {k: np.array([o[0].get(k, math.nan) for o in out], float) for k in names}
    final = np.array([o[1] for o in out])
    passive = np.array([r.subject is None for r in runs])
    predicted, theorem = _predictions([r.scenario for r in runs])
    for k in predicted:
        predicted[k][~passive] = math.nan
    theorem = [t if p else "" for t, p in zip(theorem, passive, strict=True)]
    goal = np.array([s.reference.p_h[:2] for s in scenarios])
    gain = np.array([[s.controller.k_h, s.controller.gamma_max] for s in scenarios])
    distance = np.hypot(*(goal - final[:, RL.S_PV : RL.S_PV + 2]).T)
    flags = {m: np.array([o[2][i] for o in out], bool) for i, m in enumerate(METRIC_NAMES)}
    return RealisticSweep(
        base=base,
        axes=axes,
        scenarios=tuple(scenarios),
        metrics={k: metric[k] for k in METRIC_NAMES},
        predicted=predicted,
        theorem=tuple(theorem),
        saturated_at_end=gain[:, 0] * distance > gain[:, 1],
        unstable=tuple(unstable),
        wall_s=wall,
        scenario_steps=sum(s.sim.n_steps for s in scenarios),
        coarse=tuple(coarse),
        convergence=RunsCheck(flags, tuple(o[3] for o in out)),
        base_realism=settings,
        realisms=tuple(realisms),
        extra={k: v for k, v in metric.items() if k not in METRIC_NAMES},
        seeds=seeds,
    )


def _axis_values(axes: Mapping[str, list[Any]], j: int) -> dict[str, Any]:
    """The axis values of member ``j`` in grid order (last axis fastest)."""
    shape = [len(v) for v in axes.values()]
    idx = np.unravel_index(j, shape)
    return {k: axes[k][int(i)] for k, i in zip(axes, idx, strict=True)}


def _members(base: Scenario, settings: Any, axes: dict[str, list[Any]]):
    """Each member's scenario and realism, in grid order; each distinct scenario part
    (:func:`aeroguide.params.dotted_grid`) and realism part validated once."""
    keys = list(axes)
    r_at = [i for i, k in enumerate(keys) if k.startswith(PREFIX)]
    s_at = [i for i, k in enumerate(keys) if not k.startswith(PREFIX)]
    s_grid = dotted_grid(base, {keys[i]: axes[keys[i]] for i in s_at})
    shape = [len(v) for v in axes.values()]
    idx = np.indices(shape).reshape(len(shape), -1)  # grid order, last axis fastest
    s_flat = np.ravel_multi_index(idx[s_at], [shape[i] for i in s_at]) if s_at else None
    r_cache: dict[tuple, Any] = {}
    scenarios, realisms = [], []
    for j in range(idx.shape[1]):
        scenarios.append(s_grid[0 if s_flat is None else int(s_flat[j])])
        key = tuple(int(idx[i, j]) for i in r_at)
        if key not in r_cache:
            r_cache[key] = _realism(
                settings, tuple((keys[i], axes[keys[i]][k]) for i, k in zip(r_at, key, strict=True))
            )
        realisms.append(r_cache[key])
    return scenarios, realisms


def _runs(scenarios: Sequence[Scenario], realisms: Sequence[Any]) -> list[RealisticRun]:
    """The members as runs: subject and :class:`~aeroguide.realism.Realism` built once per
    distinct realism (and ``γ_max``, which a reactive subject's b_H depends on)."""
    cache: dict[tuple, tuple] = {}
    out = []
    for s, r in zip(scenarios, realisms, strict=True):
        key = (id(r), s.controller.gamma_max)
        if key not in cache:
            cache[key] = (r.subject.build(s), r.realism())
        subject, realism = cache[key]
        out.append(RealisticRun(s, subject, realism))
    return out


def _reasons(runs: Sequence[RealisticRun]):
    """The failed stability conditions and step-size rules per run, as
    :func:`aeroguide.sim.realistic.gate_runs` checks them (the subject's m_H and b_H, every
    b_H step, the tracking model's modes), and the loop as it flies (:func:`_loop_reasons`)."""
    flat: list[Scenario] = []
    owner: list[int] = []
    for j, r in enumerate(runs):
        s = r.scenario
        if r.subject is not None:
            s = s.with_updates({"human.m_h": r.subject.m_h, "human.b_h": r.subject.b_h})
        for g in gated_scenarios(s):
            flat.append(g)
            owner.append(j)
    unstable_flat = unstable_reasons_of(flat)
    by_tracking: dict[Any, list[int]] = {}
    for i, j in enumerate(owner):
        trk = runs[j].realism.tracking
        by_tracking.setdefault(None if trk.is_ideal else (trk.k_p, trk.k_v), []).append(i)
    coarse_flat: list[tuple[str, ...]] = [()] * len(flat)
    for tracking, idx in by_tracking.items():
        for i, why in zip(idx, coarse_reasons_of([flat[i] for i in idx], tracking), strict=True):
            coarse_flat[i] = why
    unstable: list[tuple[str, ...]] = [()] * len(runs)
    coarse: list[tuple[str, ...]] = [()] * len(runs)
    for i, j in enumerate(owner):
        unstable[j] = tuple(dict.fromkeys((*unstable[j], *unstable_flat[i])))
        coarse[j] = tuple(dict.fromkeys((*coarse[j], *coarse_flat[i])))
    for j, why in enumerate(_loop_reasons(runs)):
        unstable[j] += why
    return unstable, coarse


def _loop_reasons(runs: Sequence[RealisticRun]) -> list[tuple[str, ...]]:
    """Per run, ``("the loop as it flies ... has spectral radius r > 1 ...",)`` when the
    guidance node's sampled loop with the run's sensors, estimator and tracking, linearised
    about the operating point with the subject's m_H and b_H as the mass–damper, is unstable
    (:func:`aeroguide.analysis.node_loop.node_spectrum`, the exact verdict of ``aeroguide
    stability --realistic``); empty otherwise or when the timing does not fit the linear
    model (the simulator reports that). One vectorised call per realism and operating
    point, each distinct member once (replicates differ by ``sim.seed`` only)."""
    from aeroguide.analysis.linear_report import _point
    from aeroguide.analysis.node_loop import node_spectrum

    groups: dict[tuple, dict[tuple, list[int]]] = {}
    linear: dict[tuple, Scenario] = {}
    for j, r in enumerate(runs):
        s = r.scenario
        if r.subject is not None:
            s = s.with_updates({"human.m_h": r.subject.m_h, "human.b_h": r.subject.b_h})
        sim = s.sim.model_dump(exclude={"seed"})
        key = (*(id(getattr(s, f)) for f in type(s).model_fields if f != "sim"), repr(sim))
        if r.subject is not None:
            key += (r.subject.m_h, r.subject.b_h)
        linear.setdefault(key, s)
        groups.setdefault((id(r.realism), _point(s)), {}).setdefault(key, []).append(j)
    out: list[tuple[str, ...]] = [()] * len(runs)
    for (_, point), members in groups.items():
        keys = list(members)
        realism = runs[next(iter(members.values()))[0]].realism
        try:
            sp = node_spectrum([linear[k] for k in keys], realism, point)  # type: ignore[arg-type]
        except ValueError:
            continue
        for k, stable, radius in zip(keys, sp.stable, sp.radius, strict=True):
            if stable:
                continue
            why = (
                f"the loop as it flies (node, sensors, estimator, tracking; exact linear "
                f"analysis with the subject's m_H and b_H) has spectral radius {radius:.6g} > 1 "
                "per control period",
            )
            for j in members[k]:
                out[j] = why
    return out


def _batch_key(s: Scenario) -> tuple:
    """Runs that may share one batch: one time grid, window and recording period (a batch
    without a trajectory records from its earliest window on, so mixing windows would make
    a run's samples depend on its batch)."""
    return (s.sim.dt, s.sim.substeps, s.sim.n_steps, s.sim.method, s.sim.window,
            s.sim.record_every)  # fmt: skip


def _simulate_chunk(runs: Sequence[RealisticRun]) -> list[tuple]:
    """Per run ``(metrics, final state, settled flags, unsettled lines)``: the runs of one
    :func:`_batch_key` in :func:`~aeroguide.sim.realistic.simulate_realistic_batch` batches
    of :func:`_batch_size` (the unit of work of an engine; a per-run map, so any chunking
    gives the same results)."""
    groups: dict[tuple, list[int]] = {}
    for j, r in enumerate(runs):
        groups.setdefault(_batch_key(r.scenario), []).append(j)
    out: list[tuple] = [()] * len(runs)
    for members in groups.values():
        size = _batch_size(runs[members[0]].scenario)
        for idx in (members[i : i + size] for i in range(0, len(members), size)):
            _simulate_batch(runs, idx, out)
    return out


def _batch_size(s: Scenario) -> int:
    """Runs per batch: at most about :data:`BATCH_BYTES` of sensor noise (drawn before the
    loop: at most 12 numbers per physics step) and window records per batch, and at least one
    run per numba thread (a batch's runs share the threads)."""
    import numba

    span = min(CHECK_SAMPLES + 1, round(s.sim.window / s.sim.dt) // s.sim.record_every + 2)
    per_run = 8 * (12 * (s.sim.n_steps + 1) + RL.N_RR * span)
    return max(numba.get_num_threads(), BATCH_BYTES // per_run)


def _simulate_batch(runs: Sequence[RealisticRun], idx: list[int], out: list[tuple]) -> None:
    """One :func:`~aeroguide.sim.realistic.simulate_realistic_batch` of ``runs[idx]``; each
    run's outcome into ``out`` (its metrics, final state, settled flags, unsettled lines)."""
    from aeroguide.io.realistic_output import convergence_of
    from aeroguide.sim.realistic import simulate_realistic_batch

    batch = [runs[j] for j in idx]
    results = simulate_realistic_batch(
        batch, record_every=batch[0].scenario.sim.record_every, trajectory=False,
        allow_unstable=True, allow_coarse_step=True,
    )  # fmt: skip
    for j, res in zip(idx, results, strict=True):
        metrics = {**res.metrics, "node_rejected": res.node["rejected"]}
        conv, why = convergence_of(res)
        if conv is None:
            flags, lines = (False,) * len(METRIC_NAMES), (why.removeprefix("unsettled: "),)
        else:
            flags = tuple(bool(conv.flags[m]) for m in METRIC_NAMES)
            lines = tuple(w.removeprefix("unsettled: ") for w in conv.warnings())
        out[j] = (metrics, np.asarray(res.final_state, float), flags, lines)


def _warm() -> None:
    """Compile (or load from the cache) the realistic loop on a worker: one short run."""
    from aeroguide.sim.realistic import simulate_realistic

    s = Scenario().with_updates({"sim.duration": 0.1, "sim.dt": 0.00125, "sim.control_dt": 0.01})
    simulate_realistic(s, trajectory=False)
