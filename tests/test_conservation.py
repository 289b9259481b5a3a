"""Conservation with random particle clouds (float64): the pairwise antisymmetric forces
conserve linear and angular momentum to round-off; KDK keeps the energy error bounded."""

import numpy as np
import pytest

from jaxspmhd import Box, Config, Params, Run
from jaxspmhd.problems.base import Setup, make_state
from jaxspmhd.run.diagnostics import global_diagnostics

N_STEPS = 100


def run_cloud(x, v, u, box, n_steps=N_STEPS):
    rng = np.random.default_rng(7)
    n = len(x)
    m = np.full(n, 1.0 / n) * (1 + 0.5 * rng.random(n))
    h = np.full(n, 1.2 * n ** (-1 / 3))
    config = Config(box=box, viscosity_switch=True)
    params = Params(alpha=1.0, alpha_min=0.1).astype("float64")
    state = make_state(x, v, m, u, h, dtype="float64")
    run = Run(
        Setup(state, config, params, np.array([0.0, 1.0])),
        None,
        progress=False,
        chunk_steps=25,
    )
    start = run.steps(0)
    end = run.steps(n_steps, start)
    assert int(end.step) == n_steps
    return start, end


@pytest.fixture(scope="module")
def periodic_cloud():
    rng = np.random.default_rng(42)
    n = 1000
    return run_cloud(
        rng.random((n, 3)), 0.3 * rng.normal(size=(n, 3)), 1.0 + 0.5 * rng.random(n), Box()
    )


@pytest.fixture(scope="module")
def open_cloud():
    rng = np.random.default_rng(43)
    n = 1000
    x = rng.normal(size=(n, 3)) * 0.3
    # Cold, supersonic random motions: shocks and viscosity everywhere, slow expansion.
    return run_cloud(
        x,
        0.05 * rng.normal(size=(n, 3)),
        np.full(n, 0.01),
        Box(periodic=(False, False, False)),
    )


def momentum_scale(state):
    return float(
        np.sum(np.asarray(state.mass) * np.linalg.norm(np.asarray(state.velocity), axis=1))
    )


@pytest.mark.parametrize("cloud", ["periodic_cloud", "open_cloud"])
def test_linear_momentum_conserved_to_round_off(cloud, request):
    start, end = request.getfixturevalue(cloud)
    d0, d1 = global_diagnostics(start), global_diagnostics(end)
    for axis in "xyz":
        drift = abs(d1[f"p_{axis}"] - d0[f"p_{axis}"]) / momentum_scale(start)
        print(f"{cloud}: p_{axis} change {drift:.1e} of sum m|v|")
        assert drift < 1e-13, f"p_{axis} drift {drift:.2e} of sum m|v|"


def test_angular_momentum_conserved_to_round_off(open_cloud):
    start, end = open_cloud
    d0, d1 = global_diagnostics(start), global_diagnostics(end)
    x, v, m = (np.asarray(a) for a in (end.position, end.velocity, end.mass))
    l_scale = float(np.sum(m * np.linalg.norm(x, axis=1) * np.linalg.norm(v, axis=1)))
    for axis in "xyz":
        drift = abs(d1[f"L_{axis}"] - d0[f"L_{axis}"]) / l_scale
        print(f"L_{axis} change {drift:.1e}")
        assert drift < 1e-13, f"L_{axis} drift {drift:.2e}"


@pytest.mark.parametrize("cloud", ["periodic_cloud", "open_cloud"])
def test_total_energy_error_bounded(cloud, request):
    start, end = request.getfixturevalue(cloud)
    e0, e1 = global_diagnostics(start)["E_tot"], global_diagnostics(end)["E_tot"]
    drift = abs(e1 - e0) / e0
    print(f"{cloud}: relative energy change {drift:.2e} over {N_STEPS} steps")
    # The pair sums conserve energy exactly; what remains is the O(dt^2) error of KDK
    # with a global adaptive step in strongly dissipative flows (docs/validation.md).
    assert drift < 2e-3, f"{cloud}: relative total energy change {drift:.2e} in 100 steps"


