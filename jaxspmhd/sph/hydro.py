"""Hydrodynamic rates: grad-h momentum and energy equations with artificial viscosity
and conductivity (Price 2012, J. Comp. Phys. 231, 759, Sect. 3 and 4; the form used
by Phantom, Price et al. 2018, PASA 35, e031, Eqs. 34-43)."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from jaxspmhd.core import eos
from jaxspmhd.core.state import Config, Params
from jaxspmhd.sph import mhd
from jaxspmhd.sph.operators import merge_fields, pair_sum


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
    # Per-particle factors, so the pair loop multiplies instead of dividing:
    # g = 1/(Omega rho), f = 1/(Omega rho^2), P f, alpha c and 1/h.
    g = 1.0 / (omega * density)
    f = g / density
    fields = {
        "v": velocity,
        "m": mass,
        "inv_h": 1.0 / smoothing_length,
        "rho": density,
        "g": g,
        "f": f,
        "pf": p * f,
        "ac": viscosity_alpha * c,
        "c": c,
    }
    use_conductivity = config.conductivity and config.eos == "adiabatic"
    if use_conductivity:
        fields["p"] = p
        fields["u"] = internal_energy
    if magnetic:
        fields["B"] = magnetic_field
    if extra_fields:
        fields = merge_fields(fields, extra_fields)
    beta = params.beta

    def term(a, b, pair):
        inv_r = 1.0 / pair.r
        r_hat = pair.dx * inv_r
        v_ab = a["v"][:, None] - b["v"]
        vr = jnp.sum(v_ab * r_hat, axis=0)
        approaching = vr < 0.0
        dw_a = kernel.radial_derivative_inv(pair.r, a["inv_h"])
        dw_b = kernel.radial_derivative_inv(pair.r, b["inv_h"])
        # (P + q)/(Omega rho^2) with q = -rho v_sig (v_ab . r_hat) / 2 when approaching.
        coeff_a = a["pf"] + jnp.where(
            approaching, -0.5 * (a["ac"] - beta * vr) * vr * a["g"], 0.0
        )
        coeff_b = b["pf"] + jnp.where(
            approaching, -0.5 * (b["ac"] - beta * vr) * vr * b["g"], 0.0
        )
        force = -(b["m"] * (coeff_a * dw_a + coeff_b * dw_b)) * r_hat
        if magnetic:
            force = force + mhd.lorentz_pair_force(
                a["B"],
                b["B"],
                b["m"] * a["f"],
                b["m"] * b["f"],
                dw_a * r_hat,
                dw_b * r_hat,
                params.divb_correction,
            )
        du = b["m"] * coeff_a * vr * dw_a
        if use_conductivity:
            # v_sig^u^2 = |P_a - P_b| / rho_ab; sqrt with a zero-safe derivative, so
            # gradients through equal pressures stay finite.
            dp = 2.0 * jnp.abs(a["p"] - b["p"]) / (a["rho"] + b["rho"])
            v_sig_u = jnp.where(dp > 0, jnp.sqrt(jnp.where(dp > 0, dp, 1.0)), 0.0)
            mean_f = 0.5 * (dw_a * a["g"] + dw_b * b["g"])
            du = du + b["m"] * params.alpha_u * v_sig_u * (a["u"] - b["u"]) * mean_f
        div_v = b["m"] * vr * dw_a
        v_sig = jnp.maximum(a["c"], b["c"]) + beta * jnp.maximum(-vr, 0.0)
        extra = None
        if extra_term is not None:
            extra = extra_term(a, b, pair, PairKernel(r_hat, dw_a, dw_b, v_ab, inv_r))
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
