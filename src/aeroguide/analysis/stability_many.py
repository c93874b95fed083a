"""The stability conditions of :mod:`aeroguide.analysis.stability` for many scenarios at once.

:func:`unstable_reasons_many` gives, for every scenario, exactly what
:func:`~aeroguide.analysis.stability.unstable_reasons` gives, without running the per-scenario
Python (a 10,000-member sweep spent seconds there). Every required condition of
:func:`~aeroguide.analysis.stability.stability_conditions` is evaluated for every member:

- ``0 < f_z < m_H g`` and ``k_H > 0``: the same float arithmetic on arrays of members;
- ``B_H ≻ 0``, ``B_A ≻ 0``, ``M_A ≻ 0`` (symmetry and least eigenvalue): once per distinct
  section object, with the scalar code itself (members of a
  :func:`~aeroguide.params.dotted_grid` share section objects);
- under Γ_H, ``B_H,xy − B_A,xy/4 ≻ 0``: the least eigenvalues of all members' 2×2 planar
  blocks in one stacked :func:`numpy.linalg.eigvalsh`; and, for diagonal dampings,
  ``0 < b_A < 4 b_H`` on arrays.

A member is passed as stable only when every required condition holds with a margin, the
eigenvalue test by more than a round-off bound (:data:`EIG_TOL` relative to the size of the
matrices): the stacked eigenvalue routine need not agree with the one-matrix call in the last
bits. Every other member (a condition fails, or an eigenvalue sits within round-off of zero)
goes through :func:`~aeroguide.analysis.stability.unstable_reasons` itself, which gives its
reasons word for word. So the result equals the per-member function's for every member, and
``tests/analysis/test_stability_many.py`` checks it on grids across each boundary.

Examples
--------
>>> from aeroguide.params import Scenario, dotted_grid
>>> grid = dotted_grid(Scenario().with_updates({"controller.law": "gamma_h"}),
...                    {"robot.b_a": [13.0, 150.0]})
>>> [len(r) for r in unstable_reasons_many(grid)]
[0, 2]
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from aeroguide.analysis.stability import _is_diagonal, _min_eig, unstable_reasons
from aeroguide.analysis.theory import v_h_weight
from aeroguide.params import G, Scenario

__all__ = ["EIG_TOL", "unstable_reasons_many"]

EIG_TOL = 1e-9
"""Relative margin [-] by which the stacked least eigenvalue of ``B_H,xy − B_A,xy/4`` must
exceed zero (times the largest entry of ``B_H`` and ``B_A``) for a member to pass without the
per-member check."""


def _spd_ok(matrix: np.ndarray) -> bool:
    """``B ≻ 0`` exactly as :func:`~aeroguide.analysis.stability.stability_conditions`
    decides it: symmetric (``allclose``) and least eigenvalue positive."""
    return bool(np.allclose(matrix, matrix.T)) and _min_eig(matrix) > 0


def unstable_reasons_many(scenarios: Sequence[Scenario]) -> list[tuple[str, ...]]:
    """:func:`~aeroguide.analysis.stability.unstable_reasons` of every scenario, as tuples
    (empty for the certified stable ones), computed across members (module notes)."""
    m = len(scenarios)
    if m == 0:
        return []
    f_z = np.array([s.controller.f_z for s in scenarios], dtype=float)
    m_h = np.array([s.human.m_h for s in scenarios], dtype=float)
    k_h = np.array([s.controller.k_h for s in scenarios], dtype=float)
    w = np.array([v_h_weight(s) for s in scenarios])
    ok = (np.minimum(f_z, m_h * G - f_z) > 0) & (k_h > 0)
    spd: dict[int, bool] = {}  # id of a section -> its matrices are SPD (sections are frozen)
    diagonal: dict[int, bool] = {}
    for j, s in enumerate(scenarios):
        h, r = s.human, s.robot
        if id(h) not in spd:
            spd[id(h)] = _spd_ok(h.B_H)
            diagonal[id(h)] = _is_diagonal(h.B_H)
        if id(r) not in spd:
            spd[id(r)] = _spd_ok(r.B_A) and _spd_ok(r.M_A)
            diagonal[id(r)] = _is_diagonal(r.B_A)
        ok[j] &= spd[id(h)] and spd[id(r)]
    vel = np.flatnonzero(w == 1.0)  # Γ_H: the planar Schur complement, and the diagonal test
    if vel.size:
        b_h = np.array([scenarios[j].human.B_H for j in vel])
        b_a = np.array([scenarios[j].robot.B_A for j in vel])
        d = b_h[:, :2, :2] - 0.25 * b_a[:, :2, :2]
        lam = np.linalg.eigvalsh(0.5 * (d + d.transpose(0, 2, 1)))[:, 0]
        scale = np.maximum(np.abs(b_h).max(axis=(1, 2)), np.abs(b_a).max(axis=(1, 2)))
        clear = lam > EIG_TOL * scale
        diag = np.array(
            [diagonal[id(scenarios[j].human)] and diagonal[id(scenarios[j].robot)] for j in vel]
        )
        bh, ba = (
            np.diagonal(b_h, axis1=1, axis2=2)[:, :2],
            np.diagonal(b_a, axis1=1, axis2=2)[:, :2],
        )
        margin = np.minimum(np.min(4.0 * bh - ba, axis=1), np.min(ba, axis=1))
        ok[vel] &= clear & (~diag | (margin > 0))
    out: list[tuple[str, ...]] = [()] * m
    for j in np.flatnonzero(~ok):
        out[j] = tuple(unstable_reasons(scenarios[j]))
    return out
