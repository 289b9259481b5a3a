"""Pure hydrodynamics: the scheme without a magnetic field."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import jax.numpy as jnp
import numpy as np

from jaxspmhd.schemes.base import InductionRates, MagneticField


@dataclass(frozen=True)
class Hydro:
    """No magnetic field: the field loops are empty and every magnetic rate is zero."""

    name: str = "hydro"
    magnetic = False
    OPTIONS: ClassVar[dict] = {}

    @classmethod
    def from_options(cls, values, *, eta=0.0, linear_gradient=None) -> Hydro:
        """The hydro scheme (it has no options)."""
        return cls()

    def initial_magnetic(self, position, vector_potential, magnetic_field):
        n = len(position)
        return np.zeros((n, 3)), np.zeros(n)

    def field(self, config, params, state, dens, nbr, raw_field=None, force_field=None):
        zeros = jnp.zeros_like(state.magnetic)
        scalar = jnp.zeros_like(state.cleaning)
        return MagneticField(zeros, zeros, scalar, scalar)

    def induction_fields(self, config, params, state, dens, field, fast):
        return None

    def induction_term(self, config, a, b, pair, geom):
        return None

    def induction_rates(self, config, params, state, dens, field, sums, div_v, fast):
        scalar = jnp.zeros_like(state.cleaning)
        return InductionRates(jnp.zeros_like(state.magnetic), scalar, scalar, scalar)

    def cleaning_energy(self, state) -> float:
        return 0.0


HYDRO = Hydro()
