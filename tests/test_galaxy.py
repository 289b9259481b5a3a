"""The galaxy problem at a small size: both schemes run, and in the kinematic case
(no Lorentz force) the angular momentum about the halo's centre is kept to round-off
(the halo, the self-gravity and the SPH pair forces are central). With the Lorentz
force on, direct induction's -B (div B) correction, not a stress divergence, changes it
by 1.8e-11 of sum m |x x v| over these 10 steps (the vector potential 1.5e-16).
The sampled disk follows its exponential surface density; the relaxation seeds the
ring on the relaxed particles and a restart does not repeat it; ``jaxspmhd plot``
draws the galaxy's figures."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import hernquist_halo_in_child

from jaxspmhd import Run, build_setup
from jaxspmhd.cli import main
from jaxspmhd.problems import PROBLEMS, galaxy
from jaxspmhd.problems.restart import setup_from_snapshot
from jaxspmhd.problems.rotating_disk import ring_field
from jaxspmhd.run import io


def angular_momentum(state):
    m = np.asarray(state.mass)[:, None]
    return np.sum(m * np.cross(np.asarray(state.position), np.asarray(state.velocity)), 0)


@pytest.mark.parametrize("scheme", ["vector-potential", "direct-induction"])
def test_galaxy_runs_both_schemes_and_keeps_angular_momentum(scheme):
    setup = build_setup(
        "galaxy",
        n=300,
        t_end=0.01,
        n_outputs=1,
        scheme=scheme,
        dtype="float64",
        lorentz=False,
        relax=0.0,
    )
    run = Run(setup, None, progress=False, chunk_steps=10)
    start = run.steps(0)
    end = run.steps(10, start)
    l0, l1 = angular_momentum(start), angular_momentum(end)
    scale = np.sum(
        np.asarray(start.mass)
        * np.linalg.norm(
            np.cross(np.asarray(start.position), np.asarray(start.velocity)), axis=1
        )
    )
    change = np.max(np.abs(l1 - l0)) / scale
    b = np.asarray(end.magnetic_field)
    print(f"{scheme}: t = {float(end.time):.4f} Gyr, |L - L0| / sum m |x x v| {change:.1e}")
    assert np.all(np.isfinite(b))
    assert change < 1e-13


def test_sampled_disk_follows_its_exponential_surface_density():
    """40,000 sampled disk positions binned in 2 kpc rings: each ring's Sigma agrees
    with the set-up's exponential within 4 of its Poisson standard deviations."""
    x = galaxy.disk_particles(40_000, np.random.default_rng(1))
    mass = np.full(len(x), galaxy.DISK_MASS / len(x))
    edges = np.linspace(0.0, 20.0, 11)
    sigma, _ = galaxy.disk_profiles(x, np.zeros_like(x), mass, edges)
    centres = 0.5 * (edges[1:] + edges[:-1])

    # the exact ring masses from the exponential disk's M(<R) = 1 - (1 + R/a) exp(-R/a)
    def cumulative(r):
        return 1 - (1 + r / galaxy.DISK_SCALE) * np.exp(-r / galaxy.DISK_SCALE)

    ring_mass = galaxy.DISK_MASS * np.diff(cumulative(edges)) / cumulative(edges[-1])
    expected = ring_mass / (np.pi * (edges[1:] ** 2 - edges[:-1] ** 2))
    counts = ring_mass / mass[0]
    deviation = (sigma - expected) / (expected / np.sqrt(counts))
    print("R", centres, "Sigma / exact", np.round(sigma / expected, 3))
    assert np.max(np.abs(deviation)) < 4.0


def test_relaxation_seeds_the_ring_and_a_restart_does_not_repeat_it(
    tmp_path, monkeypatch, capsys
):
    options = dict(n=200, n_outputs=2, dtype="float64", scheme="direct-induction")
    sampled = build_setup("galaxy", relax=0.0, t_end=0.002, **options)
    relaxed = build_setup("galaxy", relax=0.003, t_end=0.002, **options)
    x0, x1 = np.asarray(sampled.state.position), np.asarray(relaxed.state.position)
    moved = np.max(np.linalg.norm(x1 - x0, axis=1))
    assert float(relaxed.state.time) == 0.0 and moved > 0.01  # kpc
    b0, inner, outer = (
        galaxy.GALACTIC.gauss_to_code(galaxy.B_RING_GAUSS),
        float(relaxed.options["ring_inner"]),
        float(relaxed.options["ring_outer"]),
    )
    np.testing.assert_allclose(
        np.asarray(relaxed.state.magnetic), ring_field(x1, b0, inner, outer), atol=1e-15
    )
    run_dir = tmp_path / "galaxy"
    Run(relaxed, run_dir, progress=False).execute()
    snapshots = io.list_snapshots(run_dir)

    def no_relaxation(setup):
        raise AssertionError("a restart ran the relaxation again")

    problem = dataclasses.replace(PROBLEMS["galaxy"], prepare=no_relaxation)
    monkeypatch.setitem(PROBLEMS, "galaxy", problem)
    restarted, state, index = setup_from_snapshot(snapshots[1])
    assert index == 1 and float(state.time) == pytest.approx(0.001)
    monkeypatch.undo()
    assert main(["plot", str(run_dir)]) == 0
    names = sorted(p.name for p in run_dir.glob("*.png"))
    assert names == [
        "diagnostics.png",
        "galaxy.png",
        "galaxy_history.png",
        "galaxy_profiles.png",
    ]
    assert all(p.stat().st_size > 20_000 for p in run_dir.glob("galaxy*.png"))


