"""Checks of user input: each error names the field and the offending particle or value."""

from __future__ import annotations

import numpy as np

from .state import Config, Params, State


class InputError(ValueError):
    """Invalid initial conditions, parameters or command-line input."""


def _first_bad(mask: np.ndarray) -> int:
    return int(np.argwhere(mask.reshape(mask.shape[0], -1).any(axis=1))[0, 0])


def check_state(state: State, config: Config) -> None:
    """Raise InputError on non-finite fields, non-positive mass / h / density, particles
    outside a periodic box, or a periodic box shorter than two kernel supports."""
    for name in (
        "position",
        "velocity",
        "mass",
        "smoothing_length",
        "density",
        "internal_energy",
    ):
        values = np.asarray(getattr(state, name))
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
    vector potential built without diffusion (``diffusion=False``) and eta != 0."""
    if getattr(scheme, "diffusion", True):
        return
    eta = np.asarray(params.eta)
    if np.any(eta != 0):
        raise InputError(
            f"eta = {float(np.max(np.abs(eta)))} but the {scheme.name} scheme was built "
            "without the diffusion term (diffusion=False); use the option "
            "diffusion=auto or on"
        )
