"""Whole runs as JAX functions (jsm.simulate): neighbour lists rebuilt inside the traced
loop, vmap equal to separate runs, gradients against finite differences and forward
mode, capacity overflow redone, and the driver's host loop as the reference."""

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxspmhd as jsm
from jaxspmhd.integration.simulate import Capacities, fits, redo_until_fits
from jaxspmhd.problems.base import make_state

# A kinematic Roberts flow at 8^3 with the particles moving along the flow: they cross
# a skin every step or two, so a run of 24 steps rebuilds its list about 15 times.
ROBERTS = {"n": 8, "dtype": "float64", "relax_time": 0.0, "particles": "flow"}
DT = 5e-4
TIMES = (6 * DT, 12 * DT, 24 * DT)


_SETUPS = {}


def roberts(scheme="vector-potential"):
    """The set-up and capacities of ``scheme``, built once (on the host, before any
    trace)."""
    if scheme not in _SETUPS:
        setup = jsm.build_setup("roberts-flow", scheme=scheme, **ROBERTS)
        _SETUPS[scheme] = setup, Capacities.for_state(setup.config, setup.state)
    return _SETUPS[scheme]


def run_roberts(
    params, scheme="vector-potential", capacities=None, checkpoint=True, batch_axis=None
):
    setup, default = roberts(scheme)
    return jsm.simulate(
        setup.config,
        setup.scheme,
        setup.state,
        params,
        TIMES,
        capacities=capacities or default,
        max_steps=16,
        dt=DT,
        checkpoint=checkpoint,
        batch_axis=batch_axis,
    )


def final_energy(eta, u0, scheme="vector-potential"):
    setup, _ = roberts(scheme)
    params = setup.params.replace(eta=eta, flow_speed=u0)
    return run_roberts(params, scheme).history["E_mag"][-1]


_RUNS = {}


def jitted_run(capacities):
    """``run_roberts`` jitted once per capacities (shared by the tests)."""
    if capacities not in _RUNS:
        _RUNS[capacities] = jax.jit(functools.partial(run_roberts, capacities=capacities))
    return _RUNS[capacities]


def test_run_rebuilds_its_list_and_reaches_every_output_time():
    setup, capacities = roberts()
    result = jitted_run(capacities)(setup.params)
    np.testing.assert_allclose(result.history["t"], TIMES, rtol=0, atol=1e-15)
    assert fits(result.flags, capacities)
    assert int(result.flags.rebuilds) >= 10
    assert not bool(result.flags.steps_exhausted | result.flags.not_finite)


@pytest.mark.parametrize(
    ("problem", "options"),
    [
        ("sound-wave", {"n": 12, "amplitude": 0.05, "t_end": 0.1, "skin": 0.01}),
        ("roberts-flow", {**ROBERTS, "t_end": 0.012}),
        (
            "sound-wave",
            {"n": 12, "amplitude": 0.05, "t_end": 0.1, "skin": 0.01, "timestep_levels": 2},
        ),
    ],
)
def test_traced_run_equals_the_host_driver(problem, options):
    """The same run through the command-line driver's host loop (numba lists rebuilt
    between jitted chunks, the same adaptive dt): equal to round-off; also under block
    timesteps (2 levels), whose cycles rebuild the list at their substeps."""
    setup = jsm.build_setup(problem, **{"dtype": "float64", "n_outputs": 2, **options})
    host = jsm.run(setup, progress=False)
    capacities = Capacities.for_state(setup.config, setup.state)
    result = jax.jit(
        lambda state, params: jsm.simulate(
            setup.config,
            setup.scheme,
            state,
            params,
            setup.output_times[1:],
            capacities=capacities,
            max_steps=host.steps,
        )
    )(setup.state, setup.params)
    assert int(result.state.step) == host.steps
    assert int(result.flags.rebuilds) > 1
    for name in ("position", "velocity", "density", "magnetic", "magnetic_field"):
        np.testing.assert_allclose(
            getattr(result.state, name),
            getattr(host.state, name),
            rtol=1e-9,
            atol=1e-12,
            err_msg=name,
        )


def test_vmap_over_parameters_equals_separate_runs():
    setup, _ = roberts()
    history = jax.jit(lambda eta: run_roberts(setup.params.replace(eta=eta)).history)
    etas = jnp.asarray([0.02, 0.04, 0.06])
    batch = jax.vmap(history)(etas)
    for i, eta in enumerate(etas):
        single = history(eta)
        np.testing.assert_allclose(batch["E_mag"][i], single["E_mag"], rtol=1e-12)
        np.testing.assert_allclose(batch["mean_B"][i], single["mean_B"], rtol=1e-12)