def live_halo_setup(**options):
    """The galaxy with 200 gas and 800 dark-matter particles, unrelaxed, to 0.01 Gyr in
    float64 (galpy's sample drawn in a child process: patch ``hernquist_halo`` first)."""
    return build_setup(
        "galaxy",
        n=200,
        halo="live",
        n_dark=800,
        relax=0.0,
        t_end=0.01,
        n_outputs=1,
        scheme="vector-potential",
        dtype="float64",
        **options,
    )


def test_live_halo_moves_in_the_leapfrog_and_the_total_momenta_are_kept(monkeypatch):
    """Gas and 800 dark-matter particles under their mutual direct-sum gravity,
    kinematic field, 10 steps in float64: the dark matter moves, the step obeys its
    gravity criterion, and the momentum and angular momentum of all particles
    together are kept to round-off (every force is pairwise and central)."""
    monkeypatch.setattr(galaxy, "hernquist_halo", hernquist_halo_in_child)
    setup = live_halo_setup(lorentz=False)
    assert setup.config.external_acceleration is None
    run = Run(setup, None, progress=False, chunk_steps=10)
    start = run.steps(0)
    end = run.steps(10, start)
    dark0, dark1 = start.collisionless, end.collisionless
    assert dark1.n_particles == 800 and int(end.step) == 10

    def totals(state):
        d = state.collisionless
        m = np.concatenate([np.asarray(state.mass), np.asarray(d.mass)])[:, None]
        x = np.concatenate([np.asarray(state.position), np.asarray(d.position)])
        v = np.concatenate([np.asarray(state.velocity), np.asarray(d.velocity)])
        return np.sum(m * v, 0), np.sum(m * np.cross(x, v), 0), m, x, v

    p0, l0, m, x, v = totals(start)
    p1, l1, *_ = totals(end)
    p_scale = np.sum(m * np.linalg.norm(v, axis=1, keepdims=True))
    l_scale = np.sum(m[:, 0] * np.linalg.norm(np.cross(x, v), axis=1))
    moved = np.max(np.linalg.norm(np.asarray(dark1.position - dark0.position), axis=1))
    dp = np.max(np.abs(p1 - p0)) / p_scale
    dl = np.max(np.abs(l1 - l0)) / l_scale
    print(f"dark matter moved up to {moved:.3f} kpc; |dp| {dp:.1e}, |dL| {dl:.1e}")
    assert moved > 0.1
    assert dp < 1e-13 and dl < 1e-13
    a = np.linalg.norm(np.asarray(dark0.acceleration), axis=1)
    limit = float(setup.params.c_force) * np.min(np.sqrt(0.5 / a))
    assert float(start.dt) <= limit * (1 + 1e-12)


def test_epicyclic_frequency_of_the_halo_alone_is_hernquists():
    """Without the disk, kappa^2 = (G M / (R (R + a)^2)) (3 - 2 R / (R + a)), the
    closed form for the Hernquist potential, to the central difference's 1e-7."""
    r = np.array([0.5, 3.5, 10.0, 30.0])
    a, gm = galaxy.HALO_SCALE, galaxy.G * galaxy.HALO_MASS
    exact = np.sqrt(gm / (r * (r + a) ** 2) * (3 - 2 * r / (r + a)))
    np.testing.assert_allclose(galaxy.epicyclic_frequency(r, disk_mass=0.0), exact, 1e-7)
    # the default gas (30 km/s) is Toomre-stable everywhere, 10 km/s is not
    radii = np.linspace(0.25, 19.9, 400)
    km_s = galaxy.KM_S_CM_S / galaxy.GALACTIC.velocity_cm_s
    assert galaxy.toomre_q(radii, 30 * km_s).min() > 1.5
    assert galaxy.toomre_q(radii, 10 * km_s).min() < 0.6


