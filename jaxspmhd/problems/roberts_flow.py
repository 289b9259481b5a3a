"""Kinematic dynamo in the Roberts flow (paper Sect. 3.2): a periodic unit cube,
k = 2 pi, V = U0 [-sin(ky) cos(kx), sin(kx) cos(ky), cos(ky) cos(kx) / sqrt(2)]
(paper Eq. 13), U0 = 16 pi, eta = 0.04 (Rm = U0 / (k eta) = 200), isothermal gas with
c_s = 55 on a cubic lattice (the paper uses 50^3; the default 16^3 runs in minutes).

Kinematic: the velocity is V at the particle, and neither pressure nor the Lorentz
force acts (``hydro_forces`` and ``lorentz_force`` off); c_s only sets the timestep
(C h / (c_s + ...)). U0 is the parameter ``flow_speed``, so a run can be differentiated
and batched in it. ``planar=true`` sets V_z = 0.

How the particles move (``particles``): by default they stay on the lattice
(``fixed``: ``Config.fixed_particles``) and the induction equation takes its Eulerian
form, the advection -(v . grad) of the evolved field added (for the vector potential,
dA/dt = v x curl A + eta lap A - grad phi). With ``flow`` they move along V (the
midpoint rule each step), the paper's Lagrangian set-up. That choice is not the
default because the flow's stagnation points strain the lattice at about U0 k = 316 per
unit time: after t = 0.02 the summed densities span 0.5 to 2.5 of the mean (16^3), and
on such a set the SPH curl's zeroth-order error drives a particle-scale growth of the
field at a rate of order U0 / h, in the planar flow too (docs/validation.md). Nothing
(no pressure, no regularisation) restores the arrangement in kinematic mode.

With ``particles=flow`` the field is seeded after ``relax_time`` of advection of the
lattice (integrated on the host with RK4 along V; the paper seeds "after a small
relaxation time"); with ``fixed`` there is nothing to relax. The paper's
printed seed A = (0, sin(2ky) cos(2kz), sin(2kz) cos(2ky)) / (2k) is a gradient (zero
curl) and seeds nothing; the default is the sign-corrected
A = (0, sin(2ky) cos(2kz), -sin(2kz) cos(2ky)) / (2k), i.e. B = (2 sin 2ky sin 2kz, 0, 0)
(times ``b0``). That seed is even under the flow's half-turn about the z-axis and
every dynamo mode is odd, so on the lattice (which keeps both k_z and the half-turn)
it cannot excite the dynamo: its exact energy rises 4.4-fold and then grows at about
1.5. ``seed=dynamo`` is the rotation-odd B = (2 cos(2ky) sin(6 pi z), 0, 0), which
projects onto the box's fastest mode (k_z = 6 pi, E_B rate 53.4); ``seed=random`` draws
a small random field of the modes |k_i| <= 4 pi. Reference, for each seed:
:func:`jaxspmhd.reference.roberts.seeded_energy`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from jaxspmhd.core.box import Box
from jaxspmhd.core.options import option
from jaxspmhd.problems.base import (
    KINEMATIC_DEFAULTS,
    Problem,
    Setup,
    cubic_lattice,
    make_config,
    make_setup,
    make_state,
    periodic_resolution_option,
    t_end_option,
)
from jaxspmhd.reference.roberts import SEEDS

K = 2.0 * np.pi
U0 = 16.0 * np.pi


@dataclass(frozen=True)
class RobertsFlow:
    """The prescribed velocity ``v(position, time, params)`` (hashable, so it is part of
    the static configuration), amplitude ``params.flow_speed``."""

    planar: bool = False
    k: float = K

    def __call__(self, position, time, params):
        x, y = position[:, 0], position[:, 1]
        kx, ky = self.k * x, self.k * y
        # math.sqrt, a Python float: a numpy scalar would make a float32 run's velocity
        # float64 once x64 is enabled.
        vz = (
            jnp.zeros_like(x) if self.planar else jnp.cos(kx) * jnp.cos(ky) / math.sqrt(2.0)
        )
        v = jnp.stack([-jnp.sin(ky) * jnp.cos(kx), jnp.sin(kx) * jnp.cos(ky), vz], axis=-1)
        return params.flow_speed * v


@dataclass(frozen=True)
class RobertsFlowOptions:
    """Options of the kinematic Roberts-flow dynamo."""

    n: int = periodic_resolution_option(16)
    particles: str = option(
        str,
        "fixed",
        "fixed: particles at rest, Eulerian induction; flow: particles move along V",
        choices=("fixed", "flow"),
    )
    planar: bool = option(bool, False, "planar flow, V_z = 0 (no dynamo)")
    seed: str = option(
        str,
        "sine",
        "seed field: sine (corrected paper seed, rotation-even), dynamo (rotation-odd "
        "k_z = 6 pi, the box's fastest mode) or random",
        choices=("sine", "dynamo", "random"),
    )
    b0: float = option(float, 1.0, "seed field amplitude", low=0.0, low_open=True)
    random_seed: int = option(int, 0, "random-number seed of seed=random", low=0)
    relax_time: float = option(float, 0.01, "advection before the field is seeded", low=0.0)
    t_end: float = t_end_option(0.25)


SHARED_DEFAULTS = {
    **KINEMATIC_DEFAULTS,
    "sound_speed": 55.0,
    "eta": 0.04,
    "flow_speed": U0,
}


def advect(position, flow, u0: float, duration: float, steps: int = 200):
    """Positions after ``duration`` along the steady flow (numpy RK4), wrapped."""
    x = np.asarray(position, dtype=np.float64).copy()
    if duration <= 0:
        return x
    dt = duration / steps

    class _P:
        flow_speed = u0

    def v(p):
        return np.asarray(flow(jnp.asarray(p), 0.0, _P))

    for _ in range(steps):
        k1 = v(x)
        k2 = v(x + 0.5 * dt * k1)
        k3 = v(x + 0.5 * dt * k2)
        k4 = v(x + dt * k3)
        x = x + dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0
    return np.mod(x, 1.0)


def mode_vector_potential(b0: float, seed: str):
    """The seed B = (2 b0 g(2ky) sin(m k z), 0, 0), g = sin ("sine", even under the
    flow's half-turn) or cos ("dynamo", odd): the (p, q) = (0, +-2) modes at
    k_z = m k, even class, m that of :data:`jaxspmhd.reference.roberts.SEEDS` (2 for
    "sine", 3 for "dynamo"). A is in the Coulomb gauge,
    A = (0, a g(2ky) cos(mkz), -(2a/m) g'(2ky) sin(mkz)), a = 2 b0 m / (k (4 + m^2)),
    so that div A = 0 and curl A = B (for "sine", m = 2: the sign-corrected paper seed)."""
    m = SEEDS[seed][0]
    g, dg = (np.sin, np.cos) if seed == "sine" else (np.cos, lambda u: -np.sin(u))
    a = 2.0 * b0 * m / (K * (4.0 + m * m))

    def potential(x):
        y, z = 2 * K * x[:, 1], m * K * x[:, 2]
        out = np.zeros_like(x)
        out[:, 1] = a * g(y) * np.cos(z)
        out[:, 2] = -(2.0 * a / m) * dg(y) * np.sin(z)
        return out

    def field(x):
        out = np.zeros_like(x)
        out[:, 0] = 2.0 * b0 * g(2 * K * x[:, 1]) * np.sin(m * K * x[:, 2])
        return out

    return potential, field


def random_vector_potential(b0: float, seed: int, max_mode: int = 2):
    """A = sum over wave vectors 2 pi (i, j, l), |i|, |j|, |l| <= max_mode, of random
    amplitudes c cos(k . x) + s sin(k . x), scaled so that rms |B| is about b0."""
    rng = np.random.default_rng(seed)
    r = np.arange(-max_mode, max_mode + 1)
    waves = np.array([(i, j, l) for i in r for j in r for l in r if (i, j, l) != (0, 0, 0)])
    waves = 2 * np.pi * waves.astype(np.float64)
    cos_amp = rng.normal(size=(len(waves), 3))
    sin_amp = rng.normal(size=(len(waves), 3))
    norm = np.linalg.norm(waves, axis=1)
    scale = b0 / np.sqrt(len(waves)) / norm

    def potential(x):
        phase = x @ waves.T
        return (np.cos(phase) * scale) @ cos_amp + (np.sin(phase) * scale) @ sin_amp

    def field(x):
        phase = x @ waves.T
        # curl of c cos(k.x) + s sin(k.x): k x (c (-sin) + s cos)
        out = np.zeros_like(x)
        for i, wave in enumerate(waves):
            coeff = (
                -np.sin(phase[:, i])[:, None] * cos_amp[i]
                + np.cos(phase[:, i])[:, None] * sin_amp[i]
            )
            out += scale[i] * np.cross(wave, coeff)
        return out

    return potential, field


def build(options) -> Setup:
    n = int(options["n"])
    spacing = 1.0 / n
    flow = RobertsFlow(planar=bool(options["planar"]))
    x = cubic_lattice((n, n, n), spacing, (0.0, 0.0, 0.0))
    fixed = options["particles"] == "fixed"
    if not fixed:
        x = advect(x, flow, float(options["flow_speed"]), float(options["relax_time"]))
    config = make_config(
        options,
        box=Box(),
        eos="isothermal",
        hydro_forces=False,
        lorentz_force=False,
        prescribed_velocity=flow,
        fixed_particles=fixed,
    )
    c_s = float(options["sound_speed"])
    state = make_state(
        x,
        np.zeros_like(x),
        np.full(len(x), spacing**3),
        np.full(len(x), c_s**2),
        np.full(len(x), config.h_fact * spacing),
        dtype=options["dtype"],
        alpha=float(options["alpha"]),
    )
    b0 = float(options["b0"])
    if options["seed"] == "random":
        potential, field = random_vector_potential(b0, int(options["random_seed"]))
    else:
        potential, field = mode_vector_potential(b0, options["seed"])
    return make_setup(
        state, config, options, vector_potential=potential, magnetic_field=field
    )


PROBLEM = Problem(
    "roberts-flow",
    "kinematic Roberts-flow dynamo (paper Sect. 3.2), Rm = 200, t_end = 0.25",
    RobertsFlowOptions,
    build,
    SHARED_DEFAULTS,
)
