"""Problem registry: initial conditions with the paper's (and standard) set-ups."""

from __future__ import annotations

from typing import Any

import jax.numpy as jnp
import numpy as np

from ..precision import require
from ..schemes import get_scheme
from ..state import Params
from ..validation import InputError
from . import alfven_wave, brio_wu, orszag_tang, sod, sound_wave
from .base import COMMON_OPTIONS, Problem, Setup

PROBLEMS: dict[str, Problem] = {
    p.name: p
    for p in (
        sod.PROBLEM,
        sound_wave.PROBLEM,
        brio_wu.PROBLEM,
        alfven_wave.PROBLEM,
        orszag_tang.PROBLEM,
    )
}


def get_problem(name: str) -> Problem:
    try:
        return PROBLEMS[name]
    except KeyError:
        raise InputError(
            f"unknown problem {name!r}; valid problems: {sorted(PROBLEMS)}"
        ) from None


def problem_options(problem: Problem) -> dict[str, Any]:
    """All options a problem accepts with their defaults: common options, physical
    parameters (Params defaults) and the problem's own, later ones overriding."""
    return {**COMMON_OPTIONS, **Params().__dict__, **problem.defaults}


def _coerce(name: str, value: Any, default: Any) -> Any:
    if not isinstance(value, str):
        return value
    try:
        if isinstance(default, bool):
            if value.lower() in ("1", "true", "yes", "on"):
                return True
            if value.lower() in ("0", "false", "no", "off"):
                return False
            raise ValueError
        if isinstance(default, int):
            return int(value)
        if isinstance(default, float):
            return float(value)
    except ValueError:
        raise InputError(
            f"option {name}={value!r}: expected {type(default).__name__}"
        ) from None
    return value


def build_setup(name: str, **overrides: Any) -> Setup:
    """Build problem ``name`` with options overridden by keyword (strings are parsed)."""
    problem = get_problem(name)
    options = problem_options(problem)
    unknown = sorted(set(overrides) - set(options))
    if unknown:
        raise InputError(
            f"unknown option(s) {unknown} for problem {name!r}; valid options: "
            f"{sorted(options)}"
        )
    for key, value in overrides.items():
        options[key] = _coerce(key, value, options[key])
    if options["dtype"] not in ("float32", "float64"):
        raise InputError(f"dtype must be float32 or float64, got {options['dtype']!r}")
    require(options["dtype"])
    try:
        setup = problem.build(options)
        return with_scheme(setup, options)
    except ValueError as err:
        if isinstance(err, InputError):
            raise
        raise InputError(str(err)) from err


def with_scheme(setup: Setup, options: dict[str, Any]) -> Setup:
    """Attach the magnetic scheme named in the options and its initial field: B from the
    analytic curl for direct induction, the periodic part of A for the vector potential,
    so both schemes start from the same field."""
    name = options.get("scheme", "hydro")
    extra = {}
    if name in ("vector-potential", "direct-induction"):
        choice = str(options.get("resistivity", "auto"))
        if choice not in ("auto", "on", "off"):
            raise InputError(f"option resistivity={choice!r}: expected auto, on or off")
        if choice != "auto":
            extra["resistivity"] = choice == "on"
        extra["resistivity_switch"] = bool(options.get("resistivity_switch", False))
    if name == "vector-potential":
        diffusion = str(options.get("diffusion", "auto"))
        if diffusion not in ("auto", "on", "off"):
            raise InputError(f"option diffusion={diffusion!r}: expected auto, on or off")
        if diffusion == "auto":
            extra["diffusion"] = float(options.get("eta", 0.0)) != 0.0
        else:
            extra["diffusion"] = diffusion == "on"
        extra |= {
            "galilean": bool(options["galilean"]),
            "smooth": bool(options["smooth_field"]),
            "linear_gradient": tuple(
                tuple(float(v) for v in row) for row in setup.linear_gradient
            ),
        }
    scheme = get_scheme(name, **extra)
    setup.scheme = scheme
    if scheme.magnetic and setup.vector_potential is not None:
        x = np.asarray(setup.state.position, dtype=np.float64)
        magnetic, cleaning = scheme.initial_magnetic(
            x, setup.vector_potential, setup.magnetic_field
        )
        dtype = setup.state.position.dtype
        setup.state = setup.state.replace(
            magnetic=jnp.asarray(magnetic, dtype=dtype),
            cleaning=jnp.asarray(cleaning, dtype=dtype),
            magnetic_field=jnp.asarray(setup.magnetic_field(x), dtype=dtype),
        )
    return setup


__all__ = ["PROBLEMS", "Problem", "Setup", "build_setup", "get_problem", "problem_options"]
