"""Particle state, physical parameters and static configuration (docs/method.md)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import jax
import jax.numpy as jnp

from jaxspmhd.core.box import Box
from jaxspmhd.core.kernels import CubicSpline, Kernel


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class Collisionless:
    """Collisionless particles (dark matter, ``PartType1``): gravity only, advanced in
    the gas's leapfrog. Shapes: M particles; vectors (M, 3). ``acceleration`` is the
    gravity of the last force evaluation."""

    position: jax.Array
    velocity: jax.Array
    mass: jax.Array
    acceleration: jax.Array
    particle_id: jax.Array

    @property
    def n_particles(self) -> int:
        return self.position.shape[0]

    def replace(self, **changes) -> Collisionless:
        return dataclasses.replace(self, **changes)


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class State:
    """Immutable particle state. Shapes: N particles; vectors (N, 3).

    ``acceleration``, ``energy_rate`` and ``alpha_rate`` are the rates from the last
    force evaluation, which the kick-drift-kick integrator reuses for its first half
    kick; ``dt`` is the step the next call will take (before clipping to an output time).
    ``signal_speed`` is the largest signal speed of each particle's pairs.

    Magnetic fields (zero in pure hydrodynamics): ``magnetic`` is the evolved variable
    of the scheme (B for direct induction, the periodic part of A for the vector
    potential), ``cleaning`` its scalar (psi / c_h or the gauge phi), both with their
    rates; ``magnetic_field`` is the field B (B = curl A for the vector potential,
    before the kernel average of Eq. 10 that only the Lorentz force uses) and
    ``magnetic_divergence`` its div B.

    ``collisionless``: the dark-matter particles of a run with a live halo, or None.
    """

    position: jax.Array
    velocity: jax.Array
    mass: jax.Array
    smoothing_length: jax.Array
    density: jax.Array
    omega: jax.Array
    internal_energy: jax.Array
    viscosity_alpha: jax.Array
    acceleration: jax.Array
    energy_rate: jax.Array
    alpha_rate: jax.Array
    signal_speed: jax.Array
    magnetic: jax.Array
    magnetic_rate: jax.Array
    cleaning: jax.Array
    cleaning_rate: jax.Array
    magnetic_field: jax.Array
    magnetic_divergence: jax.Array
    particle_id: jax.Array
    time: jax.Array
    step: jax.Array
    dt: jax.Array
    collisionless: Collisionless | None = None

    @property
    def n_particles(self) -> int:
        return self.position.shape[0]

    def all_particles(self, *names: str) -> tuple[jax.Array, ...]:
        """The fields ``names`` (shared by gas and collisionless particles: position,
        velocity, mass, acceleration) of all particles, the gas first."""
        if self.collisionless is None:
            return tuple(getattr(self, name) for name in names)
        return tuple(
            jnp.concatenate([getattr(self, name), getattr(self.collisionless, name)])
            for name in names
        )

    def replace(self, **changes) -> State:
        return dataclasses.replace(self, **changes)


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class Params:
    """Physical parameters: arrays, never static, so they can be vmapped and differentiated.

    gamma: adiabatic index. alpha: artificial viscosity (the maximum when the switch is
    on). alpha_min: floor of the switch. beta: quadratic viscosity coefficient.
    alpha_u: artificial conductivity. switch_decay: sigma of the decay time
    tau = h / (sigma c). c_courant, c_force: timestep factors. sound_speed: isothermal
    sound speed. MHD: eta, the explicit magnetic diffusivity (vector potential, paper
    Eq. 11); cleaning_speed and cleaning_damping, the multipliers of c_h (in units of the
    fast speed) and of the damping rate c_h / h in the gauge / cleaning equations;
    divb_correction, the weight of the -B div B force term (paper Eq. 9); alpha_b, the
    artificial resistivity coefficient (its maximum with the switch; used only by a
    scheme with ``resistivity`` on). flow_speed: the amplitude U0 of a prescribed flow
    (kinematic problems, ``Config.prescribed_velocity``), a parameter so runs can be
    differentiated and batched in it.
    """

    gamma: jax.Array = 5.0 / 3.0
    alpha: jax.Array = 1.0
    alpha_min: jax.Array = 0.1
    beta: jax.Array = 2.0
    alpha_u: jax.Array = 1.0
    switch_decay: jax.Array = 0.1
    c_courant: jax.Array = 0.3
    c_force: jax.Array = 0.25
    sound_speed: jax.Array = 1.0
    eta: jax.Array = 0.0
    cleaning_speed: jax.Array = 1.0
    cleaning_damping: jax.Array = 1.0
    divb_correction: jax.Array = 1.0
    alpha_b: jax.Array = 1.0
    flow_speed: jax.Array = 1.0

    def replace(self, **changes) -> Params:
        return dataclasses.replace(self, **changes)

    def astype(self, dtype) -> Params:
        """All parameters as arrays of ``dtype``."""
        return jax.tree_util.tree_map(lambda v: jnp.asarray(v, dtype=dtype), self)

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in dataclasses.fields(cls)]


EOS_KINDS = ("adiabatic", "isothermal")
TIMESTEP_DESIGNS = ("compacted", "masked")


@dataclass(frozen=True)
class Config:
    """Static, hashable configuration: changing it recompiles the step.

    external_acceleration: optional ``g(position, time, params) -> (N, 3)``.
    self_gravity: optional solver ``(position, mass) -> (acceleration, potential)``
      (:mod:`jaxspmhd.gravity.solvers`), a hashable object; its acceleration is added
      to every particle's.
    prescribed_velocity: optional ``v(position, time, params) -> (N, 3)`` (kinematic
      mode: velocities are imposed, hydrodynamic accelerations are not applied).
    fixed_particles: kinematic mode with the particles at rest (an Eulerian frame): the
      prescribed velocity enters the induction equation only, which then carries the
      advection term -(v . grad) of the evolved field (each scheme's
      ``induction_term``); without it the particles move with the prescribed flow.
    neighbour_search: ``"cells"`` (numba cell list) or ``"tree"`` (cKDTree, for strongly
      clustered particles).
    newton_iterations, reevaluate_density: the h solve (see ``sph.solve_density``:
      iterations + 1 density loops, or iterations loops without the re-evaluation).
    hydro_forces, lorentz_force: switch the pressure/viscous and the magnetic forces
      (``lorentz_force=False`` with hydro on evolves the field passively in the flow).
    timestep_levels: 0 for one global step; L > 0 for power-of-two block timesteps
      over 2^L substeps of dt_min / 2 (steps from dt_min / 2 to 2^(L-1) dt_min;
      :mod:`jaxspmhd.integration.blocks`).
    timestep_design: how a block substep computes its active particles:
      ``"compacted"`` (their rows gathered into the smallest of a few padded
      capacities) or ``"masked"`` (every particle computed, the inactive ones'
      results discarded).
    """

    box: Box = Box()
    kernel: Kernel = CubicSpline()
    h_fact: float = 1.2
    eos: str = "adiabatic"
    newton_iterations: int = 2
    reevaluate_density: bool = True
    viscosity_switch: bool = False
    conductivity: bool = True
    hydro_forces: bool = True
    lorentz_force: bool = True
    external_acceleration: Callable | None = field(default=None, compare=True)
    self_gravity: Callable | None = field(default=None, compare=True)
    prescribed_velocity: Callable | None = field(default=None, compare=True)
    fixed_particles: bool = False
    batch_size: int = 2048
    skin: float = 0.2
    neighbour_search: str = "cells"
    timestep_levels: int = 0
    timestep_design: str = "compacted"

    def __post_init__(self):
        if self.eos not in EOS_KINDS:
            raise ValueError(f"unknown eos {self.eos!r}; valid: {list(EOS_KINDS)}")
        if self.h_fact <= 0:
            raise ValueError(f"h_fact must be > 0, got {self.h_fact}")
        if self.newton_iterations < 0:
            raise ValueError("newton_iterations must be >= 0")
        if self.skin <= 0:
            raise ValueError(f"skin must be > 0, got {self.skin}")
        if self.fixed_particles and self.prescribed_velocity is None:
            raise ValueError("fixed_particles needs a prescribed_velocity (kinematic mode)")
        if self.neighbour_search not in ("cells", "tree"):
            raise ValueError(
                f"unknown neighbour_search {self.neighbour_search!r}; valid: cells, tree"
            )

        if not 0 <= self.timestep_levels <= 12:
            raise ValueError(
                f"timestep_levels must be in 0..12, got {self.timestep_levels}"
            )
        if self.timestep_design not in TIMESTEP_DESIGNS:
            raise ValueError(
                f"unknown timestep_design {self.timestep_design!r}; valid: "
                + ", ".join(TIMESTEP_DESIGNS)
            )
        if self.timestep_levels and self.prescribed_velocity is not None:
            raise ValueError(
                "timestep_levels > 0 needs dynamic particles (a kinematic run has one "
                "global step)"
            )

    def replace(self, **changes) -> Config:
        return dataclasses.replace(self, **changes)
