"""Hydrodynamic rates: grad-h momentum and energy equations with artificial viscosity
and conductivity (Price 2012, J. Comp. Phys. 231, 759, Sect. 3 and 4; the form used
by Phantom, Price et al. 2018, PASA 35, e031, Eqs. 34-43)."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from . import eos, mhd
from .sph import pair_sum
from .state import Config, Params


class PairKernel(NamedTuple):
    """Kernel quantities of a pair that the hydro loop has already evaluated, handed to
    a scheme's induction term computed in the same loop."""

    r_hat: jax.Array  # (3, K) dx / r
    dw_a: jax.Array  # (K,) dW/dr at h_a
    dw_b: jax.Array  # (K,) dW/dr at h_b
    v_ab: jax.Array  # (3, K)


class HydroRates(NamedTuple):
    acceleration: jax.Array  # (N, 3)
    energy_rate: jax.Array  # (N,) du/dt
    velocity_divergence: jax.Array  # (N,) div v
    signal_speed: jax.Array  # (N,) max over pairs of the timestep signal speed
    pressure: jax.Array  # (N,)
    sound_speed: jax.Array  # (N,)
    extra: object = None  # sums of ``extra_term`` (fused induction loop)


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
    extra_fields=None,
    extra_term=None,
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

    ``extra_term(a, b, pair, PairKernel)`` (with its per-particle ``extra_fields``) is
    summed in the same pair loop, so a magnetic scheme's induction equation costs no
    loop of its own; its sums come back in ``HydroRates.extra``.
    """
    kernel = config.kernel
    p = eos.pressure(config, params, density, internal_energy)
    c = eos.sound_speed(config, params, density, internal_energy)
    magnetic = magnetic_field is not None
    if magnetic:
        c = mhd.fast_speed(c, magnetic_field, density)
    fields = {
        "v": velocity,
        "m": mass,
        "h": smoothing_length,
        "rho": density,
        "omega": omega,
        "p": p,
        "c": c,
        "u": internal_energy,
        "alpha": viscosity_alpha,
    }
    if magnetic:
        fields["B"] = magnetic_field
    if extra_fields:
        fields = {**extra_fields, **fields}
    beta = params.beta
    use_conductivity = config.conductivity and config.eos == "adiabatic"

    def term(a, b, pair):
        r_hat = pair.dx / pair.r
        v_ab = a["v"][:, None] - b["v"]
        vr = jnp.sum(v_ab * r_hat, axis=0)
        approaching = vr < 0.0
        dw_a = kernel.radial_derivative(pair.r, a["h"])
        dw_b = kernel.radial_derivative(pair.r, b["h"])
        q_a = jnp.where(
            approaching, -0.5 * a["rho"] * (a["alpha"] * a["c"] - beta * vr) * vr, 0.0
        )
        q_b = jnp.where(
            approaching, -0.5 * b["rho"] * (b["alpha"] * b["c"] - beta * vr) * vr, 0.0
        )
        coeff_a = (a["p"] + q_a) / (a["omega"] * a["rho"] ** 2)
        coeff_b = (b["p"] + q_b) / (b["omega"] * b["rho"] ** 2)
        force = -(b["m"] * (coeff_a * dw_a + coeff_b * dw_b)) * r_hat
        if magnetic:
            force = force + mhd.lorentz_pair_force(
                a["B"],
                b["B"],
                b["m"] / (a["omega"] * a["rho"] ** 2),
                b["m"] / (b["omega"] * b["rho"] ** 2),
                dw_a * r_hat,
                dw_b * r_hat,
                params.divb_correction,
            )
        du = b["m"] * coeff_a * vr * dw_a
        if use_conductivity:
            rho_ab = 0.5 * (a["rho"] + b["rho"])
            # sqrt with a zero-safe derivative, so gradients through equal pressures
            # stay finite.
            dp = jnp.abs(a["p"] - b["p"]) / rho_ab
            v_sig_u = jnp.where(dp > 0, jnp.sqrt(jnp.where(dp > 0, dp, 1.0)), 0.0)
            mean_f = 0.5 * (dw_a / (a["omega"] * a["rho"]) + dw_b / (b["omega"] * b["rho"]))
            du = du + b["m"] * params.alpha_u * v_sig_u * (a["u"] - b["u"]) * mean_f
        div_v = b["m"] * vr * dw_a
        v_sig = jnp.maximum(a["c"], b["c"]) + beta * jnp.maximum(-vr, 0.0)
        extra = None
        if extra_term is not None:
            extra = extra_term(a, b, pair, PairKernel(r_hat, dw_a, dw_b, v_ab))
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
