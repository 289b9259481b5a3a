"""Magnetic schemes: uniform fields, the curl of an analytic vector potential, a
differentiable MHD run, and the Brio-Wu tube running in both schemes."""

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxspmhd import (
    DirectInduction,
    Run,
    Setup,
    VectorPotential,
    build_neighbour_list,
    build_setup,
)
from jaxspmhd.core.validation import InputError
from jaxspmhd.integration import REACHED_T_STOP, advance, initialise, make_step

B0 = np.array([0.3, -0.4, 0.5])
V0 = np.array([0.7, 0.2, -0.4])


def uniform_field_setup(scheme_name, linear_part="sph"):
    """A lattice in uniform motion with a uniform field: A = (B0 x r) / 2 = G r."""
    base = build_setup("sound-wave", n=8, amplitude=0.0, dtype="float64", alpha=1.0)
    eps = np.zeros((3, 3, 3))
    for i, j, k in [(0, 1, 2), (1, 2, 0), (2, 0, 1)]:
        eps[i, j, k], eps[i, k, j] = 1.0, -1.0
    gradient = 0.5 * np.einsum("ijk,j->ik", eps, B0)
    state = base.state.replace(velocity=jnp.broadcast_to(jnp.asarray(V0), (512, 3)))
    if scheme_name == "vector-potential":
        scheme = VectorPotential(
            linear_gradient=tuple(map(tuple, gradient)), linear_part=linear_part
        )
        state = state.replace(magnetic=jnp.zeros((512, 3)))
    else:
        scheme = DirectInduction()
        state = state.replace(magnetic=jnp.broadcast_to(jnp.asarray(B0), (512, 3)))
    return Setup(
        state, base.config, base.params, base.output_times, base.options, scheme=scheme
    ), gradient


@pytest.mark.parametrize(
    "scheme, linear_part",
    [
        ("vector-potential", "sph"),
        ("vector-potential", "exact"),
        ("direct-induction", "sph"),
    ],
)
def test_uniform_field_in_uniform_motion_stays_uniform(scheme, linear_part):
    setup, gradient = uniform_field_setup(scheme, linear_part)
    # curl (G x) = B0 for the chosen G (the analytic check of the set-up itself).
    curl = np.array(
        [
            gradient[2, 1] - gradient[1, 2],
            gradient[0, 2] - gradient[2, 0],
            gradient[1, 0] - gradient[0, 1],
        ]
    )
    np.testing.assert_allclose(curl, B0, rtol=1e-14)
    run = Run(setup, None, progress=False)
    start = run.steps(0)
    end = run.steps(10, start)
    for state in (start, end):
        b = np.asarray(state.magnetic_field)
        assert np.max(np.abs(b - B0)) < 1e-12, (
            f"{scheme}: B deviates {np.abs(b - B0).max()}"
        )
        assert np.max(np.abs(np.asarray(state.magnetic_divergence))) < 1e-10
        np.testing.assert_allclose(
            np.asarray(state.velocity), np.broadcast_to(V0, (512, 3)), atol=1e-12
        )
    assert float(end.time) > 0


@pytest.mark.parametrize("linear_part", ["sph", "exact"])
def test_uniform_field_on_a_jittered_lattice(linear_part):
    # A = G x on particles moved off the lattice: the SPH curl of G x is B0 only up
    # to the particle disorder, its exact curl (linear_part="exact") to round-off.
    setup, _ = uniform_field_setup("vector-potential", linear_part)
    rng = np.random.default_rng(3)
    dx = 1.0 / 8
    moved = setup.state.position + jnp.asarray(0.15 * dx * rng.standard_normal((512, 3)))
    state = setup.state.replace(position=moved, velocity=jnp.zeros((512, 3)))
    scheme = dataclasses.replace(setup.scheme, smooth=False)
    run = Run(dataclasses.replace(setup, state=state, scheme=scheme), None, progress=False)
    settled = run.steps(0)
    error = np.abs(np.asarray(settled.magnetic_field) - B0).max()
    div = np.abs(np.asarray(settled.magnetic_divergence)).max()
    if linear_part == "exact":
        assert error < 1e-12 and div < 1e-12, (error, div)
    else:
        # Measured: max |B - B0| 0.062 and max |div B| 0.40 for this jitter.
        assert error > 0.03 and div > 0.2, (error, div)


