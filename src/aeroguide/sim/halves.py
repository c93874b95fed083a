"""The convergence check of a batch: the two halves of each member's window compared.

:func:`aeroguide.simulate_batch` keeps no trajectories, only running sums over the metrics
window (``kernel.ACC_*``), so the drift test of :mod:`aeroguide.analysis.convergence` (a
line fitted to ten block means, against their scatter) cannot run on its members. The
kernels also sum over the second half of the window (``ACC_H_*``; the half starts at sample
``win_start + n // 2`` of the window's ``n`` samples), which gives each mean metric on the
two halves::

    first = (Σ − Σ_h) / (n − n_h),    second = Σ_h / n_h,

and the change over the window of the line through them, ``drift = 2 · (second − first)``
(the trend fit of :mod:`~aeroguide.analysis.convergence` with two blocks instead of ten; for
a linear trend it is that fit's drift). A mean metric (``human_speed_mean``,
``cable_force_planar_mean``, ``force_error_mean``, ``slack_fraction``) is **unsettled** when
``|drift|`` exceeds the same tolerance as the single-run test, ``RTOL · scale``, with the
same scales and floors (:func:`~aeroguide.analysis.convergence.metric_scales` over the whole
window); a standard deviation is unsettled when its mean is (as there).

There is **no noise estimate**: two half-means give no scatter to weigh the drift against.
The batch kernel's signals are noise-free (ideal sensing, constant intent), but a slow
oscillation (a stop-and-go cycle of a slack cable, a period comparable to the window) can
leave the halves apart and read as drift where the single-run test would call it noise, and
a window much shorter than the slowest time constant can pass while the mean is still off.
:attr:`aeroguide.SimResult.convergence` of the member's single run gives the full test.

Examples
--------
>>> from aeroguide import Scenario, simulate_batch
>>> base = Scenario().with_updates({"controller.law": "gamma_h"})
>>> batch = simulate_batch([base.with_updates({"robot.b_a": b}) for b in (13.0, 100.0)])
>>> batch.convergence.converged.tolist()
[True, False]
>>> batch.convergence.describe(1)[0][:72]
'cable_force_planar_mean: the second half of the 30 s window averages 2.6'
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aeroguide.analysis.convergence import RTOL, metric_scales
from aeroguide.sim import kernel as K
from aeroguide.state import METRIC_NAMES

__all__ = ["CHECKED", "HalvesCheck", "halves_from_sums"]

CHECKED = {
    "cable_force_planar_mean": (K.ACC_FORCE, K.ACC_H_FORCE, "N"),
    "human_speed_mean": (K.ACC_SPEED, K.ACC_H_SPEED, "m/s"),
    "force_error_mean": (K.ACC_ERR, K.ACC_H_ERR, "N"),
    "slack_fraction": (K.ACC_SLACK, K.ACC_H_SLACK, ""),
}
"""The mean metrics compared between the halves: their sum, its second-half sum, the unit
(in the order :meth:`HalvesCheck.describe` lists them: the felt force first)."""


@dataclass(frozen=True, eq=False)
class HalvesCheck:
    """The two-halves convergence check of every member of a batch (see the module notes).

    Attributes
    ----------
    first, second : dict of str to numpy.ndarray
        Each metric of :data:`CHECKED` on the first / second half of the window, shape (m,).
    drift : dict of str to numpy.ndarray
        ``2 · (second − first)``, the change over the window [metric's unit]; NaN when a
        half holds no sample.
    tolerance : dict of str to numpy.ndarray
        ``RTOL · scale`` [metric's unit].
    flags : dict of str to numpy.ndarray of bool
        Every metric of :data:`aeroguide.state.METRIC_NAMES`: settled (a standard deviation
        follows its mean).
    window : numpy.ndarray
        Window length per member [s].
    """

    first: dict[str, np.ndarray]
    second: dict[str, np.ndarray]
    drift: dict[str, np.ndarray]
    tolerance: dict[str, np.ndarray]
    flags: dict[str, np.ndarray]
    window: np.ndarray

    @property
    def converged(self) -> np.ndarray:
        """Whether every metric of a member passed, shape (m,)."""
        return np.logical_and.reduce([self.flags[m] for m in METRIC_NAMES])

    def describe(self, j: int) -> list[str]:
        """One line per unsettled mean metric of member ``j``: both halves and the drift."""
        out = []
        for name, (_, _, unit) in CHECKED.items():
            if self.flags[name][j]:
                continue
            u = f" {unit}" if unit else ""
            d, tol, w = self.drift[name][j], self.tolerance[name][j], self.window[j]
            if not np.isfinite(d):
                out.append(f"{name}: the {w:g} s window is too short to compare its halves")
                continue
            out.append(
                f"{name}: the second half of the {w:g} s window averages "
                f"{self.second[name][j]:.4g}{u} against {self.first[name][j]:.4g}{u} in the "
                f"first (drift {d:+.2g}{u} over the window, tolerance {tol:.2g}{u})"
            )
        return out


def halves_from_sums(acc: np.ndarray, window) -> HalvesCheck:
    """The check from the kernels' running sums.

    Parameters
    ----------
    acc : numpy.ndarray, shape (m, N_ACC)
        ``kernel.ACC_*`` sums per member.
    window : array of float, shape (m,)
        Window length per member [s] (for the messages).
    """
    acc = np.asarray(acc, dtype=float)
    n, n_h = acc[:, K.ACC_N], acc[:, K.ACC_H_N]
    with np.errstate(divide="ignore", invalid="ignore"):
        scales = metric_scales(
            acc[:, K.ACC_SPEED] / n, acc[:, K.ACC_GAMMA] / n, acc[:, K.ACC_FORCE] / n
        )
        first = {m: (acc[:, s] - acc[:, h]) / (n - n_h) for m, (s, h, _) in CHECKED.items()}
        second = {m: acc[:, h] / n_h for m, (_, h, _) in CHECKED.items()}
    drift = {m: 2.0 * (second[m] - first[m]) for m in CHECKED}
    tol = {m: RTOL * scales[m.removesuffix("_mean")] for m in CHECKED}
    flags = {m: np.abs(drift[m]) <= tol[m] for m in CHECKED}  # NaN drift: not settled
    for m in METRIC_NAMES:
        if m.endswith("_std"):
            flags[m] = flags[m.replace("_std", "_mean")]
    return HalvesCheck(
        first, second, drift, tol, {m: flags[m] for m in METRIC_NAMES}, np.asarray(window)
    )
