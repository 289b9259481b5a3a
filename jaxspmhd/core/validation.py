"""Checks of user input: each error names the field and the offending particle or value."""

from __future__ import annotations

import numpy as np

from jaxspmhd.core.errors import InputError, SimulationError
from jaxspmhd.core.state import Config, Params, State

__all__ = ["InputError", "SimulationError", "check_scheme", "check_state"]


# The fields a run starts from, checked for finite values before it starts.
INITIAL_FIELDS = (
    "position",
    "velocity",
    "mass",
    "smoothing_length",
    "density",
    "internal_energy",
    "magnetic",
    "cleaning",
)
# Every floating-point field of a State (a restart reads them all from a file).
FINITE_FIELDS = (
    *INITIAL_FIELDS,
    "omega",
    "viscosity_alpha",
    "acceleration",
    "energy_rate",
    "alpha_rate",
    "signal_speed",
    "magnetic_rate",
    "cleaning_rate",
    "magnetic_field",
    "magnetic_divergence",
    "time",
    "dt",
)


def _first_bad(mask: np.ndarray) -> int:
    return int(np.argwhere(mask.reshape(mask.shape[0], -1).any(axis=1))[0, 0])


def check_state(state: State, config: Config, *, all_fields: bool = False) -> None:
    """Raise InputError on non-finite fields, non-positive mass / h / density, particles
    outside a periodic box, or a periodic box shorter than two kernel supports.

    The fields checked for finite values are those a run starts from; ``all_fields``
    checks every floating-point field, rates included (a state read from a file)."""
    for name in FINITE_FIELDS if all_fields else INITIAL_FIELDS:
        values = np.asarray(getattr(state, name))
        if values.ndim == 0:
            if not np.isfinite(values):
                raise InputError(f"{name} is not finite: {values}")
            continue
        bad = ~np.isfinite(values)
        if bad.any():
            i = _first_bad(bad)
            raise InputError(f"{name} of particle {i} is not finite: {values[i]}")
    for name in ("mass", "smoothing_length", "density"):
        values = np.asarray(getattr(state, name))
        bad = values <= 0
        if bad.any():
            i = _first_bad(bad)
            raise InputError(
                f"{name} must be > 0, but particle {i} has {name} = {values[i]}"
            )
    if config.eos == "adiabatic":
        u = np.asarray(state.internal_energy)
        if (u < 0).any():
            i = _first_bad(u < 0)
            raise InputError(f"internal_energy of particle {i} is negative: {u[i]}")
    x = np.asarray(state.position)
    box = config.box
    h_max = float(np.max(np.asarray(state.smoothing_length)))
    for axis, name in enumerate("xyz"):
        if not box.periodic[axis]:
            continue
        lo, length = box.lower[axis], box.size[axis]
        outside = (x[:, axis] < lo) | (x[:, axis] >= lo + length)
        if outside.any():
            i = _first_bad(outside)
            raise InputError(
                f"particle {i} is outside the periodic box along {name}: "
                f"{name} = {x[i, axis]} not in [{lo}, {lo + length})"
            )
        need = 2.0 * config.kernel.support * h_max
        if length < need:
            raise InputError(
                f"periodic box length along {name} ({length}) is smaller than two kernel "
                f"supports (2 x {config.kernel.support} x h_max = {need}); enlarge the box "
                f"or raise the resolution"
            )


def check_scheme(scheme, params: Params) -> None:
    """Raise InputError when the parameters ask for a term the scheme leaves out: a
    magnetic scheme built without diffusion (``diffusion=False``) and eta != 0."""
    if getattr(scheme, "diffusion", True):
        return
    eta = np.asarray(params.eta)
    if np.any(eta != 0):
        raise InputError(
            f"eta = {float(np.max(np.abs(eta)))} but the {scheme.name} scheme was built "
            "without the diffusion term (diffusion=False); use the option "
            "diffusion=auto or on"
        )