def test_curl_of_analytic_vector_potential_with_linear_part():
    # A = (0, -0.75 z, sin(2 pi y) / (2 pi)) -> B = (cos(2 pi y) + 0.75, 0, 0).
    base = build_setup("sound-wave", n=16, amplitude=0.0, dtype="float64")
    x = np.asarray(base.state.position)
    scheme = VectorPotential(
        linear_gradient=((0, 0, 0), (0, 0, -0.75), (0, 0, 0)), smooth=False
    )
    periodic = np.zeros_like(x)
    periodic[:, 2] = np.sin(2 * np.pi * x[:, 1]) / (2 * np.pi)
    state = base.state.replace(magnetic=jnp.asarray(periodic))
    run = Run(
        Setup(state, base.config, base.params, base.output_times, scheme=scheme),
        None,
        progress=False,
    )
    settled = run.steps(0)
    b = np.asarray(settled.magnetic_field)
    exact = np.zeros_like(b)
    exact[:, 0] = np.cos(2 * np.pi * x[:, 1]) + 0.75
    err = np.sqrt(np.mean((b - exact) ** 2))
    # The SPH curl's second-order error at n = 16 (test_sph measures the order).
    assert err < 0.02, f"rms error of curl A = {err}"
    assert np.max(np.abs(b[:, 1:])) < 1e-12


def test_state_holds_curl_a_not_the_force_smoothed_field():
    """The vector potential's state (and so its diagnostics and snapshots) holds
    B = curl A; the kernel average of Eq. 10 is the force's alone. On the Orszag-Tang
    field (16 x 16 x 6, float64), against the analytic B = (-sin 2 pi y, sin 4 pi x, 0)
    / sqrt(4 pi): measured rms errors 0.0889 (curl A) and 0.170 (smoothed) of the rms
    field."""
    from jaxspmhd.integration.rates import density_of
    from jaxspmhd.studies.energy_budget import evaluation_list

    setup = build_setup("orszag-tang", n=16, nz=6, dtype="float64")
    state = Run(setup, None, progress=False).steps(0)
    x = np.asarray(state.position)
    exact = np.stack(
        [-np.sin(2 * np.pi * x[:, 1]), np.sin(4 * np.pi * x[:, 0]), np.zeros(len(x))], 1
    ) / np.sqrt(4 * np.pi)
    nbr = evaluation_list(setup.config, state)
    field = setup.scheme.field(
        setup.config, setup.params, state, density_of(setup.config, state, nbr), nbr
    )
    b = np.asarray(state.magnetic_field)

    def rms(d):
        return np.sqrt(np.mean(np.sum(d**2, axis=1)) / np.mean(np.sum(exact**2, axis=1)))

    assert np.max(np.abs(b - np.asarray(field.raw_field))) < 1e-5
    assert rms(b - exact) < 0.095
    assert rms(np.asarray(field.force_field) - exact) > 1.5 * rms(b - exact)


@pytest.mark.parametrize(
    "scheme",
    ["vector-potential", pytest.param("direct-induction", marks=pytest.mark.slow)],
)
def test_brio_wu_runs_both_schemes(scheme):
    setup = build_setup("brio-wu", n=16, t_end=0.02, n_outputs=1, scheme=scheme)
    result = Run(setup, None, progress=False).execute()
    state = result.state
    assert float(state.time) == pytest.approx(0.02)
    b = np.asarray(state.magnetic_field)
    # B_x = 0.75 is carried by the linear part (VP) or the initial field (DI).
    x = np.asarray(state.position)[:, 0]
    far = (np.abs(x) > 0.25) & (np.abs(x) < 0.75)  # clear of both interfaces
    assert np.allclose(b[far, 0], 0.75, atol=0.05), b[far, 0]
    assert np.all(np.isfinite(b))


