"""Block timesteps against global steps over the same stretch of a run.

    python -m benchmarks.block_timesteps --snapshot runs/galaxy/snapshot_0000.hdf5 \
        --duration 0.02 --levels 0 3 4 --design compacted masked
    python -m benchmarks.block_timesteps --problem orszag-tang --n 32 --duration 0.1

Each variant (``timestep_levels`` L, 0 the global step, and ``timestep_design``) runs in
a fresh process from the same state: a snapshot's (``--snapshot``, restarted with the
variant's options) or a problem's settled set-up. A first run over ``--duration``
compiles the step and lets the neighbour list settle on its shapes; the timed runs
repeat the same stretch from the same state (the median of ``--repeats``), so no
compilation is in them. Printed per variant: the wall, the steps (a block step is a
cycle of 2^L substeps), the speed-up over the global step, and, against the global
run's end state, the relative change of E_kin + E_therm + E_mag, of the total momentum
(over sum m |v|) and of the mass-weighted mean |B|.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from benchmarks import run_fresh


def measure(args) -> dict:
    import jax
    import numpy as np

    from jaxspmhd import Run, build_setup
    from jaxspmhd.integration import diagnostics

    options = {"timestep_levels": args.levels[0], "timestep_design": args.design[0]}
    for item in args.set:
        key, value = item.split("=", 1)
        options[key] = value
    if args.snapshot:
        from jaxspmhd.problems.restart import setup_from_snapshot

        setup, state, _ = setup_from_snapshot(args.snapshot, **options)
    else:
        setup = build_setup(args.problem, n=args.n, **options)
        state = None
    run = Run(setup, None, progress=False)
    start = run.steps(0, state)
    t_end = float(start.time) + args.duration
    jax.block_until_ready(run.until(t_end, start))
    walls, end = [], None
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        end = jax.block_until_ready(run.until(t_end, start))
        walls.append(time.perf_counter() - t0)
    d = {k: float(v) for k, v in diagnostics(end).items()}
    m = np.asarray(end.mass, np.float64)
    v = np.asarray(end.velocity, np.float64)
    return {
        "levels": args.levels[0],
        "design": args.design[0],
        "particles": int(end.n_particles),
        "t": float(end.time),
        "steps": int(end.step) - int(start.step),
        "wall_s": statistics.median(walls),
        "energy": d["E_kin"] + d["E_therm"] + d["E_mag"],
        "momentum": np.sum(m[:, None] * v, axis=0).tolist(),
        "momentum_scale": float(np.sum(m * np.linalg.norm(v, axis=1))),
        "mean_B": d["mean_B"],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.block_timesteps")
    parser.add_argument("--snapshot")
    parser.add_argument("--problem", default="orszag-tang")
    parser.add_argument("--n", type=int, default=32)
    parser.add_argument("--duration", type=float, required=True)
    parser.add_argument("--levels", type=int, nargs="+", default=[0, 3])
    parser.add_argument("--design", nargs="+", default=["compacted", "masked"])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--dtype", default="float32")
    parser.add_argument("--json")
    parser.add_argument("--one", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        print(json.dumps(measure(args)))
        return 0
    common = [f"--duration={args.duration}", f"--repeats={args.repeats}"]
    common += [f"--problem={args.problem}", f"--n={args.n}"]
    common += [f"--snapshot={args.snapshot}"] if args.snapshot else []
    common += [f"--set={item}" for item in args.set]
    if not args.snapshot:
        common += [f"--set=dtype={args.dtype}"]
    variants = [(0, "compacted")] if 0 in args.levels else []
    variants += [(lv, d) for lv in args.levels if lv > 0 for d in args.design]
    rows = []
    for levels, design in variants:
        row = run_fresh(
            "benchmarks.block_timesteps",
            [*common, f"--levels={levels}", f"--design={design}"],
            args.dtype,
        )
        rows.append(row)
    base = rows[0] if rows and rows[0]["levels"] == 0 else None
    for row in rows:
        if base is not None:
            row["speedup"] = base["wall_s"] / row["wall_s"]
            row["energy_change"] = (row["energy"] - base["energy"]) / abs(base["energy"])
            dp = [a - b for a, b in zip(row["momentum"], base["momentum"], strict=True)]
            row["momentum_change"] = sum(x * x for x in dp) ** 0.5 / base["momentum_scale"]
            row["mean_B_change"] = (row["mean_B"] - base["mean_B"]) / base["mean_B"]
        print(json.dumps(row))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
