"""Time the full SPMHD step of a real run, its parts, and the neighbour search.

    python -m benchmarks.step --problem orszag-tang --scheme vector-potential \
        --n 32 64 --dtype float32 float64 --json results.json --csv results.csv

For each scheme, resolution n (n^3 particles; the Orszag-Tang vortex in the unit cube by
default) and precision, in a fresh subprocess (so peak memory and x64 mode are its own):

- the run: ``--steps`` steps from t = 0 through the driver (``Run.steps``), so the h
  iteration, the neighbour rebuilds the skin check asks for and the host round trips are
  all in: wall and CPU seconds per step, particle updates per wall- and CPU-second,
  builds and their share of the time, from the median of timed runs of the same
  trajectory (at least one, more up to ``--repeats`` while they add up to less than
  ``--min-seconds``; ``timed_runs``). Compilation (and the initial h solve) is done
  before, by a warm-up run of the same steps, and reported separately
  (``compile_seconds``: the warm-up less the timed run; ``warmup_seconds``: all of it);
- the parts, on one fixed list (median of ``--repeats`` calls each): the density loops
  with the h iteration, the scheme's field loops (vector potential: curl, smoothing and
  div B), the force and induction loop, and the integration (the step minus its rates);
- pair interactions per second (listed pairs, padding excluded, times the loops of one
  step), peak resident memory and the memory per particle above the process baseline.

Memory: the process's peak resident memory above its baseline (after importing JAX),
which includes compilation and the host-side neighbour search (on a GPU, the device's
peak from its allocator instead), and XLA's own account of the driver's compiled chunk
of steps (arguments + outputs + temporaries - the donated state the result is written
over), the memory the forward step needs on the device. ``largest_n_particles``
extrapolates the peak per particle linearly to the device's memory (physical memory on
the CPU).

``--markdown`` prints the table of docs/performance.md of the results.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import resource
import sys
import time

from benchmarks import run_fresh

SUMMARY_KEYS = (
    "problem",
    "scheme",
    "n",
    "n_particles",
    "dtype",
    "steps",
    "seconds_per_step",
    "particle_updates_per_s",
    "particle_updates_per_cpu_s",
)


def rss_mib() -> float:
    """Current resident memory of this process."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return float(line.split()[1]) / 1024
    return float("nan")


def memory_limit_bytes(device) -> tuple[int | None, int]:
    """(peak bytes in use, bytes available) of ``device``: the allocator's account on a
    GPU; on the CPU, where JAX keeps no such account, (None, physical memory)."""
    stats = device.memory_stats() if hasattr(device, "memory_stats") else None
    if stats and "bytes_limit" in stats:
        return stats.get("peak_bytes_in_use"), int(stats["bytes_limit"])
    return None, os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def median_seconds(fn, repeats: int) -> float:
    import jax
    import numpy as np

    jax.block_until_ready(fn())
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def time_parts(run, state, nbr, repeats: int) -> dict:
    """Median seconds of the density loops, the field loops, all rates and the step."""
    import jax
    import jax.numpy as jnp
    import numpy as np

    from jaxspmhd.integration import compute_rates, density_of

    config, params, scheme = run.config, run.params, run.scheme_obj

    density = jax.jit(lambda s, nb: density_of(config, s, nb))
    dens = density(state, nbr)
    field = jax.jit(lambda s, d, nb: scheme.field(config, params, s, d, nb))
    rates = jax.jit(lambda s, nb: compute_rates(config, params, s, nb, s.time, scheme))
    t_inf = jnp.asarray(np.inf, dtype=state.time.dtype)
    step = jax.jit(run._step)
    # Memory of what the driver runs: its compiled chunk of steps, which donates the
    # state (the result is written over it).
    stop = jnp.asarray(np.iinfo(np.int32).max, dtype=jnp.int32)
    chunk = run._advance.lower(state, params, nbr, t_inf, stop).compile()
    memory = chunk.memory_analysis()
    step_bytes = None
    if memory is not None:
        step_bytes = (
            memory.argument_size_in_bytes
            + memory.output_size_in_bytes
            + memory.temp_size_in_bytes
            - memory.alias_size_in_bytes
        )
    t_density = median_seconds(lambda: density(state, nbr), repeats)
    t_field = median_seconds(lambda: field(state, dens, nbr), repeats)
    t_rates = median_seconds(lambda: rates(state, nbr), repeats)
    t_step = median_seconds(lambda: step(state, params, nbr, t_inf), repeats)
    return {
        "density_seconds": t_density,
        "field_seconds": t_field,
        "force_induction_seconds": max(t_rates - t_density - t_field, 0.0),
        "integration_seconds": max(t_step - t_rates, 0.0),
        "fixed_list_step_seconds": t_step,
        "step_bytes": step_bytes,
    }


