"""Hydrodynamic rates: grad-h momentum and energy equations with artificial viscosity
and conductivity (Price 2012, J. Comp. Phys. 231, 759, Sect. 3 and 4; the form used
by Phantom, Price et al. 2018, PASA 35, e031, Eqs. 34-43)."""

from __future__ import annotations

from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from jaxspmhd.core import eos
from jaxspmhd.core.state import Config, Params
from jaxspmhd.sph import mhd
from jaxspmhd.sph.operators import pair_sum


class ForceParticle(NamedTuple):
    """Per-particle fields of the force loop, with the per-particle factors that let the
    loop multiply instead of divide. Fields left ``None`` are not gathered."""

    velocity: jax.Array  # (N, 3)
    mass: jax.Array  # (N,)
    inverse_smoothing_length: jax.Array  # (N,) 1 / h
    density: jax.Array  # (N,) rho
    inverse_omega_density: jax.Array  # (N,) 1 / (Omega rho)
    inverse_omega_density2: jax.Array  # (N,) 1 / (Omega rho^2)
    pressure_factor: jax.Array  # (N,) P / (Omega rho^2)
    viscous_speed: jax.Array  # (N,) alpha c (the viscosity's signal-speed term)
    signal_speed: jax.Array  # (N,) c, the fast speed with the Lorentz force
    pressure: jax.Array | None = None  # (N,) P, for the conductivity
    internal_energy: jax.Array | None = None  # (N,) u, for the conductivity
    magnetic_field: jax.Array | None = None  # (N, 3) B of the force and resistivity
    scheme: Any = None  # the scheme's own per-particle fields (a NamedTuple)


class PairKernel(NamedTuple):
    """Kernel quantities of a pair that the hydro loop has already evaluated, handed to
    a scheme's induction term computed in the same loop."""

    r_hat: jax.Array  # (3, K) dx / r
    dw_a: jax.Array  # (K,) dW/dr at h_a
    dw_b: jax.Array  # (K,) dW/dr at h_b
    v_ab: jax.Array  # (3, K)
    inv_r: jax.Array  # (K,) 1 / r


class HydroRates(NamedTuple):
    acceleration: jax.Array  # (N, 3)
    energy_rate: jax.Array  # (N,) du/dt
    velocity_divergence: jax.Array  # (N,) div v
    signal_speed: jax.Array  # (N,) max over pairs of the timestep signal speed
    pressure: jax.Array  # (N,)
    sound_speed: jax.Array  # (N,)
    extra: object = None  # sums of ``induction_term`` (fused induction loop)


