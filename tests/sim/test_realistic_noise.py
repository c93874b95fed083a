"""The realistic loop's noise drawn segment by segment (aeroguide.sim.realistic_noise)."""

import numpy as np
import pytest

from aeroguide.sim.realistic_noise import SegmentNoise, segment_steps, segments

N_STEPS = 1000
BIAS = np.array([0.1, -0.2, 0.3])
STD = np.array([0.5, 0.5, 2.0])


def _sensors(seed: int) -> list:
    """Sensors of a list: 3 numbers every step; one that takes no noise (the exact truth); 3
    every 8 steps; 6 every 7 steps with ideal sensing (zeros)."""
    a, b = np.random.SeedSequence(seed).spawn(2)
    ideal = (None, np.zeros(6), np.ones(6), 7, 6)
    return [(a, BIAS, STD, 1, 3), None, (b, BIAS, STD, 8, 3), ideal]


def _at_once(sensor) -> np.ndarray:
    """The sensor's noise of the whole run drawn in one call, as before the loop."""
    seed, bias, std, per, dim = sensor
    z = np.zeros((N_STEPS // per + 1, dim))
    if seed is not None:
        np.random.default_rng(seed).standard_normal(out=z)
        z *= std
        z += bias
    return z


@pytest.mark.parametrize("segment", [1, 7, 64, 999, 1001, 5000])
def test_segments_draw_the_numbers_of_one_draw_in_order(segment):
    runs = [_sensors(1), _sensors(2)]
    noise = SegmentNoise(runs, N_STEPS, segment)
    got = [[[] for _ in r] for r in runs]
    for k0, k1 in segments(N_STEPS, segment):
        z, off = noise.fill(k0, k1)
        for j, r in enumerate(runs):
            for q, sensor in enumerate(r):
                if sensor is None:
                    continue
                _, _, _, per, dim = sensor
                for k in range(k0, k1):
                    if k % per == 0:  # sample k // per, as the loop reads it
                        i = off[j, q] + (k // per) * dim
                        got[j][q].append(z[j, i : i + dim].copy())
    noise.close()
    for j, r in enumerate(runs):
        for q, sensor in enumerate(r):
            if sensor is not None:
                np.testing.assert_array_equal(np.array(got[j][q]), _at_once(sensor))
    assert not np.array_equal(_at_once(runs[0][0]), _at_once(runs[1][0]))


def test_the_noise_buffer_does_not_grow_with_the_duration():
    short = SegmentNoise([_sensors(1)], 10**4, 512)
    long = SegmentNoise([_sensors(1)], 10**8, 512)
    assert short.noise.shape == long.noise.shape
    assert long.noise.nbytes < 32 * 1024  # one segment: 513 · 3 + 65 · 3 + 74 · 6 numbers


def test_segment_length_keeps_a_batch_within_its_noise_budget():
    one = segment_steps([_sensors(1)])
    many = segment_steps([_sensors(1)] * 1000)
    assert one > 50 * many and many == 4096
    assert segments(10, 4) == [(0, 4), (4, 8), (8, 11)]
    assert segments(0, 4) == [(0, 1)]
