"""The magnetic energy of a snapshot in both of the vector potential's fields: the raw
B = curl A (the field the scheme evolves, paper Sect. 2.1) and the B of the Lorentz force,
smoothed by the kernel average of Eq. 10. The run's diagnostics (E_mag, E_tot) use
B = curl A; the smoothing lowers E_mag wherever B varies within a kernel, and the
difference tells how much of the energy the force sees is that smoothing's. For direct
induction, or with ``smooth_field=false``, the two are the same field.

Run as ``python -m jaxspmhd.studies.field_energy SNAPSHOT [SNAPSHOT ...]``: one JSON
line per snapshot with t, E_kin, E_therm, E_mag (B = curl A, as the diagnostics),
E_mag_smoothed (the force's B), and the totals with each (E_tot, E_tot_smoothed; the
cleaning energy E_clean included). The energies are computed again from A, so they
hold also for snapshots of earlier versions, whose stored B was the force's.
"""

from __future__ import annotations

import argparse
import functools
import json

import jax

from jaxspmhd.problems.restart import setup_from_snapshot
from jaxspmhd.run.diagnostics import global_diagnostics
from jaxspmhd.studies._script import run_script
from jaxspmhd.studies.energy_budget import evaluation_list, magnetic_energies


def field_energies(setup, state) -> dict[str, float]:
    """E_mag = sum m |B|^2 / (2 rho) of ``state`` with the raw B = curl A and with the
    force's B, from the density solve and the scheme's field on a fresh neighbour
    list (one compiled program), with t, E_kin, E_therm and E_clean of the run's own
    diagnostics (:func:`~jaxspmhd.run.diagnostics.global_diagnostics`)."""
    nbr = evaluation_list(setup.config, state)
    energies = jax.jit(functools.partial(magnetic_energies, setup))(state, nbr)
    out = {
        "E_mag": float(energies["raw_field"]),
        "E_mag_smoothed": float(energies["force_field"]),
    }
    diag = global_diagnostics(state, setup.scheme)
    out.update({k: diag[k] for k in ("t", "E_kin", "E_therm", "E_clean")})
    base = out["E_kin"] + out["E_therm"] + out["E_clean"]
    out["E_tot"] = base + out["E_mag"]
    out["E_tot_smoothed"] = base + out["E_mag_smoothed"]
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("snapshot", nargs="+")
    args = parser.parse_args(argv)
    for path in args.snapshot:
        setup, state, _ = setup_from_snapshot(path)
        print(json.dumps({"snapshot": path, **field_energies(setup, state)}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(run_script(main, "field_energy"))
