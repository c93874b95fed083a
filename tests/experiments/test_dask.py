"""The Dask engine on a 2-worker LocalCluster gives the local engine's files byte for byte
(issue 12: "a small sweep and a small population ... the same CSV as the local engine")."""

from __future__ import annotations

import pytest

from aeroguide.experiments.engine import Engine
from aeroguide.experiments.population import run_population
from aeroguide.experiments.population_report import results_csv
from aeroguide.experiments.reproduce import ReproduceConfig

distributed = pytest.importorskip("distributed")

SHORT = ReproduceConfig().with_updates(
    {"duration": 3.0, "window": 1.5, "speeds": [0.1, 0.2], "b_a_gamma_h": [100.0, 60.0]}
)


@pytest.fixture(scope="module")
def scheduler():
    """One cluster for the module's tests (its start-up dominates their time)."""
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
        host="127.0.0.1",
    ) as cluster:  # fmt: skip
        yield cluster.scheduler_address


def test_population_on_two_workers_gives_the_local_csv(scheduler):
    local = run_population(SHORT, 5)
    seen = []
    remote = run_population(
        SHORT, 5, engine=Engine(name="dask", scheduler=scheduler, chunk=2),
        progress=lambda d, n: seen.append((d, n)),
    )  # fmt: skip
    assert results_csv(remote.runs) == results_csv(local.runs)  # byte for byte
    assert remote.engine == "dask" and seen[-1] == (20, 20)
