"""Artificial resistivity, its switch and the cleaning energy of direct induction."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial import cKDTree

from jaxspmhd import (
    Box,
    Config,
    DirectInduction,
    Params,
    Run,
    VectorPotential,
    build_neighbour_list,
    build_setup,
)
from jaxspmhd.core.eos import sound_speed
from jaxspmhd.integration import compute_rates, density_of, timestep
from jaxspmhd.problems.base import Setup, make_state
from jaxspmhd.run.diagnostics import global_diagnostics


def random_magnetised_cloud(n=600, seed=5):
    rng = np.random.default_rng(seed)
    x = rng.random((n, 3))
    m = np.full(n, 1.0 / n) * (1 + 0.5 * rng.random(n))
    state = make_state(
        x,
        0.5 * rng.normal(size=(n, 3)),
        m,
        1.0 + 0.5 * rng.random(n),
        np.full(n, 1.2 * n ** (-1 / 3)),
        dtype="float64",
    )
    return state.replace(magnetic=jnp.asarray(rng.normal(size=(n, 3))))


def rates(scheme, state, params=None, config=None):
    config = config or Config(box=Box())
    params = params or Params().astype("float64")
    nbr = build_neighbour_list(
        state.position, state.smoothing_length, config.box, config.kernel.support, skin=1.0
    )
    return compute_rates(config, params, state, nbr, 0.0, scheme)


@pytest.mark.parametrize(
    "switch, speed, at_rest",
    [(False, "shear", False), (True, "shear", False), (True, "fast", True)],
)
def test_resistive_heating_balances_magnetic_energy_loss(switch, speed, at_rest):
    """Direct induction: the resistive part of dB/dt removes magnetic energy at exactly
    the rate the resistive heating adds thermal energy (pairwise, so to round-off),
    for either signal speed; the magnetosonic one also diffuses a field at rest."""
    state = random_magnetised_cloud()
    if at_rest:
        state = state.replace(velocity=jnp.zeros_like(state.velocity))
    scheme = DirectInduction(
        resistivity=True, resistivity_switch=switch, resistivity_speed=speed
    )
    on = rates(scheme, state)
    off = rates(DirectInduction(resistivity=False), state)
    m, rho = np.asarray(state.mass), np.asarray(on.density)
    b = np.asarray(state.magnetic)
    d_mag = np.sum(
        m / rho * np.sum(b * np.asarray(on.magnetic_rate - off.magnetic_rate), 1)
    )
    d_therm = np.sum(m * np.asarray(on.energy_rate - off.energy_rate))
    print(
        f"switch={switch}, speed={speed}: dE_mag/dt {d_mag:.6e}, dE_therm/dt {d_therm:.6e}"
    )
    assert d_therm > 0 and d_mag < 0
    assert abs(d_mag + d_therm) < 1e-12 * d_therm


def test_resistivity_vanishes_without_relative_motion():
    """v_sig,B = |v_ab x r_hat|: a field carried by a uniform velocity is not diffused."""
    state = random_magnetised_cloud()
    state = state.replace(
        velocity=jnp.broadcast_to(jnp.asarray([0.3, -0.2, 0.1]), (600, 3))
    )
    on = rates(DirectInduction(resistivity=True), state)
    off = rates(DirectInduction(resistivity=False), state)
    np.testing.assert_allclose(on.magnetic_rate, off.magnetic_rate, rtol=0, atol=1e-12)


def resistive_jacobian_bound(state, config, params, iterations=40):
    """The largest |eigenvalue| of d(dB/dt)/dB of direct induction's resistivity alone
    (the rates with it on minus off, linear in B without the switch), by power
    iteration on forward-mode products, and the rates with it on and off."""
    on_scheme = DirectInduction(resistivity=True)
    off_scheme = DirectInduction(resistivity=False)
    nbr = build_neighbour_list(
        state.position, state.smoothing_length, config.box, config.kernel.support, skin=1.0
    )

    def resistive(s, b):
        s = s.replace(magnetic=b)
        on = compute_rates(config, params, s, nbr, 0.0, on_scheme)
        off = compute_rates(config, params, s, nbr, 0.0, off_scheme)
        return on.magnetic_rate - off.magnetic_rate

    product = jax.jit(
        lambda s, v: jax.jvp(lambda b: resistive(s, b), (s.magnetic,), (v,))[1]
    )
    v = jnp.asarray(np.random.default_rng(3).normal(size=state.magnetic.shape))
    lam = 0.0
    for _ in range(iterations):
        jv = product(state, v / jnp.linalg.norm(v))
        lam, v = float(jnp.linalg.norm(jv)), jv
    return (
        lam,
        rates(on_scheme, state, params, config),
        rates(off_scheme, state, params, config),
    )


def core_in_envelope(n_core=400, n_envelope=200, core_radius=0.03, seed=7):
    """Equal-mass cold gas: a dense core inside a sparse envelope (density contrast
    about 1e4 with large-h envelope particles reaching into the core, as the medium
    around a galaxy's centre), rotating with a flat curve of speed 1 (c = 0.01)."""
    rng = np.random.default_rng(seed)

    def ball(n, radius):
        x = rng.normal(size=(n, 3))
        x /= np.linalg.norm(x, axis=1)[:, None]
        return x * radius * rng.random(n)[:, None] ** (1 / 3)

    rel = np.concatenate([ball(n_core, core_radius), ball(n_envelope, 1.0)])
    radius = np.linalg.norm(rel[:, :2], axis=1)[:, None]
    v = np.stack([-rel[:, 1], rel[:, 0], np.zeros(len(rel))], 1) / np.maximum(radius, 0.05)
    h = 0.5 * cKDTree(rel).query(rel, 40)[0][:, -1]
    n = len(rel)
    state = make_state(
        rel + 2.0, v, np.full(n, 1.0 / n), np.full(n, 1e-4), h, dtype="float64"
    )
    state = state.replace(magnetic=jnp.asarray(rng.normal(size=(n, 3))))
    box = Box(lower=(0, 0, 0), size=(4, 4, 4), periodic=(False, False, False))
    return state, Config(box=box)


def test_timestep_keeps_the_resistivity_inside_the_stability_region():
    """Where a dense core meets large-h envelope particles moving across it, the
    resistivity's pair coefficients carry rho_a / rho_b^2 and its diffusion rate
    exceeds what C_cour h / (c + beta |v_ab . r_hat|) resolves: dt times the largest
    eigenvalue of its Jacobian (power iteration) is 3.07 there, past 2, the bound of the
    predictor-corrector on a diffusion (the galaxy's centre blew up so). The step of
    particle_timestep, dt <= 2 C_cour / D with D = rho_a sum_b |c_ab|, keeps it
    below (measured 0.599, about 2 C_cour: the largest eigenvalue is about the largest
    D)."""
    state, config = core_in_envelope()
    params = Params().astype("float64")
    lam, on, off = resistive_jacobian_bound(state, config, params)
    dt_on = float(timestep(params, on.smoothing_length, on.signal_speed, on.acceleration))
    dt_off = float(
        timestep(params, off.smoothing_length, off.signal_speed, off.acceleration)
    )
    print(
        f"lambda_max {lam:.4g}: dt lambda {dt_on * lam:.3f}, hydro step {dt_off * lam:.3f}"
    )
    assert dt_off * lam > 2.0
    assert dt_on * lam < 2.0


@pytest.mark.parametrize("heating", ["exact", "pair"])
def test_vector_potential_resistivity_heating_returns_the_field_energy(heating):
    """Vector potential with resistivity on: the extra dA/dt lowers E_mag (through the
    SPH curl of dA/dt) at the rate the reported heating adds. The exact heating (the
    adjoint of the curl) returns it to round-off; the pair heating |B_ab|^2 up to the
    discretisation error (measured 2.7% at n = 12, 1.0% at n = 16, 0.02% at n = 24),
    with random particle velocities so the effective eta is statistically uniform
    (where eta varies in space the A and B diffusion forms differ by grad eta
    terms)."""
    setup = build_setup("sound-wave", n=16, amplitude=0.0, dtype="float64")
    x = np.asarray(setup.state.position)
    k = 2 * np.pi
    a = np.zeros_like(x)
    a[:, 2] = np.sin(k * x[:, 0]) / k  # B_y = -cos(k x)
    v = 0.2 * np.random.default_rng(1).normal(size=x.shape)
    state = setup.state.replace(magnetic=jnp.asarray(a), velocity=jnp.asarray(v))
    on_scheme = VectorPotential(resistivity=True, smooth=False, heating=heating)
    off_scheme = VectorPotential(smooth=False)
    on = rates(on_scheme, state, config=setup.config)
    off = rates(off_scheme, state, config=setup.config)
    heat = float(np.sum(state.mass * (on.energy_rate - off.energy_rate)))
    config = setup.config
    nbr = build_neighbour_list(
        state.position, state.smoothing_length, config.box, config.kernel.support
    )
    dens = density(config, state, nbr)
    b = off_scheme.field(config, setup.params, state, dens, nbr).raw_field
    rate = state.replace(magnetic=on.magnetic_rate - off.magnetic_rate)
    db = off_scheme.field(config, setup.params, rate, dens, nbr).raw_field
    d_mag = float(jnp.sum(state.mass / dens.density * jnp.sum(b * db, axis=1)))
    print(f"vector potential: dE_mag/dt {d_mag:.10e}, heat {heat:.10e}")
    assert d_mag < 0 and heat > 0
    assert abs(d_mag + heat) < (1e-12 if heating == "exact" else 0.02) * heat


def density(config, state, nbr):
    return density_of(config, state, nbr, iterations=3)


def switch_alpha(setup, state, scheme):
    config = setup.config
    nbr = build_neighbour_list(
        state.position, state.smoothing_length, config.box, config.kernel.support
    )

    @jax.jit  # one compiled program, not one per operation
    def alpha(state, nbr):
        dens = density(config, state, nbr)
        field = scheme.field(config, setup.params, state, dens, nbr)
        return field.resistivity_alpha, dens.smoothing_length

    return tuple(np.asarray(a) for a in alpha(state, nbr))


def test_resistivity_switch_marks_jumps_and_scales_with_h():
    """alpha_B = min(h |grad B| / |B|, 1): large at the Brio-Wu current sheet (measured
    1.0 and 0.22 on the planes either side, 0.86 on the next), zero in the uniform
    regions, and proportional to h for a smooth field."""
    # The Wendland C4 kernel at h_fact 1.6 that the values above were measured with.
    setup = build_setup(
        "brio-wu",
        n=16,
        scheme="direct-induction",
        resistivity_switch=True,
        dtype="float64",
        kernel="wendland-c4",
        h_fact=1.6,
    )
    alpha, h = switch_alpha(setup, setup.state, setup.scheme)
    x = np.asarray(setup.state.position[:, 0])
    sheet = np.abs(x) < 0.5 * h
    far = (np.abs(x) > 4 * h) & (np.abs(np.abs(x) - 1.0) > 4 * h)
    print(
        f"alpha_B within h/2 of the sheet {alpha[sheet].min():.3f} to "
        f"{alpha[sheet].max():.3f}, far from it {alpha[far].max():.2e}"
    )
    assert alpha[sheet].max() == pytest.approx(1.0)
    assert alpha[sheet].min() > 0.2
    assert alpha[far].max() < 1e-6

    means = []
    for n in (12, 24):
        base = build_setup("sound-wave", n=n, amplitude=0.0, dtype="float64")
        xs = np.asarray(base.state.position)
        b = np.zeros_like(xs)
        b[:, 0] = 1.0
        b[:, 1] = 0.5 * np.sin(2 * np.pi * xs[:, 2])
        state = base.state.replace(magnetic=jnp.asarray(b))
        alpha, _ = switch_alpha(base, state, DirectInduction(resistivity_switch=True))
        means.append(float(np.mean(alpha)))
    print(f"mean alpha_B for a smooth field: n = 12 {means[0]:.4f}, n = 24 {means[1]:.4f}")
    assert 1.8 < means[0] / means[1] < 2.2


def cleaning_exchange(c_courant, n_steps):
    """Static particles, B_x with a Gaussian bump (div B != 0), no damping: returns the
    energy moved into E_clean and the change of E_mag + E_clean."""
    base = build_setup("sound-wave", n=12, amplitude=0.0, dtype="float64")
    x = np.asarray(base.state.position)
    b = np.zeros_like(x)
    b[:, 0] = 1.0 + 0.3 * np.exp(-np.sum((x - 0.5) ** 2, axis=1) / 0.03)
    config = base.config.replace(
        prescribed_velocity=lambda pos, t, p: jnp.zeros_like(pos), hydro_forces=False
    )
    params = base.params.replace(cleaning_damping=0.0, c_courant=c_courant)
    scheme = DirectInduction(resistivity=False)
    state = base.state.replace(magnetic=jnp.asarray(b))
    setup = Setup(state, config, params, base.output_times, scheme=scheme)
    run = Run(setup, None, progress=False)
    start = run.steps(0)
    end = run.steps(n_steps, start)
    d0, d1 = global_diagnostics(start, scheme), global_diagnostics(end, scheme)
    change = d1["E_mag"] + d1["E_clean"] - d0["E_mag"] - d0["E_clean"]
    return d1["E_clean"], change, float(end.time)


def test_hyperbolic_cleaning_conserves_magnetic_plus_cleaning_energy():
    """The cleaning wave moves magnetic energy into E_clean = sum m w^2 / (2 rho); the
    pairwise forms conserve the sum exactly in the semi-discrete system, so what is
    left is the time integration error, which falls faster than dt^2 (measured 5.0e-6
    and 3.2e-7 of E_clean = 7e-5 at C_cour = 0.3 and 0.1, t = 0.29)."""
    clean_a, change_a, t_a = cleaning_exchange(0.3, 20)
    clean_b, change_b, t_b = cleaning_exchange(0.1, 60)
    print(
        f"t = {t_a:.3f}: E_clean {clean_a:.3e}, change of E_mag + E_clean {change_a:.2e}"
        f" (C_cour 0.3), {change_b:.2e} (C_cour 0.1)"
    )
    assert abs(t_a - t_b) < 0.01 * t_a
    assert clean_a > 1e-4 * 0.5
    assert abs(change_b) < 0.01 * clean_b
    assert abs(change_a) > 8.0 * abs(change_b)


def gauge_exchange_residual(gauge_gradient, seed=11):
    """sum (m/rho) A . (dA/dt) + sum (m/rho) phi (dphi/dt) / c_h^2 for the gauge part of
    Eq. 5-6 alone (particles at rest, no damping), relative to the sum of its two terms'
    magnitudes; the first term from a state with phi only, the second with A only (each
    rate is linear in the other field)."""
    cloud = random_magnetised_cloud(seed=seed)
    rng = np.random.default_rng(seed)
    n = cloud.mass.shape[0]
    at_rest = cloud.replace(velocity=jnp.zeros((n, 3)))
    phi = jnp.asarray(rng.normal(size=n))
    config = Config(box=Box(), lorentz_force=False)
    params = Params(cleaning_damping=0.0).astype("float64")
    scheme = VectorPotential(gauge_cleaning=True, gauge_gradient=gauge_gradient)
    a_only = rates(scheme, at_rest, params, config)
    phi_only = rates(
        scheme, at_rest.replace(magnetic=jnp.zeros((n, 3)), cleaning=phi), params, config
    )
    rho = np.asarray(a_only.density)
    c_h = params.cleaning_speed * np.asarray(
        sound_speed(config, params, a_only.density, at_rest.internal_energy)
    )
    volume = np.asarray(cloud.mass) / rho
    a = np.asarray(cloud.magnetic)
    field_term = volume * np.sum(a * np.asarray(phi_only.magnetic_rate), axis=1)
    gauge_term = volume * np.asarray(phi) * np.asarray(a_only.cleaning_rate) / c_h**2
    scale = np.sum(np.abs(field_term)) + np.sum(np.abs(gauge_term))
    return float(np.sum(field_term) + np.sum(gauge_term)) / scale


def test_vector_potential_gauge_wave_keeps_its_energy():
    """dA/dt = -grad phi in the symmetric SPH form and dphi/dt = -c_h^2 div A with the
    difference div A of Eq. 7 are adjoint, so the gauge wave keeps
    sum (m/rho) (A^2/2 + phi^2/(2 c_h^2)) exactly in the semi-discrete system (Tricco &
    Price 2012's argument for div B cleaning); with the paper's difference gradient of
    phi (``gauge_gradient="difference"``) the sum changes, by 3.0e-2 of its terms'
    magnitudes on this cloud."""
    residual = gauge_exchange_residual("symmetric")
    paper = gauge_exchange_residual("difference")
    print(f"gauge energy rate: {residual:.2e} (symmetric), {paper:.2e} (difference)")
    assert abs(residual) < 1e-12
    assert abs(paper) > 1e-2
