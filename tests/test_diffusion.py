"""Explicit diffusion eta lap A (vector potential) and eta lap B (direct induction):
a sine field on particles at rest decays at exactly eta k^2 (field) in the continuum."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxspmhd as jsm
from jaxspmhd.integration.simulate import Capacities

ETA, K = 0.04, 2 * np.pi
TIMES = (0.01, 0.05)


def with_sine_field(state, scheme: str):
    """``state`` with B = (0, -cos(k x), 0): A_z = sin(k x) / k for the vector
    potential, B itself for direct induction."""
    x = np.asarray(state.position)
    field = np.zeros_like(x)
    if scheme == "vector-potential":
        field[:, 2] = np.sin(K * x[:, 0]) / K
    else:
        field[:, 1] = -np.cos(K * x[:, 0])
    return state.replace(magnetic=jnp.asarray(field))


@pytest.mark.parametrize("scheme", ["vector-potential", "direct-induction"])
def test_sine_field_decays_at_eta_k_squared(scheme):
    setup = jsm.build_setup(
        "roberts-flow", n=16, scheme=scheme, dtype="float64", relax_time=0.0, flow_speed=0.0
    )
    state = with_sine_field(setup.state, scheme)
    params = setup.params.replace(eta=jnp.asarray(ETA))
    capacities = Capacities.for_state(setup.config, setup.state)
    result = jax.jit(
        lambda s, p: jsm.simulate(
            setup.config,
            setup.scheme,
            s,
            p,
            TIMES,
            capacities=capacities,
            max_steps=200,
        )
    )(state, params)
    assert not bool(result.flags.steps_exhausted)
    t, energy = np.asarray(result.history["t"]), np.asarray(result.history["E_mag"])
    rate = -np.log(energy[1] / energy[0]) / (t[1] - t[0])
    # Energy decays at 2 eta k^2. The SPH Laplacian on the lattice (16 particles per
    # wavelength, cubic kernel, k h = 0.47) is measured 3.5% below the continuum in
    # both schemes (the same operator acts on A and on B); the bound leaves 1.5 points.
    assert 0.95 < rate / (2 * ETA * K**2) < 1.0


@pytest.mark.parametrize("scheme", ["vector-potential", "direct-induction"])
def test_ohmic_heating_returns_the_diffused_energy(scheme):
    """The same sine field in an adiabatic gas at rest: the magnetic energy the
    diffusion removes reappears as heat (E_mag + E_therm held)."""
    setup = jsm.build_setup(
        "roberts-flow",
        n=16,
        scheme=scheme,
        dtype="float64",
        flow_speed=0.0,
        **({"resistivity": "off"} if scheme == "direct-induction" else {}),
    )
    config = setup.config.replace(eos="adiabatic")
    state = with_sine_field(setup.state, scheme)
    capacities = Capacities.for_state(config, state)
    result = jax.jit(
        lambda s, p: jsm.simulate(
            config, setup.scheme, s, p, TIMES, capacities=capacities, max_steps=200
        )
    )(state, setup.params.replace(eta=jnp.asarray(ETA)))
    e_mag = np.asarray(result.history["E_mag"])
    e_therm = np.asarray(result.history["E_therm"])
    lost, heat = e_mag[0] - e_mag[1], e_therm[1] - e_therm[0]
    print(f"{scheme}: magnetic energy lost {lost:.6e}, heat gained {heat:.6e}")
    assert lost > 0.1 * e_mag[0]  # 1 - exp(-2 eta k^2 t): 12% in t = 0.04
    assert abs(heat / lost - 1.0) < 1e-5  # measured 2e-6 and 1.4e-6


@pytest.mark.parametrize("scheme", ["vector-potential", "direct-induction"])
def test_field_budget_gives_the_decay_to_the_explicit_diffusion(scheme):
    """The term-by-term rate of ln E_mag (``studies.field_budget``) of the same sine
    field at rest: the explicit diffusion's share is the decay rate 2 eta k^2 within
    the lattice Laplacian's measured 3.5%, and the induction, cleaning and artificial
    resistivity (whose signal speed is the pairs' shear speed) give nothing."""
    from jaxspmhd.studies.field_budget import field_budget

    def build(**changes):
        options = dict(n=16, scheme=scheme, dtype="float64", flow_speed=0.0, eta=ETA)
        return jsm.build_setup("roberts-flow", **{**options, **changes})

    setup = build()
    budget = field_budget(setup, with_sine_field(setup.state, scheme), build)
    decay = 2 * ETA * K**2
    print({k: v / decay for k, v in budget.items() if k not in ("t", "E_mag")})
    assert 0.95 < -budget["explicit_diffusion"] / decay < 1.0
    assert budget["d_ln_E_mag"] == pytest.approx(budget["explicit_diffusion"], rel=1e-9)
    assert abs(budget["artificial_resistivity"]) < 1e-9 * decay
    assert abs(budget["induction_and_cleaning"]) < 1e-9 * decay


@pytest.mark.parametrize("heating", ["exact", "pair"])
def test_diffusion_heating_at_a_current_sheet(heating):
    """Brio-Wu's initial current sheet (B_y flips across one smoothing length), where
    the SPH Laplacian of A and the pair estimate of eta |curl B|^2 part: the exact
    heating (the adjoint of the curl) returns the magnetic energy the diffusion takes
    from B = curl A to round-off; the pair heating |B_ab|^2 gives 0.37 times the loss
    here (measured at n = 24; 1.2-1.7 times later in the run, docs/validation.md),
    which is why it is not the default."""
    from jaxspmhd.integration.rates import compute_rates
    from jaxspmhd.studies.energy_budget import evaluation_list, magnetic_energies_and_rates

    setup = jsm.build_setup(
        "brio-wu", n=24, dtype="float64", diffusion="on", diffusion_heating=heating
    )
    config, state = setup.config, setup.state
    nbr = evaluation_list(config, state)

    @jax.jit
    def heat_and_loss(eta):
        def budget(eta):
            params = setup.params.replace(eta=eta)
            rates = compute_rates(config, params, state, nbr, state.time, setup.scheme)
            _, d_mag = magnetic_energies_and_rates(setup, state, nbr, rates.magnetic_rate)
            return jnp.sum(state.mass * rates.energy_rate), d_mag["raw_field"]

        heat_0, d_mag_0 = budget(jnp.zeros_like(eta))
        heat, d_mag = budget(eta)
        return heat - heat_0, d_mag_0 - d_mag

    heat, loss = (float(v) for v in heat_and_loss(jnp.asarray(1e-3)))
    print(f"{heating}: magnetic energy removed {loss:.10e}, heat {heat:.10e}")
    assert loss > 0
    if heating == "exact":
        assert abs(heat / loss - 1.0) < 1e-10
    else:
        assert abs(heat / loss - 1.0) > 0.5
