"""Whole traced runs (``jaxspmhd.simulate``): the two in-loop neighbour searches, the
cost and memory of reverse-mode gradients, and vmapped batches.

    python -m benchmarks.simulate search --n 16 32 64
    python -m benchmarks.simulate gradient --n 16 32 --steps 1000
    python -m benchmarks.simulate batch --n 16 --members 8 --steps 200
    python -m benchmarks.simulate dynamic --levels 0 3 --members 4

Each measurement runs in a fresh process (its peak resident memory is its own), in
float64, on the kinematic Roberts flow (``roberts-flow``, the vector potential, the
particles moving along the flow so that lists are rebuilt as in a dynamic run):

- ``search``: one list build inside a jitted function at n^3 particles, the JAX cell
  list against the host numba search through ``jax.pure_callback`` (median of
  ``--repeats`` calls after a warm-up);
- ``gradient``: ``--steps`` fixed steps, forward only and d E_mag / d(eta, U0) by reverse
  mode (checkpointed), wall time after compilation and peak resident memory;
- ``batch``: ``--members`` values of eta in one vmapped call against the same runs one
  after another (one compiled function each way), the vmapped call with each member's
  own loop (``jax.vmap``) and with one step sequence for all (``axis_name`` and
  ``simulate(..., batch_axis=...)``), with every member's final E_mag for comparison;
- ``dynamic``: the same three ways for a dynamic run, where the members' positions
  differ: a cold cloud of 1000 particles with shocks (open box, float64, skin 0.5) to
  t = 0.5, ``--members`` values of alpha from 0.5 to 2, global steps (``--levels 0``) or
  block timesteps (``--levels 3``, ``--design``); with the members' steps, the
  relative change of each one's E_kin + E_therm against its separate run, and whether
  identical members equal the single run.
"""

from __future__ import annotations

import argparse
import json
import resource
import time

from benchmarks import run_fresh


def peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _timed(fn, *args, repeats=3):
    import jax

    jax.block_until_ready(fn(*args))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(*args))
        times.append(time.perf_counter() - t0)
    return sorted(times)[len(times) // 2]


def _setup(n):
    import jaxspmhd as jsm

    # The particles move along the flow, so the runs rebuild their lists.
    return jsm.build_setup(
        "roberts-flow", n=n, dtype="float64", relax_time=0.0, particles="flow"
    )


def one_search(n: int, repeats: int) -> dict:
    import jax

    from jaxspmhd.integration.simulate import Capacities, _build

    setup = _setup(n)
    out = {"n": n, "n_particles": setup.state.n_particles}
    for search in ("jax", "callback"):
        caps = Capacities.for_state(setup.config, setup.state, search=search)
        build = jax.jit(lambda x, h, c=caps: _build(setup.config, c, x, h)[0].indices)
        out[f"{search}_seconds"] = _timed(
            build, setup.state.position, setup.state.smoothing_length, repeats=repeats
        )
    return out


def _run(setup, steps, capacities, dt):
    import jaxspmhd as jsm

    def energy(x):
        params = setup.params.replace(eta=x[0], flow_speed=x[1])
        result = jsm.simulate(
            setup.config,
            setup.scheme,
            setup.state,
            params,
            (steps * dt,),
            capacities=capacities,
            max_steps=steps + 1,
            dt=dt,
        )
        return result.history["E_mag"][-1]

    return energy


def one_gradient(n: int, steps: int, mode: str) -> dict:
    import jax
    import jax.numpy as jnp

    from jaxspmhd.integration.simulate import Capacities
    from jaxspmhd.studies.roberts import stable_step

    setup = _setup(n)
    caps = Capacities.for_state(setup.config, setup.state, margin=0.5)
    dt = stable_step(setup)
    f = _run(setup, steps, caps, dt)
    x = jnp.asarray([0.04, 16 * jnp.pi])
    fn = jax.jit(f if mode == "forward" else jax.grad(f))
    base = peak_mib()
    t0 = time.perf_counter()
    jax.block_until_ready(fn(x))
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    jax.block_until_ready(fn(x))
    wall = time.perf_counter() - t0
    return {
        "n": n,
        "steps": steps,
        "mode": mode,
        "seconds": wall,
        "compile_seconds": first - wall,
        "peak_rss_mib": peak_mib(),
        "peak_rss_above_import_mib": peak_mib() - base,
    }


def one_batch(n: int, members: int, steps: int) -> dict:
    import jax
    import jax.numpy as jnp

    import jaxspmhd as jsm
    from jaxspmhd.integration.simulate import Capacities
    from jaxspmhd.studies.roberts import stable_step

    setup = _setup(n)
    caps = Capacities.for_state(setup.config, setup.state, margin=0.5)
    dt = stable_step(setup)

    def energy(eta, batch_axis=None):
        result = jsm.simulate(
            setup.config,
            setup.scheme,
            setup.state,
            setup.params.replace(eta=eta),
            (steps * dt,),
            capacities=caps,
            max_steps=steps + 1,
            dt=dt,
            batch_axis=batch_axis,
        )
        return result.history["E_mag"][-1], result.flags.rebuilds

    etas = jnp.linspace(0.02, 0.06, members)
    single = jax.jit(energy)
    independent = jax.jit(jax.vmap(energy))
    shared = jax.jit(jax.vmap(lambda eta: energy(eta, "members"), axis_name="members"))
    jax.block_until_ready(single(etas[0]))
    t0 = time.perf_counter()
    for eta in etas:
        jax.block_until_ready(single(eta))
    sequential = time.perf_counter() - t0
    row = {"n": n, "members": members, "steps": steps, "sequential_seconds": sequential}
    for name, batched in (("vmapped", independent), ("vmapped_one_sequence", shared)):
        energies, rebuilds = jax.block_until_ready(batched(etas))
        t0 = time.perf_counter()
        jax.block_until_ready(batched(etas))
        row[f"{name}_seconds"] = time.perf_counter() - t0
        row[f"{name}_speedup"] = sequential / row[f"{name}_seconds"]
        row[f"{name}_rebuilds"] = [int(r) for r in rebuilds]
        row[f"{name}_E_mag"] = [float(e) for e in energies]
    row["single_E_mag"] = [float(single(eta)[0]) for eta in etas]
    return row


def _cold_cloud(levels: int, design: str):
    import numpy as np

    import jaxspmhd as jsm
    from jaxspmhd.integration.simulate import Capacities
    from jaxspmhd.problems.base import make_state

    rng = np.random.default_rng(43)
    n = 1000
    x = rng.normal(size=(n, 3)) * 0.3
    v = 0.05 * rng.normal(size=(n, 3))
    m = np.full(n, 1.0 / n) * (1 + 0.5 * np.random.default_rng(7).random(n))
    h = np.full(n, 1.2 * n ** (-1 / 3))
    config = jsm.Config(
        box=jsm.Box(periodic=(False, False, False)),
        viscosity_switch=True,
        timestep_levels=levels,
        timestep_design=design,
        skin=0.5,
    )
    state = make_state(x, v, m, np.full(n, 0.01), h, dtype="float64")
    params = jsm.Params(alpha=1.0, alpha_min=0.1).astype("float64")
    return config, state, params, Capacities.for_state(config, state, margin=0.5)


def one_dynamic(levels: int, design: str, members: int) -> dict:
    import jax
    import jax.numpy as jnp
    import numpy as np

    import jaxspmhd as jsm
    from jaxspmhd.schemes import HYDRO

    config, state, params, caps = _cold_cloud(levels, design)

    def make(max_steps, axis=None):
        def run(alpha):
            r = jsm.simulate(
                config,
                HYDRO,
                state,
                params.replace(alpha=alpha),
                (0.5,),
                capacities=caps,
                max_steps=max_steps,
                batch_axis=axis,
            )
            energy = r.history["E_kin"][-1] + r.history["E_therm"][-1]
            failed = r.flags.steps_exhausted | r.flags.list_invalid
            return energy, r.state.density, r.state.step, failed

        return run

    alphas = jnp.linspace(0.5, 2.0, members)
    probe = jax.jit(make(64))
    steps = [int(probe(a)[2]) for a in alphas]
    max_steps = max(steps) + 2  # the held iterations of a plain vmap are computed
    single = jax.jit(make(max_steps))
    jax.block_until_ready(single(alphas[0]))
    t0 = time.perf_counter()
    separate = [jax.block_until_ready(single(a)) for a in alphas]
    row = {
        "levels": levels,
        "design": design,
        "members": members,
        "separate_steps": steps,
        "sequential_seconds": time.perf_counter() - t0,
    }

    def relative(a, b):
        a, b = np.asarray(a), np.asarray(b)
        return float(np.max(np.abs(a - b) / np.abs(b)))

    plain = jax.jit(jax.vmap(make(max_steps)))
    shared = jax.jit(jax.vmap(make(max_steps, "members"), axis_name="members"))
    for name, batched in (("vmapped", plain), ("vmapped_one_sequence", shared)):
        out = jax.block_until_ready(batched(alphas))
        t0 = time.perf_counter()
        out = jax.block_until_ready(batched(alphas))
        row[f"{name}_seconds"] = time.perf_counter() - t0
        row[f"{name}_speedup"] = row["sequential_seconds"] / row[f"{name}_seconds"]
        row[f"{name}_steps"] = np.asarray(out[2]).tolist()
        row[f"{name}_failed"] = np.asarray(out[3]).tolist()
        row[f"{name}_energy_vs_separate"] = max(
            relative(out[0][i], separate[i][0]) for i in range(members)
        )
    same = shared(jnp.full(members, alphas[0]))
    row["identical_members_density_vs_single"] = relative(same[1][0], separate[0][1])
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=("search", "gradient", "batch", "dynamic"))
    parser.add_argument("--n", type=int, nargs="+", default=[16])
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--members", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--mode", default="both", choices=("forward", "reverse", "both"))
    parser.add_argument("--levels", type=int, nargs="+", default=[0, 3])
    parser.add_argument("--design", default="compacted", choices=("compacted", "masked"))
    parser.add_argument("--one", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        if args.what == "search":
            result = one_search(args.n[0], args.repeats)
        elif args.what == "gradient":
            result = one_gradient(args.n[0], args.steps, args.mode)
        elif args.what == "dynamic":
            result = one_dynamic(args.levels[0], args.design, args.members)
        else:
            result = one_batch(args.n[0], args.members, args.steps)
        print(json.dumps(result))
        return 0
    if args.what == "dynamic":
        for levels in args.levels:
            child = ["dynamic", "--levels", str(levels), "--design", args.design]
            child += ["--members", str(args.members)]
            print(
                json.dumps(run_fresh("benchmarks.simulate", child, "float64")), flush=True
            )
        return 0
    for n in args.n:
        modes = ("forward", "reverse") if args.mode == "both" else (args.mode,)
        for mode in modes if args.what == "gradient" else (args.mode,):
            child = [
                args.what,
                *("--n", str(n), "--steps", str(args.steps)),
                *("--members", str(args.members), "--repeats", str(args.repeats)),
                *("--mode", mode),
            ]
            print(
                json.dumps(run_fresh("benchmarks.simulate", child, "float64")), flush=True
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
