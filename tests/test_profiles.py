"""The shock tubes' error measures: the binned L1 weights the interval by length, not by
particle count, and fills empty bins from their neighbours."""

import numpy as np
import pytest

from jaxspmhd.problems.profiles import binned_l1, binned_profile, particle_l1


def test_binned_profile_means_each_bin_and_fills_empty_ones():
    # Two particles per bin on the left half, none in bins 150-159 of 200.
    centres = np.linspace(-0.5, 0.5, 201)[:-1] + 0.0025
    keep = np.ones(200, bool)
    keep[150:160] = False
    x = np.concatenate([centres[keep] - 0.001, centres[keep] + 0.001])
    values = 3.0 * x + 1.0
    got_centres, mean = binned_profile(x, values)
    np.testing.assert_allclose(got_centres, centres, atol=1e-12)
    # A linear profile: the bin means and the interpolated empty bins are exact.
    np.testing.assert_allclose(mean, 3.0 * centres + 1.0, atol=1e-12)


def test_binned_l1_weights_length_where_particle_l1_weights_count():
    # A step reference; the dense half (x < 0) is exact, the sparse half off by 0.1.
    rng = np.random.default_rng(1)
    dense = rng.uniform(-0.5, 0.0, 8000)
    sparse = rng.uniform(0.0, 0.5, 1000)
    x = np.concatenate([dense, sparse])

    def step(xs):
        return np.where(xs < 0, 1.0, 0.125)

    values = step(x) + np.where(x < 0, 0.0, 0.1)
    assert binned_l1(x, values, step) == pytest.approx(0.05, rel=1e-12)
    assert particle_l1(x, values, step) == pytest.approx(0.1 / 9, rel=1e-12)


def test_binned_profile_without_particles_is_an_error():
    with pytest.raises(ValueError, match="no particle"):
        binned_profile(np.array([0.7, 0.8]), np.array([1.0, 2.0]))
