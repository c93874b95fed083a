"""Layout of the flat plant parameter vector ``theta`` read by the compiled kernels.

Built by :func:`aeroguide.model.system.pack_plant`; named here and nowhere else. Matrices are
stored row-major in 9 consecutive entries starting at the ``*0`` offset.
"""

TH_M_H = 0
"""m_H, human mass [kg]."""
TH_G = 1
"""g, gravitational acceleration [m/s^2]."""
TH_K_C = 2
"""k_c, cable elastic coefficient [N/m]."""
TH_L_C = 3
"""l̄_c, cable rest length [m]."""
TH_B_H0 = 4
"""First entry of B_H, human damping [kg/s]."""
TH_M_A_INV0 = 13
"""First entry of M_A^{-1}, inverse virtual inertia [1/kg]."""
TH_B_A0 = 22
"""First entry of B_A, virtual damping [kg/s]."""
TH_M_H_INV = 31
"""1 / m_H [1/kg] (precomputed: the compiled loops would otherwise divide at every stage)."""
N_THETA = 32

TH_B_H = slice(TH_B_H0, TH_B_H0 + 9)
TH_M_A_INV = slice(TH_M_A_INV0, TH_M_A_INV0 + 9)
TH_B_A = slice(TH_B_A0, TH_B_A0 + 9)
