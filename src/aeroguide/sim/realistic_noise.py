"""The realistic loop's sensor noise, drawn segment by segment as the loop goes.

The loop (:func:`aeroguide.sim.realistic_kernel.run_realistic`) runs in segments of
:func:`segment_steps` physics steps; before each, :meth:`SegmentNoise.fill` draws the noise of
the samples the segment takes, ``bias + std · z`` with ``z`` the next standard normals of the
sensor's own generator. A generator draws the same numbers in one call or in many (NumPy's
``standard_normal`` keeps nothing between calls), so the numbers of a run do not depend on
the segments, and the memory of the noise is one segment's whatever the duration.

Examples
--------
>>> import numpy as np
>>> seed = np.random.SeedSequence(7)
>>> runs = [[(seed, np.array([0.5]), np.array([2.0]), 3, 1)]]  # one sensor, every 3 steps
>>> noise = SegmentNoise(runs, n_steps=10, segment=4)
>>> drawn = []
>>> for k0, k1 in segments(10, 4):  # (0, 4), (4, 8), (8, 11); samples at steps 0, 3, 6, 9
...     z, off = noise.fill(k0, k1)
...     drawn += [z[0, off[0, 0] + k // 3] for k in range(k0, k1) if k % 3 == 0]
>>> whole = 0.5 + 2.0 * np.random.default_rng(seed).standard_normal(4)  # drawn at once
>>> bool(np.array_equal(drawn, whole))
True
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np

__all__ = ["MIN_SEGMENT", "NOISE_BYTES", "SegmentNoise", "segment_steps", "segments"]

NOISE_BYTES = 8 * 2**20  # 8 MiB
"""The memory of a segment's noise for the whole batch [bytes] (:func:`segment_steps`)."""
MIN_SEGMENT = 4096
"""The shortest segment [steps]: a call of the compiled loop is a parallel region whose end
waits for every thread, which on a loaded machine may mean a time slice of the scheduler."""

Sensor = tuple[np.random.SeedSequence | None, np.ndarray, np.ndarray, int, int] | None
"""A sensor of a run: ``(seed, bias, std, period [steps], dim)`` for a modelled one (seed
``None``: no noise, ideal sensing); ``None`` for one that takes no noise (the exact truth)."""


def _generator(sensor: Sensor):
    """The sensor with its seed replaced by its generator (``None`` stays ``None``)."""
    if sensor is None:
        return None
    seed, *rest = sensor
    return (None if seed is None else np.random.default_rng(seed), *rest)


class SegmentNoise:
    """The noise of a batch of runs, one segment at a time.

    Parameters
    ----------
    runs : sequence of sequences of :data:`Sensor`
        Per run, its sensors in the order of the sensor list (a sensor's column ``q`` in the
        offsets is its index in the list).
    n_steps : int
        Steps of the runs (samples at steps ``0, per, 2 per, … ≤ n_steps``).
    segment : int
        The longest segment ``k1 − k0`` that :meth:`fill` is asked for.
    """

    def __init__(self, runs: Sequence[Sequence[Sensor]], n_steps: int, segment: int) -> None:
        from aeroguide.sim.realistic_layout import N_SENSORS

        self._runs = [[_generator(x) for x in r] for r in runs]
        self._n = n_steps
        seg = min(segment, n_steps + 1)
        width = max(sum((seg // x[3] + 1) * x[4] for x in r if x is not None) for r in runs)
        self.noise = np.zeros((len(runs), max(width, 1)))
        self.offsets = np.zeros((len(runs), N_SENSORS), dtype=np.int64)
        import numba

        workers = min(numba.get_num_threads(), len(runs))
        self._pool = ThreadPoolExecutor(workers) if workers > 1 else None
        self._parts = [range(len(runs))[i::workers] for i in range(workers)]

    def _fill_runs(self, runs: range, k0: int, k1: int) -> None:
        for j in runs:
            self._fill_run(j, k0, k1)

    def _fill_run(self, j: int, k0: int, k1: int) -> None:
        c = 0
        for q, sensor in enumerate(self._runs[j]):
            if sensor is None:
                continue
            rng, bias, std, per, dim = sensor
            i0 = -(-k0 // per)  # the first sample at or after k0
            i1 = min(-(-k1 // per), self._n // per + 1)
            block = self.noise[j, c : c + (i1 - i0) * dim].reshape(i1 - i0, dim)
            self.offsets[j, q] = c - i0 * dim
            c += block.size
            if rng is None:
                block[:] = 0.0
                continue
            rng.standard_normal(out=block)
            block *= std
            block += bias

    def fill(self, k0: int, k1: int) -> tuple[np.ndarray, np.ndarray]:
        """Draw the noise of the samples at steps ``k0 ≤ k < k1``; returns ``(noise,
        offsets)`` as :func:`~aeroguide.sim.realistic_kernel.run_realistic` reads them
        (sample ``i`` of sensor ``q`` of run ``j`` at ``noise[j, offsets[j, q] + i · dim]``;
        the arrays are reused by the next call)."""
        if self._pool is None:
            self._fill_runs(range(len(self._runs)), k0, k1)
        else:  # one task per thread, of consecutive runs (numpy draws without the GIL)
            list(self._pool.map(lambda r: self._fill_runs(r, k0, k1), self._parts))
        return self.noise, self.offsets

    def close(self) -> None:
        """Stop the drawing threads."""
        if self._pool is not None:
            self._pool.shutdown()

    def __enter__(self) -> SegmentNoise:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def segment_steps(runs: Sequence[Sequence[Sensor]]) -> int:
    """Steps per segment for a batch: as many as keep its noise within :data:`NOISE_BYTES`,
    at least :data:`MIN_SEGMENT` (at the paper's rates a run draws 4.125 numbers per step of
    1.25 ms: 254,000 steps, 318 s, for one run; 10,600 for 24 runs; 4,096 from 62 runs on).

    Examples
    --------
    >>> force = (None, 0.0, 0.0, 1, 3)  # 3 numbers every step
    >>> segment_steps([[force]]), segment_steps([[force]] * 100)
    (349525, 4096)
    """
    per_step = sum(sum(x[4] / x[3] for x in r if x is not None) for r in runs)
    return max(MIN_SEGMENT, int(NOISE_BYTES / (8 * max(per_step, 1e-9))))


def segments(n_steps: int, segment: int) -> list[tuple[int, int]]:
    """The segments ``(k0, k1)`` of a run of ``n_steps`` steps (steps ``0 .. n_steps``).

    Examples
    --------
    >>> segments(10, 4)
    [(0, 4), (4, 8), (8, 11)]
    """
    n = n_steps + 1
    return [(k, min(k + segment, n)) for k in range(0, n, segment)] or [(0, n)]
