"""Softened self-gravity by direct summation: the pair law, its potential, and the
conservation laws of the sum."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxspmhd.gravity import (
    SUPPORT_PER_EPSILON,
    direct_gravity,
    potential_energy,
    softened_force_factor,
    softened_potential,
)

RMS_P3M = 6e-3  # measured 4.0e-3
RMS_TREE = 5e-4  # theta = 0.6: measured 3.09e-4


def test_softened_force_is_minus_the_potential_gradient_and_newtonian_outside():
    eps = 0.3
    h = SUPPORT_PER_EPSILON * eps
    r = jnp.linspace(1e-3, 2.0 * h, 2001)
    dphi = jax.vmap(jax.grad(lambda x: softened_potential(x, eps)))(r)
    np.testing.assert_allclose(dphi / r, softened_force_factor(r, eps), rtol=1e-12)
    outside = r >= h
    np.testing.assert_allclose(softened_potential(r[outside], eps), -1 / r[outside])
    np.testing.assert_allclose(softened_force_factor(r[outside], eps), r[outside] ** -3)
    # Plummer-equivalent depth at r = 0, and continuity at u = 1/2 and 1
    assert float(softened_potential(0.0, eps)) == pytest.approx(-1 / eps, rel=1e-14)
    for u in (0.5, 1.0):
        below, above = (
            softened_potential(u * h * (1 - 1e-12), eps),
            softened_potential(u * h * (1 + 1e-12), eps),
        )
        assert abs(float(below - above)) < 1e-9


def cloud(n=300, seed=1):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 3))
    m = rng.uniform(0.5, 1.5, n) / n
    eps = rng.uniform(0.05, 0.2, n)
    return jnp.asarray(x), jnp.asarray(m), jnp.asarray(eps)


def test_direct_sum_matches_the_pair_law_and_conserves_momentum():
    x, m, eps = cloud()
    acc, phi = direct_gravity(x, m, eps, 2.0, chunk=64)
    # one target by hand
    dx = x[7] - x
    r = jnp.linalg.norm(dx, axis=1)
    e = jnp.maximum(eps[7], eps)
    g = jnp.where(r > 0, softened_force_factor(r, e), 0.0)
    np.testing.assert_allclose(acc[7], -2.0 * jnp.sum((m * g)[:, None] * dx, 0), rtol=1e-12)
    # pairwise antisymmetric: total momentum change zero to round-off
    total = jnp.sum(m[:, None] * acc, axis=0)
    scale = jnp.sum(m[:, None] * jnp.abs(acc), axis=0)
    assert float(jnp.max(jnp.abs(total) / scale)) < 1e-14
    # a subset of targets gives the same rows
    sub_acc, sub_phi = direct_gravity(x, m, eps, 2.0, targets=jnp.array([3, 7, 299]))
    np.testing.assert_allclose(sub_acc, acc[jnp.array([3, 7, 299])], rtol=1e-13)
    np.testing.assert_allclose(sub_phi, phi[jnp.array([3, 7, 299])], rtol=1e-13)


def test_accelerations_are_minus_the_energy_gradient():
    """m_a a_a = -dW/dx_a: the force and the potential energy are one pair law (the
    softening pair-symmetric), so energy is conserved by the force."""
    x, m, eps = cloud(120, seed=4)
    acc, _ = direct_gravity(x, m, eps)
    grad = jax.grad(lambda p: potential_energy(p, m, eps))(x)
    np.testing.assert_allclose(m[:, None] * acc, -grad, rtol=1e-10, atol=1e-14)


def test_uniform_sphere_interior_field_is_linear():
    """A homogeneous sphere (lattice points inside radius 1, total mass 1): inside, far
    from the surface, g(r) = -G M r / R^3 to the lattice's discreteness."""
    k = np.arange(-20, 21) / 20.0
    grid = np.stack(np.meshgrid(k, k, k, indexing="ij"), -1).reshape(-1, 3)
    grid = grid[np.linalg.norm(grid, axis=1) <= 1.0]
    m = np.full(len(grid), 1.0 / len(grid))
    r = np.linalg.norm(grid, axis=1)
    inner = np.flatnonzero((r > 0.2) & (r < 0.6))[::25]
    acc, _ = direct_gravity(jnp.asarray(grid), jnp.asarray(m), 0.05, targets=inner)
    radius = (len(grid) * 0.05**3 * 3 / (4 * np.pi)) ** (1 / 3)  # the lattice's volume
    exact = -grid[inner] / radius**3
    err = np.linalg.norm(np.asarray(acc) - exact, axis=1) / np.linalg.norm(exact, axis=1)
    print(
        f"uniform sphere: max relative error {err.max():.2e}, "
        f"rms {np.sqrt(np.mean(err**2)):.2e}"
    )
    assert err.max() < 3e-3


