"""Kinematic runs with the particles at rest (``Config.fixed_particles``): the
induction equation in its Eulerian form, checked against exact kinematic solutions."""

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxspmhd as jsm
from jaxspmhd.integration.simulate import Capacities

K = 2 * np.pi
SPEED, T_END = 1.0, 0.1


@dataclass(frozen=True)
class UniformFlow:
    """v = U0 x_hat (U0 the parameter ``flow_speed``)."""

    def __call__(self, position, time, params):
        ones = jnp.ones_like(position[:, 0])
        zeros = jnp.zeros_like(ones)
        return params.flow_speed * jnp.stack([ones, zeros, zeros], axis=-1)


def advected_field(scheme):
    """B_y after T_END of a sine field B_y = -cos(k x) in a uniform flow along x, on
    a 16^3 lattice at rest; the exact solution is B_y = -cos(k (x - U0 t))."""
    setup = jsm.build_setup(
        "roberts-flow",
        n=16,
        scheme=scheme,
        dtype="float64",
        flow_speed=SPEED,
        eta=0.0,
        **({"resistivity": "off"} if scheme == "direct-induction" else {}),
    )
    config = setup.config.replace(prescribed_velocity=UniformFlow())
    x = np.asarray(setup.state.position)
    field = np.zeros_like(x)
    if scheme == "vector-potential":
        field[:, 2] = np.sin(K * x[:, 0]) / K  # curl A = (0, -cos(k x), 0)
    else:
        field[:, 1] = -np.cos(K * x[:, 0])
    state = setup.state.replace(magnetic=jnp.asarray(field))
    capacities = Capacities.for_state(config, state)
    result = jax.jit(
        lambda s: jsm.simulate(
            config,
            setup.scheme,
            s,
            setup.params,
            (T_END,),
            capacities=capacities,
            max_steps=400,
            observe=lambda s: s.magnetic_field,
        )
    )(state)
    assert not bool(result.flags.steps_exhausted)
    assert int(result.flags.rebuilds) == 1  # the initial build only
    b = np.asarray(result.history["observed"][-1])
    np.testing.assert_array_equal(np.asarray(result.state.position), x)
    return setup, x, b, result.state


def lattice_response(kernel, spacing, h, density, omega):
    """The semi-discrete solution on the lattice: the SPH derivative of exp(i k x) is
    i k_eff exp(i k x) with k_eff = -(1/(Omega rho)) sum_b m_b sin(k x_ab) dW/dx_ab
    (a sum over the lattice offsets)."""
    reach = int(np.ceil(kernel.support * h / spacing))
    r = np.arange(-reach, reach + 1) * spacing
    dx = np.stack(np.meshgrid(r, r, r, indexing="ij"), axis=-1).reshape(-1, 3)
    dist = np.linalg.norm(dx, axis=1)
    mass = spacing**3
    safe = np.where(dist > 0, dist, 1.0)
    dw_dx = np.asarray(kernel.radial_derivative(jnp.asarray(dist), h)) * dx[:, 0] / safe
    return -np.sum(mass * np.sin(K * dx[:, 0]) * dw_dx) / (omega * density)


@pytest.mark.parametrize("scheme", ["vector-potential", "direct-induction"])
def test_sine_field_is_advected_through_particles_at_rest(scheme):
    """Without the advection term the field would stand still (shift 0)."""
    setup, x, b, state = advected_field(scheme)
    # B_y = -a cos(k (x - s)) has the Fourier coefficient -a exp(-i k s) / 2.
    coeff = -2.0 * np.mean(b[:, 1] * np.exp(-1j * K * x[:, 0]))
    shift, amplitude = -np.angle(coeff) / K, np.abs(coeff)
    k_eff = lattice_response(
        setup.config.kernel,
        1.0 / 16,
        float(state.smoothing_length[0]),
        float(state.density[0]),
        float(state.omega[0]),
    )
    # The vector potential's B is the SPH curl of A_z = sin(k x) / k (the state holds
    # it unsmoothed: the kernel average of Eq. 10 is the force's alone).
    expected_amplitude = k_eff / K if scheme == "vector-potential" else 1.0
    print(
        f"{scheme}: shift {shift:.6f} (continuum {SPEED * T_END}, lattice "
        f"{SPEED * T_END * k_eff / K:.6f}), amplitude {amplitude:.6f} "
        f"(lattice {expected_amplitude:.6f}); relative errors "
        f"{shift / (SPEED * T_END * k_eff / K) - 1.0:.2e}, "
        f"{amplitude / expected_amplitude - 1.0:.2e}"
    )
    # Measured 2.6e-6 and 8e-7 (the time integration: KDK is second order in dt).
    assert abs(shift / (SPEED * T_END * k_eff / K) - 1.0) < 2e-5
    assert abs(amplitude / expected_amplitude - 1.0) < 1e-5
    np.testing.assert_allclose(b[:, [0, 2]], 0.0, atol=1e-10)


@pytest.mark.parametrize(("seed", "m", "parity"), [("sine", 2, 1), ("dynamo", 3, -1)])
def test_lattice_keeps_the_seed_kz_and_half_turn_parity(tmp_path, seed, m, parity):
    """The Roberts flow is independent of z and invariant under the half-turn
    (x, y) -> (-x, -y); so is the cell-centred lattice. A seed's field must therefore
    stay on its k_z = 2 pi m (z-spectrum) and keep its half-turn parity, which decides
    whether it can excite the dynamo (docs/validation.md). 12^3, float64, t = 0.02."""
    from jaxspmhd.cli import main
    from jaxspmhd.run import io

    argv = ["run", "roberts-flow", "--n", "12", "--t-end", "0.02", "--dtype", "float64"]
    argv += ["--set", f"seed={seed}", "--set", "n_outputs=1", "--out", str(tmp_path)]
    assert main([*argv, "--quiet", "--no-plot"]) == 0
    state, _ = io.read_snapshot(io.list_snapshots(tmp_path)[-1])
    n = 12
    cell = np.round(np.asarray(state.position) * n - 0.5).astype(int) % n
    b = np.zeros((n, n, n, 3))
    b[cell[:, 0], cell[:, 1], cell[:, 2]] = np.asarray(state.magnetic_field)
    power = (np.abs(np.fft.fft(b, axis=2)) ** 2).sum(axis=(0, 1, 3))
    assert power[[m, n - m]].sum() > (1 - 1e-12) * power.sum()
    assert np.abs(b).max() > 0.1  # not round-off (dynamo: 0.26, 4 points per wavelength)
    turned = b[::-1, ::-1] * np.array([-1.0, -1.0, 1.0])  # (-x, -y) on cell centres
    np.testing.assert_allclose(turned, parity * b, atol=1e-12 * np.abs(b).max())
