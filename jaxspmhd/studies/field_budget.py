"""What grows or removes a field, term by term: the instantaneous rate of the magnetic
energy of a region of particles, split between the terms of the scheme's induction
equation.

The rate of E_mag = sum over the region of m |B|^2 / (2 rho) (B the diagnostics' field,
B = curl A for the vector potential) along the scheme's own rates is taken by forward
mode (:func:`~jaxspmhd.studies.energy_budget.magnetic_energies_and_rates`: positions
moving with v, the evolved field, B for direct induction and A for the vector potential,
with its rate). A term's share is the full rate less the rate of the same
state with that term switched off:

- ``artificial_resistivity``: the rates with ``resistivity=off`` (the artificial
  resistivity of docs/method.md, on B or on A);
- ``explicit_diffusion``: the rates with ``eta = 0`` (eta lap B or eta lap A);
- ``induction_and_cleaning``: the rest, the ideal induction (advection, stretching and
  compression of the field, v x B for the vector potential) with the divergence or
  gauge cleaning.

Each is given as a rate of ln E_mag (per unit time), so a term's share is the growth
rate it alone would give. Run as ``python -m jaxspmhd.studies.field_budget SNAPSHOT
[--cylinder R Z]`` (the region R_cyl < R, abs(z) < Z about the origin: the galaxy's
disk is 20 2).
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable

import jax
import jax.numpy as jnp

from jaxspmhd.core.options import parse_assignments
from jaxspmhd.integration.rates import compute_rates
from jaxspmhd.problems.galaxy import in_cylinder
from jaxspmhd.problems.restart import setup_from_snapshot
from jaxspmhd.studies._script import run_script
from jaxspmhd.studies.energy_budget import evaluation_list, magnetic_energies_and_rates

TERMS = {
    "artificial_resistivity": {"resistivity": "off"},
    "explicit_diffusion": {"eta": 0.0},
}
"""The option changes that switch each term off."""


def field_budget(
    setup, state, vary: Callable[..., object], region=None
) -> dict[str, float]:
    """The rate of ln E_mag of ``region`` ((N,) bool, all particles by default) at
    ``state`` of ``setup``'s run, and each term's share (module docstring).
    ``vary(**changes)`` returns the run's set-up with the option ``changes``."""
    nbr = evaluation_list(setup.config, state)
    weights = None if region is None else jnp.asarray(region, state.position.dtype)

    def rate(variant) -> tuple[float, float]:
        def arrays(state, nbr, weights):
            rates = compute_rates(
                variant.config, variant.params, state, nbr, state.time, variant.scheme
            )
            energy, change = magnetic_energies_and_rates(
                variant, state, nbr, rates.magnetic_rate, weights
            )
            return energy["raw_field"], change["raw_field"]

        energy, rate = jax.jit(arrays)(state, nbr, weights)  # one compiled program
        return float(energy), float(rate)

    energy, full = rate(setup)
    out = {"t": float(state.time), "E_mag": energy, "d_ln_E_mag": full / energy}
    rest = full
    for name, changes in TERMS.items():
        share = full - rate(vary(**changes))[1]
        out[name] = share / energy
        rest -= share
    out["induction_and_cleaning"] = rest / energy
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("snapshot")
    parser.add_argument(
        "--cylinder", nargs=2, type=float, metavar=("R", "Z"), help="the region"
    )
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="change an option"
    )
    args = parser.parse_args(argv)
    overrides = parse_assignments(args.set)
    setup, state, _ = setup_from_snapshot(args.snapshot, **overrides)

    def vary(**changes):
        return setup_from_snapshot(args.snapshot, **overrides, **changes)[0]

    region = None if args.cylinder is None else in_cylinder(state.position, *args.cylinder)
    print(json.dumps(field_budget(setup, state, vary, region), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(run_script(main, "field_budget"))
