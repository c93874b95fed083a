"""Immutable simulation results with named fields."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from aeroguide.analysis.metric_sums import finalise, sums_of
from aeroguide.params import Scenario
from aeroguide.sim import kernel as K
from aeroguide.state import METRIC_NAMES as _METRIC_NAMES
from aeroguide.state import P_H, P_R, V_H, V_R

if TYPE_CHECKING:
    from aeroguide.analysis.convergence import ConvergenceReport
    from aeroguide.sim.halves import HalvesCheck

METRIC_NAMES = _METRIC_NAMES
"""Steady-state metrics, each over the final window ``sim.window`` [s]:

- ``human_speed_mean`` / ``human_speed_std``: mean / std of ‖v_H,xy‖ [m/s];
- ``cable_force_planar_mean``: mean ‖f_c,xy‖, the planar force the human feels [N];
- ``force_error_mean`` / ``force_error_std``: mean / std of ‖γ_xy − f_c,xy‖ [N], the gap
  between the desired (saturated) guidance force and the felt one;
- ``slack_fraction``: fraction of samples with zero cable tension (``‖l_c‖ ≤ l̄_c``).

Means are over the physics-step samples ``t_k ≥ T − window`` (uniform, so equal to time means).
"""


def metrics_from_sums(acc: np.ndarray) -> dict[str, float] | dict[str, np.ndarray]:
    """Turn the kernel's running sums (``kernel.ACC``) into :data:`METRIC_NAMES`, by the
    finalisation of the metrics table (:func:`aeroguide.analysis.metric_sums.finalise`).

    ``acc`` of shape (N_ACC,) gives floats; of shape (m, N_ACC), arrays of shape (m,).
    """
    return finalise(sums_of(acc, K.ACC), METRIC_NAMES)


@dataclass(frozen=True, eq=False)
class SimResult:
    """One simulated trajectory.

    Attributes
    ----------
    scenario : Scenario
        The parameters it ran with.
    t : numpy.ndarray, shape (n,)
        Sample times [s].
    x : numpy.ndarray, shape (n, 12)
        States, see :mod:`aeroguide.state`.
    u_a : numpy.ndarray, shape (n, 3)
        Admittance input applied from each sample on [N].
    gamma : numpy.ndarray, shape (n, 3)
        Saturated robot-state law γ, the desired guidance force [N].
    f_c : numpy.ndarray, shape (n, 3)
        Cable force on the human [N].
    tension : numpy.ndarray, shape (n,)
        Cable tension [N]; zero when slack.
    goal_index : numpy.ndarray, shape (n,)
        Index into ``scenario.reference.goals`` of the goal tracked.
    final_state : numpy.ndarray, shape (12,)
    metrics : dict of str to float
        :data:`METRIC_NAMES` over the final window, computed in the compiled loop from every
        physics step (independently of ``record_every``).
    seed : int
    """

    scenario: Scenario
    t: np.ndarray
    x: np.ndarray
    u_a: np.ndarray
    gamma: np.ndarray
    f_c: np.ndarray
    tension: np.ndarray
    goal_index: np.ndarray
    final_state: np.ndarray
    metrics: dict[str, float] = field(repr=False)
    seed: int = 0

    @classmethod
    def from_record(
        cls, scenario: Scenario, rec: np.ndarray, goal_index: np.ndarray, x_final, acc
    ) -> SimResult:
        """Build a result from the kernel's sample rows (``kernel.REC_*`` columns) and the
        goal index at each sample."""
        for a in (rec, goal_index, x_final):
            a.flags.writeable = False
        return cls(
            scenario=scenario,
            t=rec[:, K.REC_T],
            x=rec[:, K.REC_X],
            u_a=rec[:, K.REC_U_A],
            gamma=rec[:, K.REC_GAMMA],
            f_c=rec[:, K.REC_F_C],
            tension=rec[:, K.REC_TENSION],
            goal_index=goal_index,
            final_state=x_final,
            metrics=metrics_from_sums(acc),
            seed=scenario.sim.seed,
        )

    @property
    def p_h(self) -> np.ndarray:
        """Human positions, shape (n, 3) [m]."""
        return self.x[:, P_H]

    @property
    def v_h(self) -> np.ndarray:
        """Human velocities, shape (n, 3) [m/s]."""
        return self.x[:, V_H]

    @property
    def p_r(self) -> np.ndarray:
        """Robot positions, shape (n, 3) [m]."""
        return self.x[:, P_R]

    @property
    def v_r(self) -> np.ndarray:
        """Robot velocities, shape (n, 3) [m/s]."""
        return self.x[:, V_R]

    @cached_property
    def slack(self) -> np.ndarray:
        """Whether the cable is slack (zero tension) at each sample, shape (n,)."""
        return self.tension == 0.0

    @property
    def window(self) -> float:
        """Length of the final window of :attr:`metrics` [s]."""
        return self.scenario.sim.window

    @cached_property
    def convergence(self) -> ConvergenceReport:
        """Drift test of each of :attr:`metrics` over its window, on the recorded samples
        (:func:`aeroguide.analysis.convergence.check_convergence`): ``.converged``,
        ``.flags`` (``{metric: bool}``), ``.warnings()``.

        Raises
        ------
        ValueError
            If the window holds too few recorded samples (lower ``sim.record_every``).
        """
        from aeroguide.analysis.convergence import check_convergence

        return check_convergence(self.t, self.v_h, self.f_c, self.gamma, self.tension, self.window)


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Final states and steady-state metrics of many scenarios (no trajectories).

    Attributes
    ----------
    scenarios : tuple of Scenario
    final_state : numpy.ndarray, shape (m, 12)
    metrics : dict of str to numpy.ndarray
        Each of :data:`METRIC_NAMES`, shape (m,).
    convergence : aeroguide.sim.halves.HalvesCheck
        The batch form of the convergence check of :attr:`SimResult.convergence`: the two
        halves of each member's window compared (no noise estimate; see
        :mod:`aeroguide.sim.halves`). ``.converged`` (shape (m,)), ``.flags``
        (``{metric: array of bool}``), ``.describe(j)``.
    """

    scenarios: tuple[Scenario, ...]
    final_state: np.ndarray
    metrics: dict[str, np.ndarray] = field(repr=False)
    convergence: HalvesCheck | None = field(default=None, repr=False)

    def __len__(self) -> int:
        return len(self.scenarios)