def test_energy_budget_of_inviscid_hydro_sums_to_zero():
    """The budget's terms for SPH hydrodynamics without dissipation: the grad-h force
    and du/dt are conjugate, so the kinetic and thermal rates cancel to round-off."""
    import jaxspmhd as jsm
    from jaxspmhd.studies.energy_budget import energy_budget

    setup = jsm.build_setup(
        "sound-wave", n=8, dtype="float64", amplitude=0.05, alpha=0.0, alpha_u=0.0
    )
    budget = energy_budget(setup, setup.state)
    scale = abs(budget["dE_kin_hydro"])
    assert scale > 1e-6  # the wave exchanges kinetic and thermal energy
    assert abs(budget["dE_tot"]) < 1e-12 * max(scale, 1.0)
    assert budget["dE_mag"] == 0.0 and budget["dE_kin_lorentz"] == 0.0


def test_direct_induction_gains_the_work_of_the_divb_correction():
    """Direct induction's induction equation and stress force nearly cancel in the
    energy, so with no dissipation the budget's total rate is the work of the
    -B (div B) correction (not a stress divergence): an Alfven wave on jittered
    particles with its field components rescaled (div B != 0, v . B not uniform). The
    rest measured 4.8e-4 of the Lorentz work, the same 7.0e-8 with or without a
    correction to do work."""
    import jaxspmhd as jsm
    from jaxspmhd.studies.energy_budget import energy_budget

    setup = jsm.build_setup(
        "alfven-wave", scheme="direct-induction", n=8, dtype="float64", resistivity="off"
    )
    state = setup.state
    x = np.asarray(state.position)
    moved = x + 0.025 * np.random.default_rng(3).uniform(-1, 1, x.shape)
    state = state.replace(
        position=np.mod(moved, 1.0), magnetic=state.magnetic * np.array([1.0, 1.3, 0.7])
    )
    budget = energy_budget(setup, state)
    lorentz = abs(budget["dE_kin_lorentz"])
    assert abs(budget["divb_correction_work"]) > 0.1 * lorentz
    rest = budget["dE_tot"] - budget["divb_correction_work"]
    assert abs(rest) < 1e-3 * lorentz, budget


def test_field_energy_of_the_raw_and_the_smoothed_vector_potential_field():
    """The Orszag-Tang field at t = 0 (32 x 32 x 6, B = (-sin 2 pi y, sin 4 pi x) /
    sqrt(4 pi), whose energy per unit area is 1/(8 pi)): the raw B = curl A carries
    nearly all of it, the kernel average of Eq. 10 (the force's B) less; without the
    smoothing the two fields are one. Measured: raw 4.0% and smoothed 7.8% low (the SPH
    curl and the kernel average of the lattice's 4 pi x mode)."""
    import jaxspmhd as jsm
    from jaxspmhd.studies.field_energy import field_energies

    exact = 1.0 / (8.0 * np.pi) * 6 / 32  # per unit area times the slab thickness
    errors = {}
    for smooth in (True, False):
        setup = jsm.build_setup(
            "orszag-tang", n=32, nz=6, dtype="float64", smooth_field=smooth
        )
        energies = field_energies(setup, setup.state)
        errors[smooth] = (
            energies["E_mag"] / exact - 1,
            energies["E_mag_smoothed"] / exact - 1,
        )
        print(
            f"smooth_field={smooth}: raw {errors[smooth][0]:+.4f}, {errors[smooth][1]:+.4f}"
        )
    raw, force = errors[True]
    assert -0.05 < raw < 0 and force < raw - 0.03
    assert errors[False][0] == pytest.approx(errors[False][1], abs=1e-12)
    assert errors[False][0] == pytest.approx(raw, abs=1e-12)
