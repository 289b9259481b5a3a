"""Shock-tube errors against their references at several resolutions: the Sod tube's
density against the exact Riemann solution, the Brio-Wu tube's rho, v_x, v_y, B_y and P
against the 1D HLLD grid solution, each as the per-particle and the 200-bin L1 over
-0.5 <= x <= 0.5 (:mod:`jaxspmhd.problems.profiles`), with the wall time of the run;
for Brio-Wu also the minimum of the binned v_y (the HLLD solution's is -1.58).

Run as ``python -m jaxspmhd.studies.shock_tubes brio-wu --n 48 96 192 [--scheme ...]
[--set key=value ...]``; one JSON line per resolution.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import numpy as np

from jaxspmhd.core import eos
from jaxspmhd.core.options import parse_assignments
from jaxspmhd.problems import brio_wu, build_setup, profiles, sod
from jaxspmhd.run.driver import Run
from jaxspmhd.studies._script import run_script


def shock_tube_errors(problem: str, **options: Any) -> dict[str, Any]:
    """Run ``problem`` ('sod' or 'brio-wu') to its end time with ``options`` and return
    its L1 errors (``particle`` and ``binned``, per field; for Brio-Wu also
    ``vy_min_binned``), the particle count, the
    number of steps and the wall time in seconds (compilation included)."""
    setup = build_setup(problem, n_outputs=1, **options)
    start = time.perf_counter()
    result = Run(setup, None, progress=False).execute()
    wall = time.perf_counter() - start
    state = result.state
    t = float(state.time)
    if problem == "sod":
        gamma = float(setup.params.gamma)
        errors = {
            measure: {
                "rho": sod.density_l1_error(
                    state.position, state.density, t, gamma, binned=measure == "binned"
                )
            }
            for measure in ("particle", "binned")
        }
    elif problem == "brio-wu":
        p = eos.pressure(setup.config, setup.params, state.density, state.internal_energy)
        x, values = brio_wu.sph_profiles(state, p)
        errors = {
            measure: brio_wu.l1_errors(x, values, t, binned=measure == "binned")
            for measure in ("particle", "binned")
        }
        errors["vy_min_binned"] = float(profiles.binned_profile(x, values["vy"])[1].min())
    else:
        raise ValueError(f"problem must be 'sod' or 'brio-wu', got {problem!r}")
    return {
        "problem": problem,
        **options,
        "particles": int(np.asarray(state.position).shape[0]),
        "steps": int(result.steps),
        "wall_s": round(wall, 1),
        **errors,
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problem", choices=("sod", "brio-wu"))
    parser.add_argument("--n", type=int, nargs="+", default=[48])
    parser.add_argument("--scheme", default=None)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args(argv)
    extra: dict[str, Any] = parse_assignments(args.set)
    if args.scheme:
        extra["scheme"] = args.scheme
    for n in args.n:
        row = shock_tube_errors(args.problem, n=n, **extra)
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    raise SystemExit(run_script(main, "shock_tubes"))
