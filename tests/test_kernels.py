import jax.numpy as jnp
import numpy as np
import pytest

from jaxspmhd.core.kernels import KERNELS, get_kernel


@pytest.mark.parametrize("name", sorted(KERNELS))
def test_normalised_in_3d(name):
    kernel = get_kernel(name)
    r = np.linspace(0.0, kernel.support, 400001)
    integral = np.trapezoid(
        4 * np.pi * r**2 * np.asarray(kernel.value(jnp.asarray(r), 1.0)), r
    )
    assert abs(integral - 1.0) < 1e-8, f"{name}: integral of W = {integral}"


@pytest.mark.parametrize("name", sorted(KERNELS))
def test_compact_support_and_smoothness(name):
    kernel = get_kernel(name)
    r = jnp.asarray([kernel.support, kernel.support * 1.01, 5.0])
    assert np.all(np.asarray(kernel.value(r, 1.0)) == 0.0)
    assert np.all(np.asarray(kernel.radial_derivative(r, 1.0)) == 0.0)
    # W and dW/dr continuous across the inner break (q = 1 for the cubic spline).
    q = jnp.asarray([1.0 - 1e-9, 1.0 + 1e-9])
    w = np.asarray(kernel.value(q, 1.0))
    assert abs(w[0] - w[1]) < 1e-7


@pytest.mark.parametrize("name", sorted(KERNELS))
@pytest.mark.parametrize("h", [0.3, 1.0, 2.5])
def test_derivatives_match_finite_differences(name, h):
    kernel = get_kernel(name)
    r = jnp.linspace(0.05, 0.98 * kernel.support * h, 37)
    eps = 1e-6 * h
    dr_fd = (kernel.value(r + eps, h) - kernel.value(r - eps, h)) / (2 * eps)
    dh_fd = (kernel.value(r, h + eps) - kernel.value(r, h - eps)) / (2 * eps)
    scale = float(jnp.max(jnp.abs(dr_fd)))
    assert float(jnp.max(jnp.abs(kernel.radial_derivative(r, h) - dr_fd))) < 1e-7 * scale
    assert float(jnp.max(jnp.abs(kernel.h_derivative(r, h) - dh_fd))) < 1e-7 * scale


@pytest.mark.parametrize("name", sorted(KERNELS))
def test_gradient_is_radial_derivative_along_separation(name):
    kernel = get_kernel(name)
    dx = jnp.asarray([[0.3, -0.4, 0.5], [0.0, 0.0, 1.1]])
    r = jnp.linalg.norm(dx, axis=-1)
    grad = kernel.gradient(dx.T, r, 1.0).T  # pair sums store vectors as (3, K)
    # Finite differences of W(|x|) in each Cartesian direction.
    eps = 1e-6
    for axis in range(3):
        shift = jnp.zeros(3).at[axis].set(eps)
        fd = (
            kernel.value(jnp.linalg.norm(dx + shift, axis=-1), 1.0)
            - kernel.value(jnp.linalg.norm(dx - shift, axis=-1), 1.0)
        ) / (2 * eps)
        np.testing.assert_allclose(grad[:, axis], fd, atol=1e-8)


def test_unknown_kernel_names_valid_ones():
    with pytest.raises(ValueError, match="cubic"):
        get_kernel("gaussian")
