"""Population studies: every arm of the reproduction for N subjects drawn from a population.

The reproduction (:mod:`~aeroguide.experiments.reproduce`) has the paper's three subjects; a
population study draws ``N`` subjects from the documented model of
:mod:`aeroguide.realism.population` (medians: the nominal subject ``config.population``;
spreads: ``config.population_model``), runs every arm (the two laws at every instructed speed,
with the same gains, realism and time grid as the reproduction) for every subject, and asks,
per claim of :mod:`~aeroguide.experiments.claims`, **for how many subjects it holds**: the
claim is evaluated on that subject's runs alone (as the reproduction evaluates it on the mean
over its subjects), and the share of subjects ``k / N`` is given with its exact
(Clopper–Pearson) 95 % interval (:func:`scipy.stats.binomtest`), the subjects being
independent draws.

Randomness: subject ``i`` (0-based) owns ``SeedSequence(seed).spawn(N)[i]``; its traits come
from the child ``(i, 0)`` (:func:`aeroguide.realism.population.draw_members`), the sensor
noise at speed index ``k`` from ``(i, 1, k)`` (the same for both laws: common random numbers)
and the trial's gait phase of law ``j`` from ``(i, 2, k, j)``. A subject's runs are therefore a
function of ``(config, seed, i)`` alone.

**The unit of work** is :func:`run_chunk` ``(config, indices) → rows``: a pure function of its
arguments, whose rows do not depend on which other subjects share the chunk, so that any
engine may cut the subjects into any chunks and get the same rows; :func:`run_population`
runs the chunks on an :class:`~aeroguide.experiments.engine.Engine` (this process, where the
compiled loop runs each chunk's runs on every numba thread, or a Dask cluster).

Examples
--------
>>> cfg = ReproduceConfig().with_updates(
...     {"duration": 4.0, "window": 2.0, "speeds": [0.2], "b_a_gamma_h": [60.0]})
>>> rows = run_chunk(cfg, [1])
>>> [(r["controller"], r["subject"]) for r in rows]
[('gamma', 2), ('gamma_h', 2)]
>>> check_subject_count(0)
Traceback (most recent call last):
...
ValueError: subjects = 0 must be a whole number >= 1 (subjects drawn from the population)
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np

from aeroguide.experiments.claims import evaluate_claims
from aeroguide.experiments.engine import Engine, map_chunks
from aeroguide.experiments.reproduce import LAWS, ReproduceConfig, arm_run
from aeroguide.experiments.table import b_a_limits
from aeroguide.realism import Subject
from aeroguide.realism.population import (
    POPULATION_TRAITS,
    PopulationMember,
    draw_members,
    member_subject,
)
from aeroguide.sim.realistic import simulate_realistic_batch
from aeroguide.sim.realistic_result import REALISTIC_METRIC_NAMES, RealisticRun

__all__ = [
    "CI_METHOD",
    "RUN_COLUMNS",
    "SUBJECT_COLUMNS",
    "Population",
    "check_subject_count",
    "claim_shares",
    "member_runs",
    "rows_per_subject",
    "run_chunk",
    "run_population",
    "subject_rows",
    "subject_verdicts",
]

CI_METHOD = "exact"
"""``scipy.stats.BinomTestResult.proportion_ci`` method: Clopper–Pearson (never below the
nominal 95 % coverage)."""

RUN_COLUMNS = (
    "controller",
    "speed",
    "subject",
    "b_a",
    "b_h_nominal",
    "b_h_subject",
    "seed",
    *REALISTIC_METRIC_NAMES,
    "converged",
    "unsettled",
)
"""Keys of a run row (:func:`run_chunk`), the columns of ``results.csv``."""

SUBJECT_COLUMNS = ("subject", "m_h", *(f"{t}_factor" for t in POPULATION_TRAITS if t != "m_h"))
"""Trait columns of ``subjects.csv`` (then one verdict column per claim)."""


def check_subject_count(n) -> int:
    """``n`` as an int if it is a whole number >= 1, else :class:`ValueError` naming it."""
    ok = not isinstance(n, bool) and isinstance(n, int | np.integer) and n >= 1
    if not ok:
        raise ValueError(
            f"subjects = {n!r} must be a whole number >= 1 (subjects drawn from the population)"
        )
    return int(n)


def _noise_seed(seed: int, i: int, k: int) -> int:
    return int(np.random.SeedSequence(seed, spawn_key=(i, 1, k)).generate_state(1)[0])


def _phase(seed: int, i: int, k: int, j: int) -> float:
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i, 2, k, j)))
    return float(rng.uniform(0.0, 2.0 * np.pi))


def _subject(config: ReproduceConfig, m: PopulationMember, v: float, m_h: float) -> Subject:
    if config.subjects == "passive":  # the paper's mass–damper with the member's b_H and m_H
        t = m.traits
        b_h = config.gamma_xy / v * t.b_h_factor
        return Subject.passive(b_h, m_h=m_h * t.m_h_factor)
    return member_subject(m, config.population, v, config.gamma_xy)


def member_runs(
    config: ReproduceConfig, members: Sequence[PopulationMember]
) -> tuple[list[dict], list[RealisticRun]]:
    """The run descriptions and runs of ``members``, in order subject → speed → law."""
    base = config.base_scenario()
    info, runs = [], []
    for m in members:
        i = m.index - 1
        for k, v in enumerate(config.speeds):
            sub = _subject(config, m, v, base.human.m_h)
            for j in range(len(LAWS)):
                d, run = arm_run(config, base, j, k, m.index, sub, _noise_seed(config.seed, i, k),
                                 _phase(config.seed, i, k, j))  # fmt: skip
                info.append(d)
                runs.append(run)
    return info, runs


def run_chunk(
    config: ReproduceConfig, indices: Sequence[int], *, allow_coarse_step: bool = False
) -> list[dict]:
    """The run rows (:data:`RUN_COLUMNS`) of the subjects of draw ``indices`` (0-based).

    Pure: the rows depend on ``config``, ``allow_coarse_step`` and the indices only, each
    subject's rows on its own index only. The Γ_H arms above the sufficient bound b_A < 4 b_H
    run as in the reproduction (``allow_unstable``); a too coarse step is refused
    (:class:`aeroguide.sim.CoarseStepError`) unless ``allow_coarse_step``.
    """
    members = draw_members(config.population_model, config.seed, indices)
    info, runs = member_runs(config, members)
    if not runs:
        return []
    results = simulate_realistic_batch(
        runs,
        record_every=config.record_every,
        f_near=config.f_near,
        trajectory=False,  # the rows need the metrics and the convergence check only
        allow_unstable=True,
        allow_coarse_step=allow_coarse_step,
    )
    rows = []
    for d, res in zip(info, results, strict=True):
        unsettled = [k for k, ok in res.convergence.flags.items() if not ok]
        metrics = {k: float(res.metrics[k]) for k in REALISTIC_METRIC_NAMES}
        rows.append({**d, **metrics, "converged": not unsettled, "unsettled": unsettled})
    return rows


@dataclass(frozen=True, eq=False)
class Population:
    """Outcome of :func:`run_population`.

    Attributes
    ----------
    config : ReproduceConfig
    n_subjects : int
    runs : list of dict
        One row per run (:data:`RUN_COLUMNS`), in order subject → speed → law.
    members : list of PopulationMember
        The drawn subjects, in order.
    elapsed : float
        Wall time of the simulations [s].
    chunk : int or None
        Subjects per chunk used (``None``: the Dask engine's default, 4 tasks per worker; the
        rows do not depend on it).
    engine : str
        ``"local"`` or ``"dask"``.
    """

    config: ReproduceConfig
    n_subjects: int
    runs: list[dict]
    members: list[PopulationMember]
    elapsed: float
    chunk: int | None
    engine: str = "local"


def rows_per_subject(
    config: ReproduceConfig, indices: Sequence[int], *, allow_coarse_step: bool = False
) -> list[list[dict]]:
    """:func:`run_chunk`'s rows grouped per subject of ``indices``, in order (the per-item map
    of :func:`~aeroguide.experiments.engine.map_chunks`)."""
    rows = run_chunk(config, indices, allow_coarse_step=allow_coarse_step)
    by: dict[int, list[dict]] = {i + 1: [] for i in indices}
    for r in rows:
        by[r["subject"]].append(r)
    return [by[i + 1] for i in indices]


def _warm() -> None:
    """Compile (or load from the cache) the realistic loop on a worker: one short run."""
    cfg = ReproduceConfig().with_updates(
        {"duration": 1.0, "window": 0.5, "speeds": [0.2], "b_a_gamma_h": [60.0]}
    )
    run_chunk(cfg, [0])


def run_population(
    config: ReproduceConfig,
    n_subjects: int,
    *,
    chunk: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    allow_coarse_step: bool = False,
    engine: Engine | None = None,
) -> Population:
    """Run every arm for ``n_subjects`` subjects, ``chunk`` subjects at a time.

    Parameters
    ----------
    config : ReproduceConfig
        Arms, gains, realism, seed and the population (``population``, ``population_model``).
    n_subjects : int
        Whole number >= 1 (:func:`check_subject_count`).
    chunk : int, optional
        Subjects per call of :func:`run_chunk` (default: the engine's ``chunk``, else locally
        2 × the numba threads — a subject's six 160 s runs keep about 23 MB of samples —
        and on Dask 4 tasks per worker); the rows do not depend on it.
    progress : callable ``(done, total)``, optional
        Called with the runs done after each chunk.
    allow_coarse_step : bool
        As :func:`run_chunk`.
    engine : Engine, optional
        Where the chunks run (default: this process).
    """
    import numba

    n = check_subject_count(n_subjects)
    engine = engine or Engine()
    if chunk is None and engine.chunk is None and engine.name == "local":
        chunk = 2 * numba.get_num_threads()
    if chunk is not None:
        engine = engine.model_copy(update={"chunk": check_subject_count(chunk)})
    per_subject = len(config.speeds) * len(LAWS)
    report = None if progress is None else (lambda d, _: progress(d * per_subject, n * per_subject))
    fn = partial(rows_per_subject, config, allow_coarse_step=allow_coarse_step)
    t0 = time.perf_counter()
    grouped = map_chunks(fn, range(n), engine, warm=_warm, progress=report)
    elapsed = time.perf_counter() - t0
    rows = [r for g in grouped for r in g]
    members = draw_members(config.population_model, config.seed, range(n))
    return Population(config, n, rows, members, float(elapsed), engine.chunk, engine.name)


def subject_verdicts(runs: list[dict], config: ReproduceConfig) -> dict[int, dict[str, bool]]:
    """Per subject number, whether each claim holds on that subject's runs alone."""
    by: dict[int, list[dict]] = {}
    for r in runs:
        by.setdefault(r["subject"], []).append(r)
    limits = b_a_limits(config)
    return {
        k: {c["id"]: c["verdict"] == "confirmed" for c in
            evaluate_claims(rs, config.gamma_xy, limits)}
        for k, rs in sorted(by.items())
    }  # fmt: skip


