"""Newtonian self-gravity of particles with spline softening.

- :mod:`~jaxspmhd.gravity.softening`: the softened pair potential and force (the cubic
  spline of Monaghan & Lattanzio 1985 in the form of GADGET-2, Springel 2005), exactly
  Newtonian beyond the softening kernel's support ``2.8 epsilon``;
- :mod:`~jaxspmhd.gravity.direct`: direct summation over all pairs, in target chunks:
  the reference every faster solver is measured against, and the solver for small N;
- :mod:`~jaxspmhd.gravity.mesh`: particle-particle particle-mesh (P3M) gravity with
  isolated boundaries;
- :mod:`~jaxspmhd.gravity.tree`: a Barnes-Hut tree with quadrupoles and group walks
  under ``jit`` (O(N log N); the solver for large N);
- :mod:`~jaxspmhd.gravity.halo`: a static Hernquist halo (an external acceleration);
- :mod:`~jaxspmhd.gravity.solvers`: the solvers as the static objects a run's
  ``Config.self_gravity`` holds.
"""

from jaxspmhd.gravity.direct import direct_gravity, potential_energy
from jaxspmhd.gravity.halo import HernquistHalo
from jaxspmhd.gravity.softening import (
    SUPPORT_PER_EPSILON,
    softened_force_factor,
    softened_potential,
)
from jaxspmhd.gravity.solvers import DirectGravity, TreeGravity

__all__ = [
    "DirectGravity",
    "HernquistHalo",
    "SUPPORT_PER_EPSILON",
    "TreeGravity",
    "direct_gravity",
    "potential_energy",
    "softened_force_factor",
    "softened_potential",
]
