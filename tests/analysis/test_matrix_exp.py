"""The stacked matrix exponential (aeroguide.analysis.matrix_exp) against scipy.linalg.expm."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from aeroguide.analysis.matrix_exp import expm_stack


@pytest.mark.parametrize("scale", [1e-3, 0.3, 3.0, 30.0])
def test_agrees_with_scipy(scale):
    rng = np.random.default_rng(7)
    a = rng.normal(size=(40, 19, 19)) * scale / np.sqrt(19)
    ref = np.array([scipy.linalg.expm(m) for m in a])
    err = np.abs(expm_stack(a) - ref).max(axis=(1, 2)) / np.abs(ref).max(axis=(1, 2))
    assert err.max() < 1e-12


def test_closed_forms_and_shape():
    # a nilpotent chain (the target extrapolation of the node loop): e^{N h} = I + N h + N²h²/2
    n = np.diag([1.0, 1.0], k=1)
    h = 0.37
    assert np.allclose(expm_stack(n * h), np.eye(3) + n * h + n @ n * h * h / 2, atol=1e-15)
    # a rotation and a decay, stacked in a (2, 2, 2, 2) array
    w = np.array([[0.0, -2.0], [2.0, 0.0]])
    stack = np.array([[w, -np.eye(2)], [2 * w, np.zeros((2, 2))]])
    out = expm_stack(stack)
    assert out.shape == stack.shape
    c, s = np.cos(2.0), np.sin(2.0)
    assert np.allclose(out[0, 0], [[c, -s], [s, c]], atol=1e-14)
    assert np.allclose(out[0, 1], np.exp(-1.0) * np.eye(2), atol=1e-15)
    assert np.allclose(out[1, 1], np.eye(2), atol=0)
