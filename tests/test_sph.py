"""SPH operators on analytic fields: linear fields to the operator's discretisation
error on a disordered lattice, smooth periodic fields with a measured convergence order
on a lattice."""

from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxspmhd import Box, CubicSpline, build_neighbour_list
from jaxspmhd.problems.base import cubic_lattice
from jaxspmhd.sph import operators

# The operators compiled whole (kernel, box and the loop sizes static): called eagerly,
# each of their operations would be compiled on its own.
LOOP = ("batch_size",)
sph = SimpleNamespace(
    **{
        name: jax.jit(
            getattr(operators, name), static_argnums=(0, box), static_argnames=names
        )
        for name, box, names in (
            ("curl", 7, LOOP),
            ("divergence", 7, LOOP),
            ("gradient", 7, LOOP),
            ("laplacian", 6, LOOP),
            ("kernel_smooth", 4, LOOP),
            ("solve_density", 4, (*LOOP, "h_fact", "iterations", "reevaluate")),
        )
    }
)

KERNEL = CubicSpline()
BOX = Box()
K = 2 * np.pi


def lattice_setup(n, jitter=0.0, iterations=4, seed=0):
    x = cubic_lattice((n, n, n), 1.0 / n, (0.0, 0.0, 0.0))
    if jitter:
        x = (x + np.random.default_rng(seed).uniform(-jitter, jitter, x.shape) / n) % 1.0
    x = jnp.asarray(x)
    m = jnp.full(len(x), 1.0 / n**3)
    nbr = build_neighbour_list(x, jnp.full(len(x), 1.2 / n), BOX, KERNEL.support, 0.3)
    dens = sph.solve_density(
        KERNEL,
        m,
        jnp.full(len(x), 1.2 / n),
        nbr.indices,
        BOX,
        x,
        h_fact=1.2,
        iterations=iterations,
    )
    return x, m, nbr, dens


def args(x, m, nbr, dens):
    return (m, dens.smoothing_length, dens.density, dens.omega, nbr.indices, BOX, x)


def test_density_of_uniform_lattice_and_newton_tolerance():
    x, m, nbr, dens = lattice_setup(12)
    rel = float(jnp.max(jnp.abs(dens.density - 1.0)))
    assert rel < 2e-3, f"lattice density error {rel}"
    assert float(jnp.max(dens.residual)) < 1e-10, "h-rho Newton iteration not converged"
    # h = h_fact (m / rho)^(1/3) holds to the residual.
    h_expected = 1.2 * (m / dens.density) ** (1 / 3)
    np.testing.assert_allclose(dens.smoothing_length, h_expected, rtol=1e-9)


def test_newton_converges_quadratically():
    # Cold start h = 1.2 dx on a strongly disordered lattice: the residual falls
    # quadratically (measured 6e-2, 4e-3, 1e-5, 2e-10 after 1-4 iterations).
    res = [
        float(jnp.max(lattice_setup(10, jitter=0.3, iterations=k)[3].residual))
        for k in (1, 2, 3, 4)
    ]
    assert res[3] < 1e-8, res
    for a, b in zip(res[1:], res[2:], strict=False):
        assert b < 10 * a**2 + 1e-14, f"not quadratic: {res}"


def linear_field_errors(jitter):
    x, m, nbr, dens = lattice_setup(12, jitter=jitter)
    inside = np.all((np.asarray(x) > 0.25) & (np.asarray(x) < 0.75), axis=1)
    g = jnp.asarray([0.3, -1.2, 0.7])
    grad = sph.gradient(KERNEL, x @ g, *args(x, m, nbr, dens))
    # V = M x with a general matrix M: div = trace M, curl from the antisymmetric part.
    M = jnp.asarray([[0.2, 1.0, -0.4], [0.5, -0.3, 0.8], [-1.1, 0.6, 0.1]])
    v = x @ M.T
    div = sph.divergence(KERNEL, v, *args(x, m, nbr, dens))
    curl = sph.curl(KERNEL, v, *args(x, m, nbr, dens))
    curl_exact = np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])

    def rms(d):
        return float(np.sqrt(np.mean(np.asarray(d)[inside] ** 2)))

    # Periodic boxes hold no global linear field: only particles whose support stays
    # clear of the jump at the box faces are compared.
    return (
        rms(grad - g) / float(jnp.linalg.norm(g)),
        rms(div - jnp.trace(M)) / float(jnp.linalg.norm(M)),
        rms(curl - curl_exact) / float(jnp.linalg.norm(M)),
    )


