"""Time to the first step: how long a run from a snapshot waits for its compiled step.

    python -m benchmarks.first_step --snapshot runs/galaxy/snapshot_0010.hdf5

The snapshot's run is restarted (``jaxspmhd run --restart``'s set-up) with chunks of
one step (a block cycle under block timesteps). Printed as JSON: the wall of the first
step, compilation included (``first_s``), of the second, compiled (``second_s``),
their difference (``compile_s``), and the time and first particle's x after both, to
check that two versions of the code take the same steps.
"""

from __future__ import annotations

import argparse
import json
import time


def measure(snapshot: str) -> dict:
    import jax

    from jaxspmhd import Run
    from jaxspmhd.problems.restart import setup_from_snapshot

    setup, state, _ = setup_from_snapshot(snapshot)
    run = Run(setup, None, progress=False, chunk_steps=1)
    start = run.steps(0, state)
    walls, current = [], start
    for _ in range(2):
        t0 = time.perf_counter()
        current = jax.block_until_ready(run.steps(1, current))
        walls.append(time.perf_counter() - t0)
    return {
        "snapshot": snapshot,
        "first_s": walls[0],
        "second_s": walls[1],
        "compile_s": walls[0] - walls[1],
        "t": float(current.time),
        "x0": float(current.position[0, 0]),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.first_step")
    parser.add_argument("--snapshot", required=True)
    args = parser.parse_args(argv)
    print(json.dumps(measure(args.snapshot)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
