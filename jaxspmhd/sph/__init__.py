"""SPH operators and forces: the one pair-sum abstraction and the density, divergence,
curl, gradient, Laplacian and smoothing sums built on it
(:mod:`~jaxspmhd.sph.operators`), the hydrodynamic force loop
(:mod:`~jaxspmhd.sph.hydro`) and the magnetic stress and Lorentz force
(:mod:`~jaxspmhd.sph.mhd`)."""

from jaxspmhd.sph.operators import (
    Pair,
    curl,
    divergence,
    gradient,
    kernel_smooth,
    laplacian,
    pair_sum,
    solve_density,
)

__all__ = [
    "Pair",
    "curl",
    "divergence",
    "gradient",
    "kernel_smooth",
    "laplacian",
    "pair_sum",
    "solve_density",
]