def gravitating_sphere_run(n_steps, n=400, seed=3, solver=None):
    """A self-gravitating gas sphere (G = M = 1, radius about 1, half virial thermal
    energy, so it contracts), open boundaries, float64, through the host driver."""
    from jaxspmhd import Box, Config, DirectGravity, Params, Run
    from jaxspmhd.problems.base import Setup, make_state

    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 3))
    x = x / np.linalg.norm(x, axis=1)[:, None] * rng.random(n)[:, None] ** (1 / 3)
    m = np.full(n, 1.0 / n)
    eps = 0.1
    w = float(potential_energy(jnp.asarray(x), jnp.asarray(m), eps))
    u = np.full(n, 0.25 * abs(w))  # E_therm = |W| / 4: half the virial value
    config = Config(
        box=Box(periodic=(False, False, False)),
        self_gravity=(solver or DirectGravity)(eps),
    )
    state = make_state(
        x, np.zeros_like(x), m, u, np.full(n, 1.2 * n ** (-1 / 3)), dtype="float64"
    )
    run = Run(
        Setup(state, config, Params().astype("float64"), np.array([0.0, 10.0])),
        None,
        progress=False,
        chunk_steps=50,
    )
    start = run.steps(0)
    return start, run.steps(n_steps, start), eps


def total_energy(state, eps):
    m = np.asarray(state.mass)
    e_kin = 0.5 * np.sum(m * np.sum(np.asarray(state.velocity) ** 2, axis=1))
    e_therm = np.sum(m * np.asarray(state.internal_energy))
    w = float(potential_energy(state.position, state.mass, eps))
    return e_kin, e_therm, w


def test_self_gravitating_sphere_conserves_momentum_and_energy():
    """Gravity inside the step: momentum to round-off, and E_kin + E_therm + W kept to
    the time-integration error while a fifth of W is turned into motion and heat."""
    start, end, eps = gravitating_sphere_run(60)
    m = np.asarray(end.mass)[:, None]
    p = np.sum(m * np.asarray(end.velocity), axis=0)
    assert np.max(np.abs(p)) < 1e-14 * np.sum(m * np.abs(np.asarray(end.velocity)))
    e0, e1 = total_energy(start, eps), total_energy(end, eps)
    released = e0[2] - e1[2]
    drift = (sum(e1) - sum(e0)) / abs(e0[2])
    print(
        f"t = {float(end.time):.3f}: W {e0[2]:.5f} -> {e1[2]:.5f}, E_kin {e1[0]:.5f},"
        f" E_therm {e0[1]:.5f} -> {e1[1]:.5f}, (E_tot change)/|W| {drift:.2e}"
    )
    assert released > 0.05 * abs(e0[2])
    assert abs(drift) < 5e-4


def test_p3m_matches_direct_summation_and_conserves_momentum():
    """Mesh long range plus short-range pairs against the direct sum (a Plummer-like
    cloud of 2000 particles, 32^3 mesh): rms relative error and round-off momentum."""
    from scipy.spatial import cKDTree

    from jaxspmhd.gravity.mesh import CUTOFF_PER_SPLIT, mesh_long_range, short_range_pairs

    rng = np.random.default_rng(11)
    n, cells = 2000, 32
    r = 1.0 / np.sqrt(rng.uniform(0.0, 1.0, n) ** (-2 / 3) - 1.0)
    r = r[r < 5.0]
    d = rng.normal(size=(len(r), 3))
    x = d / np.linalg.norm(d, axis=1)[:, None] * r[:, None]
    m = np.full(len(x), 1.0 / len(x))
    eps = 0.02
    lo = x.min(0) - 0.5
    size = float((x.max(0) - lo).max()) + 0.5
    r_split = 1.25 * size / cells
    pairs = cKDTree(x).query_pairs(CUTOFF_PER_SPLIT * r_split, output_type="ndarray")
    xj, mj = jnp.asarray(x), jnp.asarray(m)
    acc = mesh_long_range(xj, mj, 1.0, cells, r_split, jnp.asarray(lo), size)
    acc = acc + short_range_pairs(xj, mj, eps, 1.0, r_split, pairs[:, 0], pairs[:, 1])
    exact, _ = direct_gravity(xj, mj, eps)
    err = np.linalg.norm(np.asarray(acc - exact), axis=1) / np.linalg.norm(
        np.asarray(exact), axis=1
    )
    rms = float(np.sqrt(np.mean(err**2)))
    total = np.abs(np.sum(m[:, None] * np.asarray(acc), 0))
    scale = np.sum(m[:, None] * np.abs(np.asarray(acc)), 0)
    print(
        f"P3M, {len(x)} particles, {cells}^3: rms {rms:.2e}, max {err.max():.2e}, "
        f"momentum {np.max(total / scale):.1e}"
    )
    assert rms < RMS_P3M
    assert np.max(total / scale) < 1e-12


