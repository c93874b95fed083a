"""The vectorised batch kernel (aeroguide.sim.lanes): every lane must compute exactly what
the single-run loop computes, whatever its neighbours in the work array are doing."""

import platform

import numba
import numpy as np
import pytest

from aeroguide import Scenario, _jit, simulate, simulate_batch
from aeroguide.control.guidance import N_CTHETA
from aeroguide.model.layout import N_THETA
from aeroguide.sim import METRIC_NAMES
from aeroguide.sim import lanes as LN
from aeroguide.sim.kernel import ACC_H_N, ACC_N, N_ACC, N_REC, diagonal_plant, run_block
from aeroguide.sim.packing import scenario_arrays
from aeroguide.sim.simulate import Grid


def _mixed_group(rng: np.random.Generator) -> list[Scenario]:
    """LANES + 5 scenarios on one time grid, so two work arrays, the second partly padded;
    their parameters, laws, goal lists, inputs and metric windows all differ."""
    base = Scenario().with_updates(
        {"sim.duration": 1.5, "sim.control_dt": 5e-3, "sim.control_mode": "zoh"}
    )
    out = []
    for j in range(LN.LANES + 5):
        goal = (float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)), 0.0)
        updates = {
            "human.b_h": float(rng.uniform(10, 60)),
            "human.m_h": float(rng.uniform(50, 90)),
            "robot.b_a": float(rng.uniform(5, 40)),
            "cable.k_c": float(rng.uniform(200, 800)),
            "controller.law": ("gamma", "gamma_h")[j % 2],
            "controller.gamma_max": float(rng.uniform(1, 5)),
            "reference.p_h": goal,
            "human.u_h": tuple(float(v) for v in rng.normal(0, 0.5, 3)),
            "robot.delta": tuple(float(v) for v in rng.normal(0, 0.5, 3)),
            "sim.metrics_window": float(rng.choice([0.2, 0.7, 1.5])),
        }
        if j % 3 == 0:  # a waypoint close enough to be reached, so goals switch mid-run
            updates["reference.waypoints"] = [(0.05, 0.0, 0.0), (0.3, 0.1, 0.0)]
        out.append(base.with_updates(updates))
    return out


@pytest.mark.parametrize("method", ["rk4", "rk2", "euler"])
@pytest.mark.parametrize("mode", ["zoh", "continuous"])
def test_every_lane_equals_its_single_run_bitwise(mode, method):
    group = [
        s.with_updates({"sim.control_mode": mode, "sim.method": method})
        for s in _mixed_group(np.random.default_rng(7))
    ]
    batch = simulate_batch(group)
    for j, s in enumerate(group):
        one = simulate(s)
        np.testing.assert_array_equal(batch.final_state[j], one.final_state, err_msg=str(j))
        for name in METRIC_NAMES:
            assert batch.metrics[name][j] == one.metrics[name], (j, name)
    switched = [simulate(s).goal_index[-1] for s in group[::3]]
    assert max(switched) > 0  # the waypoint lanes did switch goals


def test_every_running_sum_equals_the_single_loop_bitwise():
    # Also the sums the metrics do not use (the force scale and the half-window sums of the
    # batch convergence check, aeroguide.sim.halves): the kernels' own outputs compared.
    group = _mixed_group(np.random.default_rng(11))
    args = scenario_arrays(group), Grid.of(group[0]).run_args()
    acc_lanes, acc_loop = np.zeros((len(group), N_ACC)), np.zeros((len(group), N_ACC))
    LN.run_batch(*args, np.empty((len(group), 12)), acc_lanes)
    run_block(
        0,
        len(group),
        *args,
        1,
        0,
        np.empty((len(group), 12)),
        acc_loop,
        np.empty((0, 0, N_REC)),
        np.empty((0, 0), dtype=np.int64),
    )
    np.testing.assert_array_equal(acc_lanes, acc_loop)
    assert np.all(acc_loop[:, ACC_H_N] > 0) and np.all(acc_loop[:, ACC_H_N] < acc_loop[:, ACC_N])


def test_diagonal_and_full_matrix_paths_agree_bitwise():
    # The loops multiply by the diagonals alone where every matrix is diagonal (scalar
    # gains) and by the full matrices otherwise (aeroguide.model.fused.mat3_vec_of). A
    # member with full B_H and B_A makes its block of lanes take the full products, while
    # the single runs of the block's other (diagonal) members take the diagonal ones: both
    # must give the same bits, and the full member its own single run's.
    full = {"human.b_h": [[30.0, 4.0, 0.0], [4.0, 30.0, 0.0], [0.0, 0.0, 30.0]],
            "robot.b_a": [[20.0, 2.0, 1.0], [2.0, 20.0, 0.0], [1.0, 0.0, 20.0]]}  # fmt: skip
    for mode in ("zoh", "continuous"):
        group = [s.with_updates({"sim.control_mode": mode}) for s in _mixed_group(
            np.random.default_rng(5))][: LN.LANES]  # fmt: skip
        group[3] = group[3].with_updates(full)
        batch = simulate_batch(group, allow_unstable=True)
        for j, s in enumerate(group):
            one = simulate(s, allow_unstable=True)
            np.testing.assert_array_equal(batch.final_state[j], one.final_state, err_msg=str(j))
        thetas = scenario_arrays(group).theta
        assert [diagonal_plant(th) for th in thetas].count(False) == 1  # the full member


def test_a_lane_does_not_depend_on_its_neighbours():
    group = _mixed_group(np.random.default_rng(3))
    alone = simulate_batch(group[:1])
    together = simulate_batch(group)
    shuffled = simulate_batch(group[::-1])
    np.testing.assert_array_equal(together.final_state[0], alone.final_state[0])
    np.testing.assert_array_equal(shuffled.final_state[::-1], together.final_state)


def test_work_arrays_hold_every_lane_quantity_once():
    # The layouts derive the rows from their field lists (aeroguide.layout): rows are
    # disjoint and cover the arrays by construction; what is checked here is that the
    # blocks have the sizes of what they hold.
    sizes = dict(LN.WORK.fields)
    assert (sizes["x"], sizes["u"], sizes["th"], sizes["ct"], sizes["acc"]) == (
        12,
        9,
        N_THETA,
        N_CTHETA,
        N_ACC,
    )
    assert LN.N_ROWS == sum(sizes.values())
    assert LN.IWORK.dtype == np.int64 and LN.N_IROWS == len(LN.IWORK.fields)


@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="x86 assembly")
def test_the_lane_loops_compile_to_packed_vector_instructions():
    # The point of the kernel: a regression to scalar code would keep the results and lose
    # the speed silently. Packed square roots (sqrtpd / vsqrtpd) appear only if the cable's
    # and the saturation's square roots were vectorised over lanes. Compiled afresh here
    # (a kernel loaded from numba's cache keeps no assembly to inspect).
    options = {**_jit._OPTIONS, "cache": False}
    run_lanes = numba.njit(**options)(LN.run_lanes.py_func)
    s = Scenario().with_updates({"sim.duration": 0.01})
    xf, acc = np.empty((1, 12)), np.zeros((1, N_ACC))
    run_lanes(0, 1, scenario_arrays([s], [None]), Grid.of(s).run_args(), xf, acc)
    np.testing.assert_array_equal(xf[0], simulate(s).final_state)
    asm = run_lanes.inspect_asm(run_lanes.signatures[0])
    assert "sqrtpd" in asm
    assert "sqrtsd" not in asm
