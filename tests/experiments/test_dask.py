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


def test_sweep_on_two_workers_gives_the_local_csv(scheduler):
    from aeroguide import Scenario
    from aeroguide.experiments.sweep import run_sweep

    base = Scenario().with_updates({"sim.duration": 8.0})
    axes = {"human.b_h": [15.0, 30.0, 45.0], "robot.b_a": [5.0, 13.0], "controller.law":
            ["gamma", "gamma_h"]}  # fmt: skip
    local = run_sweep(base, axes)
    seen = []
    remote = run_sweep(
        base, axes, engine=Engine(name="dask", scheduler=scheduler, chunk=5),
        progress=lambda d, n: seen.append(n),
    )  # fmt: skip
    assert remote.to_csv() == local.to_csv()  # byte for byte
    assert len(seen) == 3 and set(seen) == {12}


def test_realistic_sweep_on_two_workers_gives_the_local_csv(scheduler):
    # issue #12 item 5: realism and subject axes, spawned seeds, on the cluster
    from aeroguide import Scenario
    from aeroguide.experiments.sweep_realistic import run_realistic_sweep
    from aeroguide.realism.settings import RealismSettings

    base = Scenario().with_updates({"sim.duration": 3.0, "sim.dt": 0.00125, "sim.control_dt": 0.01})
    axes = {"realism.sensing.force.latency": [0.0, 0.02], "realism.subject.kind":
            ["passive", "reactive"], "robot.b_a": [20.0, 25.0]}  # fmt: skip
    local = run_realistic_sweep(base, RealismSettings(), axes, seeds=2)
    remote = run_realistic_sweep(
        base, RealismSettings(), axes, seeds=2,
        engine=Engine(name="dask", scheduler=scheduler, chunk=3),
    )  # fmt: skip
    assert remote.to_csv() == local.to_csv()  # byte for byte
    assert len(local) == 16


def test_sweep_realistic_cli_on_the_cluster_writes_the_local_csv(scheduler, tmp_path):
    from typer.testing import CliRunner

    from aeroguide.cli import app

    args = ["sweep", "--realistic", "--set", "sim.duration=2", "-a", "realism.subject.kind="
            "passive,reactive", "-a", "robot.b_a=20,25", "--seeds", "2"]  # fmt: skip
    local = CliRunner().invoke(app, [*args, "--out", str(tmp_path / "local")])
    assert local.exit_code == 0, local.stderr
    remote = CliRunner().invoke(
        app, [*args, "--engine", "dask", "--scheduler", scheduler, "--chunk", "3",
              "--out", str(tmp_path / "dask")],
    )  # fmt: skip
    assert remote.exit_code == 0, remote.stderr
    csv_local = (tmp_path / "local" / "sweep.csv").read_bytes()
    assert (tmp_path / "dask" / "sweep.csv").read_bytes() == csv_local  # byte for byte
    assert csv_local.count(b"\n") == 9
