"""The block-timestep study: bins from each particle's own step, the neighbour limiter
and the ideal speed-up, on states whose answer is known by construction."""

import jax.numpy as jnp
import numpy as np

from jaxspmhd import build_setup, write_snapshot
from jaxspmhd.studies.timestep_bins import analyse, limited_bins


def test_limiter_keeps_neighbours_within_two_bins_and_leaves_loners():
    # a chain 0.0, 0.1, 0.2 (reach 0.15: each touches the next) and a loner at 5.0
    x = np.array([[0.0, 0, 0], [0.1, 0, 0], [0.2, 0, 0], [5.0, 0, 0]])
    bins = limited_bins(np.array([0, 7, 9, 9]), x, np.full(4, 0.15))
    np.testing.assert_array_equal(bins, [0, 2, 4, 9])


def test_ideal_speedup_of_known_bins(tmp_path):
    """Isolated particles (h far below their spacing) with Courant steps dt0 2^k_i:
    the speed-up is N / sum 2^-k_i exactly."""
    setup = build_setup("sod", n=16, dtype="float64")
    state = setup.state
    n = state.n_particles
    k = np.arange(n) % 4  # bins 0, 1, 2, 3 in turn
    h = np.full(n, 1e-5)
    c_cour = float(setup.params.c_courant)
    dt0 = 1e-3
    state = state.replace(
        smoothing_length=jnp.asarray(h),
        signal_speed=jnp.asarray(c_cour * h / (dt0 * 2.0**k * 1.0001)),
        acceleration=jnp.zeros((n, 3)),
    )
    path = write_snapshot(
        tmp_path / "bins.hdf5",
        state,
        setup.config,
        scheme="hydro",
        pressure=np.ones(n),
        parameters={"c_courant": c_cour, "c_force": 0.25, "eta": 0.0},
    )
    row = analyse(path)
    assert row["bin_counts"][:4] == [int(np.sum(k == b)) for b in range(4)]
    expected = n / np.sum(2.0**-k)
    assert abs(row["ideal_speedup"] - expected) < 1e-12
    assert abs(row["ideal_speedup_without_limiter"] - expected) < 1e-12
