"""Block timesteps (``jaxspmhd.integration.blocks``): the compacted pair sums equal the
full ones on their rows, the neighbour limiter's bins, and a run with shocks and a wide
range of particle steps against the same run with one global step (float64)."""

import jax.numpy as jnp
import numpy as np
import pytest

from jaxspmhd import Box, Config, Params, Run
from jaxspmhd.core.kernels import CubicSpline
from jaxspmhd.integration.blocks import capacities, limited_bins, timestep_bins
from jaxspmhd.neighbours.lists import ActiveRows, build_neighbour_list
from jaxspmhd.problems.base import Setup, make_state
from jaxspmhd.run.diagnostics import global_diagnostics
from jaxspmhd.sph.operators import solve_density


def test_active_rows_sum_only_their_particles():
    """The density of a random cloud over an active subset (padded rows included) is
    the full sum's on those particles, to round-off, and zero elsewhere."""
    rng = np.random.default_rng(5)
    n = 600
    x = rng.random((n, 3))
    m = np.full(n, 1.0 / n) * (1 + rng.random(n))
    h = np.full(n, 1.2 * n ** (-1 / 3)) * (1 + 0.5 * rng.random(n))
    kernel, box = CubicSpline(), Box()
    nbr = build_neighbour_list(x, h, box, kernel.support, 0.2, None, None)
    x, m, h = (jnp.asarray(a, jnp.float64) for a in (x, m, h))
    full = solve_density(kernel, m, h, nbr, box, x, h_fact=1.2, iterations=0)
    rows = np.sort(rng.choice(n, 100, replace=False))
    padded = jnp.asarray(np.concatenate([rows, np.full(28, n)]), jnp.int32)
    part = solve_density(
        kernel, m, h, ActiveRows(nbr, padded), box, x, h_fact=1.2, iterations=0
    )
    rho_full, rho_part = np.asarray(full.density), np.asarray(part.density)
    np.testing.assert_allclose(rho_part[rows], rho_full[rows], rtol=1e-13)
    others = np.setdiff1d(np.arange(n), rows)
    # only the particle's own kernel term remains (added outside the pair sum)
    self_term = np.asarray(m * kernel.value(jnp.zeros_like(h), h))
    np.testing.assert_allclose(rho_part[others], self_term[others], rtol=1e-13)


def test_limiter_bins_on_a_chain():
    """Particles on a line, each listing its two nearest neighbours: a particle in bin 0
    holds the others to 2, 4, 6, ... bins, capped at the levels."""
    n, levels = 12, 8
    x = np.zeros((n, 3))
    x[:, 0] = np.arange(n, dtype=float)
    h = np.full(n, 0.6)  # support 2h (1 + skin) = 1.44: nearest neighbours only
    nbr = build_neighbour_list(
        x, h, Box(periodic=(False, False, False)), 2.0, 0.2, None, None
    )
    dt = np.full(n, 2.0**levels)
    dt[0] = 1.0
    bins = timestep_bins(jnp.asarray(dt), 1.0, levels)
    assert list(np.asarray(bins)) == [0] + [levels] * (n - 1)
    limited = np.asarray(limited_bins(bins, nbr, levels))
    assert list(limited) == [0, 2, 4, 6, 8, 8, 8, 8, 8, 8, 8, 8]


def test_capacities_halve_down_to_a_floor():
    assert capacities(1000, "masked") == (1000,)
    assert capacities(1000, "compacted") == (1000, 500, 250, 125)
    assert capacities(10_000, "compacted") == (10_000, 5000, 2500, 1250, 625, 313)


def cold_cloud(levels: int, t_end: float):
    """1000 particles in an open box with cold supersonic random motions (shocks and
    viscosity everywhere; particle steps spread over a factor of about 8), float64,
    run to ``t_end``."""
    rng = np.random.default_rng(43)
    n = 1000
    x = rng.normal(size=(n, 3)) * 0.3
    v = 0.05 * rng.normal(size=(n, 3))
    u = np.full(n, 0.01)
    m = np.full(n, 1.0 / n) * (1 + 0.5 * np.random.default_rng(7).random(n))
    h = np.full(n, 1.2 * n ** (-1 / 3))
    config = Config(
        box=Box(periodic=(False, False, False)),
        viscosity_switch=True,
        timestep_levels=levels,
    )
    params = Params(alpha=1.0, alpha_min=0.1).astype("float64")
    state = make_state(x, v, m, u, h, dtype="float64")
    run = Run(
        Setup(state, config, params, np.array([0.0, t_end])),
        None,
        progress=False,
        chunk_steps=8,
    )
    start = run.steps(0)
    return start, run.until(t_end, start)


@pytest.fixture(scope="module")
def cloud_runs():
    t_end = 2.0
    return {levels: cold_cloud(levels, t_end) for levels in (0, 3)}


def test_block_steps_keep_energy_and_follow_the_global_run(cloud_runs):
    """Block steps (3 levels) against global steps over the same time: the total
    energy error stays at the global step's level, the momentum, which individual
    steps no longer keep to round-off (an active particle's pair force is not returned
    by its inactive neighbour in the same substep), is kept to a small fraction of
    sum m |v|, and the densities agree."""
    (start, glob), (_, block) = cloud_runs[0], cloud_runs[3]
    assert float(block.time) == pytest.approx(float(glob.time), rel=1e-12)
    d0 = global_diagnostics(start)
    dg, db = global_diagnostics(glob), global_diagnostics(block)
    e0 = d0["E_tot"]
    drift_global = abs(dg["E_tot"] - e0) / e0
    drift_block = abs(db["E_tot"] - e0) / e0
    m, v = np.asarray(start.mass), np.asarray(start.velocity)
    scale = float(np.sum(m * np.linalg.norm(v, axis=1)))
    momentum = max(abs(db[f"p_{a}"] - d0[f"p_{a}"]) for a in "xyz") / scale
    rho_g, rho_b = np.asarray(glob.density), np.asarray(block.density)
    rho_diff = float(np.mean(np.abs(rho_b - rho_g)) / np.mean(rho_g))
    print(
        f"energy change: global {drift_global:.2e} ({int(glob.step)} steps), "
        f"block {drift_block:.2e} ({int(block.step)} cycles); block momentum change "
        f"{momentum:.2e} of sum m|v|; mean density difference {rho_diff:.2e}"
    )
    # measured: energy 1.04e-3 against 7.60e-4 (26 global steps, 8 cycles),
    # momentum 5.8e-5, density 1.2e-3
    assert drift_block < 2.0 * drift_global
    assert momentum < 2e-4
    assert rho_diff < 4e-3


def test_unsupported_block_runs_are_refused_in_one_line():
    from jaxspmhd.cli import main

    with pytest.raises(ValueError, match="kinematic run has one global step"):
        Config(timestep_levels=2, prescribed_velocity=lambda x, t, p: x)
    assert main(["run", "sod", "--set", "timestep_levels=13", "--quiet"]) == 2
    assert main(["run", "sod", "--set", "timestep_design=sorted", "--quiet"]) == 2