@pytest.mark.slow
def test_grad_wrt_eta_matches_finite_differences():
    setup = build_setup("sound-wave", n=8, amplitude=0.0, dtype="float64", alpha=1.0)
    x = np.asarray(setup.state.position)
    k = 2 * np.pi
    periodic = np.zeros_like(x)
    periodic[:, 2] = np.sin(k * x[:, 1]) / k  # B_x = cos(k y)
    periodic[:, 1] = np.sin(k * x[:, 0]) / k  # B_z = cos(k x)
    scheme = VectorPotential()
    config = setup.config
    rng = np.random.default_rng(3)
    state = setup.state.replace(
        magnetic=jnp.asarray(0.3 * periodic),
        velocity=jnp.asarray(0.05 * rng.normal(size=x.shape)),
    )
    nbr = build_neighbour_list(
        state.position, state.smoothing_length, config.box, config.kernel.support, skin=0.5
    )
    step = make_step(config, scheme)

    @jax.jit
    def magnetic_energy(eta):
        params = setup.params.replace(eta=eta)
        s = initialise(config, params, state, nbr, scheme)
        s, status = advance(step, s, params, nbr, jnp.inf, 20, 20)
        e = jnp.sum(s.mass * jnp.sum(s.magnetic_field**2, axis=1) / (2 * s.density))
        return e, status

    eta = jnp.asarray(0.01)
    value, status = magnetic_energy(eta)
    assert int(status) == REACHED_T_STOP
    grad = float(jax.grad(lambda e: magnetic_energy(e)[0])(eta))
    h = 1e-6
    fd = float((magnetic_energy(eta + h)[0] - magnetic_energy(eta - h)[0]) / (2 * h))
    print(f"dE_mag/deta: grad {grad:.10e}, central difference {fd:.10e}")
    assert grad < 0, "diffusion must remove magnetic energy"
    assert abs(grad - fd) <= 1e-5 * abs(fd), f"grad {grad} vs finite difference {fd}"


def test_diffusion_option_follows_eta_and_leaves_the_rates_at_eta_zero():
    """``diffusion=auto`` leaves the eta lap A sums out exactly when eta = 0, where they
    do not change the rates; a run with them out and eta != 0 is refused."""
    common = {"n": 16, "nz": 6, "dtype": "float64"}
    off = build_setup("orszag-tang", **common)
    assert off.scheme.diffusion is False
    assert build_setup("orszag-tang", eta=0.01, **common).scheme.diffusion is True
    on = build_setup("orszag-tang", diffusion="on", **common)
    assert on.scheme.diffusion is True
    state, config, params = on.state, on.config, on.params
    nbr = build_neighbour_list(
        state.position, state.smoothing_length, config.box, config.kernel.support, skin=0.5
    )
    with_lap = initialise(config, params, state, nbr, on.scheme)
    without = initialise(config, params, state, nbr, off.scheme)
    for field in ("magnetic_rate", "cleaning_rate", "acceleration", "energy_rate"):
        np.testing.assert_array_equal(
            np.asarray(getattr(without, field)), np.asarray(getattr(with_lap, field))
        )
    off = dataclasses.replace(off, params=off.params.replace(eta=jnp.asarray(0.01)))
    with pytest.raises(InputError, match="eta = 0.01.*diffusion=False"):
        Run(off, None, progress=False)
    with pytest.raises(InputError, match="diffusion='maybe'"):
        build_setup("orszag-tang", diffusion="maybe", **common)


def abc_flow(x, t, params):
    """A smooth periodic flow with vorticity and compression (kinematic tests)."""
    k = 2 * jnp.pi
    return 0.5 * jnp.stack(
        [
            jnp.sin(k * x[:, 1] + 0.3) + 0.3 * jnp.sin(k * x[:, 0]),
            jnp.sin(k * x[:, 2] + 1.1),
            jnp.sin(k * x[:, 0] + 2.0),
        ],
        axis=-1,
    )


def random_flow(seed=11, n_modes=8, amplitude=0.5):
    """A smooth random periodic flow: Fourier modes with integer wavevectors up to 2,
    random polarisations and phases, compressive and rotational parts alike."""
    rng = np.random.default_rng(seed)
    waves = jnp.asarray(2 * np.pi * rng.integers(-2, 3, size=(n_modes, 3)), jnp.float64)
    pol = jnp.asarray(rng.normal(size=(n_modes, 3)) * amplitude / np.sqrt(n_modes))
    phase = jnp.asarray(2 * np.pi * rng.random(n_modes))

    def flow(x, t, params):
        return jnp.sin(x @ waves.T + phase) @ pol

    return flow


def abc_potential(x):
    k = 2 * np.pi
    return np.stack([np.sin(k * x[:, 2]), np.sin(k * x[:, 0]), np.sin(k * x[:, 1])], -1) / k