def test_hernquist_halo_acceleration_is_its_potential_gradient_and_its_particles_field():
    """The static halo: g = -grad Phi (autodiff), also softened; 20,000 particles
    sampled from it (the inverse of M(< r)) hold its M(< r) to their Poisson noise, and
    their direct-sum field averaged over 400 directions at r = 0.5, 1, 2, 4 obeys
    Gauss's law."""
    from jaxspmhd.gravity import HernquistHalo
    from jaxspmhd.studies.gravity_solvers import hernquist_sample

    halo = HernquistHalo(mass=1.0, scale=1.0)
    x = jnp.asarray(np.random.default_rng(2).normal(size=(50, 3)))
    grad = jax.vmap(jax.grad(lambda p: halo.potential(p)))(x)
    np.testing.assert_allclose(halo(x), -grad, rtol=1e-12)
    # softened: still -grad Phi, harmonic in its core, the cusp's field far outside it
    soft = HernquistHalo(mass=1.0, scale=1.0, softening=0.1)
    grad = jax.vmap(jax.grad(lambda p: soft.potential(p)))(x)
    np.testing.assert_allclose(soft(x), -grad, rtol=1e-12)
    small = jnp.asarray([[1e-4, -2e-4, 3e-4]])
    # the core's linear field, to its O((r / epsilon)^2) = 1.4e-5 correction
    np.testing.assert_allclose(soft(small), -small / (0.1 * 1.1**2), rtol=4e-5)
    far = jnp.asarray([[30.0, 0.0, 0.0]])
    # outside it, the cusp's field to its 1.5 (epsilon / r)^2 = 1.7e-5 correction
    np.testing.assert_allclose(soft(far), halo(far), rtol=3e-5)
    sample, m = hernquist_sample(20_000, r_max=1e4)
    # 400 Fibonacci-sphere directions at each radius (single probes scatter by several
    # percent: the field of the nearest particles)
    j = np.arange(400) + 0.5
    z, phi = 1 - 2 * j / 400, np.pi * (1 + 5**0.5) * j
    d = np.stack([np.sqrt(1 - z**2) * np.cos(phi), np.sqrt(1 - z**2) * np.sin(phi), z], 1)
    radii = np.array([0.5, 1.0, 2.0, 4.0])
    probes = (radii[:, None, None] * d[None]).reshape(-1, 3)
    k = len(probes)
    all_x = jnp.asarray(np.concatenate([probes, sample]))
    all_m = jnp.asarray(np.concatenate([np.zeros(k), m * (1e4 / (1e4 + 1)) ** 2]))
    acc, _ = direct_gravity(all_x, all_m, 1e-4, targets=jnp.arange(k))
    radial = np.sum(np.asarray(acc) * probes, axis=1) / np.linalg.norm(probes, axis=1)
    mean = radial.reshape(4, 400).mean(axis=1)
    # Gauss's law: the mean over the sphere is -G M(< r) / r^2 of the sample itself
    r_sample = np.linalg.norm(sample, axis=1)
    enclosed = np.array([np.sum(m[r_sample < r]) for r in radii])
    err = mean / (-enclosed / radii**2) - 1
    print(
        "mean g_r over 400 directions vs Gauss's law, r = 0.5, 1, 2, 4:", np.round(err, 4)
    )
    assert np.abs(err).max() < 0.01
    # and the sample's enclosed mass is the analytic M(< r) to its Poisson noise
    analytic = radii**2 / (radii + 1.0) ** 2
    sigma = np.sqrt(analytic * (1 - analytic) / len(m))
    assert np.all(np.abs(enclosed - analytic) < 4 * sigma)


