"""float32 against float64: the accuracy each precision gives on two acceptance tests.

    python -m benchmarks.precision --json benchmarks/results/precision_cpu.json

For each scheme and precision, in a fresh subprocess (x64 mode is per process):

- Brio-Wu shock tube (paper Sect. 3.3) at ``--brio-wu-n`` particles per unit length to
  t = 0.1: L1 errors of rho, vx, vy, By and P over -0.5 <= x <= 0.5 against the 1D HLLD
  grid solution (:mod:`jaxspmhd.reference.mhd1d`), the independent reference of the
  validation tests;
- Orszag-Tang vortex (paper Sect. 3.4; ``--orszag-tang-n``^2 x 8 particles) to
  ``--t-end``: the relative drift of the total energy, the largest h |div B| / |B|, and
  the particle densities at the end, from which the float32-float64 difference per
  particle is compared with the difference between the two schemes in float64 (a
  yardstick of the discretisation error at this resolution).

The particles keep their identity (Lagrangian, same initial order), so fields are
compared particle by particle. ``--markdown`` prints the table of docs/validation.md.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from benchmarks import run_fresh

FIELDS = ("rho", "vx", "vy", "By", "p")


def run_case(scheme: str, dtype: str, brio_wu_n: int, orszag_tang_n: int, t_end: float):
    import numpy as np

    from jaxspmhd import Run, build_setup
    from jaxspmhd._runtime.allocator import retain_freed_memory
    from jaxspmhd.core import eos
    from jaxspmhd.problems.brio_wu import l1_errors, sph_profiles
    from jaxspmhd.run.diagnostics import global_diagnostics

    retain_freed_memory()
    out = {"scheme": scheme, "dtype": dtype}
    setup = build_setup("brio-wu", n=brio_wu_n, n_outputs=1, scheme=scheme, dtype=dtype)
    t0 = time.perf_counter()
    state = Run(setup, None, progress=False).execute().state
    out["brio_wu_seconds"] = time.perf_counter() - t0
    p = eos.pressure(setup.config, setup.params, state.density, state.internal_energy)
    x, values = sph_profiles(state, p)
    out["brio_wu_l1"] = l1_errors(x, values, float(state.time))

    setup = build_setup(
        "orszag-tang",
        n=orszag_tang_n,
        t_end=t_end,
        n_outputs=1,
        scheme=scheme,
        dtype=dtype,
    )
    run = Run(setup, None, progress=False)
    start = run.steps(0)
    t0 = time.perf_counter()
    end = run.execute(start).state
    out["orszag_tang_seconds"] = time.perf_counter() - t0
    first = global_diagnostics(start, run.scheme_obj)
    last = global_diagnostics(end, run.scheme_obj)
    out["orszag_tang_steps"] = int(end.step) - int(start.step)
    out["orszag_tang_t"] = float(end.time)
    out["energy_drift"] = (last["E_tot"] - first["E_tot"]) / abs(first["E_tot"])
    out["max_divb_error"] = last["divB_err_max"]
    out["E_mag"] = last["E_mag"]
    out["E_kin"] = last["E_kin"]
    out["density"] = np.asarray(end.density, dtype=np.float64).tolist()
    return out


def relative_l1(a, b) -> float:
    """sum |a - b| / sum |b| over particles."""
    import numpy as np

    a, b = np.asarray(a), np.asarray(b)
    return float(np.sum(np.abs(a - b)) / np.sum(np.abs(b)))


def summarise(rows: list[dict]) -> list[dict]:
    """Per scheme and precision: Brio-Wu L1 errors, Orszag-Tang energy drift and div B,
    and the density differences (float32 vs float64, and scheme vs scheme in float64)."""
    by = {(r["scheme"], r["dtype"]): r for r in rows}
    summary = []
    for (scheme, dtype), r in by.items():
        item = {k: v for k, v in r.items() if k != "density"}
        ref = by.get((scheme, "float64"))
        if ref is not None and dtype != "float64":
            item["density_vs_float64"] = relative_l1(r["density"], ref["density"])
        other = [s for (s, d) in by if d == "float64" and s != scheme]
        if other and dtype == "float64":
            item["density_vs_other_scheme"] = relative_l1(
                r["density"], by[(other[0], "float64")]["density"]
            )
        summary.append(item)
    return summary


def markdown_table(summary: list[dict]) -> str:
    head = (
        "| scheme | dtype | Brio-Wu L1: rho, vx, vy, By, P | Orszag-Tang dE_tot/E_tot | "
        "max h div B / B | density vs float64 | density vs other scheme |\n"
        + "|---" * 7
        + "|"
    )
    lines = [head]
    for s in summary:
        l1 = ", ".join(f"{s['brio_wu_l1'][f]:.4f}" for f in FIELDS)
        vs64 = s.get("density_vs_float64")
        other = s.get("density_vs_other_scheme")
        lines.append(
            f"| {s['scheme']} | {s['dtype']} | {l1} | {s['energy_drift']:.2e} | "
            f"{s['max_divb_error']:.3f} | "
            f"{'-' if vs64 is None else f'{vs64:.2e}'} | "
            f"{'-' if other is None else f'{other:.2e}'} |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--scheme", nargs="+", default=["vector-potential", "direct-induction"]
    )
    parser.add_argument("--dtype", nargs="+", default=["float32", "float64"])
    parser.add_argument("--brio-wu-n", type=int, default=32)
    parser.add_argument("--orszag-tang-n", type=int, default=32)
    parser.add_argument("--t-end", type=float, default=0.5)
    parser.add_argument("--json", help="write the per-run results and the summary")
    parser.add_argument(
        "--markdown", action="store_true", help="print the table of docs/validation.md"
    )
    parser.add_argument("--one", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        row = run_case(
            args.scheme[0], args.dtype[0], args.brio_wu_n, args.orszag_tang_n, args.t_end
        )
        print(json.dumps(row))
        return 0
    rows = []
    for scheme in args.scheme:
        for dtype in args.dtype:
            args_one = [
                f"--scheme={scheme}",
                f"--dtype={dtype}",
                f"--brio-wu-n={args.brio_wu_n}",
                f"--orszag-tang-n={args.orszag_tang_n}",
                f"--t-end={args.t_end}",
            ]
            row = run_fresh("benchmarks.precision", args_one, dtype)
            rows.append(row)
            print(
                f"{scheme} {dtype}: Brio-Wu {row['brio_wu_seconds']:.0f} s, "
                f"Orszag-Tang {row['orszag_tang_steps']} steps "
                f"{row['orszag_tang_seconds']:.0f} s",
                flush=True,
            )
    summary = summarise(rows)
    if args.json:
        import jax

        runs = [{k: v for k, v in r.items() if k != "density"} for r in rows]
        payload = {
            "jax_version": jax.__version__,
            "command": "python -m benchmarks.precision " + " ".join(argv or sys.argv[1:]),
            "runs": runs,
            "summary": summary,
        }
        with open(args.json, "w") as f:
            json.dump(payload, f, indent=1)
    if args.markdown:
        print(markdown_table(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
