"""The differentially rotating disk (paper Sect. 3.1) against its exact solutions: the
toroidal ring is stationary, a radial seed winds up linearly in time."""

import jax
import jax.numpy as jnp
import numpy as np

import jaxspmhd as jsm
from jaxspmhd.integration.simulate import Capacities
from jaxspmhd.neighbours.lists import build_neighbour_list
from jaxspmhd.problems import rotating_disk
from jaxspmhd.problems.rotating_disk import cylindrical_components, exact_field
from jaxspmhd.sph import operators

TIMES = (0.01, 0.1)  # two rotations at r = 2 after the first output
SMALL = {"spacing": 0.5, "dtype": "float64"}  # 2,512 particles


def test_drift_turns_each_particle_by_omega_dt_on_its_circle():
    flow = rotating_disk.BrandtRotation()
    params = jsm.Params(flow_speed=360.0).astype("float64")
    x = jnp.asarray(np.random.default_rng(1).uniform(-5, 5, size=(100, 3)))
    dt = 1e-3
    moved = np.asarray(flow.drift(x, 0.0, dt, params))
    x = np.asarray(x)
    radius = np.hypot(x[:, 0], x[:, 1])
    np.testing.assert_allclose(np.hypot(moved[:, 0], moved[:, 1]), radius)
    np.testing.assert_array_equal(moved[:, 2], x[:, 2])
    omega, _ = rotating_disk.angular_velocity(radius)
    turned = np.arctan2(moved[:, 1], moved[:, 0]) - np.arctan2(x[:, 1], x[:, 0])
    np.testing.assert_allclose(np.angle(np.exp(1j * turned)), omega * dt, rtol=1e-12)
    # The velocity is the drift's time derivative (central difference, error
    # (Omega dt)^2 / 6 relative).
    v = np.asarray(flow(jnp.asarray(x), 0.0, params))
    ahead, back = (
        np.asarray(flow.drift(jnp.asarray(x), 0.0, s, params)) for s in (1e-6, -1e-6)
    )
    np.testing.assert_allclose((ahead - back) / 2e-6, v, rtol=1e-7, atol=1e-7)


def disk_run(scheme, times=TIMES, **options):
    """B at the particles at ``times`` (the simulate path), and the positions."""
    setup = jsm.build_setup("rotating-disk", scheme=scheme, **{**SMALL, **options})
    capacities = Capacities.for_state(setup.config, setup.state, margin=0.5)
    result = jax.jit(
        lambda s, p: jsm.simulate(
            setup.config,
            setup.scheme,
            s,
            p,
            times,
            capacities=capacities,
            max_steps=200,
            observe=lambda s: (s.position, s.magnetic_field),
        )
    )(setup.state, setup.params)
    assert not bool(result.flags.steps_exhausted)
    assert not bool(result.flags.not_finite)
    positions, fields = (np.asarray(a) for a in result.history["observed"])
    return setup, positions, fields, result.state


def error_against_exact(setup, positions, fields, b1=0.0):
    """rms over particles of |B - B_exact| / b0 at each output time."""
    b0 = float(setup.options["b0"])
    return [
        np.sqrt(np.mean(np.sum((b - exact_field(x, t, b0, b1)) ** 2, axis=1))) / b0
        for t, x, b in zip(TIMES, positions, fields, strict=True)
    ]


def test_vector_potential_keeps_the_toroidal_ring_stationary():
    setup, positions, fields, _ = disk_run("vector-potential")
    first, last = error_against_exact(setup, positions, fields)
    b0 = float(setup.options["b0"])
    b_r = [cylindrical_components(x, b)[0] for x, b in zip(positions, fields, strict=True)]
    b_z = fields[-1][:, 2]
    mean_b = [np.mean(np.linalg.norm(b, axis=1)) for b in fields]
    print(f"error {first:.6f} -> {last:.6f}, mean |B| {mean_b[0]:.6e} -> {mean_b[1]:.6e}")
    b_r_max = [float(np.max(np.abs(b))) / b0 for b in b_r]
    print(f"max |B_r| / b0 {b_r_max[0]:.3e} -> {b_r_max[1]:.3e}")
    # The SPH curl smooths the field's jumps at r = 1 and 2 (an error of 0.134 b0 at this
    # resolution): it must not change while the flow turns the ring twice.
    assert abs(last - first) < 1e-4
    assert abs(mean_b[1] / mean_b[0] - 1.0) < 1e-5
    # B_r is the SPH curl's error on the random-phase rings beside the jumps (measured
    # 6.4e-3 b0 at t = 0, 6.2e-3 at the end): it stays what it was, it does not grow.
    assert b_r_max[1] < 1e-2 and b_r_max[1] < 1.1 * b_r_max[0]
    assert np.max(np.abs(b_z)) < 1e-3 * b0