def test_gravity_inside_a_traced_run_is_differentiable():
    """A self-gravitating gas sphere through ``jsm.simulate`` (the list rebuilt inside
    the run): the derivative of the final kinetic energy in the initial thermal energy
    (a scale of u), reverse mode against central differences, to t = 0.4 (early:
    the kinetic energy is that of the edge, pushed out by its pressure)."""
    import jaxspmhd as jsm
    from jaxspmhd import Box, Capacities, Config, Params
    from jaxspmhd.gravity import DirectGravity
    from jaxspmhd.problems.base import make_state
    from jaxspmhd.schemes import HYDRO

    rng = np.random.default_rng(5)
    n = 200
    x = rng.normal(size=(n, 3))
    x = x / np.linalg.norm(x, axis=1)[:, None] * rng.random(n)[:, None] ** (1 / 3)
    m = np.full(n, 1.0 / n)
    config = Config(
        box=Box(periodic=(False, False, False)), self_gravity=DirectGravity(0.1), skin=0.05
    )
    state = make_state(
        x,
        np.zeros_like(x),
        m,
        np.full(n, 0.15),
        np.full(n, 1.2 * n ** (-1 / 3)),
        dtype="float64",
    )
    params = Params().astype("float64")
    capacities = Capacities.for_state(config, state)
    dt = 0.01

    def kinetic(scale):
        result = jsm.simulate(
            config,
            HYDRO,
            state.replace(internal_energy=scale * state.internal_energy),
            params,
            (20 * dt, 40 * dt),
            capacities=capacities,
            max_steps=41,
            dt=dt,
        )
        return result.history["E_kin"][-1], result.flags.rebuilds

    value, rebuilds = jax.jit(kinetic)(1.0)
    grad = jax.jit(jax.grad(lambda s: kinetic(s)[0]))(1.0)
    fd = (kinetic(1.0 + 1e-5)[0] - kinetic(1.0 - 1e-5)[0]) / 2e-5
    print(
        f"E_kin {float(value):.6f}, rebuilds {int(rebuilds)}, "
        f"d E_kin / d scale {float(grad):.8e} vs {float(fd):.8e}"
    )
    assert int(rebuilds) >= 1
    np.testing.assert_allclose(grad, fd, rtol=1e-6)


def hernquist_cloud(n=3000, seed=5):
    from jaxspmhd.studies.gravity_solvers import hernquist_sample

    x, m = hernquist_sample(n, seed=seed)
    return jnp.asarray(x), jnp.asarray(m)


def test_tree_matches_direct_summation():
    """Barnes-Hut with quadrupoles (theta 0.6) against the direct sum on a Hernquist
    halo of 3000 particles whose centre is inside the softening (eps = 0.05 against a
    scale of 1): rms relative force error, the potential, and momentum only to the
    multipole error (the tree's forces are not pairwise antisymmetric)."""
    from jaxspmhd.gravity import TreeGravity

    x, m = hernquist_cloud()
    eps = 0.05
    acc, phi = jax.jit(TreeGravity(eps, 2.0))(x, m)
    exact, exact_phi = direct_gravity(x, m, eps, 2.0)
    err = np.linalg.norm(np.asarray(acc - exact), axis=1) / np.linalg.norm(
        np.asarray(exact), axis=1
    )
    rms = float(np.sqrt(np.mean(err**2)))
    phi_err = float(np.max(np.abs(np.asarray(phi / exact_phi) - 1.0)))
    total = np.abs(np.sum(np.asarray(m)[:, None] * np.asarray(acc), 0))
    momentum = float(np.max(total / np.sum(np.asarray(m)[:, None] * np.abs(acc), 0)))
    print(f"tree: rms {rms:.2e}, max {err.max():.2e}, Phi {phi_err:.2e}, p {momentum:.1e}")
    assert rms < RMS_TREE
    assert phi_err < 3e-4  # measured 1.86e-4
    assert momentum < 1e-4  # measured 4.1e-5


