"""Named layouts (aeroguide.layout): offsets derived from field lists, packers that fill
exactly their fields, and every flat array of the compiled simulators declared that way."""

import sys

import numpy as np
import pytest

from aeroguide import Scenario
from aeroguide.layout import Layout
from aeroguide.model import layout as ML
from aeroguide.model.system import pack_plants
from aeroguide.runtime import layout as RTL
from aeroguide.sim import kernel as K
from aeroguide.sim import lanes as LN
from aeroguide.sim import plant as SP
from aeroguide.sim import realistic_layout as RL
from aeroguide.sim.packing import scenario_arrays

CG = sys.modules["aeroguide.control.guidance"]  # (the package exports a function of that name)

LAYOUTS = {
    "theta": ML.THETA,
    "ctheta": CG.CTHETA,
    "rec": K.REC,
    "acc": K.ACC,
    "lanes": LN.WORK,
    "lanes_int": LN.IWORK,
    "plant_row": SP.ROW,
    "setpoint": SP.SETPOINT,
    "node_par": RTL.PAR,
    "node_ipar": RTL.IPAR,
    "node_state": RTL.NS,
    "stream_row": RTL.SC,
    "node_out": RTL.OUT,
    "reasons": RTL.REASONS,
    "realistic_state": RL.STATE,
    "realistic_par": RL.RPAR,
    "realistic_ipar": RL.RIPAR,
    "realistic_rec": RL.REC,
    "realistic_sample": RL.SAMPLE,
    "realistic_acc": RL.ACC,
}


@pytest.mark.parametrize("name", LAYOUTS)
def test_fields_tile_the_array_without_overlap_or_gap(name):
    lay = LAYOUTS[name]
    covered = np.zeros(lay.size, dtype=int)
    for field, size in lay.fields:
        covered[lay.slice(field)] += 1
        assert lay.field_size(field) == size
    assert covered.tolist() == [1] * lay.size


def test_the_named_constants_are_the_layouts_offsets():
    # A sample of the module-level constants the kernels (and other modules) import.
    assert (ML.TH_K_C, ML.TH_L_C, ML.TH_B_A0, ML.N_THETA) == (
        ML.THETA.offset("k_c"),
        ML.THETA.offset("l_c"),
        ML.THETA.offset("b_a"),
        ML.THETA.size,
    )
    assert (CG.CT_F_Z, CG.N_CTHETA) == (CG.CTHETA.offset("f_z"), CG.CTHETA.size)
    assert (K.ACC_H_SLACK, K.N_ACC, K.REC_TENSION) == (K.ACC.size - 1, K.ACC.size, K.REC.size - 1)
    assert LN.W_ACC + K.N_ACC == LN.N_ROWS
    # Codes and flags are int64 parameters; the reason names follow the bit layout.
    assert RTL.IPAR.dtype == RL.RIPAR.dtype == np.int64
    assert len(RTL.REASON_NAMES) == RTL.REASONS.size
    assert RTL.REASON_NAMES[RTL.R_STALE0 + RTL.ODOMETRY] == "stale:odometry"
    assert RTL.REASON_NAMES[RTL.R_SELF_PAUSE] == "self_pause"


def test_pack_refuses_a_missing_an_unknown_or_a_misshapen_field():
    lay = Layout("demo", [("a", 1), ("m", 9)])
    with pytest.raises(ValueError, match=r"leaves field\(s\) \['m'\] unset"):
        lay.pack({"a": 1.0})
    with pytest.raises(ValueError, match=r"unknown field\(s\) \['b'\]"):
        lay.pack({"a": 1.0, "m": np.eye(3), "b": 2.0})
    with pytest.raises(ValueError, match="field 'm' takes 9 entries per row"):
        lay.pack({"a": 1.0, "m": np.eye(2)})
    with pytest.raises(ValueError, match="declared twice"):
        Layout("bad", [("a", 1), ("a", 2)])
    with pytest.raises(ValueError, match="size 0"):
        Layout("bad", [("a", 0)])


def test_unpack_inverts_pack():
    lay = Layout("demo", [("a", 1), ("m", 9), ("v", 3)])
    packed = lay.pack({"a": [1.0, 2.0], "m": np.arange(18.0).reshape(2, 3, 3), "v": 7.0}, rows=2)
    assert packed.shape == (2, 13)
    np.testing.assert_array_equal(lay.pack(lay.unpack(packed), rows=2), packed)
    np.testing.assert_array_equal(lay.unpack(packed)["m"][1], np.arange(9.0, 18.0))


def test_the_packers_fill_every_field_with_the_scenario_values():
    s = Scenario().with_updates(
        {
            "human.m_h": 70.0,
            "human.b_h": [20.0, 21.0, 22.0],
            "robot.b_a": [13.0, 14.0, 15.0],
            "robot.M_a": [5.0, 4.0, 2.0],
            "cable.k_c": 600.0,
            "controller.law": "gamma_h",
            "controller.k_h": 2.5,
        }
    )
    th = ML.THETA.unpack(pack_plants([s])[0])
    assert (th["m_h"], th["k_c"], th["l_c"], th["m_h_inv"]) == (70.0, 600.0, 1.5, 1 / 70.0)
    np.testing.assert_array_equal(th["b_h"], s.human.B_H.ravel())
    np.testing.assert_array_equal(th["b_a"], s.robot.B_A.ravel())
    np.testing.assert_allclose(th["m_a_inv"], np.linalg.inv(s.robot.M_A).ravel(), rtol=1e-15)
    a = scenario_arrays([s, Scenario()])
    assert a.law.dtype == np.int64 and a.law.tolist() == [CG.LAW_GAMMA_H, CG.LAW_GAMMA]
    ct = CG.CTHETA.unpack(a.ctheta)
    assert ct["k_h"].tolist() == [2.5, 1.5] and ct["f_z"].tolist() == [5.0, 5.0]