def test_direct_induction_grows_a_radial_field_from_the_ring():
    """Direct induction's (B . grad) v turns discretisation errors into B_r, which the
    shear winds into B_phi (paper Sect. 3.1): the error against the exact solution grows."""
    setup, positions, fields, _ = disk_run("direct-induction")
    first, last = error_against_exact(setup, positions, fields)
    mean_b = [np.mean(np.linalg.norm(b, axis=1)) for b in fields]
    print(f"error {first:.4f} -> {last:.4f}, mean |B| {mean_b[0]:.4e} -> {mean_b[1]:.4e}")
    # Measured 0.200 -> 0.331 (spacing 0.5, where the artificial resistivity also
    # lowers mean |B|; at the default spacing 0.25 mean |B| rises by 60% by t = 0.1).
    assert last > 1.4 * first


def sph_curl(setup, state, potential):
    """The vector potential's B for the given A on the final particles: the SPH curl
    (paper Eq. 2), on a fresh neighbour list (the state holds B unsmoothed)."""
    kernel, box = setup.config.kernel, setup.config.box
    nbr = build_neighbour_list(
        state.position, state.smoothing_length, box, kernel.support, setup.config.skin
    )
    raw = operators.curl(
        kernel,
        jnp.asarray(potential),
        state.mass,
        state.smoothing_length,
        state.density,
        state.omega,
        nbr,
        box,
        state.position,
    )
    return np.asarray(raw)


def test_radial_seed_winds_up_as_the_exact_solution():
    """The seed alone (no toroidal ring, whose jumps the SPH curl smooths) at the default
    spacing in a thinner slab (7,500 particles), t = 0.01 to 0.05."""
    times = (0.01, 0.05)
    setup, positions, fields, state = disk_run(
        "vector-potential", times, seed="wound", spacing=0.25, height=1.5, b0=0.0
    )
    b1 = float(setup.options["b1"])
    # The scheme carries A_z with the particles as the exact solution does: its B is
    # the SPH B of the exact A(x, t) at the particles, to the time integration.
    exact_a = rotating_disk.exact_potential(positions[-1], times[-1], 0.0, b1)
    expected = sph_curl(setup, state, exact_a)
    scale = np.sqrt(np.mean(np.sum(expected**2, axis=1)))
    deviation = np.sqrt(np.mean(np.sum((fields[-1] - expected) ** 2, axis=1))) / scale
    # Against the closed-form B: the change between the outputs (the static error of
    # representing the seed cancels), in the wound-up region.
    r = np.hypot(positions[-1][:, 0], positions[-1][:, 1])
    inside = (r > 1.5) & (r < 3.5)
    exact = [exact_field(x, t, 0.0, b1) for t, x in zip(times, positions, strict=True)]
    change, exact_change = fields[1] - fields[0], exact[1] - exact[0]
    error = np.sqrt(np.mean(np.sum((change - exact_change)[inside] ** 2, axis=1)))
    signal = np.sqrt(np.mean(np.sum(exact_change[inside] ** 2, axis=1)))
    print(f"B against the SPH B of the exact A: {deviation:.3e}; change: error {error:.4e}")
    print(f"against its rms {signal:.4e}")
    assert deviation < 1e-12  # measured 1.4e-15: A_z is carried exactly
    # Measured 0.089: the SPH curl at 16 h per wavelength of the wound pattern (the
    # force's B, smoothed with Eq. 10, is 0.165 off).
    assert error < 0.1 * signal
