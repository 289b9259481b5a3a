"""Equilibrium initial conditions of a collisionless Hernquist (1990) halo, sampled
from its isotropic distribution function with galpy (``galpy.df.isotropicHernquistdf``,
Bovy 2015) in galpy's natural units (G = M = a = 1), then scaled to the mass, scale
length and G of the run: x -> a x, v -> sqrt(G M / a) v."""

from __future__ import annotations

import numpy as np


def hernquist_halo(
    n: int,
    mass: float,
    scale: float,
    gravitational_constant: float,
    seed: int = 0,
    r_max: float | None = None,
):
    """Positions (n, 3), velocities (n, 3) and equal masses (n,) of a Hernquist halo in
    equilibrium; ``r_max`` (in units of ``scale``) drops the particles beyond it (the
    kept ones keep mass / n each)."""
    from galpy.df import isotropicHernquistdf
    from galpy.potential import HernquistPotential

    if n < 1 or not (mass > 0 and scale > 0 and gravitational_constant > 0):
        raise ValueError(
            f"hernquist_halo: n >= 1 and positive mass, scale, G needed, got {n}, "
            f"{mass}, {scale}, {gravitational_constant}"
        )
    state = np.random.get_state()  # noqa: NPY002
    np.random.seed(seed)  # noqa: NPY002  (galpy samples with the global generator)
    try:
        # galpy's amp of the Hernquist potential is twice its mass
        df = isotropicHernquistdf(pot=HernquistPotential(amp=2.0, a=1.0))
        orbits = df.sample(n=n)
    finally:
        np.random.set_state(state)  # noqa: NPY002
    x = np.stack(
        [
            orbits.x(use_physical=False),
            orbits.y(use_physical=False),
            orbits.z(use_physical=False),
        ],
        axis=1,
    )
    v = np.stack(
        [
            orbits.vx(use_physical=False),
            orbits.vy(use_physical=False),
            orbits.vz(use_physical=False),
        ],
        axis=1,
    )
    m = np.full(n, mass / n)
    if r_max is not None:
        keep = np.linalg.norm(x, axis=1) <= r_max
        x, v, m = x[keep], v[keep], m[keep]
    v_unit = np.sqrt(gravitational_constant * mass / scale)
    return x * scale, v * v_unit, m