def pair_loops(config, scheme) -> int:
    """Pair loops of one step: density (per iteration), field, force and induction."""
    density = config.newton_iterations + (1 if config.reevaluate_density else 0)
    field = 0
    if scheme.name == "vector-potential":
        field = 2
    elif scheme.name == "direct-induction" and scheme.resistivity_switch:
        field = 1
    return max(density, 1) + field + 1


def measure(
    problem: str,
    scheme: str,
    n: int,
    dtype: str,
    steps: int,
    repeats: int,
    options,
    min_seconds: float = 10.0,
) -> dict:
    import jax
    import numpy as np

    from jaxspmhd import Run, build_setup
    from jaxspmhd._runtime.allocator import retain_freed_memory

    retain_freed_memory()  # as the command line does (jaxspmhd._runtime.allocator)
    baseline = rss_mib()
    extra = {"nz": 0} if problem == "orszag-tang" else {}
    setup = build_setup(problem, n=n, dtype=dtype, scheme=scheme, **extra, **options)
    run = Run(setup, None, progress=False)
    t0 = time.perf_counter()
    start = run.steps(0)
    # Warm-up: the same run once, so every shape the lists take (and so every
    # compilation) happens before the timed repeat of the identical trajectory.
    jax.block_until_ready(run.steps(steps, start))
    warmup_seconds = time.perf_counter() - t0
    # Timed runs of the identical trajectory: at least one, then more (up to
    # ``repeats``) while they fit ``min_seconds``; the median run is reported. One run
    # of 50 steps at 16^3 lasts under a second, and the machine's speed drifts by tens
    # of percent over seconds, so a single short run says little.
    walls, cpus, build_counts, build_times = [], [], [], []
    while not walls or (len(walls) < repeats and sum(walls) < min_seconds):
        builds0, build_s0 = run.nbrs.builds, run.nbrs.build_seconds
        c0, t0 = time.process_time(), time.perf_counter()
        end = jax.block_until_ready(run.steps(steps, start))
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        build_counts.append(run.nbrs.builds - builds0)
        build_times.append(run.nbrs.build_seconds - build_s0)
    middle = int(np.argsort(walls)[(len(walls) - 1) // 2])  # the median run (lower)
    wall, cpu = walls[middle], cpus[middle]
    builds, build_seconds = build_counts[middle], build_times[middle]
    nbr = run.nbrs.build(start, float("inf"))  # at the first step's positions
    n_particles = start.n_particles
    listed = int(np.sum(np.asarray(nbr.indices) < n_particles)) + int(nbr.extra_pairs)
    parts = time_parts(run, start, nbr, repeats)
    loops = pair_loops(run.config, run.scheme_obj)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    device = jax.devices()[0]
    device_peak, memory_limit = memory_limit_bytes(device)
    # Memory per particle that bounds N: the device's peak on a GPU, the process's
    # peak above its baseline on the CPU (compilation and host search included).
    if device_peak is not None:
        per_particle = device_peak / n_particles
    else:
        per_particle = (peak - baseline) * 2**20 / n_particles
    return {
        "problem": problem,
        "scheme": scheme,
        "kernel": run.config.kernel.name,
        "n": n,
        "n_particles": n_particles,
        "dtype": dtype,
        "steps": steps,
        "timed_runs": len(walls),
        "t_end": float(end.time),
        "seconds_per_step": wall / steps,
        "cpu_seconds_per_step": cpu / steps,
        "particle_updates_per_s": n_particles * steps / wall,
        "particle_updates_per_cpu_s": n_particles * steps / cpu,
        # The warm-up (initial h solve and the same steps) less the timed repeat: the
        # compilations and the settling.
        "compile_seconds": max(warmup_seconds - wall, 0.0),
        "warmup_seconds": warmup_seconds,
        "neighbour_builds": builds,
        "steps_per_build": steps / max(builds, 1),
        "neighbour_build_seconds": build_seconds / max(builds, 1),
        "neighbour_build_share": build_seconds / wall,
        "neighbour_capacity": nbr.capacity,
        "mean_listed_neighbours": listed / n_particles,
        "pair_loops_per_step": loops,
        "pair_interactions_per_s": listed * loops / parts["fixed_list_step_seconds"],
        **parts,
        "peak_rss_mib": peak,
        "baseline_rss_mib": baseline,
        "bytes_per_particle": (peak - baseline) * 2**20 / n_particles,
        "step_bytes_per_particle": (parts["step_bytes"] or 0) / n_particles,
        "device_peak_bytes": device_peak,
        "memory_limit_bytes": memory_limit,
        # Linear extrapolation of the measured memory per particle to the memory there.
        "largest_n_particles": int(memory_limit / per_particle),
        "jax_version": jax.__version__,
        "device": str(device),
        "cpu_count": os.cpu_count(),
    }


def markdown_table(rows: list[dict]) -> str:
    head = (
        "| scheme | N | dtype | s / step | updates / s | per CPU-s | steps / build | "
        "build share | density | field | force + induction | integration | "
        "pairs / s | KiB / particle (step, peak) |\n" + "|---" * 14 + "|"
    )
    lines = [head]
    for r in rows:
        # The peak: the device's on a GPU, the process's above its baseline on the CPU.
        peak = r["bytes_per_particle"]
        if r.get("device_peak_bytes") is not None:
            peak = r["device_peak_bytes"] / r["n_particles"]
        lines.append(
            f"| {r['scheme']} | {r['n']}^3 | {r['dtype']} | {r['seconds_per_step']:.3f} | "
            f"{r['particle_updates_per_s']:,.0f} | "
            f"{r['particle_updates_per_cpu_s']:,.0f} | "
            f"{r['steps_per_build']:.1f} | {100 * r['neighbour_build_share']:.0f}% | "
            f"{r['density_seconds']:.3f} | {r['field_seconds']:.3f} | "
            f"{r['force_induction_seconds']:.3f} | {r['integration_seconds']:.3f} | "
            f"{r['pair_interactions_per_s']:.2e} | "
            f"{r['step_bytes_per_particle'] / 1024:.2f}, {peak / 1024:.2f} |"
        )
    # Fixed costs (compilation, buffers) dominate small runs, so the largest N is
    # extrapolated from each scheme and precision's largest run only.
    largest = {}
    for r in rows:
        key = (r["scheme"], r["dtype"])
        if r.get("largest_n_particles") and r["n"] >= largest.get(key, {}).get("n", 0):
            largest[key] = r
    if largest:
        lines.append("")
    for (scheme, dtype), r in largest.items():
        lines.append(
            f"- Largest N in {r['memory_limit_bytes'] / 2**30:.0f} GiB ({r['device']}), "
            f"{scheme} {dtype}, from the {r['n']}^3 run: "
            f"{r['largest_n_particles']:.3g} particles."
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--problem", default="orszag-tang")
    parser.add_argument(
        "--scheme",
        nargs="+",
        default=["vector-potential"],
        choices=["hydro", "vector-potential", "direct-induction"],
    )
    parser.add_argument("--n", type=int, nargs="+", default=[32, 64])
    parser.add_argument("--dtype", nargs="+", default=["float32", "float64"])
    parser.add_argument("--steps", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--min-seconds",
        type=float,
        default=10.0,
        help="repeat the timed run (up to --repeats times) while the runs last less",
    )
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="problem option"
    )
    parser.add_argument("--json", help="write the results as a JSON list")
    parser.add_argument("--csv", help="write the results as CSV")
    parser.add_argument(
        "--markdown", action="store_true", help="print the table of docs/performance.md"
    )
    parser.add_argument("--one", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    options = dict(item.split("=", 1) for item in args.set)
    if args.one:
        row = measure(
            args.problem,
            args.scheme[0],
            args.n[0],
            args.dtype[0],
            args.steps,
            args.repeats,
            options,
            args.min_seconds,
        )
        print(json.dumps(row))
        return 0
    results = []
    for scheme in args.scheme:
        for n in args.n:
            for dtype in args.dtype:
                args_one = [
                    "--problem",
                    args.problem,
                    "--scheme",
                    scheme,
                    "--n",
                    str(n),
                    "--dtype",
                    dtype,
                    "--steps",
                    str(args.steps),
                    "--repeats",
                    str(args.repeats),
                    "--min-seconds",
                    str(args.min_seconds),
                    *[f"--set={item}" for item in args.set],
                ]
                row = run_fresh("benchmarks.step", args_one, dtype)
                results.append(row)
                print(
                    f"{scheme} n={n}^3 {dtype}: {row['seconds_per_step']:.3f} s/step, "
                    f"{row['particle_updates_per_s']:.3g} updates/s "
                    f"({row['particle_updates_per_cpu_s']:.3g}/CPU-s), "
                    f"{row['neighbour_builds']} builds in {args.steps} steps "
                    f"({100 * row['neighbour_build_share']:.0f}% of the time), "
                    f"compile {row['compile_seconds']:.1f} s, "
                    f"{row['bytes_per_particle'] / 1024:.2f} KiB/particle",
                    flush=True,
                )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(results[0]))
            writer.writeheader()
            writer.writerows(results)
    if args.markdown:
        print(markdown_table(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
