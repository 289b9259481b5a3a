"""Differentiating and batching whole runs: jax.grad through 20 steps equals central
finite differences (float64); jax.vmap over parameters equals separate runs."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxspmhd import build_neighbour_list, build_setup
from jaxspmhd.integration import REACHED_T_STOP, advance, initialise, make_step

N_STEPS = 20


@pytest.fixture(scope="module")
def wave_problem():
    # A finite-amplitude sound wave steepening: viscosity acts on approaching pairs.
    setup = build_setup(
        "sound-wave", n=8, amplitude=0.05, alpha=0.5, alpha_u=0.5, dtype="float64"
    )
    config = setup.config.replace(conductivity=True)
    state = setup.state
    nbr = build_neighbour_list(
        state.position, state.smoothing_length, config.box, config.kernel.support, skin=0.5
    )
    step = make_step(config)

    @jax.jit
    def final_kinetic_energy(params):
        s = initialise(config, params, state, nbr)
        s, status = advance(step, s, params, nbr, jnp.inf, N_STEPS, N_STEPS)
        e_kin = 0.5 * jnp.sum(s.mass * jnp.sum(s.velocity**2, axis=1))
        return e_kin, status

    return setup.params, final_kinetic_energy


def test_grad_wrt_viscosity_matches_finite_differences(wave_problem):
    params, f = wave_problem
    value, status = f(params)
    assert int(status) == REACHED_T_STOP, "neighbour list must cover all 20 steps"

    def energy(alpha):
        return f(params.replace(alpha=alpha))[0]

    alpha = params.alpha
    grad = float(jax.grad(energy)(alpha))
    eps = 1e-5
    fd = float((energy(alpha + eps) - energy(alpha - eps)) / (2 * eps))
    print(f"dE/dalpha: grad {grad:.10e}, central difference {fd:.10e}")
    assert grad < 0, "more viscosity must remove kinetic energy"
    assert abs(grad - fd) <= 1e-5 * abs(fd), f"grad {grad} vs finite difference {fd}"


def test_grad_wrt_conductivity_matches_finite_differences(wave_problem):
    params, f = wave_problem

    def energy(alpha_u):
        return f(params.replace(alpha_u=alpha_u))[0]

    grad = float(jax.grad(energy)(params.alpha_u))
    eps = 1e-5
    fd = float((energy(params.alpha_u + eps) - energy(params.alpha_u - eps)) / (2 * eps))
    print(f"dE/dalpha_u: grad {grad:.10e}, central difference {fd:.10e}")
    assert abs(grad - fd) <= 1e-5 * abs(fd), f"grad {grad} vs finite difference {fd}"


def test_vmap_over_parameters_equals_separate_runs(wave_problem):
    params, f = wave_problem
    alphas = jnp.asarray([0.2, 0.9])
    batched = params.replace(alpha=alphas)
    axes = jax.tree_util.tree_map(lambda _: None, params).replace(alpha=0)
    energies, statuses = jax.vmap(f, in_axes=(axes,))(batched)
    for i, a in enumerate(alphas):
        single, _ = f(params.replace(alpha=a))
        np.testing.assert_allclose(energies[i], single, rtol=1e-12)
    assert float(energies[0]) > float(energies[1])


@pytest.mark.parametrize("limit", ["t_stop", "step_stop", "list"])
def test_while_loop_equals_differentiable_scan(limit):
    """advance_while (the forward loop on one list) stops where advance (lax.scan) stops,
    with the same state to the bit and the same status, for each way a chunk ends."""
    from jaxspmhd.integration import advance_while

    setup = build_setup("sound-wave", n=8, amplitude=0.05, dtype="float64")
    config, params, state = setup.config, setup.params, setup.state
    skin = 0.05 if limit == "list" else 0.5  # 0.05: the list covers one step
    nbr = build_neighbour_list(
        state.position, state.smoothing_length, config.box, config.kernel.support, skin
    )
    step = make_step(config)
    state = initialise(config, params, state, nbr)
    t_stop = 4.5 * float(state.dt) if limit == "t_stop" else jnp.inf
    step_stop = 7 if limit == "step_stop" else None
    scan_state, scan_status = jax.jit(
        lambda s: advance(step, s, params, nbr, t_stop, 12, step_stop)
    )(state)
    loop_state, loop_status = jax.jit(
        lambda s: advance_while(step, s, params, nbr, t_stop, 12, step_stop)
    )(state)
    expected = {"t_stop": REACHED_T_STOP, "step_stop": REACHED_T_STOP, "list": 2}
    assert int(scan_status) == int(loop_status) == expected[limit]
    assert 0 < int(loop_state.step) < 12
    for a, b in zip(
        jax.tree_util.tree_leaves(scan_state),
        jax.tree_util.tree_leaves(loop_state),
        strict=True,
    ):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
