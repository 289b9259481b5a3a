"""Command line: ``jaxspmhd list | run PROBLEM ... | plot DIR`` (docs/formats.md)."""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path

from jaxspmhd._runtime.allocator import retain_freed_memory
from jaxspmhd.core.errors import InputError, SimulationError
from jaxspmhd.core.options import parse_assignments

SCHEMES = ("hydro", "vector-potential", "direct-induction")


def cmd_list(args) -> int:
    from jaxspmhd.core.options import describe
    from jaxspmhd.problems import PROBLEMS, get_problem, problem_options

    if args.problem is None:
        for name, problem in PROBLEMS.items():
            print(f"{name}: {problem.description}")
            for line in describe(problem_options(problem)):
                print(f"    {line}")
        return 0
    problem = get_problem(args.problem)
    print(f"{problem.name}: {problem.description}")
    print("options (--set NAME=VALUE; default, valid values, meaning):")
    for line in describe(problem_options(problem, args.scheme)):
        print(f"    {line}")
    return 0


def _refuse_overwrite(run_dir: Path, after: int, overwrite: bool) -> None:
    """Refuse to write over snapshots numbered above ``after`` unless asked."""
    from jaxspmhd.run import io

    taken = [p.name for p in io.list_snapshots(run_dir) if io.snapshot_number(p) > after]
    if taken and not overwrite:
        shown = ", ".join(taken[:3]) + (", ..." if len(taken) > 3 else "")
        raise InputError(
            f"{run_dir} already holds a run ({shown}); choose another --out or pass "
            "--overwrite to replace it"
        )


def cmd_run(args) -> int:
    from jaxspmhd.plotting.figures import plot_run
    from jaxspmhd.problems import build_setup
    from jaxspmhd.problems.restart import setup_from_snapshot
    from jaxspmhd.run.driver import Run

    overrides = parse_assignments(args.set or [])
    if args.t_end is not None:
        overrides["t_end"] = args.t_end
    if args.restart:
        fixed = [f"--{k}" for k in ("n", "dtype", "scheme") if getattr(args, k) is not None]
        if args.problem is not None or fixed:
            given = ", ".join(([args.problem] if args.problem else []) + fixed)
            raise InputError(
                f"--restart reads the problem, resolution, dtype and scheme from the "
                f"snapshot; drop {given}"
            )
        snapshot = Path(args.restart)
        setup, state, index = setup_from_snapshot(snapshot, **overrides)
        run_dir = Path(args.out) if args.out else snapshot.resolve().parent
        _refuse_overwrite(run_dir, index, args.overwrite)
        run = Run(setup, run_dir, progress=not args.quiet)
        result = run.execute(state, first_output=index)
    else:
        if args.problem is None:
            raise InputError(
                "jaxspmhd run needs a PROBLEM (see `jaxspmhd list`) or --restart SNAPSHOT"
            )
        for key in ("n", "dtype", "scheme"):
            if getattr(args, key) is not None:
                overrides[key] = getattr(args, key)
        run_dir = Path(args.out) if args.out else Path("runs") / args.problem
        members = _batch_members(overrides)
        if members is not None:
            return _run_batch(args, overrides, members, run_dir)
        setup = build_setup(args.problem, **overrides)
        _refuse_overwrite(run_dir, -1, args.overwrite)
        run = Run(setup, run_dir, progress=not args.quiet)
        result = run.execute()
    print(
        f"finished: {result.steps} steps in {result.wall_seconds:.1f} s "
        f"({result.updates_per_second:.3g} particle updates/s, "
        f"{result.neighbour_builds} neighbour builds), output in {run_dir}"
    )
    if not args.no_plot:
        for path in plot_run(run_dir, references=False):
            print(f"figure: {path}")
    return 0


def _batch_members(overrides: dict[str, str]) -> list[dict[str, str]] | None:
    """The members of a batch, one dict of values per member, when some ``--set``
    gives a comma-separated list (every list the same length); None otherwise."""
    from jaxspmhd.core.state import Params

    lists = {
        k: v.split(",") for k, v in overrides.items() if isinstance(v, str) and "," in v
    }
    if not lists:
        return None
    physical = {f.name for f in dataclasses.fields(Params)}
    for key in lists:
        if key not in physical:
            names = ", ".join(sorted(physical))
            raise InputError(
                f"--set {key}=...: only physical parameters ({names}) take a list of values"
            )
    lengths = {len(v) for v in lists.values()}
    if len(lengths) > 1:
        given = ", ".join(f"{k} has {len(v)}" for k, v in lists.items())
        raise InputError(f"--set lists must have the same length ({given})")
    count = lengths.pop()
    return [{k: v[i].strip() for k, v in lists.items()} for i in range(count)]


