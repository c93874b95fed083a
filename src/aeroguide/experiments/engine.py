"""Where the runs of a sweep or a population execute: this process, or a Dask cluster.

A study is a list of independent *items* (sweep members, subjects) and a pure function
``fn(items) -> list`` that runs a chunk of them (vectorised inside: one batch call per chunk)
and returns one result per item, in order. :func:`map_chunks` splits the items into chunks,
runs them on the chosen :class:`Engine` and concatenates the results in item order:

- ``local``: one call in this process (the compiled batch uses this machine's cores);
- ``dask``: one task per chunk on a ``distributed`` cluster — a running scheduler at
  ``scheduler`` (any cluster: ``dask-jobqueue``, Kubernetes, ``dask scheduler`` by hand) or,
  without one, a :class:`distributed.LocalCluster` of ``workers`` processes with one thread
  each. Every worker first runs ``warm`` (compile or load the numba cache once per process)
  and keeps numba to one thread (the cluster's processes are the parallelism).

Results do not depend on the engine or the chunking as long as ``fn`` is a per-item map
(each batch lane is independent of the others; randomness comes per item from
:meth:`numpy.random.SeedSequence.spawn`, never from a chunk's position). The tests check it
byte for byte on the CSV files (``tests/experiments/test_engine.py``).

Examples
--------
>>> map_chunks(_square, [1, 2, 3, 4, 5], Engine(chunk=2))
[1, 4, 9, 16, 25]
>>> chunk_ranges(5, 2)
[range(0, 2), range(2, 4), range(4, 5)]
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, PositiveInt

__all__ = ["ENGINES", "Engine", "chunk_ranges", "map_chunks", "run_chunks"]

ENGINES = ("local", "dask")
"""Engine names accepted by ``--engine``."""


class Engine(BaseModel):
    """Where and in what pieces a study runs (``--engine``, ``--scheduler``, ``--workers``,
    ``--chunk``)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: Literal["local", "dask"] = Field("local", description="local process or Dask")
    scheduler: str | None = Field(
        None, description="dask: address of a running scheduler (tcp://host:8786); None: local"
    )
    workers: PositiveInt | None = Field(
        None, description="dask without scheduler: LocalCluster worker processes (default: cores)"
    )
    chunk: PositiveInt | None = Field(
        None, description="items per task (default: all at once locally, 4 tasks per worker)"
    )


def chunk_ranges(n: int, size: int) -> list[range]:
    """Consecutive index ranges of at most ``size`` items covering ``range(n)``."""
    return [range(i, min(i + size, n)) for i in range(0, n, size)]


def _square(items: Sequence[int]) -> list[int]:
    """Doctest helper: a per-item map."""
    return [i * i for i in items]


def _worker_setup(warm: Callable[[], Any] | None):
    """A ``distributed`` worker plugin: one numba thread per process, then ``warm`` — on
    every worker, those that join later included."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class Setup(WorkerPlugin):
        name = "aeroguide-setup"

        def setup(self, worker) -> None:
            import numba

            numba.set_num_threads(1)
            if warm is not None:
                warm()

    return Setup()


def map_chunks(
    fn: Callable[[Sequence[Any]], list[Any]],
    items: Sequence[Any],
    engine: Engine | None = None,
    *,
    warm: Callable[[], Any] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[Any]:
    """``fn`` over ``items`` in chunks on ``engine``; the results in item order.

    Parameters
    ----------
    fn : callable
        ``fn(chunk) -> list`` with one result per item of the chunk; must be importable by
        the workers (a module-level function of an installed package, or a
        :func:`functools.partial` of one).
    items : sequence
        The items (picklable).
    engine : Engine, optional
        Default: ``Engine()`` (local, one chunk).
    warm : callable, optional
        Run once on every Dask worker before its first task (compile/load the numba cache).
    progress : callable, optional
        ``progress(done, total)`` in items, after each finished chunk (in completion order).

    Raises
    ------
    ValueError
        If ``fn`` does not return one result per item of a chunk.
    """
    items = list(items)
    ranges, results = run_chunks(fn, items, engine, warm=warm, progress=progress)
    out: list[Any] = []
    for r, res in zip(ranges, results, strict=True):
        if len(res) != len(r):
            raise ValueError(f"a chunk of {len(r)} items returned {len(res)} results")
        out += list(res)
    return out


def run_chunks(
    fn: Callable[[Sequence[Any]], Any],
    items: Sequence[Any],
    engine: Engine | None = None,
    *,
    warm: Callable[[], Any] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[list[range], list[Any]]:
    """``fn(chunk)`` for each chunk of ``items`` on ``engine``: the chunks' index ranges and
    their results, in chunk order (for results that are one object per chunk, e.g. a batch
    result to concatenate). Arguments as :func:`map_chunks`."""
    engine = engine or Engine()
    items = list(items)
    if not items:
        return [], []
    if engine.name == "local":
        ranges = chunk_ranges(len(items), engine.chunk or len(items))
        results = []
        for r in ranges:
            results.append(fn([items[i] for i in r]))
            if progress is not None:
                progress(r.stop, len(items))
        return ranges, results
    return _run_dask(fn, items, engine, warm, progress)


def _run_dask(fn, items, engine: Engine, warm, progress) -> tuple[list[range], list[Any]]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError as e:  # pragma: no cover - depends on the install
        raise ImportError(
            "engine 'dask' needs the dask extra: pip install 'aeroguide[dask]'"
        ) from e
    cluster = None
    if engine.scheduler is None:
        cluster = LocalCluster(
            n_workers=engine.workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            host="127.0.0.1",
        )
    try:
        with Client(engine.scheduler or cluster) as client:
            n_workers = max(1, len(client.scheduler_info()["workers"]))
            size = engine.chunk or max(1, -(-len(items) // (4 * n_workers)))
            ranges = chunk_ranges(len(items), size)
            client.register_plugin(_worker_setup(warm))
            futures = client.map(fn, [[items[i] for i in r] for r in ranges], pure=False)
            size_of = {f.key: len(r) for f, r in zip(futures, ranges, strict=True)}
            done = 0
            for f in as_completed(futures):
                done += size_of[f.key]
                if progress is not None:
                    progress(done, len(items))
            results = client.gather(futures)
    finally:
        if cluster is not None:
            cluster.close()
    return ranges, list(results)