@pytest.mark.parametrize("scheme", ["direct-induction", "vector-potential"])
def test_uniform_seed_is_b_x_everywhere(scheme):
    """``seed=uniform-x``: direct induction starts from B = b0 x_hat exactly; the vector
    potential from the SPH curl of A_z = b0 y on the unrelaxed 300-particle sample,
    along x with a mean of 1.376 b0 in the disk (the curl's error on disordered
    particles, measured) and transverse components of 0.10 b0 rms."""
    from jaxspmhd.core.units import GALACTIC

    b0 = GALACTIC.gauss_to_code(galaxy.B_RING_GAUSS)
    setup = build_setup(
        "galaxy", n=300, relax=0.0, seed="uniform-x", scheme=scheme, dtype="float64"
    )
    state = Run(setup, None, progress=False).steps(0)
    b = np.asarray(state.magnetic_field) / b0
    x = np.asarray(state.position)
    disk = (np.hypot(x[:, 0], x[:, 1]) < 15) & (np.abs(x[:, 2]) < 1)
    mean_x = b[disk, 0].mean()
    transverse = np.sqrt(np.mean(b[disk, 1:] ** 2))
    print(f"{scheme}: mean B_x / b0 {mean_x:.3f}, rms B_y, B_z / b0 {transverse:.3f}")
    if scheme == "direct-induction":
        np.testing.assert_allclose(b, np.tile([1.0, 0.0, 0.0], (len(b), 1)), atol=1e-12)
    else:
        assert 1.2 < mean_x < 1.55
        assert transverse < 0.2


@pytest.fixture(scope="module")
def live_halo_runs():
    """The live-halo galaxy (200 gas, 800 dark-matter particles, direct-sum gravity,
    float64, Lorentz force on) to 0.01 Gyr with global steps and with 5 block levels."""
    mp = pytest.MonkeyPatch()
    mp.setattr(galaxy, "hernquist_halo", hernquist_halo_in_child)
    runs = {}
    for levels in (0, 5):
        setup = live_halo_setup(timestep_levels=levels)
        run = Run(setup, None, progress=False, chunk_steps=8)
        start = run.steps(0)
        runs[levels] = (setup, start, run.until(0.01, start))
    mp.undo()
    return runs


def test_block_steps_bin_the_dark_matter_and_follow_the_global_run(live_halo_runs):
    """Block steps with collisionless particles: the dark matter takes bins of its own
    C_force sqrt(epsilon / |a|) step (most of it above the smallest), is kicked only at
    the end of its step with gravity at those particles alone, and follows the global
    run; the total energy (gravitational included) changes as under global steps and
    the momentum of all particles is kept to the integration error."""
    from jaxspmhd.integration.blocks import timestep_bins
    from jaxspmhd.integration.rates import collisionless_particle_timestep
    from jaxspmhd.run.diagnostics import global_diagnostics

    setup, start, glob = live_halo_runs[0]
    _, _, block = live_halo_runs[5]
    softening = setup.config.self_gravity.softening
    dark = start.collisionless
    dt_dark = collisionless_particle_timestep(setup.params, softening, dark.acceleration)
    bins = np.bincount(np.asarray(timestep_bins(dt_dark, 0.5 * start.dt, 5)), minlength=6)

    def total_energy(state):
        x, m = state.all_particles("position", "mass")
        phi = np.asarray(setup.config.self_gravity(x, m)[1])
        w = 0.5 * float(np.sum(np.asarray(m) * phi))
        return global_diagnostics(state)["E_tot"] + w

    e0 = total_energy(start)
    drift_global = (total_energy(glob) - e0) / abs(e0)
    drift_block = (total_energy(block) - e0) / abs(e0)
    d0, db = global_diagnostics(start), global_diagnostics(block)
    m, v = (np.asarray(a) for a in start.all_particles("mass", "velocity"))
    scale = float(np.sum(m * np.linalg.norm(v, axis=1)))
    momentum = max(abs(db[f"p_{a}"] - d0[f"p_{a}"]) for a in "xyz") / scale
    moved = np.linalg.norm(np.asarray(glob.collisionless.position - dark.position), axis=1)
    apart = np.linalg.norm(
        np.asarray(block.collisionless.position - glob.collisionless.position), axis=1
    )
    print(
        f"dark bins at the start {bins.tolist()}; energy change: global {drift_global:.3e} "
        f"({int(glob.step)} steps), block {drift_block:.3e} ({int(block.step)} cycles); "
        f"momentum {momentum:.1e} of sum m|v|; dark matter apart {apart.max():.2e} kpc "
        f"after moving up to {moved.max():.2f}"
    )
    # measured: bins [0, 0, 0, 92, 224, 484]; energy -1.333e-3 (24 steps), -1.347e-3
    # (2 cycles); momentum 6.7e-6; dark matter 7.8e-3 kpc apart after moving 2.67 kpc
    assert float(block.time) == pytest.approx(0.01, rel=1e-12)
    assert np.count_nonzero(bins) >= 3 and bins[4:].sum() > bins.sum() / 2
    assert int(block.step) < int(glob.step) / 3
    assert abs(drift_block - drift_global) < 0.05 * abs(drift_global)
    assert momentum < 3e-5
    assert apart.max() < 5e-3 * moved.max()
    dark_end = block.collisionless
    limit = float(setup.params.c_force) * np.min(
        np.sqrt(softening / np.linalg.norm(np.asarray(dark_end.acceleration), axis=1))
    )
    assert float(block.dt) <= limit * (1 + 1e-12)


