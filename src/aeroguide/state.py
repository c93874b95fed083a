"""Names of the state and input vectors, defined once.

The closed-loop state is the paper's ``x = [p_H, v_H, p_R, v_R]`` in ``R^12``
(section MODELING, ``eqn:closedLoopSystemDyn``), all expressed in the world frame
``F_W`` (REP 103: x forward/east, y left/north, z up, SI units).

======== ========= ======= ===============================================
slice    symbol    unit    meaning
======== ========= ======= ===============================================
``P_H``  p_H       m       human handle position (cable attachment point)
``V_H``  v_H       m/s     human handle velocity
``P_R``  p_R       m       robot position
``V_R``  v_R       m/s     robot velocity
======== ========= ======= ===============================================

The guidance law reads the measurement vector ``y = [p_R, v_H]`` in ``R^6`` (``Y_P_R``,
``Y_V_H``): the robot position for Γ and the human velocity for Γ_H. In the ideal loop it is
copied from the state; with sensors it holds measurements and estimates.

The plant input is ``u = [u_A, u_H, delta]`` in ``R^9``:

========== ======== ===== =====================================================
slice      symbol   unit  meaning
========== ======== ===== =====================================================
``U_A``    u_A      N     admittance input, the guidance law (``eqn:admittance``)
``U_H``    u_H      N     human intent force (``eqn:humanModel``)
``DELTA``  delta    N     bounded robot model error (``eqn:admittance``)
========== ======== ===== =====================================================

Examples
--------
>>> import numpy as np
>>> x = np.arange(NX, dtype=float)
>>> x[P_R]
array([6., 7., 8.])
"""

from __future__ import annotations

import numpy as np

NX = 12
"""Length of the closed-loop state vector."""
NU = 9
"""Length of the plant input vector."""

P_H = slice(0, 3)
V_H = slice(3, 6)
P_R = slice(6, 9)
V_R = slice(9, 12)

U_A = slice(0, 3)
U_H = slice(3, 6)
DELTA = slice(6, 9)

Y_P_R = slice(0, 3)
Y_V_H = slice(3, 6)
NY = 6
I_Y_PR, I_Y_VH = 0, 3

# Integer offsets of the same blocks, for compiled code that indexes element-wise.
I_PH, I_VH, I_PR, I_VR = 0, 3, 6, 9
I_UA, I_UH, I_DELTA = 0, 3, 6

STATE_NAMES: tuple[str, ...] = tuple(
    f"{block}_{axis}" for block in ("p_h", "v_h", "p_r", "v_r") for axis in "xyz"
)
"""Names of the 12 state components, in order (``p_h_x``, ..., ``v_r_z``)."""


METRIC_NAMES: tuple[str, ...] = (
    "human_speed_mean",
    "human_speed_std",
    "cable_force_planar_mean",
    "force_error_mean",
    "force_error_std",
    "slack_fraction",
)
"""Names of the six steady-state metrics of every simulator, shared by the simulators,
:func:`aeroguide.analysis.metrics.steady_metrics`, the bag evaluator and the CLI; defined (unit,
definition, finalisation) in :data:`aeroguide.metrics_table.METRICS`, whose first six they are
(``metrics_table.STEADY``; a test checks)."""


def pack_state(p_h, v_h, p_r, v_r) -> np.ndarray:
    """Stack the four 3-vectors into a state ``x`` of shape ``(12,)``.

    Parameters
    ----------
    p_h, v_h, p_r, v_r : array_like, shape (3,)
        Human position [m], human velocity [m/s], robot position [m], robot velocity [m/s].

    Returns
    -------
    numpy.ndarray, shape (12,)

    Examples
    --------
    >>> pack_state([0, 0, 0], [0, 0, 0], [0, 0, 1.6], [0, 0, 0])[P_R]
    array([0. , 0. , 1.6])
    """
    parts = [np.asarray(v, dtype=float).reshape(3) for v in (p_h, v_h, p_r, v_r)]
    return np.concatenate(parts)
