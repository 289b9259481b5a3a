"""Magnetic terms common to both induction schemes (code units, mu0 = 1).

Lorentz force from the magnetic stress tensor, paper Eq. 8-9, in the symmetric grad-h SPH
form (Price 2012, J. Comp. Phys. 231, 759, Eq. 121), with the -B (div B) correction of
Borve et al. (2001) written with the same kernel terms (Tricco & Price 2012, J. Comp.
Phys. 231, 7214, Eq. 40); fast magnetosonic speed for the signal velocity; diagnostics.
"""

from __future__ import annotations

import jax.numpy as jnp


def stress_tensor(b):
    """M^ij = B^i B^j - |B|^2 delta^ij / 2 (paper Eq. 8 with mu0 = 1), shape (..., 3, 3)."""
    outer = b[..., :, None] * b[..., None, :]
    return outer - 0.5 * jnp.sum(b * b, axis=-1)[..., None, None] * jnp.eye(
        3, dtype=b.dtype
    )


def lorentz_pair_force(b_a, b_b, coeff_a, coeff_b, grad_a, grad_b, divb_correction=1.0):
    """Pair contributions m_b [...] to dv_a/dt from the magnetic stress.

    Args:
      b_a: (3,) field of particle a; b_b: (3, K) of its neighbours.
      coeff_a, coeff_b: m_b / (Omega_a rho_a^2) and m_b / (Omega_b rho_b^2), shape (K,).
      grad_a, grad_b: grad_a W_ab(h_a) and grad_a W_ab(h_b), shape (3, K).
      divb_correction: weight of the -B_a (div B)_a term (1: full Borve subtraction).
    Returns:
      (3, K): sum over b gives (1/rho) d M^ij / dx^j - B^i (div B)/rho at particle a.
    """
    # M . g = B (B . g) - |B|^2 g / 2, without forming the 3 x 3 tensors.
    b_a = b_a[:, None]
    ba_g = jnp.sum(b_a * grad_a, axis=0)
    bb_g = jnp.sum(b_b * grad_b, axis=0)
    force = coeff_a * (b_a * ba_g - 0.5 * jnp.sum(b_a * b_a) * grad_a)
    force = force + coeff_b * (b_b * bb_g - 0.5 * jnp.sum(b_b * b_b, axis=0) * grad_b)
    div_terms = coeff_a * ba_g + coeff_b * bb_g
    return force - divb_correction * div_terms * b_a


def fast_speed(sound_speed, magnetic_field, density):
    """Fast magnetosonic speed across the field, sqrt(c^2 + |B|^2 / rho): the largest
    signal speed of the MHD waves, used for viscosity, the timestep and cleaning."""
    return jnp.sqrt(sound_speed**2 + jnp.sum(magnetic_field**2, axis=-1) / density)


def magnetic_energy(mass, density, magnetic_field):
    """E_mag = sum_a m_a |B_a|^2 / (2 rho_a), the volume integral of B^2 / 2."""
    return jnp.sum(mass * jnp.sum(magnetic_field**2, axis=-1) / (2.0 * density))


def divergence_error(smoothing_length, divergence, magnetic_field):
    """h |div B| / |B| per particle (0 where B = 0)."""
    b = jnp.sqrt(jnp.sum(magnetic_field**2, axis=-1))
    return jnp.where(
        b > 0, smoothing_length * jnp.abs(divergence) / jnp.where(b > 0, b, 1.0), 0.0
    )
