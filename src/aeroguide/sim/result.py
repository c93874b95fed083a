"""Simulation results: the metrics of the ideal loop, :class:`BatchResult`, and
:class:`~aeroguide.sim.response.SimResult` (defined in :mod:`aeroguide.sim.response`, the one
result type of every simulator)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from aeroguide.analysis.metric_sums import finalise, sums_of
from aeroguide.params import Scenario
from aeroguide.sim import kernel as K
from aeroguide.sim.response import SimResult
from aeroguide.state import METRIC_NAMES as _METRIC_NAMES

__all__ = ["METRIC_NAMES", "BatchResult", "SimResult", "metrics_from_sums"]

if TYPE_CHECKING:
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

    @classmethod
    def concat(cls, parts: list[BatchResult]) -> BatchResult:
        """The batches ``parts`` (e.g. the chunks of a sweep run on several workers) as one,
        members in order; every array is concatenated, so the result equals one batch of all
        members exactly (each lane is independent of the others)."""
        from dataclasses import fields

        from aeroguide.sim.halves import HalvesCheck

        def cat(dicts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
            return {k: np.concatenate([d[k] for d in dicts]) for k in dicts[0]}

        conv = None
        if all(p.convergence is not None for p in parts):
            conv = HalvesCheck(
                **{
                    f.name: (
                        cat([getattr(p.convergence, f.name) for p in parts])
                        if f.name != "window"
                        else np.concatenate([p.convergence.window for p in parts])
                    )
                    for f in fields(HalvesCheck)
                }
            )
        return cls(
            scenarios=tuple(s for p in parts for s in p.scenarios),
            final_state=np.concatenate([p.final_state for p in parts]),
            metrics=cat([p.metrics for p in parts]),
            convergence=conv,
        )
