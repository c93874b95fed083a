"""``--engine``, ``--scheduler``, ``--workers``, ``--chunk``: where a study's runs execute
(:mod:`aeroguide.experiments.engine`), and a progress bar across the cluster's workers."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Annotated

import typer

from aeroguide.cli.common import fail
from aeroguide.experiments.engine import ENGINES, Engine

__all__ = ["ChunkOpt", "EngineOpt", "SchedulerOpt", "WorkersOpt", "engine_from", "progress_bar"]

EngineOpt = Annotated[
    str,
    typer.Option(
        "--engine",
        metavar="NAME",
        help="Where the runs execute: local (this process) or dask (a Dask cluster: the "
        "dask extra; a local cluster without --scheduler). Results are identical.",
    ),
]
SchedulerOpt = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        metavar="ADDR",
        help="--engine dask: address of a running Dask scheduler (tcp://host:8786).",
        show_default=False,
    ),
]
WorkersOpt = Annotated[
    int | None,
    typer.Option(
        "--workers",
        help="--engine dask without --scheduler: worker processes of the local cluster "
        "(default: the number of cores).",
        show_default=False,
    ),
]
ChunkOpt = Annotated[
    int | None,
    typer.Option(
        "--chunk",
        help="Runs per task (one vectorised batch each); default: 4 tasks per worker.",
        show_default=False,
    ),
]


def engine_from(
    command: str, engine: str, scheduler: str | None, workers: int | None, chunk: int | None
) -> Engine:
    """The :class:`Engine` of ``command``'s options; exit 2 naming the option and the rule on
    a bad value or combination."""
    if engine not in ENGINES:
        fail([f"aeroguide: error: --engine={engine!r}: must be one of {', '.join(ENGINES)}"])
    if engine != "dask" and (scheduler is not None or workers is not None):
        name = "--scheduler" if scheduler is not None else "--workers"
        fail([f"aeroguide: error: {name}: only with --engine dask"])
    if scheduler is not None and workers is not None:
        fail([f"aeroguide: error: --workers={workers}: a running --scheduler has its own"])
    for name, value in (("--workers", workers), ("--chunk", chunk)):
        if value is not None and value < 1:
            fail([f"aeroguide: error: {name}={value}: must be a positive integer"])
    if engine == "dask":
        from aeroguide.cli.extras import require_extra

        require_extra(f"{command} --engine dask", "dask")
    return Engine(name=engine, scheduler=scheduler, workers=workers, chunk=chunk)


@contextmanager
def progress_bar(label: str, enabled: bool) -> Iterator[Callable[[int, int], None] | None]:
    """A ``progress(done, total)`` callback drawing a rich bar on stderr (``None`` if not
    ``enabled``)."""
    if not enabled:
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    with Progress(
        f"[bold]{label}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=Console(stderr=True),
        transient=True,
    ) as bar:
        task = bar.add_task(label, total=None)

        def update(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield update
