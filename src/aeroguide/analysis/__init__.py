"""Closed forms of the paper's theorems, stability conditions, Lyapunov functions, metrics.

- :mod:`~aeroguide.analysis.theory`: regulation equilibrium, saturated steady states
  (Theorems ``thm:stability:posCtrlSat``, ``thm:stability:posCtrlSat:Hvel``), human damping
  from walking speed (Table ``tab:damping_summary``);
- :mod:`~aeroguide.analysis.stability`: the theorems' sufficient conditions on a scenario;
- :mod:`~aeroguide.analysis.lyapunov`: the Lyapunov functions and their closed-form rates;
- :mod:`~aeroguide.analysis.metrics`: steady-state and stop-and-go metrics on any arrays;
- :mod:`~aeroguide.analysis.linear_loop`, :mod:`~aeroguide.analysis.node_loop`,
  :mod:`~aeroguide.analysis.linear_report`, :mod:`~aeroguide.analysis.delay_bounds`: exact
  linear stability of the ideal and of the node's sampled loop, limits of b_A
  (``docs/stability.md``); :mod:`~aeroguide.analysis.matrix_exp`: their stacked ``expm``;
- :mod:`~aeroguide.analysis.subject_loop`, :mod:`~aeroguide.analysis.stop_go`: the reactive
  subject's states in the node loop, its least damped modes and steady walk (stop-and-go
  under Γ, ``docs/stability.md``).
"""

from aeroguide.analysis.lyapunov import (
    dissipation_matrix,
    lyapunov_rate_closed_form,
    lyapunov_regulation,
    lyapunov_saturated,
    position_potential,
)
from aeroguide.analysis.metrics import (
    near_zero_force_fraction,
    steady_metrics,
    stop_and_go_cycles,
    stop_intervals,
)
from aeroguide.analysis.stability import (
    Condition,
    gamma_h_damping_limit,
    is_stable,
    stability_conditions,
    unstable_reasons,
)
from aeroguide.analysis.theory import (
    TAB_DAMPING_SUMMARY,
    DampingRow,
    SteadyState,
    damping_from_speed,
    regulation_equilibrium,
    saturated_guidance,
    saturated_steady_state,
    saturated_velocity_paper,
)

__all__ = [
    "TAB_DAMPING_SUMMARY",
    "Condition",
    "DampingRow",
    "SteadyState",
    "damping_from_speed",
    "dissipation_matrix",
    "gamma_h_damping_limit",
    "is_stable",
    "lyapunov_rate_closed_form",
    "lyapunov_regulation",
    "lyapunov_saturated",
    "near_zero_force_fraction",
    "position_potential",
    "regulation_equilibrium",
    "saturated_guidance",
    "saturated_steady_state",
    "saturated_velocity_paper",
    "stability_conditions",
    "steady_metrics",
    "stop_and_go_cycles",
    "stop_intervals",
    "unstable_reasons",
]
