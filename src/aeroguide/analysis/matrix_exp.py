"""Matrix exponential of a stack of small matrices in one vectorised pass.

:func:`expm_stack` is scaling and squaring with the degree-15 Taylor polynomial evaluated by
the Paterson–Stockmeyer scheme (six batched ``matmul`` of the whole stack, no solve): each
matrix is scaled by its own ``2^-s`` so that its 1-norm is at most :data:`THETA`, where the
truncation error is below ``θ¹⁶/16! ≈ 7·10⁻¹⁹`` (relative to ``‖e^A‖ ≥ e^-θ``, below double
precision), and squared back ``s`` times. Why not :func:`scipy.linalg.expm`: on a stack it
loops in Python, one LAPACK call per matrix (0.05–5 ms per 19 × 19 matrix here, the slow end
when the BLAS threads of a shared machine contend), while the stacked pass costs a few µs per
matrix. The two agree to rounding (checked in the tests against :func:`scipy.linalg.expm`).
The loops of :mod:`aeroguide.analysis.node_loop` and :mod:`aeroguide.analysis.linear_loop`
take it over one physics step or control period, where ``s`` is 0 or a few.

Examples
--------
>>> import numpy as np
>>> a = np.array([[[0.0, 1.0], [-1.0, 0.0]]]) * np.pi / 2  # a quarter turn
>>> np.round(expm_stack(a), 12)[0] + 0.0
array([[ 0.,  1.],
       [-1.,  0.]])
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["THETA", "expm_stack"]

THETA = 0.5
"""Largest 1-norm of a scaled matrix (module notes)."""
_C = [1.0 / math.factorial(k) for k in range(16)]


def expm_stack(a: np.ndarray) -> np.ndarray:
    """``expm`` of every matrix of ``a`` (shape (..., n, n), real), module notes."""
    a = np.asarray(a, dtype=float)
    shape = a.shape
    a = a.reshape(-1, shape[-1], shape[-1])
    norm = np.abs(a).sum(axis=1).max(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.ceil(np.log2(norm / THETA))
    s = np.where(np.isfinite(s) & (s > 0), s, 0).astype(int)
    a = a * np.ldexp(1.0, -s)[:, None, None]
    eye = np.eye(shape[-1])
    a2 = a @ a
    a3 = a2 @ a
    a4 = a2 @ a2
    c = _C
    blk = [c[k] * eye + c[k + 1] * a + c[k + 2] * a2 + c[k + 3] * a3 for k in (0, 4, 8, 12)]
    r = blk[0] + a4 @ (blk[1] + a4 @ (blk[2] + a4 @ blk[3]))
    for k in range(int(s.max(initial=0))):
        sq = s > k
        r[sq] = r[sq] @ r[sq]
    return r.reshape(shape)
