"""A small isolated disk galaxy in a dark-matter halo (paper Sect. 4.1, reduced). The
halo is an analytic Hernquist potential (``halo=static``, the cheap default) or
``n_dark`` collisionless particles sampled from its equilibrium distribution function
(``halo=live``, ``PartType1`` in the snapshots). Self-gravity (``gravity``) is the
direct sum, or the Barnes-Hut tree from 10^4 particles on (``auto``).

Units are GALACTIC (kpc, Msun, Gyr; B in code units with mu0 = 1, written to the
snapshots' /Units so readers give Gauss). Total mass 2.4e11 Msun: a Hernquist halo of
2.2e11 Msun and scale 15 kpc, and a gas disk of 2e10 Msun, exponential in radius
(scale 5 kpc) out to r0 = 20 kpc, Gaussian in height (0.4 kpc), ``n`` equal-mass
particles sampled at random (seeded), self-gravitating (softening ``softening``). A
low-density medium at rest (``igm_density``, the same particle mass) fills a 64 kpc
cube around the disk, so the disk has no free boundary. Isothermal gas, c_s = 30 km/s
(so the disk is Toomre-stable). The halo's static potential is softened with the
same ``softening`` (a core, not a cusp). The disk rotates with v_phi = sqrt(R |g_R|)
from the gravity of the halo and the gas at the particles themselves (the pressure
support, (c_s / v_phi)^2 of it or about 4%, is left to the relaxation). The field is
the paper's ring, B_phi = b0 = 1e-12 G for ``ring_inner`` < R < ``ring_outer``
through A_z as in the rotating disk (Sect. 3.1), with the paper's eta = 6e24 cm^2/s
and the artificial resistivity on in both schemes;
``seed=uniform-x`` seeds B_x = b0 everywhere instead (A_z = b0 y; the box is open, so A
needs no periodic part).
As in the paper, the galaxy first relaxes without a field (``relax``, default 0.2 Gyr:
hydrodynamics and gravity, a run of its own before the set-up is returned); the ring
is then seeded on the relaxed particles and the clock restarts at t = 0. ``relax=0``
seeds the sampled disk directly. Extra diagnostics:
the mass-weighted means of |B_r|, |B_phi|, |B_z| and |B| of the disk gas (R < r0,
|z| < 2 kpc) in units of b0, and the gravitational energy E_grav of all particles
(in the static halo and their own; E_tot leaves it out, and the isothermal gas does
not conserve energy anyway). E_kin and the momenta include the dark matter.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from jaxspmhd.core.box import Box
from jaxspmhd.core.options import option
from jaxspmhd.core.state import Collisionless
from jaxspmhd.core.units import GALACTIC, KM_S_CM_S
from jaxspmhd.gravity import DirectGravity, HernquistHalo, TreeGravity
from jaxspmhd.problems.base import (
    Problem,
    Setup,
    make_config,
    make_setup,
    make_state,
    t_end_option,
)
from jaxspmhd.problems.halo import hernquist_halo
from jaxspmhd.problems.rotating_disk import (
    cylindrical_components,
    ring_field,
    ring_potential,
)
from jaxspmhd.run.driver import run as run_setup

G = GALACTIC.gravitational_constant
HALO_MASS, HALO_SCALE = 2.2e11, 15.0
DISK_MASS, DISK_SCALE, DISK_RADIUS, DISK_HEIGHT = 2.0e10, 5.0, 20.0, 0.4
DISK_HALF_THICKNESS = 2.0  # the disk diagnostics' and profiles' |z| < 2 kpc
BOX_HALF = 32.0
B_RING_GAUSS = 1e-12
ETA_CM2_S = 6e24


@dataclass(frozen=True)
class GalaxyOptions:
    """Options of the isolated galaxy (lengths in kpc, times in Gyr)."""

    n: int = option(int, 4000, "gas particles in the disk", low=100)
    softening: float = option(
        float, 0.5, "gravitational softening (kpc)", low=0.0, low_open=True
    )
    igm_density: float = option(
        float, 2e4, "density of the surrounding medium (Msun/kpc^3)", low=0.0
    )
    ring_inner: float = option(float, 4.0, "inner radius of the B_phi ring (kpc)", low=0.0)
    ring_outer: float = option(float, 12.0, "outer radius of the B_phi ring (kpc)", low=0.0)
    seed: str = option(
        str,
        "ring",
        "the seed field: the B_phi ring, or B_x uniform everywhere (both 1e-12 G)",
        choices=("ring", "uniform-x"),
    )
    lorentz: bool = option(bool, True, "the Lorentz force (false: kinematic field)")
    random_seed: int = option(int, 0, "seed of the particle sampling", low=0)
    relax: float = option(
        float, 0.2, "relaxation without a field before the seed (Gyr)", low=0.0
    )
    halo: str = option(
        str,
        "static",
        "dark matter: an analytic potential or collisionless particles",
        choices=("static", "live"),
    )
    n_dark: int = option(int, 34000, "dark-matter particles of a live halo", low=100)
    gravity: str = option(
        str,
        "auto",
        "self-gravity solver (auto: the tree from 10^4 particles on)",
        choices=("auto", "direct", "tree"),
    )
    viscosity_switch: bool = option(
        bool, True, "time-dependent viscosity switch (Morris & Monaghan 1997)"
    )
    t_end: float = t_end_option(1.0)


SHARED_DEFAULTS = {
    "scheme": "vector-potential",
    "kernel": "cubic",
    "alpha": 1.0,
    "alpha_u": 0.0,
    # 30 km/s: Toomre's Q of the gas disk is at least 1.75 (at R = 3.5 kpc); at 10 km/s
    # it is 0.58 there and the disk fragments into clumps (docs/validation.md).
    "sound_speed": 30.0 * KM_S_CM_S / GALACTIC.velocity_cm_s,
    "eta": GALACTIC.diffusivity_to_code(ETA_CM2_S),
    "n_outputs": 20,
    # As in the rotating disk: without the gauge cleaning of Eq. 6 and in the Galilean
    # form. With cleaning, the kinematic field grows 1.3e6-fold by t = 0.1 Gyr at
    # n = 1000; without it, 2.7-fold (docs/validation.md, "Isolated galaxy").
    "gauge_cleaning": False,
    "galilean": True,
    # The artificial resistivity (shear signal speed) in both schemes, as the paper
    # uses "the same switches and the magnetic signal velocity" for the vector
    # potential as for direct induction. Without it the vector potential's field grows
    # at the kernel scale (n = 1000, kinematic: 25 times the seed at 0.2 Gyr and 2.7e3
    # at 0.5, against 1.51 and 1.21 with it; docs/validation.md, "Isolated galaxy").
    "resistivity": "on",
}


def disk_particles(n: int, rng):
    """Positions of n disk particles: exponential in R truncated at r0, Gaussian in z."""
    # inverse of the truncated exponential's M(<R) by bisection-free tabulation
    radii = np.linspace(0.0, DISK_RADIUS, 4001)
    cdf = 1 - (1 + radii / DISK_SCALE) * np.exp(-radii / DISK_SCALE)
    r = np.interp(rng.uniform(0, cdf[-1], n), cdf, radii)
    phi = rng.uniform(0, 2 * np.pi, n)
    z = rng.normal(0.0, DISK_HEIGHT, n)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def disk_density(position):
    """The disk's density rho(R, z) = Sigma(R) exp(-z^2 / (2 z0^2)) / (sqrt(2 pi) z0),
    Sigma exponential and truncated at r0 (zero beyond)."""
    r = np.hypot(position[:, 0], position[:, 1])
    sigma = exact_surface_density(r)
    vertical = np.exp(-0.5 * (position[:, 2] / DISK_HEIGHT) ** 2) / (
        np.sqrt(2 * np.pi) * DISK_HEIGHT
    )
    return sigma * vertical


def igm_particles(density: float, particle_mass: float, rng):
    """Particles at rest filling the box outside the disk at ``density`` (equal mass)."""
    count = int(round(density * (2 * BOX_HALF) ** 3 / particle_mass))
    x = rng.uniform(-BOX_HALF, BOX_HALF, (count, 3))
    outside = (np.hypot(x[:, 0], x[:, 1]) > DISK_RADIUS) | (np.abs(x[:, 2]) > 3.0)
    return x[outside]


TREE_FROM = 10_000
"""Particle count from which ``gravity=auto`` takes the tree: at 10^4 one tree
evaluation is already faster than the direct sum (docs/validation.md)."""


def gravity_solver(name: str, softening: float, count: int):
    """The self-gravity solver of option ``gravity`` for ``count`` particles."""
    if name == "tree" or (name == "auto" and count >= TREE_FROM):
        return TreeGravity(softening, G)
    return DirectGravity(softening, G)


def in_cylinder(position, radius: float, half_thickness: float) -> np.ndarray:
    """(N,) bool: the particles with sqrt(x^2 + y^2) < radius and abs(z) <
    half_thickness (the disk's diagnostics: ``DISK_RADIUS``, ``DISK_HALF_THICKNESS``)."""
    x = np.asarray(position, dtype=np.float64)
    return (np.hypot(x[:, 0], x[:, 1]) < radius) & (np.abs(x[:, 2]) < half_thickness)


def disk_diagnostics(b0: float, halo, gravity):
    """The disk's field diagnostics and E_grav: the potential energy of the gas and the
    collisionless particles in the static halo (``halo``, or None with a live one) and
    in their own gravity (sum m Phi / 2)."""

    def diagnostics(state) -> dict[str, float]:
        x = np.asarray(state.position, dtype=np.float64)
        b = np.asarray(state.magnetic_field, dtype=np.float64)
        m = np.asarray(state.mass, dtype=np.float64)
        disk = in_cylinder(x, DISK_RADIUS, DISK_HALF_THICKNESS)
        comps = cylindrical_components(x[disk], b[disk])
        names = ("disk_B_r", "disk_B_phi", "disk_B_z")
        w = m[disk] / np.sum(m[disk])
        row = {
            k: float(np.sum(w * np.abs(c)) / b0) for k, c in zip(names, comps, strict=True)
        }
        row["disk_mean_B"] = float(np.sum(w * np.linalg.norm(b[disk], axis=1)) / b0)
        position, mass = state.all_particles("position", "mass")
        m_all = np.asarray(mass, dtype=np.float64)
        phi = 0.5 * np.asarray(gravity(position, mass)[1], dtype=np.float64)
        if halo is not None:
            phi = phi + np.asarray(halo.potential(position), dtype=np.float64)
        row["E_grav"] = float(np.sum(m_all * phi))
        return row

    return diagnostics


def disk_profiles(position, velocity, mass, edges):
    """The disk gas's radial profiles on the cylindrical-radius bins ``edges`` (kpc):
    surface density Sigma(R) = sum m / (pi (R_out^2 - R_in^2)) of the particles with
    |z| < 2 kpc, and their mass-weighted mean rotation velocity v_phi(R) (NaN in an
    empty bin). Numpy in, numpy out."""
    x, v, m = (np.asarray(a, dtype=np.float64) for a in (position, velocity, mass))
    r = np.hypot(x[:, 0], x[:, 1])
    v_phi = (x[:, 0] * v[:, 1] - x[:, 1] * v[:, 0]) / np.where(r > 0, r, 1.0)
    near = np.abs(x[:, 2]) < DISK_HALF_THICKNESS
    mass_in, _ = np.histogram(r[near], edges, weights=m[near])
    momentum, _ = np.histogram(r[near], edges, weights=(m * v_phi)[near])
    area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        return mass_in / area, np.where(mass_in > 0, momentum / mass_in, np.nan)


def exact_surface_density(radius):
    """The set-up's Sigma(R): exponential, scale 5 kpc, truncated at r0 = 20 kpc."""
    enclosed = 1 - (1 + DISK_RADIUS / DISK_SCALE) * np.exp(-DISK_RADIUS / DISK_SCALE)
    central = DISK_MASS / (2 * np.pi * DISK_SCALE**2 * enclosed)
    return np.where(radius < DISK_RADIUS, central * np.exp(-radius / DISK_SCALE), 0.0)


def circular_speed_squared(radius, disk_mass: float = DISK_MASS):
    """v_c^2(R) in the mid-plane: the Hernquist halo's G M R / (R + a)^2 plus a razor-thin
    exponential disk's (Freeman 1970), 4 pi G Sigma_0 R_d y^2 (I0 K0 - I1 K1)(y),
    y = R / (2 R_d) (the disk's truncation at r0 left out)."""
    from scipy.special import i0, i1, k0, k1

    r = np.asarray(radius, dtype=np.float64)
    sigma0 = exact_surface_density(0.0) * disk_mass / DISK_MASS
    y = r / (2 * DISK_SCALE)
    disk = 4 * np.pi * G * sigma0 * DISK_SCALE * y**2 * (i0(y) * k0(y) - i1(y) * k1(y))
    return G * HALO_MASS * r / (r + HALO_SCALE) ** 2 + disk


def epicyclic_frequency(radius, disk_mass: float = DISK_MASS):
    """kappa = sqrt(R d Omega^2 / dR + 4 Omega^2) of :func:`circular_speed_squared`, the
    derivative by central differences (relative step 1e-4)."""
    r = np.asarray(radius, dtype=np.float64)
    step = 1e-4 * r

    def omega2(x):
        return circular_speed_squared(x, disk_mass) / x**2

    slope = (omega2(r + step) - omega2(r - step)) / (2 * step)
    return np.sqrt(r * slope + 4 * omega2(r))


def toomre_q(radius, sound_speed):
    """Toomre's Q = c_s kappa / (pi G Sigma) of the gas disk (thin-disk form), with the
    set-up's Sigma(R); the disk is stable to axisymmetric collapse where Q > 1."""
    r = np.asarray(radius, dtype=np.float64)
    return sound_speed * epicyclic_frequency(r) / (np.pi * G * exact_surface_density(r))


def relax(setup: Setup) -> Setup:
    """The paper's relaxation: the galaxy evolves ``relax`` Gyr with hydrodynamics and
    gravity and no field; the relaxed particles (positions, velocities, h) become the
    initial state at t = 0, on which the field is then seeded."""
    duration = float(setup.options["relax"])
    if duration <= 0:
        return setup
    relaxing = dataclasses.replace(
        setup, output_times=np.array([duration]), scheme=None, extra_diagnostics=None
    )
    relaxed = run_setup(relaxing, None)
    s = relaxed.state
    zero = jnp.zeros_like(s.time)
    state = setup.state.replace(
        position=s.position,
        velocity=s.velocity,
        smoothing_length=s.smoothing_length,
        density=s.density,
        omega=s.omega,
        viscosity_alpha=s.viscosity_alpha,
        time=zero,
        step=jnp.zeros_like(s.step),
        dt=zero,
        collisionless=s.collisionless,
    )
    return dataclasses.replace(setup, state=state)


def live_halo(options, first_id: int) -> Collisionless:
    """The dark matter as particles: ``n_dark`` from galpy's isotropic Hernquist
    distribution function (:func:`~jaxspmhd.problems.halo.hernquist_halo`), untruncated,
    each of mass HALO_MASS / n_dark, at rest on average about the origin."""
    n_dark = int(options["n_dark"])
    x, v, m = hernquist_halo(
        n_dark, HALO_MASS, HALO_SCALE, G, seed=int(options["random_seed"]) + 1
    )
    dtype = options["dtype"]
    arr = lambda a: jnp.asarray(np.asarray(a, dtype=np.float64), dtype=dtype)  # noqa: E731
    return Collisionless(
        position=arr(x),
        velocity=arr(v),
        mass=arr(m),
        acceleration=jnp.zeros((len(m), 3), dtype=dtype),
        particle_id=jnp.arange(first_id, first_id + len(m), dtype=jnp.int32),
    )


def build(options) -> Setup:
    rng = np.random.default_rng(int(options["random_seed"]))
    n = int(options["n"])
    m = DISK_MASS / n
    disk = disk_particles(n, rng)
    igm = igm_particles(float(options["igm_density"]), m, rng)
    x = np.concatenate([disk, igm])
    mass = np.full(len(x), m)
    # the static halo softened with the particles' softening, as a live one would be
    halo = HernquistHalo(HALO_MASS, HALO_SCALE, G, softening=float(options["softening"]))
    gravity = gravity_solver(
        str(options["gravity"]),
        float(options["softening"]),
        len(x) + (int(options["n_dark"]) if options["halo"] == "live" else 0),
    )
    # The rotation from the smooth halo's field (also with a live halo, whose sampled
    # field is this one's plus Poisson noise) and the gas's own gravity.
    acc = np.asarray(halo(jnp.asarray(x))) + np.asarray(
        gravity(jnp.asarray(x), jnp.asarray(mass))[0]
    )
    r = np.hypot(x[:, 0], x[:, 1])
    g_r = (acc[:, 0] * x[:, 0] + acc[:, 1] * x[:, 1]) / np.where(r > 0, r, 1.0)
    v_phi = np.sqrt(np.maximum(-g_r * r, 0.0))
    on_disk = np.arange(len(x)) < n
    v = np.zeros_like(x)
    safe = np.where(r > 0, r, 1.0)
    v[:, 0] = np.where(on_disk, -v_phi * x[:, 1] / safe, 0.0)
    v[:, 1] = np.where(on_disk, v_phi * x[:, 0] / safe, 0.0)
    margin = 2.0 * BOX_HALF
    box = Box(lower=(-margin,) * 3, size=(2 * margin,) * 3, periodic=(False, False, False))
    live = options["halo"] == "live"
    config = make_config(
        options,
        box=box,
        eos="isothermal",
        external_acceleration=None if live else halo,
        self_gravity=gravity,
        lorentz_force=bool(options["lorentz"]),
        viscosity_switch=bool(options["viscosity_switch"]),
    )
    c_s = float(options["sound_speed"])
    # First guess of h from the set-up's density (the h solve refines it)
    rho = np.maximum(disk_density(x), max(float(options["igm_density"]), 1e-30))
    h0 = config.h_fact * (m / rho) ** (1 / 3)
    state = make_state(
        x,
        v,
        mass,
        np.full(len(x), c_s**2),
        h0,
        dtype=options["dtype"],
        alpha=float(options["alpha"]),
    )
    if live:
        state = state.replace(collisionless=live_halo(options, len(x)))
    b0 = GALACTIC.gauss_to_code(B_RING_GAUSS)
    inner, outer = float(options["ring_inner"]), float(options["ring_outer"])
    if options["seed"] == "uniform-x":
        potential, field = uniform_potential, uniform_field
    else:
        potential = lambda p, b: ring_potential(p, b, inner, outer)  # noqa: E731
        field = lambda p, b: ring_field(p, b, inner, outer)  # noqa: E731
    return make_setup(
        state,
        config,
        options,
        vector_potential=lambda p: potential(p, b0),
        magnetic_field=lambda p: field(p, b0),
        extra_diagnostics=disk_diagnostics(b0, None if live else halo, gravity),
        units=GALACTIC,
    )


def uniform_potential(position, b0: float):
    """A = b0 y z_hat (numpy, (N, 3)), whose curl is the uniform B = b0 x_hat (the
    paper's alternative seed, Sect. 4.1)."""
    a = np.zeros_like(position, dtype=np.float64)
    a[:, 2] = b0 * position[:, 1]
    return a


def uniform_field(position, b0: float):
    """B = b0 x_hat (N, 3), the curl of :func:`uniform_potential`."""
    b = np.zeros_like(position, dtype=np.float64)
    b[:, 0] = b0
    return b


PROBLEM = Problem(
    "galaxy",
    "isolated gas disk in a Hernquist halo, B_phi ring (paper Sect. 4.1, reduced)",
    GalaxyOptions,
    build,
    SHARED_DEFAULTS,
    prepare=relax,
)