def test_gravity_of_an_active_set_is_the_full_sum_at_its_rows():
    """Self-gravity at a block timestep's active rows (ids padded with N): each solver's
    ``targets`` values equal its full evaluation at those particles, the rates'
    gravity is zero elsewhere, and the padding (which evaluates particle 0 and is
    dropped) leaves derivatives finite."""
    from jaxspmhd import Config, Params
    from jaxspmhd.gravity import DirectGravity, TreeGravity
    from jaxspmhd.integration.rates import gravity
    from jaxspmhd.problems.base import make_state

    x, m = hernquist_cloud(n=600)
    n = x.shape[0]
    rows = jnp.concatenate([jnp.arange(3, n, 7), jnp.full(13, n)]).astype(jnp.int32)
    valid = rows[rows < n]
    for solver in (DirectGravity(0.05, 2.0, chunk=64), TreeGravity(0.05, 2.0)):
        solver = jax.jit(solver)  # one compilation, not one per operation
        full_acc, full_phi = solver(x, m)
        acc, phi = solver(x, m, targets=valid)
        np.testing.assert_allclose(acc, full_acc[valid], rtol=1e-12, atol=0)
        np.testing.assert_allclose(phi, full_phi[valid], rtol=1e-12, atol=0)
    state = make_state(
        x, jnp.zeros_like(x), m, jnp.ones(n), jnp.full(n, 0.1), dtype="float64"
    )
    config = Config(self_gravity=DirectGravity(0.05, 2.0, chunk=64))
    params = Params().astype("float64")
    at_rows = jax.jit(lambda s, r: gravity(config, params, s, 0.0, r))
    gas, _ = at_rows(state, rows)
    full, _ = jax.jit(lambda s: gravity(config, params, s, 0.0))(state)
    inactive = np.setdiff1d(np.arange(n), np.asarray(valid))
    np.testing.assert_allclose(gas[valid], full[valid], rtol=1e-12, atol=0)
    assert np.all(np.asarray(gas)[inactive] == 0.0)

    def work(position):
        moved = state.replace(position=position)
        return jnp.sum(gravity(config, params, moved, 0.0, rows)[0] ** 2)

    assert bool(jnp.all(jnp.isfinite(jax.jit(jax.grad(work))(state.position))))