def abc_field(x):
    k = 2 * np.pi
    return np.stack([np.cos(k * x[:, 1]), np.cos(k * x[:, 2]), np.cos(k * x[:, 0])], -1)


def mean_div_b_error(state, divergence=None):
    """Mean h |div B| / |B| over particles."""
    div = state.magnetic_divergence if divergence is None else divergence
    b = np.linalg.norm(np.asarray(state.magnetic_field), axis=1)
    return float(np.mean(np.asarray(state.smoothing_length) * np.abs(np.asarray(div)) / b))


def curl_operator_level(config, params, state):
    """h |div B| / |B| of the SPH curl of the analytic ABC potential on the particles
    of ``state``: the error floor of div(curl) for that particle disorder."""
    from jaxspmhd.sph.operators import solve_density

    nbr = build_neighbour_list(
        state.position, state.smoothing_length, config.box, config.kernel.support
    )
    x = np.asarray(state.position)
    probe = state.replace(magnetic=jnp.asarray(abc_potential(x)))

    @jax.jit  # one compiled program, not one per operation
    def field(probe, nbr):
        dens = solve_density(
            config.kernel,
            probe.mass,
            probe.smoothing_length,
            nbr,
            config.box,
            probe.position,
            h_fact=config.h_fact,
            iterations=2,
        )
        return VectorPotential().field(config, params, probe, dens, nbr)

    field = field(probe, nbr)
    return mean_div_b_error(probe.replace(magnetic_field=field.raw_field), field.divergence)


def kinematic_div_b(scheme, n, flow, n_steps, **params):
    """Evolve the ABC field in the prescribed ``flow``: (error at start, error at the
    end, the curl-operator level on the final particles, end time)."""
    base = build_setup("sound-wave", n=n, amplitude=0.0, dtype="float64")
    x = np.asarray(base.state.position)
    config = base.config.replace(prescribed_velocity=flow, hydro_forces=False)
    field = abc_potential(x) if scheme.name == "vector-potential" else abc_field(x)
    state = base.state.replace(magnetic=jnp.asarray(field))
    setup = Setup(
        state, config, base.params.replace(**params), base.output_times, scheme=scheme
    )
    run = Run(setup, None, progress=False)
    start = run.steps(0)
    end = run.steps(n_steps, start)
    level = curl_operator_level(config, setup.params, end)
    return mean_div_b_error(start), mean_div_b_error(end), level, float(end.time)


def test_kinematic_div_b_levels():
    vp0, vp1, level, t = kinematic_div_b(VectorPotential(), 12, abc_flow, 40)
    di0, di1, _, _ = kinematic_div_b(DirectInduction(), 12, abc_flow, 40)
    print(
        f"mean h|divB|/|B| after t = {t:.3f}: vector potential {vp0:.2e} -> {vp1:.2e} "
        f"(curl operator on the final particles {level:.2e}), direct induction "
        f"{di0:.2e} -> {di1:.2e}"
    )
    # B = curl A: div B is the discretisation error of div(curl), not accumulated.
    assert vp1 < 2.0 * level, (vp1, level)
    # Direct induction: div B grows from the initial discretisation level but the
    # cleaning keeps it bounded.
    assert di1 < 0.2, di1


@pytest.mark.slow
def test_kinematic_div_b_in_a_random_flow():
    """n = 24, a random smooth flow for 60 steps: the vector potential stays at the curl
    operator's level on the disordered particles; direct induction is held down by
    cleaning (compared with the same run without cleaning, cleaning_speed = 0)."""
    flow = random_flow()
    vp0, vp1, level, t = kinematic_div_b(VectorPotential(), 24, flow, 60)
    di0, di1, _, _ = kinematic_div_b(DirectInduction(), 24, flow, 60)
    _, raw1, _, _ = kinematic_div_b(DirectInduction(), 24, flow, 60, cleaning_speed=0.0)
    print(
        f"mean h|divB|/|B| at t = {t:.3f}: vector potential {vp0:.2e} -> {vp1:.2e} "
        f"(curl operator level {level:.2e}); direct induction {di0:.2e} -> {di1:.2e}, "
        f"without cleaning {raw1:.2e}"
    )
    # Measured: VP 3.33e-2 against a curl level of 2.86e-2 at t = 0.152; DI 1.35e-2
    # with cleaning and 2.33e-2 without (cleaning removes 42%).
    assert vp1 < 2.0 * level
    assert di1 < 0.75 * raw1


