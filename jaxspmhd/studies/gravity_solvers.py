"""Accuracy and speed of self-gravity solvers against direct summation, on a sampled
Hernquist (1990) halo: the rms relative acceleration error over up to ``--targets``
particles, and the wall time of one evaluation after compilation.

Solvers: ``direct`` (:func:`jaxspmhd.gravity.direct_gravity`, the reference),
``tree`` (:class:`jaxspmhd.gravity.TreeGravity`, ``--theta``),
``jaxfmm`` (the jaxFMM package's kernel-independent FMM, ``jaxfmm.kifmm``, Newtonian
1/r) and ``p3m`` (:mod:`jaxspmhd.gravity.mesh` on a ``--cells``^3 mesh over the
particles' bounding cube, r_s = 1.25 cells, the short-range pairs from scipy's cKDTree,
their search timed apart). The softening is far below the particle spacing, so every
solver is compared on the Newtonian law. Run as
``python -m jaxspmhd.studies.gravity_solvers --n 10000 [--solver direct jaxfmm p3m]``;
one JSON line per solver and size.
"""

from __future__ import annotations

import argparse
import json
import time

import jax
import jax.numpy as jnp
import numpy as np

from jaxspmhd.core.errors import InputError
from jaxspmhd.gravity import direct_gravity
from jaxspmhd.gravity.mesh import CUTOFF_PER_SPLIT, mesh_long_range, short_range_pairs
from jaxspmhd.studies._script import run_script


def hernquist_sample(n: int, scale: float = 1.0, r_max: float = 30.0, seed: int = 0):
    """n equal-mass positions (total mass 1) of a Hernquist halo, rho ~ 1 / (r (r + a)^3)
    truncated at r_max: M(<r) / M = r^2 / (r + a)^2 inverted for uniform deviates."""
    rng = np.random.default_rng(seed)
    cap = (r_max / (r_max + scale)) ** 2
    root = np.sqrt(rng.uniform(0.0, cap, n))
    r = scale * root / (1.0 - root)
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    return direction * r[:, None], np.full(n, 1.0 / n)


def _timed(fn, repeat: int = 2):
    """Result and best wall time of ``fn()`` over ``repeat`` calls after a first one."""
    out = jax.block_until_ready(fn())
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        out = jax.block_until_ready(fn())
        best = min(best, time.perf_counter() - start)
    return out, best


def measure(
    solver: str,
    n: int,
    targets: int = 2000,
    order: int = 3,
    cells: int = 64,
    theta: float = 0.6,
) -> dict:
    """One row: the solver's rms and max relative acceleration error over ``targets``
    particles against direct summation, and its evaluation time (s)."""
    position, mass = hernquist_sample(n)
    eps = 1e-6  # the direct sum is Newtonian for every pair of this sample
    index = np.linspace(0, n - 1, min(targets, n)).astype(int)
    x, m = jnp.asarray(position), jnp.asarray(mass)
    reference, _ = direct_gravity(x, m, eps, targets=jnp.asarray(index))
    row: dict = {"solver": solver, "n": n}
    if solver == "direct":
        fn = jax.jit(lambda p: direct_gravity(p, m, eps)[0])
        acc, wall = _timed(lambda: fn(x), repeat=1)
        acc = acc[index]
    elif solver == "tree":
        from jaxspmhd.gravity import TreeGravity

        tree = TreeGravity(eps, theta=theta)
        fn = jax.jit(lambda p: tree(p, m)[0])
        acc, wall = _timed(lambda: fn(x), repeat=1)
        acc = acc[index]
        row["theta"] = theta
    elif solver == "jaxfmm":
        try:
            from jaxfmm import kifmm
        except ImportError as err:
            raise InputError(
                "the jaxfmm solver needs the jaxFMM package (pip install jaxfmm)"
            ) from err

        start = time.perf_counter()
        setup = kifmm.setup(x, p=order)
        row["setup_s"] = round(time.perf_counter() - start, 2)
        evaluate = kifmm.compile_evaluator(setup, field=True)
        # jaxFMM's field is -grad of sum q / (4 pi r): a = -4 pi G E(q = m).
        field, wall = _timed(lambda: evaluate(m))
        acc = -4.0 * jnp.pi * field[index]
        row["order"] = order
    elif solver == "p3m":
        from scipy.spatial import cKDTree

        lo = position.min(axis=0) - 1e-9
        size = float((position.max(axis=0) - lo).max()) * (1.0 + 2.0 / cells)
        lo = lo - size / cells
        r_split = 1.25 * size / cells
        start = time.perf_counter()
        pairs = cKDTree(position).query_pairs(
            CUTOFF_PER_SPLIT * r_split, output_type="ndarray"
        )
        row["pair_search_s"] = round(time.perf_counter() - start, 2)
        i, j = jnp.asarray(pairs[:, 0]), jnp.asarray(pairs[:, 1])

        @jax.jit
        def fn(p):
            long = mesh_long_range(p, m, 1.0, cells, r_split, jnp.asarray(lo), size)
            return long + short_range_pairs(p, m, eps, 1.0, r_split, i, j)

        acc, wall = _timed(lambda: fn(x))
        acc = acc[index]
        row.update(cells=cells, pairs=int(len(pairs)), r_split=r_split)
    else:
        raise ValueError(
            f"solver must be 'direct', 'tree', 'jaxfmm' or 'p3m', got {solver!r}"
        )
    err = np.linalg.norm(np.asarray(acc - reference), axis=1) / np.linalg.norm(
        np.asarray(reference), axis=1
    )
    row.update(
        rms_relative_error=float(np.sqrt(np.mean(err**2))),
        max_relative_error=float(err.max()),
        eval_s=round(wall, 3),
        targets=len(index),
    )
    return row


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[10_000])
    parser.add_argument("--solver", nargs="+", default=["direct", "jaxfmm"])
    parser.add_argument("--targets", type=int, default=2000)
    parser.add_argument("--order", type=int, default=3, help="jaxfmm expansion order")
    parser.add_argument("--cells", type=int, default=64, help="p3m mesh cells per side")
    parser.add_argument("--theta", type=float, default=0.6, help="tree opening angle")
    parser.add_argument("--float32", action="store_true", help="default: float64")
    args = parser.parse_args(argv)
    jax.config.update("jax_enable_x64", not args.float32)
    for n in args.n:
        for solver in args.solver:
            row = measure(solver, n, args.targets, args.order, args.cells, args.theta)
            row["dtype"] = "float32" if args.float32 else "float64"
            print(json.dumps(row), flush=True)


if __name__ == "__main__":
    raise SystemExit(run_script(main, "gravity_solvers"))