def test_tree_walks_only_the_groups_of_its_targets_and_the_dark_rows_are_kept_apart():
    """A compact target set (the 40 particles nearest one point, a few of the tree's
    groups): the tree walks those groups only, and the values equal the full walk's;
    with collisionless particles the rates' gravity at the active gas and dark rows
    (ids padded with N and M) equals the full evaluation there, and is zero at the
    other particles of both kinds."""
    from jaxspmhd import Config, Params
    from jaxspmhd.core.state import Collisionless
    from jaxspmhd.gravity import TreeGravity
    from jaxspmhd.gravity.tree import build_tree, target_groups
    from jaxspmhd.integration.rates import gravity
    from jaxspmhd.problems.base import make_state

    x, m = hernquist_cloud(n=3000)
    n = x.shape[0]
    near = np.argsort(np.linalg.norm(np.asarray(x) - np.asarray(x[17]), axis=1))[:40]
    targets = jnp.asarray(near, jnp.int32)
    solver = TreeGravity(0.05, 2.0)
    jitted = jax.jit(solver)  # one compilation, not one per operation
    full_acc, full_phi = jitted(x, m)
    acc, phi = jitted(x, m, targets=targets)
    np.testing.assert_allclose(acc, full_acc[targets], rtol=1e-12, atol=0)
    np.testing.assert_allclose(phi, full_phi[targets], rtol=1e-12, atol=0)
    tree = jax.jit(build_tree, static_argnums=(2, 3))(x, m, 8, 32)
    chosen = int(jnp.sum(jax.jit(target_groups, static_argnums=2)(tree, targets, 32)))
    groups = int(tree["n_groups"])
    print(f"groups walked: {chosen} of {groups}")
    # gathered into a 16th of the groups' slots
    assert 0 < chosen <= -(-tree["group_start"].shape[0] // 16) < groups / 10

    gas_n = 1000
    state = make_state(
        x[:gas_n],
        jnp.zeros((gas_n, 3)),
        m[:gas_n],
        jnp.ones(gas_n),
        jnp.full(gas_n, 0.1),
        dtype="float64",
    )
    dark_x = x[gas_n:]
    state = state.replace(
        collisionless=Collisionless(
            dark_x,
            jnp.zeros_like(dark_x),
            m[gas_n:],
            jnp.zeros_like(dark_x),
            jnp.arange(n - gas_n),
        )
    )
    config = Config(self_gravity=solver)
    params = Params().astype("float64")
    rows = jnp.asarray(np.r_[near[near < gas_n], [gas_n] * 5], jnp.int32)
    dark_ids = near[near >= gas_n] - gas_n
    dark_rows = jnp.asarray(np.r_[dark_ids, [n - gas_n] * 3], jnp.int32)
    gas, dark = jax.jit(lambda s: gravity(config, params, s, 0.0, rows, dark_rows))(state)
    gas_full, dark_full = jax.jit(lambda s: gravity(config, params, s, 0.0))(state)
    g_ids, d_ids = np.asarray(rows[rows < gas_n]), np.asarray(dark_ids)
    assert len(g_ids) > 0 and len(d_ids) > 0
    np.testing.assert_allclose(gas[g_ids], gas_full[g_ids], rtol=1e-12, atol=0)
    np.testing.assert_allclose(dark[d_ids], dark_full[d_ids], rtol=1e-12, atol=0)
    assert np.all(np.delete(np.asarray(gas), g_ids, axis=0) == 0.0)
    assert np.all(np.delete(np.asarray(dark), d_ids, axis=0) == 0.0)


def test_tree_gradients_match_finite_differences():
    """grad and jvp through the tree (moments and interactions are differentiable, its
    structure piecewise constant) against central differences, in positions (10
    interior particles moved, so no cell boundary or box edge is crossed) and masses."""
    from jaxspmhd.gravity import TreeGravity

    x, m = hernquist_cloud(1500)
    tree = TreeGravity(0.05)
    rng = np.random.default_rng(0)
    w = jnp.asarray(rng.normal(size=x.shape))

    @jax.jit
    def objective(p, mass):
        acc, phi = tree(p, mass)
        return jnp.sum(acc * w) + jnp.sum(phi * mass)

    grad_x, grad_m = jax.jit(jax.grad(objective, argnums=(0, 1)))(x, m)
    moved = np.argsort(np.linalg.norm(np.asarray(x), axis=1))[100:110]
    d = np.zeros(x.shape)
    d[moved] = rng.normal(size=(10, 3))
    d = jnp.asarray(d)
    step = 1e-6
    fd = (objective(x + step * d, m) - objective(x - step * d, m)) / (2 * step)
    _, jvp = jax.jit(lambda d: jax.jvp(lambda p: objective(p, m), (x,), (d,)))(d)
    np.testing.assert_allclose(float(jnp.sum(grad_x * d)), float(fd), rtol=1e-6)
    np.testing.assert_allclose(float(jvp), float(jnp.sum(grad_x * d)), rtol=1e-12)
    dm = jnp.asarray(rng.normal(size=m.shape)) * float(m[0])
    fd_m = (objective(x, m + step * dm) - objective(x, m - step * dm)) / (2 * step)
    np.testing.assert_allclose(float(jnp.sum(grad_m * dm)), float(fd_m), rtol=1e-6)


def test_tree_overflow_is_non_finite_and_batches_under_vmap():
    """Lists too short for the walk give non-finite accelerations (a run stops on them,
    never uses a truncated force); under vmap over the masses' scale the force scales."""
    from jaxspmhd.gravity import TreeGravity

    x, m = hernquist_cloud(600)
    acc, _ = jax.jit(TreeGravity(0.05, far_capacity=8, near_capacity=8))(x, m)
    assert not np.isfinite(np.asarray(acc)).any()
    tree = TreeGravity(0.05)
    both = jax.jit(jax.vmap(lambda s: tree(x, m * s)[0]))(jnp.array([1.0, 3.0]))
    np.testing.assert_allclose(both[1], 3.0 * both[0], rtol=1e-12)


@pytest.mark.slow
def test_self_gravitating_sphere_with_the_tree_conserves_energy():
    """The same contracting sphere as above under the tree in the step: E_kin + E_therm
    + W (W from the direct sum) kept near the direct-sum run's value, momentum to the
    tree's multipole error."""
    from jaxspmhd.gravity import TreeGravity

    start, end, eps = gravitating_sphere_run(60, solver=TreeGravity)
    m = np.asarray(end.mass)[:, None]
    p = np.sum(m * np.asarray(end.velocity), axis=0)
    e0, e1 = total_energy(start, eps), total_energy(end, eps)
    drift = (sum(e1) - sum(e0)) / abs(e0[2])
    momentum = np.max(np.abs(p)) / np.sum(m * np.abs(np.asarray(end.velocity)))
    print(f"tree in the step: (E_tot change)/|W| {drift:.2e}, momentum {momentum:.1e}")
    assert e0[2] - e1[2] > 0.05 * abs(e0[2])
    assert abs(drift) < 5e-4
    assert momentum < 8e-4  # measured 4.1e-4
