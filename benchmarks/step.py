"""Time the SPH step and the neighbour build.

    python -m benchmarks.step --n 32 64 --dtype float32 float64 --json results.json

For each resolution n (n^3 particles on a periodic lattice carrying a sound wave) and
precision: neighbour-build time, compile time, median time per step over ``--steps``
steps on a fixed neighbour list (density with the Newton h iteration, forces, KDK
integration), particle updates per second (wall and per CPU-second), pair interactions
per second (listed pairs, padding excluded) and the process's peak resident memory.
Each configuration runs in a fresh subprocess so peak memory and x64 mode are its own.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time


def measure(
    n: int, dtype: str, steps: int, kernel: str, problem: str, scheme: str = "hydro"
) -> dict:
    import jax
    import jax.numpy as jnp
    import numpy as np

    from jaxspmhd.integrator import initialise, make_step
    from jaxspmhd.neighbours import build_neighbour_list
    from jaxspmhd.problems import build_setup

    setup = build_setup(
        problem, n=n, dtype=dtype, kernel=kernel, amplitude=1e-3, scheme=scheme
    )
    config, params, state, sch = setup.config, setup.params, setup.state, setup.scheme
    t0 = time.perf_counter()
    nbr = build_neighbour_list(
        state.position,
        state.smoothing_length,
        config.box,
        config.kernel.support,
        config.skin,
    )
    build_seconds = time.perf_counter() - t0
    state = jax.jit(lambda s, p, nb: initialise(config, p, s, nb, sch))(state, params, nbr)
    step = jax.jit(make_step(config, sch))
    t_stop = jnp.asarray(np.inf, dtype=state.time.dtype)
    t0 = time.perf_counter()
    jax.block_until_ready(step(state, params, nbr, t_stop))
    compile_seconds = time.perf_counter() - t0
    times, cpu_times = [], []
    current = state
    for _ in range(steps):
        c0, t0 = time.process_time(), time.perf_counter()
        current = jax.block_until_ready(step(current, params, nbr, t_stop)).state
        times.append(time.perf_counter() - t0)
        cpu_times.append(time.process_time() - c0)
    n_particles = state.n_particles
    pairs = int(np.sum(np.asarray(nbr.indices) < n_particles))
    median = float(np.median(times))
    cpu = float(np.median(cpu_times))
    return {
        "problem": problem,
        "scheme": scheme,
        "kernel": kernel,
        "n": n,
        "n_particles": n_particles,
        "dtype": dtype,
        "steps": steps,
        "neighbour_capacity": nbr.capacity,
        "mean_listed_neighbours": pairs / n_particles,
        "neighbour_build_seconds": build_seconds,
        "compile_seconds": compile_seconds,
        "seconds_per_step": median,
        "particle_updates_per_s": n_particles / median,
        "particle_updates_per_cpu_s": n_particles / cpu,
        "pair_interactions_per_s": pairs / median,
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "jax_version": jax.__version__,
        "device": str(jax.devices()[0]),
        "cpu_count": os.cpu_count(),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--n", type=int, nargs="+", default=[32, 64])
    parser.add_argument("--dtype", nargs="+", default=["float32", "float64"])
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--kernel", default="cubic")
    parser.add_argument("--problem", default="sound-wave")
    parser.add_argument(
        "--scheme",
        default="hydro",
        choices=["hydro", "vector-potential", "direct-induction"],
    )
    parser.add_argument("--json", help="write the results to this file")
    parser.add_argument("--one", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        print(
            json.dumps(
                measure(
                    args.n[0],
                    args.dtype[0],
                    args.steps,
                    args.kernel,
                    args.problem,
                    args.scheme,
                )
            )
        )
        return 0
    results = []
    for n in args.n:
        for dtype in args.dtype:
            cmd = [
                sys.executable,
                "-m",
                "benchmarks.step",
                "--one",
                "--n",
                str(n),
                "--dtype",
                dtype,
                "--steps",
                str(args.steps),
                "--kernel",
                args.kernel,
                "--problem",
                args.problem,
                "--scheme",
                args.scheme,
            ]
            env = {**os.environ, "JAX_ENABLE_X64": "1" if dtype == "float64" else "0"}
            out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=env)
            row = json.loads(out.stdout.strip().splitlines()[-1])
            results.append(row)
            print(
                f"n={n:4d}^3 {dtype}: build {row['neighbour_build_seconds']:.2f} s, "
                f"compile {row['compile_seconds']:.1f} s, "
                f"{row['seconds_per_step']:.3f} s/step, "
                f"{row['particle_updates_per_s']:.3g} updates/s "
                f"({row['particle_updates_per_cpu_s']:.3g}/CPU-s), "
                f"{row['pair_interactions_per_s']:.3g} pairs/s, "
                f"peak {row['peak_rss_mib']:.0f} MiB",
                flush=True,
            )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