def claim_shares(runs: list[dict], config: ReproduceConfig) -> list[dict]:
    """The claims on the means over all subjects (:func:`~.claims.evaluate_claims`), each
    with ``subjects_confirmed`` (k), ``subjects`` (N), ``share`` (k / N) and ``share_ci95``
    (the exact 95 % interval, :data:`CI_METHOD`)."""
    from scipy.stats import binomtest

    verdicts = subject_verdicts(runs, config)
    out = []
    for c in evaluate_claims(runs, config.gamma_xy, b_a_limits(config)):
        flags = [v[c["id"]] for v in verdicts.values() if c["id"] in v]
        k, n = sum(flags), len(flags)
        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method=CI_METHOD)
        out.append({**c, "subjects_confirmed": k, "subjects": n, "share": k / n,
                    "share_ci95": [float(ci.low), float(ci.high)]})  # fmt: skip
    return out


def subject_rows(pop: Population) -> list[dict]:
    """One row per subject: :data:`SUBJECT_COLUMNS` (body mass [kg], trait factors [-]) and
    the subject's verdict per claim (``True``: holds)."""
    verdicts = subject_verdicts(pop.runs, pop.config)
    m_h = pop.config.population.m_h
    rows = []
    for m in pop.members:
        t = m.traits
        factors = {f"{name}_factor": getattr(t, f"{name}_factor") for name in POPULATION_TRAITS
                   if name not in ("pace", "m_h")}  # fmt: skip
        rows.append({"subject": m.index, "m_h": m_h * t.m_h_factor,
                     "pace_factor": m.pace_factor, **factors, **verdicts[m.index]})  # fmt: skip
    return rows