def test_linear_fields_exact_on_lattice_and_error_scales_with_disorder():
    assert max(linear_field_errors(0.0)) < 1e-12
    small, large = linear_field_errors(0.05), linear_field_errors(0.2)
    for name, a, b in zip(("gradient", "divergence", "curl"), small, large, strict=True):
        # Standard SPH derivatives are not linear-exact on disordered particles; the
        # error is proportional to the disorder (about 0.2 x the jitter in dx units).
        assert b < 0.3 * 0.2, f"{name}: rms error {b} at jitter 0.2"
        assert 3.0 < b / a < 5.0, f"{name}: error not linear in disorder ({a}, {b})"


def smooth_errors(n):
    x, m, nbr, dens = lattice_setup(n)
    a = args(x, m, nbr, dens)
    X, Y, Z = x[:, 0], x[:, 1], x[:, 2]
    A = jnp.stack([jnp.sin(K * Y), jnp.sin(K * Z), jnp.sin(K * X)], axis=-1)
    curl_exact = -K * jnp.stack([jnp.cos(K * Z), jnp.cos(K * X), jnp.cos(K * Y)], axis=-1)
    div_exact = K * (jnp.cos(K * X) + jnp.cos(K * Y) + jnp.cos(K * Z))
    B = jnp.stack([jnp.sin(K * X), jnp.sin(K * Y), jnp.sin(K * Z)], axis=-1)
    phi = jnp.sin(K * X) * jnp.cos(K * Y)
    grad_exact = K * jnp.stack(
        [jnp.cos(K * X) * jnp.cos(K * Y), -jnp.sin(K * X) * jnp.sin(K * Y), 0 * X], axis=-1
    )

    def rms(d):
        return float(jnp.sqrt(jnp.mean(d**2)))

    return {
        "curl": rms(sph.curl(KERNEL, A, *a) - curl_exact) / K,
        "divergence": rms(sph.divergence(KERNEL, B, *a) - div_exact) / K,
        "gradient": rms(sph.gradient(KERNEL, phi, *a) - grad_exact) / K,
        "smooth": rms(
            sph.kernel_smooth(KERNEL, phi, dens.smoothing_length, nbr.indices, BOX, x) - phi
        ),
        "laplacian": rms(
            sph.laplacian(
                KERNEL, phi, m, dens.smoothing_length, dens.density, nbr.indices, BOX, x
            )
            + 2 * K**2 * phi
        )
        / K**2,
    }


@pytest.fixture(scope="module")
def convergence():
    return {n: smooth_errors(n) for n in (12, 16, 24)}


@pytest.mark.parametrize("operator", ["curl", "divergence", "gradient", "smooth"])
def test_second_order_convergence(convergence, operator):
    ns = np.array(sorted(convergence))
    errs = np.array([convergence[n][operator] for n in ns])
    order = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert 1.8 < order < 2.3, f"{operator}: measured order {order:.2f}, errors {errs}"


def test_brookshaw_laplacian_converges(convergence):
    # The Brookshaw Laplacian converges more slowly than the first derivatives: its
    # lattice-normalisation error at fixed h/dx adds to the O(h^2) part (measured
    # errors 7.4%, 5.0%, 3.3% at n = 12, 16, 24, order about 1.2).
    ns = np.array(sorted(convergence))
    errs = np.array([convergence[n]["laplacian"] for n in ns])
    order = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert order > 1.0 and errs[-1] < 0.04, f"order {order:.2f}, errors {errs}"


def test_kernel_smoothing_preserves_constants():
    x, m, nbr, dens = lattice_setup(8, jitter=0.3)
    c = jnp.full((len(x), 3), 2.5)
    out = sph.kernel_smooth(KERNEL, c, dens.smoothing_length, nbr.indices, BOX, x)
    np.testing.assert_allclose(out, 2.5, rtol=1e-13)


def test_batch_size_does_not_change_sums():
    x, m, nbr, dens = lattice_setup(8, jitter=0.3)
    phi = jnp.sin(K * x[:, 0])
    ref = sph.gradient(KERNEL, phi, *args(x, m, nbr, dens), batch_size=len(x))
    for size in (7, 100):
        out = sph.gradient(KERNEL, phi, *args(x, m, nbr, dens), batch_size=size)
        np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-12)
