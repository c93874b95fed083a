"""Layout of the flat plant parameter vector ``theta`` read by the compiled kernels.

Built by :func:`aeroguide.model.system.pack_plant`; declared here once as a field list
(:class:`aeroguide.layout.Layout`), every offset derived from it. Matrices are stored
row-major in 9 consecutive entries starting at the ``*0`` offset.
"""

from aeroguide._jit import leaf
from aeroguide.layout import Layout

THETA = Layout(
    "theta",
    [
        ("m_h", 1),  # m_H, human mass [kg]
        ("g", 1),  # g, gravitational acceleration [m/s^2]
        ("k_c", 1),  # k_c, cable elastic coefficient [N/m]
        ("l_c", 1),  # l̄_c, cable rest length [m]
        ("b_h", 9),  # B_H, human damping [kg/s]
        ("m_a_inv", 9),  # M_A^{-1}, inverse virtual inertia [1/kg]
        ("b_a", 9),  # B_A, virtual damping [kg/s]: the only copy the kernels read
        ("m_h_inv", 1),  # 1 / m_H [1/kg] (the compiled loops would otherwise divide per stage)
    ],
)
"""The plant parameters, in storage order."""

TH_M_H = THETA.offset("m_h")
"""m_H, human mass [kg]."""
TH_G = THETA.offset("g")
"""g, gravitational acceleration [m/s^2]."""
TH_K_C = THETA.offset("k_c")
"""k_c, cable elastic coefficient [N/m]."""
TH_L_C = THETA.offset("l_c")
"""l̄_c, cable rest length [m]."""
TH_B_H0 = THETA.offset("b_h")
"""First entry of B_H, human damping [kg/s]."""
TH_M_A_INV0 = THETA.offset("m_a_inv")
"""First entry of M_A^{-1}, inverse virtual inertia [1/kg]."""
TH_B_A0 = THETA.offset("b_a")
"""First entry of B_A, virtual damping [kg/s]."""
TH_M_H_INV = THETA.offset("m_h_inv")
"""1 / m_H [1/kg]."""
N_THETA = THETA.size

TH_B_H = THETA.slice("b_h")
TH_M_A_INV = THETA.slice("m_a_inv")
TH_B_A = THETA.slice("b_a")


@leaf
def mat3_vec(a, o, vx, vy, vz):
    """``A v`` as a 3-tuple for the row-major 3×3 matrix stored in ``a[o:o + 9]``.

    ``o`` is a layout offset: a constant once LLVM has inlined the call, so every index is
    static (tuples included).
    """
    return (
        a[o] * vx + a[o + 1] * vy + a[o + 2] * vz,
        a[o + 3] * vx + a[o + 4] * vy + a[o + 5] * vz,
        a[o + 6] * vx + a[o + 7] * vy + a[o + 8] * vz,
    )