def hydro_rates(
    config: Config,
    params: Params,
    position,
    velocity,
    mass,
    smoothing_length,
    density,
    omega,
    internal_energy,
    viscosity_alpha,
    indices,
    magnetic_field=None,
    *,
    lorentz_force: bool = True,
    scheme_fields=None,
    induction_term=None,
) -> HydroRates:
    """Accelerations and du/dt for every particle.

    Momentum (Price 2012 Eq. 64 with viscosity as in Phantom Eq. 35):
      dv_a/dt = -sum_b m_b [ (P_a + q_a)/(Omega_a rho_a^2) grad_a W_ab(h_a)
                            + (P_b + q_b)/(Omega_b rho_b^2) grad_a W_ab(h_b) ]
    with q_a = -rho_a v_sig,a (v_ab . r_ab_hat) / 2 for approaching pairs,
    v_sig,a = alpha_a c_a + beta |v_ab . r_ab_hat|.
    Energy (Price 2012 Eq. 73 plus the matching viscous heating and conductivity):
      du_a/dt = sum_b m_b (P_a + q_a)/(Omega_a rho_a^2) v_ab . grad_a W_ab(h_a)
              + sum_b m_b alpha_u v_sig^u (u_a - u_b) [F_ab(h_a)/(Omega_a rho_a)
                + F_ab(h_b)/(Omega_b rho_b)] / 2,
    F = dW/dr, v_sig^u = sqrt(|P_a - P_b| / rho_ab) (Price 2008). Both are pairwise
    antisymmetric, so momentum and total energy are conserved to round-off in the sum.

    ``magnetic_field`` is the B of the Lorentz force (applied with ``lorentz_force``) and
    of the schemes' resistivity. ``induction_term(a, b, pair, PairKernel)`` is summed in
    the same pair loop, so a magnetic scheme's induction equation costs no loop of its
    own: ``a`` and ``b`` are :class:`ForceParticle` values whose ``scheme`` field holds
    ``scheme_fields``; the sums come back in ``HydroRates.extra``.
    """
    kernel = config.kernel
    p = eos.pressure(config, params, density, internal_energy)
    c = eos.sound_speed(config, params, density, internal_energy)
    magnetic = magnetic_field is not None and lorentz_force
    if magnetic:
        c = mhd.fast_speed(c, magnetic_field, density)
    g = 1.0 / (omega * density)
    f = g / density
    use_conductivity = config.conductivity and config.eos == "adiabatic"
    fields = ForceParticle(
        velocity=velocity,
        mass=mass,
        inverse_smoothing_length=1.0 / smoothing_length,
        density=density,
        inverse_omega_density=g,
        inverse_omega_density2=f,
        pressure_factor=p * f,
        viscous_speed=viscosity_alpha * c,
        signal_speed=c,
        pressure=p if use_conductivity else None,
        internal_energy=internal_energy if use_conductivity else None,
        magnetic_field=magnetic_field,
        scheme=scheme_fields,
    )
    beta = params.beta

    def term(a, b, pair):
        inv_r = 1.0 / pair.r
        r_hat = pair.dx * inv_r
        v_ab = a.velocity[:, None] - b.velocity
        vr = jnp.sum(v_ab * r_hat, axis=0)
        approaching = vr < 0.0
        dw_a = kernel.radial_derivative_inv(pair.r, a.inverse_smoothing_length)
        dw_b = kernel.radial_derivative_inv(pair.r, b.inverse_smoothing_length)
        # (P + q)/(Omega rho^2) with q = -rho v_sig (v_ab . r_hat) / 2 when approaching.
        coeff_a = a.pressure_factor + jnp.where(
            approaching,
            -0.5 * (a.viscous_speed - beta * vr) * vr * a.inverse_omega_density,
            0.0,
        )
        coeff_b = b.pressure_factor + jnp.where(
            approaching,
            -0.5 * (b.viscous_speed - beta * vr) * vr * b.inverse_omega_density,
            0.0,
        )
        force = -(b.mass * (coeff_a * dw_a + coeff_b * dw_b)) * r_hat
        if magnetic:
            force = force + mhd.lorentz_pair_force(
                a.magnetic_field,
                b.magnetic_field,
                b.mass * a.inverse_omega_density2,
                b.mass * b.inverse_omega_density2,
                dw_a * r_hat,
                dw_b * r_hat,
                params.divb_correction,
            )
        du = b.mass * coeff_a * vr * dw_a
        if use_conductivity:
            # v_sig^u^2 = |P_a - P_b| / rho_ab; sqrt with a zero-safe derivative, so
            # gradients through equal pressures stay finite.
            dp = 2.0 * jnp.abs(a.pressure - b.pressure) / (a.density + b.density)
            v_sig_u = jnp.where(dp > 0, jnp.sqrt(jnp.where(dp > 0, dp, 1.0)), 0.0)
            mean_f = 0.5 * (dw_a * a.inverse_omega_density + dw_b * b.inverse_omega_density)
            du_ab = a.internal_energy - b.internal_energy
            du = du + b.mass * params.alpha_u * v_sig_u * du_ab * mean_f
        div_v = b.mass * vr * dw_a
        # The signal speed of the pairs that interact (r < support max(h_a, h_b)), so
        # dt does not depend on which further pairs the list's skin happens to hold.
        interacting = (pair.r * a.inverse_smoothing_length < kernel.support) | (
            pair.r * b.inverse_smoothing_length < kernel.support
        )
        v_sig = jnp.where(
            interacting,
            jnp.maximum(a.signal_speed, b.signal_speed) + beta * jnp.maximum(-vr, 0.0),
            0.0,
        )
        extra = None
        if induction_term is not None:
            extra = induction_term(a, b, pair, PairKernel(r_hat, dw_a, dw_b, v_ab, inv_r))
        return (force, du, div_v, extra), v_sig

    (acc, du, div_v, extra), v_sig = pair_sum(
        term,
        fields,
        indices,
        config.box,
        position,
        batch_size=config.batch_size,
        with_max=True,
    )
    div_v = -div_v / (omega * density)
    v_sig = jnp.maximum(v_sig, c)
    if config.eos == "isothermal":
        du = jnp.zeros_like(du)
    return HydroRates(acc, du, div_v, v_sig, p, c, extra)


def viscosity_switch_rate(
    params: Params, alpha, velocity_divergence, smoothing_length, sound_speed
):
    """Morris & Monaghan (1997) switch: d alpha/dt = -(alpha - alpha_min)/tau
    + max(-div v, 0)(alpha_max - alpha), tau = h / (sigma c), sigma = switch_decay."""
    tau = smoothing_length / (params.switch_decay * jnp.maximum(sound_speed, 1e-30))
    source = jnp.maximum(-velocity_divergence, 0.0) * (params.alpha - alpha)
    return -(alpha - params.alpha_min) / tau + source