def alfven_speed(scheme, n):
    from jaxspmhd.problems.alfven_wave import wave_phase

    setup = build_setup("alfven-wave", scheme=scheme, n=n, n_outputs=1, dtype="float64")
    amp0, phase0 = wave_phase(setup.state.position, setup.state.magnetic_field[:, 1])
    state = Run(setup, None, progress=False).execute().state
    amp1, phase1 = wave_phase(state.position, state.magnetic_field[:, 1])
    shift = (phase1 - phase0 + np.pi) % (2 * np.pi) - np.pi
    return -shift / (2 * np.pi * float(state.time)), amp1 / amp0


@pytest.mark.parametrize("scheme", ["vector-potential", "direct-induction"])
def test_alfven_wave_speed_at_n16(scheme):
    # Measured at n = 16 (M6, h_fact 1.0, t = 0.3): speed 0.945 v_A (vector potential,
    # smoothed B; 0.964 unsmoothed) and 0.968 v_A (direct induction); B amplitude 0.978
    # and 0.998. The error falls with resolution (n = 24: 0.975 and 0.986); the 2%
    # criterion is checked at n = 32 in the slow test.
    speed, amp = alfven_speed(scheme, 16)
    print(f"{scheme}: Alfven speed {speed:.4f} v_A, amplitude ratio {amp:.4f}")
    assert abs(speed - 1) < 0.06 and amp > 0.95, (speed, amp)


@pytest.mark.slow
@pytest.mark.parametrize("scheme", ["vector-potential", "direct-induction"])
def test_alfven_wave_speed_within_two_percent(scheme):
    speed, amp = alfven_speed(scheme, 32)
    print(f"{scheme}: Alfven speed {speed:.4f} v_A, amplitude ratio {amp:.4f} at n = 32")
    assert abs(speed - 1) < 0.02, speed


def brio_wu_l1(scheme, n):
    from jaxspmhd.studies.shock_tubes import shock_tube_errors

    return shock_tube_errors("brio-wu", n=n, scheme=scheme)["binned"]


@pytest.mark.slow
@pytest.mark.parametrize("scheme", ["vector-potential", "direct-induction"])
def test_brio_wu_l1_falls_with_n_against_grid_reference(scheme):
    """Binned L1 against the 1D HLLD solution at t = 0.1 at n = 48, 96 and 192 (the
    default): every field's error falls with n (docs/validation.md)."""
    errs = {n: brio_wu_l1(scheme, n) for n in (48, 96, 192)}
    for n, e in errs.items():
        print(f"{scheme} n = {n}: " + ", ".join(f"{k} {v:.4f}" for k, v in e.items()))
    for field in errs[48]:
        assert errs[48][field] > errs[96][field] > errs[192][field], (field, errs)
    if scheme == "vector-potential":
        assert errs[192]["rho"] <= 0.015, errs[192]


@functools.lru_cache(maxsize=1)
def brio_wu_vector_potential_n768() -> tuple[float, float, float]:
    """The default vector-potential Brio-Wu run at n = 768 to t = 0.1 with one output,
    run once for the tests that read it: (t at the end, max |v_z|, relative change of
    the total energy)."""
    from jaxspmhd.run.diagnostics import global_diagnostics

    setup = build_setup("brio-wu", n=768, n_outputs=1)
    run = Run(setup, None, progress=False)
    start = run.steps(0)
    end = run.execute().state
    vz = float(np.abs(np.asarray(end.velocity)[:, 2]).max())
    e0 = global_diagnostics(start, setup.scheme)["E_tot"]
    e1 = global_diagnostics(end, setup.scheme)["E_tot"]
    print(f"n = 768: max |v_z| {vz:.3f}, total energy {100 * (e1 / e0 - 1):+.3f}%")
    return float(end.time), vz, e1 / e0 - 1


