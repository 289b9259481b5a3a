"""Where the time of the step's rates goes: each pair loop's kernels, by kind.

    python -m benchmarks.profile --problem orszag-tang --scheme vector-potential --n 32

Traces ``--calls`` evaluations of all rates of one state (density, the scheme's field
loops, the force and induction loop) with ``jax.profiler``, reads the trace with xprof
(``pip install xprof``) and assigns every XLA kernel to the pair loop (the while loop of
``lax.map``) whose body holds it, using the compiled HLO. For each loop, in the order
they run: its kernel time summed over threads, split into gathers (neighbour fields),
transposes (gathered 3-vectors to component-first), reductions (K-sums with the pair
terms XLA fused into them), minimum images, r = |dx| and the other pair-term kernels,
and its largest kernels. Times are per call; thread-summed, so on 2 cores a loop's wall
time is about half its sum. Checked with jax 0.10; with jax 0.12.1 no traced kernel
matches the loops of the compiled HLO, and the command stops saying so.
"""

from __future__ import annotations

import argparse
import collections
import glob
import gzip
import json
import re
import sys
import tempfile

KINDS = (
    ("gather", "gathers"),
    ("transpose", "transposes"),
    ("reduce", "reductions"),
    ("round-nearest", "minimum image"),
    ("maximum_sqrt", "r"),
)


def kernel_times(trace_dir: str, calls: int) -> tuple[dict, dict]:
    """Per-call thread-summed microseconds and first start time of every traced op."""
    try:
        from xprof.convert import raw_to_tool_data
    except ImportError as err:
        raise SystemExit(
            "benchmarks.profile needs xprof to read the trace: pip install xprof"
        ) from err
    paths = glob.glob(f"{trace_dir}/**/*.xplane.pb", recursive=True)
    data, _ = raw_to_tool_data.xspace_to_tool_data(paths, "trace_viewer", {})
    if isinstance(data, bytes):
        try:
            data = gzip.decompress(data)
        except OSError:
            pass
    trace = json.loads(data)
    events = trace["traceEvents"] if isinstance(trace, dict) else trace
    total, first = collections.Counter(), {}
    for event in events:
        if event.get("ph") == "X":
            total[event["name"]] += event.get("dur", 0) / calls
            first[event["name"]] = min(first.get(event["name"], 1e300), event["ts"])
    return total, first


def loop_bodies(hlo: str) -> dict[str, list[tuple[str, str]]]:
    """For each while-loop body of the compiled HLO, its instructions (name, shape)."""
    computations, current = {}, None
    for line in hlo.splitlines():
        head = re.match(r"^(ENTRY )?%?([\w.\-]+) .*\{$", line)
        if head and not line.startswith(" "):
            current = head.group(2)
            computations[current] = []
            continue
        if current and line.startswith("  "):
            op = re.match(r"\s+(ROOT )?%([\w.\-]+) = (\S+) ", line)
            if op:
                computations[current].append((op.group(2), op.group(3), line))
    bodies = {}
    for instructions in computations.values():
        for _, _, line in instructions:
            body = re.search(r"\bwhile\(.*body=%([\w.\-]+)", line)
            if body and body.group(1) in computations:
                bodies[body.group(1)] = [(n, s) for n, s, _ in computations[body.group(1)]]
    return bodies


OTHER = "other pair terms"


def kind_of(name: str) -> str:
    for key, label in KINDS:
        if key in name:
            return label
    return OTHER


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--problem", default="orszag-tang")
    parser.add_argument("--scheme", default="vector-potential")
    parser.add_argument("--n", type=int, default=32)
    parser.add_argument("--dtype", default="float32")
    parser.add_argument("--calls", type=int, default=3)
    parser.add_argument("--top", type=int, default=5, help="largest kernels per loop")
    args = parser.parse_args(argv)

    import jax

    from jaxspmhd import Run, build_setup
    from jaxspmhd._runtime.allocator import retain_freed_memory
    from jaxspmhd.integration import compute_rates

    retain_freed_memory()
    extra = {"nz": 0} if args.problem == "orszag-tang" else {}
    setup = build_setup(
        args.problem, n=args.n, dtype=args.dtype, scheme=args.scheme, **extra
    )
    run = Run(setup, None, progress=False)
    state = run.steps(3, run.steps(0))
    nbr = run.nbrs.build(state, float("inf"))
    config, params, scheme = run.config, run.params, run.scheme_obj
    rates = jax.jit(lambda s, nb: compute_rates(config, params, s, nb, s.time, scheme))
    # One executable, traced and read: its HLO names the kernels the trace times.
    compiled = rates.lower(state, nbr).compile()
    jax.block_until_ready(compiled(state, nbr))
    with tempfile.TemporaryDirectory() as trace_dir:
        with jax.profiler.trace(trace_dir):
            for _ in range(args.calls):
                jax.block_until_ready(compiled(state, nbr))
        total, first = kernel_times(trace_dir, args.calls)
    bodies = loop_bodies(compiled.as_text())
    loops = []
    for instructions in bodies.values():
        timed = [(total[n], n, s) for n, s in instructions if n in total]
        if timed:
            start = min(first[n] for _, n, _ in timed)
            loops.append((start, timed))
    if not loops:
        # Seen with jax 0.12.1, whose traces time the loops as whole calls and whose
        # kernel names do not match the loop bodies of the compiled HLO.
        raise SystemExit(
            f"no traced kernel matched a pair loop of the compiled HLO (jax "
            f"{jax.__version__}); the trace reading is checked with jax 0.10"
        )
    print(
        f"{args.problem} {args.scheme} n={args.n}^3 {args.dtype}: kernel time per call "
        f"of each loop (thread-summed ms), in the order they run"
    )
    everything = sum(sum(t for t, _, _ in timed) for _, timed in loops)
    # The short loops over the pairs spilled beyond the padded rows are left out.
    shown = [t for _, t in sorted(loops) if sum(x for x, _, _ in t) >= 0.02 * everything]
    for index, timed in enumerate(shown, 1):
        loop_total = sum(t for t, _, _ in timed)
        kinds = collections.Counter()
        for t, name, _ in timed:
            kinds[kind_of(name)] += t
        split = ", ".join(
            f"{label} {100 * kinds[label] / loop_total:.0f}%"
            for label in [k for _, k in KINDS] + [OTHER]
            if kinds[label]
        )
        print(f"loop {index}: {loop_total / 1000:.1f} ms ({split})")
        for t, name, shape in sorted(timed, reverse=True)[: args.top]:
            print(f"    {t / 1000:7.2f} ms  {name:40s} {shape}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
