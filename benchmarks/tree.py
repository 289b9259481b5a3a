"""The Barnes-Hut tree: compilation and run time of its build and of a whole call.

    python -m benchmarks.tree --n 3000 35255 200000

On Hernquist samples (``hernquist_sample(n, seed=5)``, float32), ``jax.jit`` of
``build_tree`` (leaf 8, groups of 32) and of ``TreeGravity(0.05, 0.6)``: each is
compiled once (``*_compile_s``) and its compiled call timed as the mean of
``--repeats`` calls after one warm call. Printed as JSON, one line per size, with the
first particle's acceleration to check that two versions compute the same forces.
"""

from __future__ import annotations

import argparse
import json
import time


def _compiled(function, *args, repeats: int):
    import jax

    t0 = time.perf_counter()
    compiled = jax.jit(function).lower(*args).compile()
    compile_s = time.perf_counter() - t0
    out = jax.block_until_ready(compiled(*args))
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(compiled(*args))
        walls.append(time.perf_counter() - t0)
    return compile_s, sum(walls) / repeats, out


def measure(n: int, repeats: int) -> dict:
    import jax.numpy as jnp

    from jaxspmhd.gravity import TreeGravity
    from jaxspmhd.gravity.tree import build_tree
    from jaxspmhd.studies.gravity_solvers import hernquist_sample

    x, m = hernquist_sample(n, seed=5)
    x, m = jnp.asarray(x, jnp.float32), jnp.asarray(m, jnp.float32)
    build_compile, build, _ = _compiled(
        lambda x, m: build_tree(x, m, 8, 32), x, m, repeats=repeats
    )
    whole_compile, whole, (acc, _) = _compiled(
        TreeGravity(0.05, 0.6), x, m, repeats=repeats
    )
    return {
        "n": n,
        "build_compile_s": build_compile,
        "build_s": build,
        "whole_compile_s": whole_compile,
        "whole_s": whole,
        "acc0": [float(a) for a in acc[0]],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.tree")
    parser.add_argument("--n", type=int, nargs="+", default=[3000, 35255, 200000])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    for n in args.n:
        print(json.dumps(measure(n, args.repeats)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
