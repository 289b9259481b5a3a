"""Particle-particle particle-mesh (P3M) gravity with isolated boundaries.

The Newtonian pair force is split as in GADGET-2's TreePM (Springel 2005, Eqs. 19-21)
with the split scale r_s: the long-range part, force factor

    f_long(r) = [erf(r / (2 r_s)) - r / (r_s sqrt(pi)) exp(-r^2 / (4 r_s^2))] / r^3,

is convolved on a mesh (cloud-in-cell deposit and interpolation, both CIC windows
deconvolved in k-space, the mesh zero-padded to twice its size so nothing wraps:
Hockney & Eastwood 1988, Sect. 6-5), and the rest,
g(r) - f_long(r) with g the softened factor of :mod:`jaxspmhd.gravity.softening`, is
summed over the pairs closer than ``CUTOFF_PER_SPLIT * r_s``. The mesh convolves the
three components of the force kernel itself (three inverse FFTs, no finite
differences), so the mesh force is pairwise antisymmetric and conserves momentum.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
from jax.scipy.special import erf

from jaxspmhd.gravity.softening import softened_force_factor

CUTOFF_PER_SPLIT = 4.5
"""Short-range pairs are summed to r = 4.5 r_s, where the short-range part has fallen to
1.5e-3 of the Newtonian force (erfc(2.25) and its companion term)."""


def long_range_factor(r, r_split):
    """f_long(r) of the module docstring; its r -> 0 limit 1 / (6 sqrt(pi) r_s^3) below
    r = 1e-3 r_s (the first term of its series)."""
    small = r < 1e-3 * r_split
    rr = jnp.where(small, r_split, r)
    x = rr / (2.0 * r_split)
    value = (erf(x) - 2.0 * x / math.sqrt(math.pi) * jnp.exp(-x * x)) / rr**3
    return jnp.where(small, 1.0 / (6.0 * math.sqrt(math.pi) * r_split**3), value)


def _cic(position, lo, spacing, cells):
    """Lower cell index (N, 3) and the 8 CIC weights (N, 8) with their offsets (8, 3)."""
    s = (position - lo) / spacing - 0.5
    base = jnp.floor(s).astype(jnp.int32)
    frac = s - base
    offsets = jnp.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    w = jnp.prod(jnp.where(offsets[None] == 1, frac[:, None], 1.0 - frac[:, None]), -1)
    index = jnp.clip(base[:, None, :] + offsets[None], 0, cells - 1)
    return index, w


def mesh_long_range(position, mass, gravitational_constant, cells: int, r_split, lo, size):
    """Long-range accelerations (N, 3) from a ``cells``^3 mesh of side ``size`` from
    ``lo`` (every particle at least one cell inside), deposit and interpolation by CIC."""
    spacing = size / cells
    index, w = _cic(position, lo, spacing, cells)
    padded = 2 * cells
    flat = (index[..., 0] * padded + index[..., 1]) * padded + index[..., 2]
    rho = (
        jnp.zeros(padded**3, position.dtype)
        .at[flat.ravel()]
        .add((w * mass[:, None]).ravel())
    )
    rho_k = jnp.fft.rfftn(rho.reshape(padded, padded, padded))
    offset = jnp.arange(padded)
    offset = jnp.where(offset < cells, offset, offset - padded) * spacing
    dx = jnp.stack(jnp.meshgrid(offset, offset, offset, indexing="ij"))
    r = jnp.sqrt(jnp.sum(dx * dx, axis=0))
    # The plane at offset -cells has no +cells partner: zeroed, so the kernel times dx
    # is exactly odd (no particle pair is that far apart on the mesh).
    inside = jnp.arange(padded) != cells
    odd = inside[:, None, None] & inside[None, :, None] & inside[None, None, :]
    kernel = jnp.where(odd, -gravitational_constant * long_range_factor(r, r_split), 0.0)
    # Deconvolve the CIC window of the deposit and of the interpolation (Hockney &
    # Eastwood 1988, Eq. 7-40 with W(k) = prod sinc^2(k_i spacing / 2)) once each.
    n_full = jnp.pi * jnp.fft.fftfreq(padded)
    n_half = jnp.pi * jnp.fft.rfftfreq(padded)
    window = (
        jnp.sinc(n_full / jnp.pi)[:, None, None] ** 2
        * jnp.sinc(n_full / jnp.pi)[None, :, None] ** 2
        * jnp.sinc(n_half / jnp.pi)[None, None, :] ** 2
    )
    rho_k = rho_k / window**2
    acc = []
    for axis in range(3):
        green = jnp.fft.rfftn(kernel * dx[axis])
        grid = jnp.fft.irfftn(rho_k * green, s=(padded,) * 3).ravel()
        acc.append(jnp.sum(grid[flat] * w, axis=1))
    return jnp.stack(acc, axis=1)


def short_range_pairs(position, mass, softening, gravitational_constant, r_split, i, j):
    """Short-range accelerations (N, 3) over the listed pairs (i, j), each unordered
    pair once: -G m_b [g(r) - f_long(r)] (x_a - x_b) on a and the opposite on b."""
    n = position.shape[0]
    dx = position[i] - position[j]
    r = jnp.sqrt(jnp.sum(dx * dx, axis=1))
    factor = softened_force_factor(r, softening) - long_range_factor(r, r_split)
    pair = -gravitational_constant * factor[:, None] * dx
    acc = jax.ops.segment_sum(pair * mass[j][:, None], i, num_segments=n)
    return acc - jax.ops.segment_sum(pair * mass[i][:, None], j, num_segments=n)
