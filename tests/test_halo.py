"""An isolated live Hernquist halo (galpy equilibrium sample, galactic units) under its
own softened gravity: the equilibrium holds, angular momentum to round-off, energy to
the leapfrog's error."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import hernquist_halo_in_child

from jaxspmhd.core.units import GALACTIC
from jaxspmhd.gravity import DirectGravity
from jaxspmhd.gravity.nbody import leapfrog

MASS, SCALE, SOFTENING = 2.0e11, 10.0, 0.5  # Msun, kpc, kpc


def run_halo(n, solver=None):
    """n particles for 1 Gyr (500 steps of 2 Myr), direct-sum gravity by default."""
    g = GALACTIC.gravitational_constant
    x, v, m = hernquist_halo_in_child(n, MASS, SCALE, g, seed=1)
    solver = solver or DirectGravity(SOFTENING, g, chunk=250)
    run = jax.jit(leapfrog, static_argnums=(0, 5))
    orbits = run(solver, jnp.asarray(x), jnp.asarray(v), jnp.asarray(m), 2e-3, 500)
    return x, v, m, orbits


@pytest.fixture(scope="module")
def halo_run():
    return run_halo(1000)


def test_halo_sample_is_in_virial_equilibrium(halo_run):
    """2 E_kin + W = 0 for the sample (to its Poisson noise and the softening)."""
    x, v, m, orbits = halo_run
    e_kin = 0.5 * np.sum(m * np.sum(v * v, 1))
    w = float(orbits.energy[0]) - e_kin
    ratio = 2 * e_kin / abs(w)
    print(f"2 E_kin / |W| = {ratio:.4f}")
    assert abs(ratio - 1) < 0.06


def test_isolated_halo_conserves_energy_and_angular_momentum_over_1_gyr(halo_run):
    x, v, m, orbits = halo_run
    e = np.asarray(orbits.energy)
    ang = np.asarray(orbits.angular_momentum)
    scale = np.sum(m * np.linalg.norm(np.cross(x, v), axis=1))
    drift = np.max(np.abs(e - e[0])) / abs(e[0])
    spin = np.max(np.abs(ang - ang[0])) / scale
    print(
        f"1 Gyr: max |E - E0| / |E0| {drift:.2e}, max |L - L0| / sum m |x x v| {spin:.1e}"
    )
    assert drift < 1e-3
    assert spin < 1e-12


@pytest.mark.slow
def test_isolated_halo_keeps_its_mass_profile_over_1_gyr():
    """4000 particles: the quartile radii stay within 4% over 1 Gyr (with 1000 the
    median grows 10%: two-body relaxation and sampling noise, falling with N)."""
    x, _, _, orbits = run_halo(4000)
    before = np.percentile(np.linalg.norm(x, axis=1), [25, 50, 75])
    after = np.percentile(np.linalg.norm(np.asarray(orbits.position), axis=1), [25, 50, 75])
    print("quartile radii (kpc)", before.round(2), "->", after.round(2))
    assert np.all(np.abs(after / before - 1) < 0.04)


@pytest.mark.slow
def test_halo_under_the_tree_keeps_energy_and_angular_momentum():
    """20,000 particles for 1 Gyr under the Barnes-Hut tree (theta 0.6): the energy
    within the leapfrog's and the multipole's error, the angular momentum to the
    multipole error (the tree's forces are not central pair forces)."""
    from jaxspmhd.gravity import TreeGravity

    g = GALACTIC.gravitational_constant
    x, v, m, orbits = run_halo(20_000, TreeGravity(SOFTENING, g))
    energy = np.asarray(orbits.energy)
    drift = np.max(np.abs(energy - energy[0])) / abs(energy[0])
    ang = np.asarray(orbits.angular_momentum)
    scale = np.sum(m * np.linalg.norm(np.cross(x, v), axis=1))
    spin = np.max(np.linalg.norm(ang - ang[0], axis=1)) / scale
    print(
        f"tree halo: max |E - E_0| / |E_0| {drift:.2e}, |L - L_0| / sum m|x x v| {spin:.2e}"
    )
    assert drift < 1.5e-4  # measured 6.75e-5
    assert spin < 1.5e-5  # measured 6.4e-6
