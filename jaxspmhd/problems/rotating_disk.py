"""Differentially rotating disk (paper Sect. 3.1, Fig. 1): a toroidal field in a purely
azimuthal flow, whose exact solution is stationary.

Brandt rotation V_phi(r) = r Omega0 / sqrt(1 + r^2 / r0^2) with Omega0 = 180 and r0 = 2
(kpc and Gyr: lengths in kpc, times in Gyr), kinematic: the velocity is prescribed, no
pressure or Lorentz force acts (the static potential of the paper only balances the
rotation, so in kinematic mode it has nothing left to do), and c_s only sets the
timestep. The particles move on their circles exactly (each step rotates them by
Omega(r) dt: :meth:`BrandtRotation.drift`); the midpoint rule would let them spiral
outwards by (Omega dt)^4 / 8 of the radius per step. The flow amplitude is the parameter
``flow_speed`` = Omega0 r0 (the asymptotic rotation speed, 360), so runs can be
differentiated and batched in it.

Disk of radius 5 and height 4 (``height``), periodic in z, open in x and y. Particles
sit on rings equidistant in radius, height and polar angle (``spacing``; a ring at
radius r holds round(2 pi r / spacing) particles) with a random phase per ring and
layer, their masses giving density 1 (``spacing=0.11`` gives 229,032 particles, near
the paper's 220,949; the default 0.25 gives 20,112).

Field (``seed=toroidal``, the paper's): A_z = 0 (r < 1), -b0 (r - 1) (1 < r < 2), -b0
(r > 2), so B_phi = b0 = 0.1 on the ring 1 < r < 2: parallel to the flow, v x B = 0, the
exact solution is B(t) = B(0). ``seed=wound`` adds a radial component,
A_z += b1 s(r) sin(phi) with s = sin^2(pi (r - 1) / 3) on 1 < r < 4: in this flow A_z is
carried with the particles, A_z(r, phi, t) = A_z(r, phi - Omega(r) t, 0), so B_r =
(1/r) d A_z / d phi keeps its size and B_phi = -d A_z / dr winds up linearly in time,
B_phi = b0 - b1 s' sin(psi) + b1 s Omega'(r) t cos(psi), psi = phi - Omega(r) t
(:func:`exact_field`). Extra diagnostics: the mass-weighted means of |B_r|, |B_phi|,
|B_z| and the rms error of B against the exact solution at the particles.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from jaxspmhd.core.box import Box
from jaxspmhd.core.options import option
from jaxspmhd.problems.base import (
    KINEMATIC_DEFAULTS,
    Problem,
    Setup,
    make_config,
    make_setup,
    make_state,
    t_end_option,
)

R0 = 2.0
OMEGA0 = 180.0
RADIUS, HEIGHT = 5.0, 4.0
RING = (1.0, 2.0)
WOUND = (1.0, 4.0)  # support of the radial seed, resolved by 12 rings at the default


@dataclass(frozen=True)
class BrandtRotation:
    """V = Omega(r) (-y, x, 0), Omega(r) = Omega0 / sqrt(1 + r^2 / r0^2) with
    Omega0 = ``params.flow_speed`` / r0 (hashable: part of the static configuration)."""

    r0: float = R0

    def angular_velocity(self, position, params):
        r2 = position[:, 0] ** 2 + position[:, 1] ** 2
        return params.flow_speed / self.r0 / jnp.sqrt(1.0 + r2 / self.r0**2)

    def __call__(self, position, time, params):
        omega = self.angular_velocity(position, params)
        zero = jnp.zeros_like(omega)
        return omega[:, None] * jnp.stack([-position[:, 1], position[:, 0], zero], axis=-1)

    def drift(self, position, time, dt, params):
        """Positions after ``dt``: each particle rotated by Omega(r) dt about the z axis
        (its radius and height unchanged)."""
        angle = self.angular_velocity(position, params) * dt
        c, s = jnp.cos(angle), jnp.sin(angle)
        x, y = position[:, 0], position[:, 1]
        return jnp.stack([c * x - s * y, s * x + c * y, position[:, 2]], axis=-1)


def angular_velocity(r, omega0: float = OMEGA0, r0: float = R0):
    """Omega(r) and d Omega / dr of the Brandt rotation (numpy)."""
    q = 1.0 + (r / r0) ** 2
    omega = omega0 / np.sqrt(q)
    return omega, -omega0 * r / r0**2 * q**-1.5


def _seed_profile(r):
    """s(r) = sin^2(pi (r - 1) / 3) on 1 < r < 4 and its derivative, zero outside."""
    width = WOUND[1] - WOUND[0]
    inside = (r > WOUND[0]) & (r < WOUND[1])
    phase = np.pi * (r - WOUND[0]) / width
    return (
        np.where(inside, np.sin(phase) ** 2, 0.0),
        np.where(inside, np.pi / width * np.sin(2.0 * phase), 0.0),
    )


def ring_potential(position, b0: float, inner: float = RING[0], outer: float = RING[1]):
    """A = A_z z_hat with A_z = -b0 clip(R - inner, 0, outer - inner) (numpy, (N, 3)):
    the toroidal ring B_phi = b0 on inner < R < outer (the paper's Sect. 3.1 seed)."""
    a = np.zeros_like(position, dtype=np.float64)
    r = np.hypot(position[:, 0], position[:, 1])
    a[:, 2] = -b0 * np.clip(r - inner, 0.0, outer - inner)
    return a


def ring_field(position, b0: float, inner: float = RING[0], outer: float = RING[1]):
    """B = curl of :func:`ring_potential`: B_phi = b0 on inner < R < outer (N, 3)."""
    x, y = position[:, 0], position[:, 1]
    r = np.hypot(x, y)
    b_phi = np.where((r > inner) & (r < outer), b0, 0.0)
    return _cartesian(x, y, r, np.zeros_like(r), b_phi)


def exact_potential(position, t: float, b0: float, b1: float, omega0: float = OMEGA0):
    """A_z of the exact solution at (N, 3) ``position`` and time ``t`` (numpy, (N, 3))."""
    x, y = position[:, 0], position[:, 1]
    r = np.hypot(x, y)
    a = ring_potential(position, b0)
    if b1:
        omega, _ = angular_velocity(r, omega0)
        s, _ = _seed_profile(r)
        a[:, 2] += b1 * s * np.sin(np.arctan2(y, x) - omega * t)
    return a


def exact_field(position, t: float, b0: float, b1: float, omega0: float = OMEGA0):
    """B of the exact solution at (N, 3) ``position`` and time ``t`` (numpy, (N, 3)):
    B_r = b1 s cos(psi) / r, B_phi = b0 [1 < r < 2] - b1 s' sin(psi) + b1 s Omega' t
    cos(psi), psi = phi - Omega(r) t, B_z = 0."""
    x, y = position[:, 0], position[:, 1]
    r = np.hypot(x, y)
    b_r = np.zeros_like(r)
    b_phi = np.where((r > RING[0]) & (r < RING[1]), b0, 0.0)
    if b1:
        omega, d_omega = angular_velocity(r, omega0)
        s, ds = _seed_profile(r)
        psi = np.arctan2(y, x) - omega * t
        b_r = b1 * s * np.cos(psi) / np.where(r > 0, r, 1.0)
        b_phi = b_phi - b1 * ds * np.sin(psi) + b1 * s * d_omega * t * np.cos(psi)
    return _cartesian(x, y, r, b_r, b_phi)


def _cartesian(x, y, r, b_r, b_phi):
    safe = np.where(r > 0, r, 1.0)
    cos, sin = x / safe, y / safe
    return np.stack([b_r * cos - b_phi * sin, b_r * sin + b_phi * cos, 0.0 * r], axis=-1)


def cylindrical_components(position, field):
    """(B_r, B_phi, B_z) of (N, 3) ``field`` at (N, 3) ``position`` (numpy)."""
    x, y = position[:, 0], position[:, 1]
    r = np.hypot(x, y)
    safe = np.where(r > 0, r, 1.0)
    cos, sin = x / safe, y / safe
    b_r = field[:, 0] * cos + field[:, 1] * sin
    b_phi = -field[:, 0] * sin + field[:, 1] * cos
    return b_r, b_phi, field[:, 2]


def ring_lattice(
    spacing: float, seed: int, height: float = HEIGHT
) -> tuple[np.ndarray, np.ndarray]:
    """Positions and masses (density 1) of rings of ``spacing`` in radius, height and
    arc length, a random phase per ring and layer."""
    rng = np.random.default_rng(seed)
    rings = max(1, int(round(RADIUS / spacing)))
    layers = max(1, int(round(height / spacing)))
    dr, dz = RADIUS / rings, height / layers
    positions, masses = [], []
    for k in range(layers):
        z = -0.5 * height + (k + 0.5) * dz
        for i in range(rings):
            r = (i + 0.5) * dr
            count = max(1, int(round(2.0 * np.pi * r / dr)))
            phi = rng.uniform(0.0, 2.0 * np.pi) + 2.0 * np.pi * np.arange(count) / count
            ring = [r * np.cos(phi), r * np.sin(phi), np.full(count, z)]
            positions.append(np.stack(ring, axis=1))
            masses.append(np.full(count, 2.0 * np.pi * r * dr * dz / count))
    return np.concatenate(positions), np.concatenate(masses)


@dataclass(frozen=True)
class RotatingDiskOptions:
    """Options of the differentially rotating disk."""

    spacing: float = option(
        float, 0.25, "ring spacing in radius, height and arc (kpc)", low=0.05, high=1.0
    )
    seed: str = option(
        str,
        "toroidal",
        "toroidal: the paper's ring (stationary); wound: plus a radial component",
        choices=("toroidal", "wound"),
    )
    height: float = option(
        float,
        HEIGHT,
        "disk height, periodic (kpc; the field is uniform in z)",
        low=0.0,
        low_open=True,
    )
    b0: float = option(float, 0.1, "toroidal field on the ring 1 < r < 2", low=0.0)
    b1: float = option(float, 0.02, "radial seed amplitude of seed=wound", low=0.0)
    random_seed: int = option(int, 0, "random-number seed of the ring phases", low=0)
    t_end: float = t_end_option(1.0)


SHARED_DEFAULTS = {
    **KINEMATIC_DEFAULTS,
    "sound_speed": 10.0,
    "eta": 0.0,
    "flow_speed": OMEGA0 * R0,
    "n_outputs": 20,
    # The vector potential without the gauge cleaning of Eq. 6: A = A_z(x, y) z_hat in
    # a flow with v_z = 0 keeps div A = 0 and dA/dt = 0 exactly (Eq. 5 in either form),
    # so there is no gauge error to clean; the cleaning acts on the SPH estimate of
    # div A on the random-phase layers instead, and the in-plane A it makes grows
    # (docs/validation.md). With cleaning, the Galilean-invariant form lasts longer.
    "gauge_cleaning": False,
    "galilean": True,
}


def field_diagnostics(b0: float, b1: float, omega0: float = OMEGA0):
    """The extra diagnostics: mass-weighted means of |B_r|, |B_phi|, |B_z| and the rms
    over particles of |B - B_exact| (exact solution at the particle, normalised by b0)."""

    def diagnostics(state) -> dict[str, float]:
        x = np.asarray(state.position, dtype=np.float64)
        b = np.asarray(state.magnetic_field, dtype=np.float64)
        m = np.asarray(state.mass, dtype=np.float64)
        components = cylindrical_components(x, b)
        exact = exact_field(x, float(state.time), b0, b1, omega0)
        error = np.sqrt(np.mean(np.sum((b - exact) ** 2, axis=1))) / (b0 or 1.0)
        names = ("mean_B_r", "mean_B_phi", "mean_B_z")
        row = {
            k: float(np.sum(m * np.abs(c)) / np.sum(m))
            for k, c in zip(names, components, strict=True)
        }
        row["B_error_rms"] = float(error)
        return row

    return diagnostics


def build(options) -> Setup:
    spacing = float(options["spacing"])
    height = float(options["height"])
    x, mass = ring_lattice(spacing, int(options["random_seed"]), height)
    margin = RADIUS + 2.0 * spacing
    box = Box(
        lower=(-margin, -margin, -0.5 * height),
        size=(2.0 * margin, 2.0 * margin, height),
        periodic=(False, False, True),
    )
    flow = BrandtRotation()
    config = make_config(
        options,
        box=box,
        eos="isothermal",
        hydro_forces=False,
        lorentz_force=False,
        prescribed_velocity=flow,
    )
    c_s = float(options["sound_speed"])
    state = make_state(
        x,
        np.zeros_like(x),
        mass,
        np.full(len(x), c_s**2),
        np.full(len(x), config.h_fact * spacing),
        dtype=options["dtype"],
        alpha=float(options["alpha"]),
    )
    b0 = float(options["b0"])
    b1 = float(options["b1"]) if options["seed"] == "wound" else 0.0
    omega0 = float(options["flow_speed"]) / R0
    return make_setup(
        state,
        config,
        options,
        vector_potential=lambda p: exact_potential(p, 0.0, b0, b1, omega0),
        magnetic_field=lambda p: exact_field(p, 0.0, b0, b1, omega0),
        extra_diagnostics=field_diagnostics(b0, b1, omega0),
    )


PROBLEM = Problem(
    "rotating-disk",
    "kinematic differentially rotating disk with a toroidal field (paper Sect. 3.1)",
    RotatingDiskOptions,
    build,
    SHARED_DEFAULTS,
)
