"""The state, input and measurement layouts are defined once and consistently."""

import numpy as np

from aeroguide import state as S


def _indices(slices):
    return [i for sl in slices for i in range(sl.start, sl.stop)]


def test_state_slices_partition_the_state():
    # x = [p_H, v_H, p_R, v_R] (eqn:closedLoopSystemDyn)
    assert _indices([S.P_H, S.V_H, S.P_R, S.V_R]) == list(range(S.NX))
    assert S.NX == 12
    assert (S.I_PH, S.I_VH, S.I_PR, S.I_VR) == (S.P_H.start, S.V_H.start, S.P_R.start, S.V_R.start)


def test_input_slices_partition_the_input():
    # u = [u_A, u_H, δ] (eqn:closedLoopSystemDynPassivity)
    assert _indices([S.U_A, S.U_H, S.DELTA]) == list(range(S.NU))
    assert (S.I_UA, S.I_UH, S.I_DELTA) == (S.U_A.start, S.U_H.start, S.DELTA.start)


def test_measurement_slices_partition_the_measurement():
    assert _indices([S.Y_P_R, S.Y_V_H]) == list(range(S.NY))
    assert (S.I_Y_PR, S.I_Y_VH) == (S.Y_P_R.start, S.Y_V_H.start)


def test_state_names_follow_the_layout():
    assert len(S.STATE_NAMES) == S.NX
    assert S.STATE_NAMES[S.I_PR + 2] == "p_r_z"
    assert S.STATE_NAMES[S.I_VH] == "v_h_x"
    assert len(set(S.STATE_NAMES)) == S.NX


def test_pack_state_round_trips():
    rng = np.random.default_rng(3)
    p_h, v_h, p_r, v_r = rng.normal(size=(4, 3))
    x = S.pack_state(p_h, v_h, p_r, v_r)
    assert x.shape == (S.NX,)
    for sl, v in zip((S.P_H, S.V_H, S.P_R, S.V_R), (p_h, v_h, p_r, v_r), strict=True):
        np.testing.assert_array_equal(x[sl], v)
