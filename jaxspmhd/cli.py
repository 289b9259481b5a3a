"""Command line: ``jaxspmhd list | run PROBLEM ... | plot DIR`` (DESIGN.md Sect. 3)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .allocator import retain_freed_memory
from .validation import InputError

SCHEMES = ("hydro", "vector-potential", "direct-induction")


def _parse_sets(pairs: list[str]) -> dict[str, str]:
    out = {}
    for pair in pairs:
        if "=" not in pair:
            raise InputError(f"--set expects key=value, got {pair!r}")
        key, value = pair.split("=", 1)
        out[key.strip().replace("-", "_")] = value.strip()
    return out


def cmd_list(args) -> int:
    from .problems import PROBLEMS

    for name, problem in PROBLEMS.items():
        print(f"{name}: {problem.description}")
        for key, value in problem.defaults.items():
            print(f"    {key} = {value}")
    return 0


def cmd_run(args) -> int:
    from . import io
    from .driver import Run
    from .plotting import plot_run
    from .problems import build_setup

    overrides = _parse_sets(args.set or [])
    if args.restart:
        snapshot = Path(args.restart)
        if not snapshot.exists():
            raise InputError(f"restart snapshot {snapshot} does not exist")
        run_dir = Path(args.out) if args.out else snapshot.parent
        meta = json.loads((snapshot.parent / "run.json").read_text())
        problem = meta["problem"]
        options = {**meta["options"], **overrides}
        if args.t_end is not None:
            options["t_end"] = args.t_end
        setup = build_setup(problem, **options)
        state, _ = io.read_snapshot(snapshot)
        index = int(snapshot.stem.split("_")[-1])
        run = Run(setup, run_dir, problem=problem, progress=not args.quiet)
        result = run.execute(state, first_output=index)
    else:
        if args.problem is None:
            raise InputError(
                "jaxspmhd run needs a PROBLEM (see `jaxspmhd list`) or --restart"
            )
        if args.n is not None:
            overrides["n"] = args.n
        if args.t_end is not None:
            overrides["t_end"] = args.t_end
        if args.dtype is not None:
            overrides["dtype"] = args.dtype
        if args.scheme is not None:
            overrides["scheme"] = args.scheme
        setup = build_setup(args.problem, **overrides)
        run_dir = Path(args.out) if args.out else Path("runs") / args.problem
        run = Run(
            setup,
            run_dir,
            problem=args.problem,
            progress=not args.quiet,
        )
        result = run.execute()
    print(
        f"finished: {result.steps} steps in {result.wall_seconds:.1f} s "
        f"({result.updates_per_second:.3g} particle updates/s, "
        f"{result.neighbour_builds} neighbour builds), output in {run_dir}"
    )
    if not args.no_plot:
        for path in plot_run(run_dir):
            print(f"figure: {path}")
    return 0


def cmd_plot(args) -> int:
    from .plotting import plot_run

    for path in plot_run(args.run_dir):
        print(f"figure: {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="jaxspmhd", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="problems and their defaults").set_defaults(func=cmd_list)
    run = sub.add_parser("run", help="run a problem")
    run.add_argument("problem", nargs="?")
    run.add_argument("--scheme", choices=SCHEMES, help="default: the problem's")
    run.add_argument("--n", type=int, help="resolution (particles per unit length)")
    run.add_argument("--t-end", type=float)
    run.add_argument("--out", help="run directory (default runs/PROBLEM)")
    run.add_argument("--dtype", choices=("float32", "float64"))
    run.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override any option or physical parameter",
    )
    run.add_argument("--restart", metavar="SNAPSHOT", help="continue from a snapshot")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--no-plot", action="store_true", help="skip the figures")
    run.set_defaults(func=cmd_run)
    plot = sub.add_parser("plot", help="figures from a run directory")
    plot.add_argument("run_dir")
    plot.set_defaults(func=cmd_plot)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from .driver import SimulationError

    if argv is None:  # a command-line process: it owns its memory (jaxspmhd.allocator)
        retain_freed_memory()

    try:
        return args.func(args)
    except InputError as err:
        print(f"jaxspmhd: error: {err}", file=sys.stderr)
        return 2
    except SimulationError as err:
        print(f"jaxspmhd: simulation stopped: {err}", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