def test_block_steps_call_gravity_once_per_substep_as_in_each_capacity(monkeypatch):
    """A solver whose cost follows its targets (the tree) is called once per substep
    at all active particles, before the capacity switch. The cycle equals, to
    round-off, the one that calls the solver inside each capacity's branch: here the
    direct sum, with and without that flag (the tree's targets are checked against
    its full walk in tests/test_gravity.py)."""
    from jaxspmhd.gravity import DirectGravity

    class DirectOnce(DirectGravity):
        cost_follows_targets = True

    monkeypatch.setattr(galaxy, "hernquist_halo", hernquist_halo_in_child)
    # a small softening gives the dark matter the shortest steps, so that some
    # substeps have active dark matter and no active gas
    setup = live_halo_setup(timestep_levels=3, softening=0.05)
    direct = setup.config.self_gravity
    assert type(direct) is DirectGravity
    fields = {f.name: getattr(direct, f.name) for f in dataclasses.fields(direct)}
    once = dataclasses.replace(
        setup, config=dataclasses.replace(setup.config, self_gravity=DirectOnce(**fields))
    )
    ends = []
    for s in (once, setup):
        run = Run(s, None, progress=False, chunk_steps=2)
        ends.append(run.steps(2, run.steps(0)))
    hoisted, in_branches = ends
    assert float(hoisted.time) == float(in_branches.time) > 0
    pairs = [(hoisted, in_branches, n) for n in ("position", "velocity", "magnetic")]
    pairs += [
        (hoisted.collisionless, in_branches.collisionless, n)
        for n in ("position", "velocity", "acceleration")
    ]
    for a, b, name in pairs:
        a, b = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b)), name


def test_energy_budget_splits_the_gravity_work_from_the_isothermal_loss(monkeypatch):
    """The energy budget of a live-halo galaxy state: the gravity's work on the gas
    and the dark matter is what the potential energy gives up (dW/dt from forward
    mode through the direct sum's W, along every particle's velocity), and with the
    isothermal gas dE_therm is zero, so the total rate is the pressure and viscosity
    work on the gas, of which the viscosity's share only removes energy."""
    from jaxspmhd.studies.energy_budget import energy_budget

    monkeypatch.setattr(galaxy, "hernquist_halo", hernquist_halo_in_child)
    setup = live_halo_setup(lorentz=False)
    state = setup.state
    x, m, v = state.all_particles("position", "mass", "velocity")
    solver = setup.config.self_gravity

    def potential_energy(x):
        return 0.5 * jnp.sum(m * solver(x, m)[1])

    _, dw = jax.jvp(potential_energy, (x,), (v,))
    budget = energy_budget(setup, state)
    print({k: f"{val:.6e}" for k, val in budget.items()})
    assert budget["dW"] == pytest.approx(float(dw), rel=1e-10)
    assert abs(budget["dE_kin_collisionless"]) > 0.1 * abs(budget["dE_kin_gravity"])
    assert budget["dE_therm"] == 0.0
    assert budget["dE_tot"] == pytest.approx(
        budget["dE_kin_hydro"] + budget["dE_kin_lorentz"] + budget["dE_mag"], rel=1e-12
    )
    # the viscosity only removes kinetic energy (each pair's term is <= 0); on this
    # unrelaxed state it is nearly all of the hydrodynamic work (measured -2.697e14
    # of -2.693e14)
    assert budget["dE_kin_viscosity"] < 0.0