def _run_batch(args, overrides, members, run_dir: Path) -> int:
    """The members in one vmapped call (jaxspmhd.run.batch), a run directory each."""
    from jaxspmhd.plotting.figures import plot_run
    from jaxspmhd.problems import build_setup
    from jaxspmhd.run.batch import member_name, run_batch, summary_table

    setups = [build_setup(args.problem, **{**overrides, **m}) for m in members]
    values = [{k: float(getattr(s.params, k)) for k in members[0]} for s in setups]
    for v in values:
        member_dir = run_dir / member_name(v)
        if member_dir.exists():
            _refuse_overwrite(member_dir, -1, args.overwrite)
    if not args.quiet:
        print(
            f"{len(setups)} members of {args.problem} in one vmapped call "
            f"({setups[0].state.n_particles} particles each)",
            flush=True,
        )
    result = run_batch(setups, values, run_dir)
    print(summary_table(result.members))
    print(
        f"finished: {len(setups)} members in {result.wall_seconds:.1f} s "
        f"({result.rebuilds} neighbour builds), summary in {result.summary}"
    )
    if not args.no_plot:
        for member in result.members:
            for path in plot_run(member.run_dir, references=False):
                print(f"figure: {path}")
    failed = [member_name(m.values) for m in result.members if not m.finished]
    if failed:
        raise SimulationError(
            f"non-finite values in batch members {', '.join(failed)}; "
            "their last good states are kept in their run directories"
        )
    return 0


def cmd_plot(args) -> int:
    from jaxspmhd.plotting.figures import plot_run
    from jaxspmhd.plotting.history import compare_runs

    if args.compare:
        dirs = [*args.run_dirs, *args.compare]
        if len(dirs) < 2:
            raise InputError("plot --compare needs at least two run directories")
        try:
            print(f"figure: {compare_runs(dirs, args.out)}")
        except (FileNotFoundError, ValueError) as err:
            raise InputError(str(err)) from None
        return 0
    if len(args.run_dirs) != 1:
        raise InputError("plot takes one run directory (several with --compare)")
    for path in plot_run(args.run_dirs[0]):
        print(f"figure: {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="jaxspmhd", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    listing = sub.add_parser("list", help="problems and their options")
    listing.add_argument("problem", nargs="?", help="one problem: its options in full")
    listing.add_argument("--scheme", choices=SCHEMES, help="show this scheme's options")
    listing.set_defaults(func=cmd_list)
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
    run.add_argument(
        "--restart",
        metavar="SNAPSHOT",
        help="continue from a snapshot (any name, anywhere; output beside it or in --out)",
    )
    run.add_argument(
        "--overwrite", action="store_true", help="write over an existing run in --out"
    )
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--no-plot", action="store_true", help="skip the figures")
    run.set_defaults(func=cmd_run)
    plot = sub.add_parser("plot", help="figures from a run directory")
    plot.add_argument("run_dirs", nargs="*", metavar="DIR")
    plot.add_argument(
        "--compare",
        nargs="+",
        metavar="DIR",
        help="overlay the diagnostics of these runs (with any DIR before) in one figure",
    )
    plot.add_argument("--out", help="the --compare figure's path")
    plot.set_defaults(func=cmd_plot)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if argv is None:  # a command-line process owns its memory (_runtime.allocator)
        retain_freed_memory()

    try:
        return args.func(args)
    except InputError as err:
        print(f"jaxspmhd: error: {err}", file=sys.stderr)
        return 2
    except SimulationError as err:
        print(f"jaxspmhd: simulation stopped: {err}", file=sys.stderr)
        return 3
    except BrokenPipeError:  # output piped into a reader that closed early (| head)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as err:  # an output directory that cannot be written, a full disk
        print(f"jaxspmhd: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