@pytest.fixture
def host_searches(monkeypatch):
    """A list that grows by one at each host neighbour search of a traced run."""
    from jaxspmhd.neighbours import callback

    calls = []
    search = callback.build_neighbour_list

    def counting(*args, **kwargs):
        calls.append(1)
        return search(*args, **kwargs)

    monkeypatch.setattr(callback, "build_neighbour_list", counting)
    return calls


def test_batch_with_one_step_sequence_shares_its_list_builds(host_searches):
    """vmap with ``batch_axis``: the members (eta only differs; kinematic) keep one
    list, so the host search runs as often as for one run, not once per member, and
    each member equals its separate run to round-off."""
    calls = host_searches
    setup, _ = roberts()

    def history(eta, axis=None):
        return run_roberts(setup.params.replace(eta=eta), batch_axis=axis).history

    etas = jnp.asarray([0.02, 0.04, 0.06])
    batched = jax.jit(jax.vmap(lambda e: history(e, "members"), axis_name="members"))
    batch = jax.block_until_ready(batched(etas))
    batch_calls = len(calls)
    single = jax.jit(history)
    for i, eta in enumerate(etas):
        del calls[:]
        one = jax.block_until_ready(single(eta))
        np.testing.assert_allclose(batch["E_mag"][i], one["E_mag"], rtol=1e-12)
    assert batch_calls == len(calls) > 2, (batch_calls, len(calls))


@pytest.mark.parametrize(
    "scheme",
    ["vector-potential", pytest.param("direct-induction", marks=pytest.mark.slow)],
)
def test_gradient_equals_forward_mode_and_finite_differences(scheme):
    """d E_mag(t_end) / d(eta, U0): reverse mode, forward mode (both columns of the
    Jacobian from one jvp, vmapped over the tangents) and central differences."""
    point = jnp.asarray([0.04, 16 * np.pi])
    roberts(scheme)

    def f(x):
        return final_energy(x[0], x[1], scheme)

    grad = jax.jit(jax.grad(f))(point)
    tangents = jnp.eye(2)
    forward = jax.jit(jax.vmap(lambda t: jax.jvp(f, (point,), (t,))[1]))(tangents)
    np.testing.assert_allclose(grad, forward, rtol=1e-8)
    value = jax.jit(f)
    for i, step in enumerate((1e-5, 1e-4)):
        shift = step * tangents[i]
        fd = (value(point + shift) - value(point - shift)) / (2 * step)
        np.testing.assert_allclose(grad[i], fd, rtol=1e-4)


def test_hydro_gradient_through_rebuilds_equals_finite_differences():
    """A hydro run (sound wave 8^3, skin 0.01, the list rebuilt several times): the
    derivative of the final kinetic energy in the viscosity alpha and in the initial
    amplitude (a scale of the initial velocities: a derivative in the initial state),
    reverse mode against forward mode and central differences."""
    setup = jsm.build_setup(
        "sound-wave", n=8, amplitude=0.05, skin=0.01, dtype="float64", t_end=0.1
    )
    capacities = Capacities.for_state(setup.config, setup.state)
    dt = 2e-3

    def energy(x):
        state = setup.state.replace(velocity=x[1] * setup.state.velocity)
        result = jsm.simulate(
            setup.config,
            setup.scheme,
            state,
            setup.params.replace(alpha=x[0]),
            (20 * dt, 40 * dt),
            capacities=capacities,
            max_steps=21,
            dt=dt,
        )
        return result.history["E_kin"][-1], result.flags.rebuilds

    point = jnp.asarray([1.0, 1.0])
    energy = jax.jit(energy)
    value, rebuilds = energy(point)
    assert int(rebuilds) >= 3
    grad = jax.jit(jax.grad(lambda x: energy(x)[0]))(point)
    forward = jax.jit(
        jax.vmap(lambda t: jax.jvp(lambda x: energy(x)[0], (point,), (t,))[1])
    )(jnp.eye(2))
    np.testing.assert_allclose(grad, forward, rtol=1e-8)
    for i in range(2):
        shift = 1e-5 * jnp.eye(2)[i]
        fd = (energy(point + shift)[0] - energy(point - shift)[0]) / 2e-5
        np.testing.assert_allclose(grad[i], fd, rtol=1e-4)
    assert grad[0] < 0 < grad[1]  # viscosity removes kinetic energy; a larger wave has more


