"""Equations of state: pressure and sound speed."""

from __future__ import annotations

import jax.numpy as jnp

from jaxspmhd.core.state import Config, Params


def pressure(config: Config, params: Params, density, internal_energy):
    """P = (gamma - 1) rho u (adiabatic) or P = c_s^2 rho (isothermal)."""
    if config.eos == "isothermal":
        return params.sound_speed**2 * density
    return (params.gamma - 1.0) * density * internal_energy


def sound_speed(config: Config, params: Params, density, internal_energy):
    """c = sqrt(gamma P / rho) (adiabatic) or the constant c_s (isothermal)."""
    if config.eos == "isothermal":
        return jnp.full_like(density, params.sound_speed)
    return jnp.sqrt(params.gamma * (params.gamma - 1.0) * jnp.maximum(internal_energy, 0.0))
