"""Problem registry: initial conditions with the paper's (and standard) set-ups."""

from __future__ import annotations

import dataclasses
from typing import Any

import jax.numpy as jnp
import numpy as np

from jaxspmhd._runtime.precision import require
from jaxspmhd.core.options import Option, options_of, parse_options, with_defaults
from jaxspmhd.core.parameters import PARAMETER_OPTIONS
from jaxspmhd.core.validation import InputError, check_state
from jaxspmhd.problems import (
    alfven_wave,
    brio_wu,
    galaxy,
    orszag_tang,
    roberts_flow,
    rotating_disk,
    sod,
    sound_wave,
)
from jaxspmhd.problems.base import COMMON_OPTIONS, Problem, Setup
from jaxspmhd.schemes import SCHEMES

PROBLEMS: dict[str, Problem] = {
    p.name: p
    for p in (
        sod.PROBLEM,
        sound_wave.PROBLEM,
        brio_wu.PROBLEM,
        alfven_wave.PROBLEM,
        orszag_tang.PROBLEM,
        roberts_flow.PROBLEM,
        rotating_disk.PROBLEM,
        galaxy.PROBLEM,
    )
}


def get_problem(name: str) -> Problem:
    try:
        return PROBLEMS[name]
    except KeyError:
        raise InputError(
            f"unknown problem {name!r}; valid problems: {', '.join(sorted(PROBLEMS))}"
        ) from None


def list_problems() -> dict[str, str]:
    """The problems by name, with their one-line descriptions."""
    return {name: problem.description for name, problem in PROBLEMS.items()}


def problem_options(problem: Problem | str, scheme: str | None = None) -> dict[str, Option]:
    """Every option ``problem`` accepts with ``scheme`` (default: the problem's), by
    name, with the problem's defaults: its own options, the shared ones, the scheme's
    and the physical parameters."""
    problem = get_problem(problem) if isinstance(problem, str) else problem
    name = scheme or problem.defaults.get("scheme", COMMON_OPTIONS["scheme"].default)
    specs = {
        **options_of(problem.options),
        **COMMON_OPTIONS,
        **(SCHEMES[name].OPTIONS if name in SCHEMES else {}),
        **PARAMETER_OPTIONS,
    }
    return with_defaults(specs, {k: v for k, v in problem.defaults.items() if k in specs})


def _scheme_of(problem: Problem, overrides: dict[str, Any]) -> str:
    spec = COMMON_OPTIONS["scheme"]
    default = problem.defaults.get("scheme", spec.default)
    return spec.parse("scheme", overrides.get("scheme", default))


def build_setup(name: str, *, prepared: bool = True, **overrides: Any) -> Setup:
    """Build problem ``name`` with options overridden by keyword.

    Values may be strings (as from ``--set key=value``): each is parsed by its option's
    type and checked against its range, and an unknown name, a bad value or an initial
    state that cannot run (particles outside the box, a box shorter than two kernel
    supports) raises :class:`InputError` naming the option, the value and the range.
    Returns a finished :class:`Setup` with its scheme and initial field; with
    ``prepared=False`` the problem's preparation run (``Problem.prepare``) is skipped,
    as a restart does.
    """
    problem = get_problem(name)
    scheme_name = _scheme_of(problem, overrides)
    specs = problem_options(problem, scheme_name)
    for key in overrides:
        owners = [s for s, cls in SCHEMES.items() if key in cls.OPTIONS]
        if key not in specs and owners:
            raise InputError(
                f"option {key} belongs to the {' and '.join(owners)} scheme, not to "
                f"{scheme_name}"
            )
    values = parse_options(specs, overrides, f"problem {name!r} (scheme {scheme_name})")
    require(values["dtype"])
    try:
        setup = problem.build(values)
    except InputError:
        raise
    except ValueError as err:
        raise InputError(f"problem {name!r}: {err}") from None
    setup = dataclasses.replace(setup, problem=name)
    if prepared and problem.prepare is not None:
        setup = problem.prepare(setup)
    setup = with_scheme(
        setup,
        SCHEMES[scheme_name].from_options(
            values, eta=values["eta"], linear_gradient=setup.linear_gradient
        ),
    )
    check_state(setup.state, setup.config)
    return setup


def with_scheme(setup: Setup, scheme) -> Setup:
    """``setup`` with the magnetic ``scheme`` and its initial field: B from the analytic
    curl for direct induction, the periodic part of A for the vector potential, so both
    schemes start from the same field."""
    state = setup.state
    if scheme.magnetic and setup.vector_potential is not None:
        x = np.asarray(state.position, dtype=np.float64)
        magnetic, cleaning = scheme.initial_magnetic(
            x, setup.vector_potential, setup.magnetic_field
        )
        dtype = state.position.dtype
        state = state.replace(
            magnetic=jnp.asarray(magnetic, dtype=dtype),
            cleaning=jnp.asarray(cleaning, dtype=dtype),
            magnetic_field=jnp.asarray(setup.magnetic_field(x), dtype=dtype),
        )
    return dataclasses.replace(setup, state=state, scheme=scheme)


__all__ = [
    "PROBLEMS",
    "Problem",
    "Setup",
    "build_setup",
    "get_problem",
    "list_problems",
    "problem_options",
]
