"""Where the total energy goes: the instantaneous rate of each energy of a state, term
by term, from the scheme's own rates.

dE_kin/dt = sum m v . a, split into the hydrodynamic and the Lorentz part (the rates
with the Lorentz force off and on); dE_therm/dt = sum m du/dt; dE_mag/dt is the time
derivative of E_mag = sum m |B|^2 / (2 rho) (B the diagnostics' field, B = curl A for
the vector potential) along the step's own rates, by forward mode (``jax.jvp``) through
the density solve and the scheme's field: positions moving with v, the evolved field
with its rate. The sum of the three is the rate at which the discretisation gains or
loses energy; the magnetic rate plus the Lorentz work is the part that the induction and
the force do not exchange (``dE_mag_smoothed_plus_lorentz_work`` the same with the
energy of the force's B, the vector potential's kernel average of Eq. 10), and
``divb_correction_work`` the part of the Lorentz work done by the -B (div B)
correction, which is not a stress divergence. With gravity, its work on the
gas and on the collisionless particles (``dE_kin_gravity``, ``dE_kin_collisionless``)
is what the potential energy gives up, dW/dt = -(their sum), so ``dE_kin_hydro`` is
the pressure and viscosity work alone and ``dE_tot`` the rate of E_kin + E_therm +
E_mag + W; ``dE_kin_viscosity`` is the viscosity's share of ``dE_kin_hydro`` (the
rates with it off). With an isothermal gas dE_therm is zero: ``dE_tot`` is then the
work of pressure and viscosity that the isothermal equation of state does not return
as heat. Run as
``python -m jaxspmhd.studies.energy_budget SNAPSHOT [SNAPSHOT ...]``.
"""

from __future__ import annotations

import argparse
import functools
import json

import jax
import jax.numpy as jnp

from jaxspmhd.core.options import parse_assignments
from jaxspmhd.integration.rates import compute_rates, density_of, gravity
from jaxspmhd.neighbours.lists import build_neighbour_list
from jaxspmhd.problems.restart import setup_from_snapshot
from jaxspmhd.sph.mhd import magnetic_energy
from jaxspmhd.studies._script import run_script


def evaluation_list(config, state):
    """A neighbour list for evaluating the rates of ``state`` once: its skin (0.5)
    covers the h the density solve finds, and its shapes fit every pair."""
    return build_neighbour_list(
        state.position, state.smoothing_length, config.box, config.kernel.support, 0.5
    )


def magnetic_energies(setup, state, nbr, weights=None) -> dict[str, jax.Array]:
    """{field: E_mag} of ``state`` (traceable) for both fields of
    :class:`~jaxspmhd.schemes.base.MagneticField`: ``"raw_field"`` (B = curl A for the
    vector potential, the diagnostics' field) and ``"force_field"`` (the force's B,
    smoothed by Eq. 10). E_mag = sum w m |B|^2 / (2 rho) (w = ``weights`` (N,), 1 by
    default) from the density solve and the scheme's field on ``nbr``."""
    config, scheme, params = setup.config, setup.scheme, setup.params
    m = state.mass if weights is None else weights * state.mass
    dens = density_of(config, state, nbr)
    field = scheme.field(config, params, state, dens, nbr)
    return {
        which: magnetic_energy(m, dens.density, getattr(field, which))
        for which in ("raw_field", "force_field")
    }


def magnetic_energies_and_rates(setup, state, nbr, magnetic_rate, weights=None):
    """({field: E_mag}, {field: dE_mag/dt}) of ``state`` along its rates, as arrays
    (traceable): :func:`magnetic_energies` differentiated by one ``jax.jvp`` with the
    positions moving with v and the evolved field with ``magnetic_rate``."""

    def e_mag(position, magnetic):
        moved = state.replace(position=position, magnetic=magnetic)
        return magnetic_energies(setup, moved, nbr, weights)

    return jax.jvp(e_mag, (state.position, state.magnetic), (state.velocity, magnetic_rate))


def energy_budget(setup, state) -> dict[str, float]:
    """The energy rates of ``state`` (a state of ``setup``'s run), as floats; every
    term is computed in one compiled program (:func:`energy_terms`)."""
    nbr = evaluation_list(setup.config, state)
    terms = jax.jit(functools.partial(energy_terms, setup))(state, nbr)
    return {k: float(v) for k, v in terms.items()}


def energy_terms(setup, state, nbr) -> dict[str, jax.Array]:
    """The terms of :func:`energy_budget` as arrays (traceable), on the list ``nbr``."""
    config, scheme, params = setup.config, setup.scheme, setup.params
    # gravity reads positions and masses only: one evaluation for every variant below
    gas_gravity, dark_gravity = gravity_field = gravity(config, params, state, state.time)

    def rates_of(config=config, params=params):
        return compute_rates(
            config, params, state, nbr, state.time, scheme, gravity_field=gravity_field
        )

    def work(acc, particles=state):
        return jnp.sum(particles.mass * jnp.sum(particles.velocity * acc, axis=-1))

    rates = rates_of()
    without = rates_of(config.replace(lorentz_force=False))
    _, d_mags = magnetic_energies_and_rates(setup, state, nbr, rates.magnetic_rate)
    d_mag, d_mag_smoothed = d_mags["raw_field"], d_mags["force_field"]
    lorentz = work(rates.acceleration - without.acceleration)
    # The -B (div B) correction of the force (Borve et al. 2001) is not the divergence
    # of a stress, so it does work that no energy term returns: its share of the
    # Lorentz work, from the rates with the correction off.
    uncorrected = rates_of(params=params.replace(divb_correction=0.0))
    gravity_work = 0.0 if gas_gravity is None else work(gas_gravity)
    dark_work = 0.0
    if dark_gravity is not None:
        dark_work = work(dark_gravity, state.collisionless)
    hydro_acceleration = without.acceleration
    if gas_gravity is not None:
        hydro_acceleration = hydro_acceleration - gas_gravity
    inviscid = rates_of(
        config.replace(lorentz_force=False, viscosity_switch=False),
        params.replace(alpha=0.0, beta=0.0),
    )
    out = {
        "t": state.time,
        "dE_kin_hydro": work(hydro_acceleration),
        "dE_kin_viscosity": work(without.acceleration - inviscid.acceleration),
        "dE_kin_gravity": gravity_work,
        "dE_kin_collisionless": dark_work,
        "dW": -(gravity_work + dark_work),
        "dE_kin_lorentz": lorentz,
        "dE_therm": jnp.sum(state.mass * rates.energy_rate),
        "dE_mag": d_mag,
        "dE_mag_plus_lorentz_work": d_mag + lorentz,
        # The same exchange with the energy of the force's B, the vector potential's
        # kernel average of B = curl A (Eq. 10).
        "dE_mag_smoothed": d_mag_smoothed,
        "dE_mag_smoothed_plus_lorentz_work": d_mag_smoothed + lorentz,
        "divb_correction_work": work(rates.acceleration - uncorrected.acceleration),
    }
    # the gravity's work and dW/dt cancel
    out["dE_tot"] = out["dE_kin_hydro"] + lorentz + out["dE_therm"] + d_mag
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("snapshot", nargs="+")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="change an option"
    )
    args = parser.parse_args(argv)
    overrides = parse_assignments(args.set)
    for path in args.snapshot:
        setup, state, _ = setup_from_snapshot(path, **overrides)
        print(json.dumps(energy_budget(setup, state), indent=1), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(run_script(main, "energy_budget"))
