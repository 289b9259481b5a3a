"""Magnetic schemes: small objects of pure functions with one interface
(:class:`~jaxspmhd.schemes.base.MagneticScheme`), so ``make_step(config, scheme)``
swaps the induction method with one argument: :class:`Hydro` (no field),
:class:`DirectInduction` and :class:`VectorPotential`."""

from __future__ import annotations

from jaxspmhd.core.validation import InputError
from jaxspmhd.schemes.base import InductionRates, MagneticField, MagneticScheme
from jaxspmhd.schemes.direct_induction import DirectInduction
from jaxspmhd.schemes.hydro import HYDRO, Hydro
from jaxspmhd.schemes.vector_potential import VectorPotential

SCHEMES = {
    "hydro": Hydro,
    "direct-induction": DirectInduction,
    "vector-potential": VectorPotential,
}


def get_scheme(name: str, **options):
    """Scheme object by name (``--scheme`` on the command line)."""
    try:
        cls = SCHEMES[name]
    except KeyError:
        raise InputError(
            f"unknown scheme {name!r}; valid schemes: {sorted(SCHEMES)}"
        ) from None
    return cls(**options)


__all__ = [
    "HYDRO",
    "SCHEMES",
    "DirectInduction",
    "Hydro",
    "InductionRates",
    "MagneticField",
    "MagneticScheme",
    "VectorPotential",
    "get_scheme",
]