@pytest.mark.slow
def test_brio_wu_vector_potential_stays_planar_at_n768():
    """The default eta = 1e-4 keeps the vector potential's contact in the plane at
    n = 768: measured max |v_z| 0.083 at t = 0.1 (one output), where the ideal run
    (eta = 0) reaches |v_z| 5.8 and +7.6% in total energy by t = 0.08
    (docs/validation.md; with the energy test below, one run, 1460 s on 2 cores
    beside another run)."""
    t_end, vz, _ = brio_wu_vector_potential_n768()
    assert t_end == pytest.approx(0.1)
    assert vz < 0.15, vz


@pytest.mark.slow
def test_brio_wu_vector_potential_total_energy_within_half_a_percent_at_n768():
    """Total energy to t = 0.1 at n = 768 within 0.5%: measured +0.373% with the exact
    heating of the diffusion (+0.537% with the pair heating, whose heat departs from
    the magnetic energy the diffusion removes at the jumps; docs/validation.md)."""
    _, _, change = brio_wu_vector_potential_n768()
    assert abs(change) < 0.005, change


@pytest.mark.parametrize("scheme", ["vector-potential", "direct-induction"])
def test_total_energy_with_lorentz_force(scheme):
    from jaxspmhd.run.diagnostics import global_diagnostics

    # Alfven wave, no viscosity, conductivity or resistivity: E_kin + E_therm + E_mag
    # (+ E_clean for direct induction) over 30 steps (t = 0.47) changed by 1.7e-4
    # (vector potential) and 8.5e-5 (direct induction) when measured.
    setup = build_setup(
        "alfven-wave", scheme=scheme, n_outputs=1, dtype="float64", resistivity="off"
    )
    run = Run(setup, None, progress=False)
    start = run.steps(0)
    end = run.steps(30, start)
    e0 = global_diagnostics(start, setup.scheme)["E_tot"]
    e1 = global_diagnostics(end, setup.scheme)["E_tot"]
    drift = abs(e1 - e0) / e0
    print(f"{scheme}: relative total-energy change {drift:.2e} over 30 steps")
    assert drift < 1e-3, drift


def test_lorentz_pair_force_equals_stress_tensor_divergence_form():
    from jaxspmhd.sph.mhd import lorentz_pair_force, stress_tensor

    rng = np.random.default_rng(0)
    b_a, b_b = jnp.asarray(rng.normal(size=3)), jnp.asarray(rng.normal(size=(5, 3)))
    ca, cb = jnp.asarray(rng.random(5)), jnp.asarray(rng.random(5))
    ga, gb = jnp.asarray(rng.normal(size=(5, 3))), jnp.asarray(rng.normal(size=(5, 3)))
    # Pair sums store neighbour vectors component first, (3, K).
    got = lorentz_pair_force(b_a, b_b.T, ca, cb, ga.T, gb.T, 0.0).T
    expected = ca[:, None] * jnp.einsum("ij,kj->ki", stress_tensor(b_a), ga) + cb[
        :, None
    ] * jnp.einsum("kij,kj->ki", stress_tensor(b_b), gb)
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    # The Borve term: -B_a times the symmetric div B estimate.
    corrected = lorentz_pair_force(b_a, b_b.T, ca, cb, ga.T, gb.T, 1.0).T
    div = ca * (ga @ b_a) + cb * jnp.sum(b_b * gb, axis=-1)
    np.testing.assert_allclose(
        corrected, expected - div[:, None] * b_a[None, :], rtol=1e-12
    )


def test_lorentz_force_switch_leaves_hydro_forces():
    setup = build_setup("alfven-wave", scheme="direct-induction", n=8, dtype="float64")
    nbr = build_neighbour_list(
        setup.state.position,
        setup.state.smoothing_length,
        setup.config.box,
        setup.config.kernel.support,
    )
    on = initialise(setup.config, setup.params, setup.state, nbr, setup.scheme)
    off = initialise(
        setup.config.replace(lorentz_force=False),
        setup.params,
        setup.state,
        nbr,
        setup.scheme,
    )
    hydro = initialise(setup.config, setup.params, setup.state, nbr)
    # Uniform pressure: without the Lorentz force nothing accelerates the gas, but the
    # field still evolves (the induction rates are the same).
    assert float(jnp.max(jnp.abs(on.acceleration))) > 1e-3
    np.testing.assert_allclose(off.acceleration, hydro.acceleration, atol=1e-12)
    np.testing.assert_allclose(off.magnetic_rate, on.magnetic_rate, rtol=1e-10, atol=1e-12)
