"""The valid range and meaning of each physical parameter (the fields of
:class:`~jaxspmhd.core.state.Params`), and the check a run makes of its parameters."""

from __future__ import annotations

import dataclasses

import numpy as np

from jaxspmhd.core.options import Option
from jaxspmhd.core.state import Params

_DEFAULTS = Params()


def _p(name: str, help: str, **valid) -> tuple[str, Option]:
    return name, Option(float, float(getattr(_DEFAULTS, name)), help, **valid)


PARAMETER_OPTIONS: dict[str, Option] = dict(
    [
        _p("gamma", "adiabatic index", low=1.0, low_open=True),
        _p("alpha", "artificial viscosity (the switch's maximum)", low=0.0),
        _p("alpha_min", "floor of the viscosity switch", low=0.0),
        _p("beta", "quadratic viscosity coefficient", low=0.0),
        _p("alpha_u", "artificial conductivity", low=0.0),
        _p(
            "switch_decay",
            "decay factor sigma of the viscosity switch",
            low=0.0,
            low_open=True,
        ),
        _p("c_courant", "Courant factor of the timestep", low=0.0, high=1.0, low_open=True),
        _p("c_force", "force factor of the timestep", low=0.0, high=1.0, low_open=True),
        _p("sound_speed", "isothermal sound speed", low=0.0, low_open=True),
        _p("eta", "explicit magnetic diffusivity (paper Eq. 11)", low=0.0),
        _p("cleaning_speed", "cleaning / gauge wave speed in fast speeds", low=0.0),
        _p("cleaning_damping", "damping of the cleaning / gauge scalar", low=0.0),
        _p(
            "divb_correction",
            "weight of the -B div B force term (Eq. 9)",
            low=0.0,
            high=1.0,
        ),
        _p("alpha_b", "artificial resistivity coefficient", low=0.0),
        _p("flow_speed", "amplitude U0 of a prescribed flow (kinematic problems)", low=0.0),
    ]
)


def check_params(params: Params) -> None:
    """Raise :class:`InputError` naming the first parameter outside its range (every
    member of a batched parameter is checked)."""
    for field in dataclasses.fields(Params):
        value = np.asarray(getattr(params, field.name), dtype=np.float64)
        PARAMETER_OPTIONS[field.name].check(
            field.name, value if value.ndim else float(value)
        )