@pytest.mark.parametrize(
    "search", [pytest.param("jax", marks=pytest.mark.slow), "callback"]
)
def test_overflow_is_redone_and_equals_the_larger_capacity_run(search):
    setup, default = roberts()
    capacities = dataclasses.replace(default, search=search)
    small = Capacities(8, 4, capacities.grid, search)

    def call(caps):
        result = jitted_run(caps)(setup.params)
        return result.history, result.flags

    _, flags = call(small)
    assert not fits(flags, small)
    redone, flags, used = redo_until_fits(call, small, setup.config, setup.state)
    assert used.capacity > 8 and fits(flags, used)
    reference, _ = call(capacities)
    np.testing.assert_allclose(redone["E_mag"], reference["E_mag"], rtol=1e-12)


def cold_cloud(levels: int):
    """400 particles in an open box with cold supersonic random motions (shocks, a
    spread of particle steps), float64, and capacities for a traced run."""
    rng = np.random.default_rng(43)
    n = 400
    x = rng.normal(size=(n, 3)) * 0.3
    v = 0.05 * rng.normal(size=(n, 3))
    m = np.full(n, 1.0 / n) * (1 + 0.5 * rng.random(n))
    h = np.full(n, 1.2 * n ** (-1 / 3))
    config = jsm.Config(
        box=jsm.Box(periodic=(False, False, False)),
        viscosity_switch=True,
        timestep_levels=levels,
        skin=0.5,  # h grows by more than the default skin in one step here
    )
    state = make_state(x, v, m, np.full(n, 0.01), h, dtype="float64")
    params = jsm.Params(alpha=1.0, alpha_min=0.1).astype("float64")
    return config, state, params, Capacities.for_state(config, state, margin=0.5)


@pytest.mark.parametrize("levels", [0, 2])
def test_dynamic_batch_with_one_step_sequence_rebuilds_only_when_a_member_must(
    levels, host_searches
):
    """A dynamic run (the positions differ between members) vmapped over alpha with
    ``batch_axis``: the members rebuild their lists together when one must, and under
    block timesteps share each particle's bin. Identical members equal the single run
    to round-off; different members finish together, close to their separate runs
    (measured, 1000 particles: E within 3.6e-6 with global steps, 1.3e-5 with 3
    levels), with no more host searches than their separate runs together (a plain
    vmap rebuilds at every step for every member)."""
    from jaxspmhd.schemes import HYDRO

    calls = host_searches
    config, state, params, capacities = cold_cloud(levels)
    t_end = 0.3

    def run(alpha, axis=None):
        result = jsm.simulate(
            config,
            HYDRO,
            state,
            params.replace(alpha=alpha),
            (t_end,),
            capacities=capacities,
            max_steps=12,
            batch_axis=axis,
        )
        energy = result.history["E_kin"][-1] + result.history["E_therm"][-1]
        failed = result.flags.list_invalid | result.flags.steps_exhausted
        return energy, result.state.density, result.state.step, failed

    single = jax.jit(run)
    alphas = jnp.asarray([0.5, 2.0])
    separate, separate_calls = [], 0
    for alpha in alphas:
        del calls[:]
        separate.append(jax.block_until_ready(single(alpha)))
        separate_calls += len(calls)
        assert not bool(separate[-1][3])
    batched = jax.jit(jax.vmap(lambda a: run(a, "members"), axis_name="members"))
    del calls[:]
    energy, density, steps, failed = jax.block_until_ready(batched(alphas))
    assert len(calls) <= separate_calls, (len(calls), separate_calls)
    assert not np.any(np.asarray(failed))
    assert int(steps[0]) == int(steps[1])
    for i in range(2):
        np.testing.assert_allclose(energy[i], separate[i][0], rtol=1e-4)
    assert abs(float(energy[1] - energy[0])) > 100 * abs(float(energy[0] - separate[0][0]))
    same = batched(jnp.asarray([2.0, 2.0]))
    np.testing.assert_allclose(same[1][0], separate[1][1], rtol=1e-12)
    np.testing.assert_allclose(same[1][1], separate[1][1], rtol=1e-12)
