"""The one pair-sum primitive of the code and the SPH operators built on it.

Every interaction is "gather both ends of each pair, compute a pair term, sum onto the
particle". Neighbours are a padded (N, K) matrix (sentinel N); rows are processed in
chunks of ``batch_size`` particles with ``lax.map`` (a scan over chunks, each chunk
vectorised), which keeps the working set in cache (docs/performance.md).

Layout: inside a pair term the neighbour axis K is last. Fields of the neighbours b are
(K,) for scalars and (3, K) for vectors (gathered from component-first copies), the
separation ``pair.dx`` is (3, K), the fields of particle a keep their own shapes ((3,)
for vectors, so ``a.velocity[:, None] - b.velocity`` is v_ab), and a term returns
(..., K) arrays that are summed over K. With the short vector axis leading, every
operation runs along K with unit stride. The per-particle fields of a loop are a
NamedTuple with full names (fields left ``None`` are absent: nothing is gathered).

Sign conventions: ``dx = x_a - x_b`` (minimum image), ``grad_a W_ab = dW/dr dx / r``,
``q_ab = q_a - q_b``. Operators follow Price (2012, J. Comp. Phys. 231, 759), with
``Omega_a`` the grad-h term (the paper's ``f_a = 1 / Omega_a``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
from jax import lax

from jaxspmhd.core.box import Box
from jaxspmhd.core.kernels import Kernel
from jaxspmhd.neighbours.lists import ActiveRows, NeighbourList

PyTree = Any
DEFAULT_BATCH_SIZE = 2048


class Pair(NamedTuple):
    """Geometry of the pairs of one particle a with its K listed neighbours b."""

    dx: jax.Array  # (3, K) x_a - x_b, minimum image
    r: jax.Array  # (K,) |dx|, clamped away from zero where unused


class DensityParticle(NamedTuple):
    """Per-particle fields of the density loop."""

    mass: jax.Array  # (N,)
    smoothing_length: jax.Array  # (N,)


class OperatorParticle(NamedTuple):
    """Per-particle fields of the derivative, Laplacian and smoothing operators."""

    quantity: jax.Array  # (N,) or (N, 3) the field operated on
    mass: jax.Array | None = None  # (N,)
    smoothing_length: jax.Array | None = None  # (N,)
    density: jax.Array | None = None  # (N,)
    omega: jax.Array | None = None  # (N,)


def _gather(field, ids):
    """``field[ids]`` for ids that may hold the padding id N: unsigned ids gathered in
    clip mode, so padded entries read particle N - 1 (the callers mask them). Signed
    ids would first be wrapped (a compare, add and select per gathered field and slot)
    and a clamp to 0 adds a select; clip mode avoids both (docs/performance.md)."""
    return jnp.take(field, ids.astype(jnp.uint32), axis=0, mode="clip")


def pair_sum(
    pair_term: Callable[[PyTree, PyTree, Pair], PyTree],
    particles: PyTree,
    neighbours,
    box: Box,
    position: jax.Array,
    *,
    batch_size: int = DEFAULT_BATCH_SIZE,
    with_max: bool = False,
) -> PyTree:
    """Sum ``pair_term(a, b, pair)`` over each particle's neighbours.

    Args:
      pair_term: function of the fields of particle a (a pytree of per-particle values),
        the gathered fields of its K neighbours (trailing axis K: (K,) or (3, K)) and
        their geometry; returns a pytree of (..., K) pair contributions.
      particles: pytree of (N, ...) fields.
      neighbours: a :class:`NeighbourList` (padded rows plus the flat list of pairs
        beyond them), a bare (N, K) id matrix padded with N, or an
        :class:`~jaxspmhd.neighbours.lists.ActiveRows` (only its rows are summed; the
        other particles get zeros).
      box: domain (minimum image).
      position: (N, 3) positions.
      with_max: ``pair_term`` returns ``(sums, maxima)``; the second pytree is reduced
        by a maximum over neighbours (its terms must be >= 0: padded slots give 0).
    Returns:
      pytree of (N, ...) reductions, the structure of ``pair_term``'s output.
    """
    rows = None
    if isinstance(neighbours, ActiveRows):
        rows, neighbours = neighbours.rows, neighbours.neighbours
    if isinstance(neighbours, NeighbourList):
        indices, extra_rows, extra_cols = (
            neighbours.indices,
            neighbours.extra_rows,
            neighbours.extra_cols,
        )
    else:
        indices, extra_rows, extra_cols = neighbours, None, None
    n = indices.shape[0]
    tiny = jnp.finfo(position.dtype).tiny ** 0.5
    tree_map = jax.tree_util.tree_map

    def pair_terms(a, x_a, row):
        """Masked pair terms of particle a with the ids in ``row`` (K,)."""
        valid = row < n  # padded slots are masked below
        b = tree_map(lambda f: jnp.moveaxis(_gather(f, row), 0, -1), particles)
        dx = box.minimum_image(x_a[None, :] - _gather(position, row)).T
        r2 = jnp.where(valid, jnp.sum(dx * dx, axis=0), 1.0)
        r = jnp.sqrt(jnp.maximum(r2, tiny))
        terms = pair_term(a, b, Pair(dx, r))
        return tree_map(lambda t: jnp.where(valid, t, 0.0), terms)

    def reduce(terms, op):
        if with_max:
            sums, maxima = terms
            return tree_map(op[0], sums), tree_map(op[1], maxima)
        return tree_map(op[0], terms)

    def one_particle(args):
        a, x_a, row = args
        return reduce(
            pair_terms(a, x_a, row),
            (lambda t: jnp.sum(t, axis=-1), lambda t: jnp.max(t, axis=-1)),
        )

    # Reverse mode keeps each chunk's inputs and recomputes its pair terms in the
    # backward pass, so a loop holds the pair residuals of one chunk at a time, not of
    # every pair (a no-op when nothing is differentiated; ``lax.map``'s scan already
    # keeps the chunks apart, hence no CSE guard).
    one_particle = jax.checkpoint(one_particle, prevent_cse=False)
    if rows is None:
        size = min(batch_size, n)
        total = lax.map(one_particle, (particles, position, indices), batch_size=size)
    else:
        # Only the active rows, scattered back into zeros (padded ids N are dropped).
        targets = (
            tree_map(lambda f: _gather(f, rows), particles),
            _gather(position, rows),
            _gather(indices, rows),
        )
        compact = lax.map(one_particle, targets, batch_size=min(batch_size, len(rows)))
        total = tree_map(
            lambda t: jnp.zeros((n, *t.shape[1:]), t.dtype).at[rows].set(t, mode="drop"),
            compact,
        )
    if extra_rows is None or extra_rows.shape[0] == 0:
        return total
    if rows is not None:
        active = jnp.zeros(n, bool).at[rows].set(True, mode="drop")
        listed = _gather(active, extra_rows) & (extra_rows < n)
        extra_rows = jnp.where(listed, extra_rows, n)

    # Pairs beyond the padded rows: each is a row of length one, reduced onto its
    # particle with segment sums (rows padded with id n are dropped; their padded
    # columns make the terms zero anyway).
    @jax.checkpoint
    def one_pair(args):
        a, x_a, col = args
        return pair_terms(a, x_a, col[None])

    extra = _paged(one_pair, particles, position, extra_rows, extra_cols, batch_size)

    def seg_sum(t):
        return jax.ops.segment_sum(t[..., 0], extra_rows, num_segments=n)

    def seg_max(t):
        return jnp.maximum(0.0, jax.ops.segment_max(t[..., 0], extra_rows, num_segments=n))

    spilled = reduce(extra, (seg_sum, seg_max))
    if with_max:
        return (
            tree_map(jnp.add, total[0], spilled[0]),
            tree_map(jnp.maximum, total[1], spilled[1]),
        )
    return tree_map(jnp.add, total, spilled)


def _paged(one_pair, particles, position, extra_rows, extra_cols, page_size: int):
    """``one_pair`` over the flat list in pages of ``page_size`` pairs, a page whose
    rows are all padding (id N) skipped (``lax.cond``): the list keeps its pairs first
    and its headroom after them, and under an active set its other rows are padded, so
    the work follows the pairs present rather than the list's capacity. Returns the
    (E, ...) terms, zero on skipped pages."""
    n = position.shape[0]
    length = extra_rows.shape[0]
    size = min(page_size, length)
    pages = -(-length // size)
    pad = pages * size - length
    rows = jnp.pad(extra_rows, (0, pad), constant_values=n).reshape(pages, size)
    cols = jnp.pad(extra_cols, (0, pad), constant_values=n).reshape(pages, size)

    def one_page(ids):
        page_rows, page_cols = ids

        def evaluate(_):
            a_fields = jax.tree_util.tree_map(lambda f: _gather(f, page_rows), particles)
            return jax.vmap(one_pair)((a_fields, _gather(position, page_rows), page_cols))

        shapes = jax.eval_shape(evaluate, None)
        return lax.cond(
            jnp.all(page_rows >= n),
            lambda _: jax.tree_util.tree_map(lambda s: jnp.zeros(s.shape, s.dtype), shapes),
            evaluate,
            None,
        )

    terms = lax.map(one_page, (rows, cols))
    return jax.tree_util.tree_map(
        lambda t: t.reshape(pages * size, *t.shape[2:])[:length], terms
    )


class Density(NamedTuple):
    """Result of the density / smoothing-length solve."""

    density: jax.Array  # (N,) rho_a = sum_b m_b W(r_ab, h_a), self included
    smoothing_length: jax.Array  # (N,) h_a
    omega: jax.Array  # (N,) Omega_a = 1 + h_a/(3 rho_a) d rho_a / d h_a (1 / f_a)
    residual: jax.Array  # (N,) |rho_sum - rho(h)| / rho(h) at the returned h


def _density_sums(kernel: Kernel, mass, h, indices, box, position, batch_size):
    def term(a, b, pair):
        return (
            b.mass * kernel.value(pair.r, a.smoothing_length),
            b.mass * kernel.h_derivative(pair.r, a.smoothing_length),
        )

    fields = DensityParticle(mass, h)
    rho, drho_dh = pair_sum(term, fields, indices, box, position, batch_size=batch_size)
    zero = jnp.zeros_like(h)
    rho = rho + mass * kernel.value(zero, h)
    drho_dh = drho_dh + mass * kernel.h_derivative(zero, h)
    return rho, drho_dh


def solve_density(
    kernel: Kernel,
    mass,
    smoothing_length_guess,
    indices,
    box: Box,
    position,
    *,
    h_fact: float,
    iterations: int = 2,
    batch_size: int = DEFAULT_BATCH_SIZE,
    reevaluate: bool = True,
) -> Density:
    """Solve rho_a = sum_b m_b W(r_ab, h_a) together with h_a = h_fact (m_a/rho_a)^(1/3).

    Newton–Raphson on f(h) = rho_sum(h) - m (h_fact/h)^3 (Price 2012, Sect. 2.6), a fixed
    number of ``iterations`` under jit, each step limited to a factor 1.2 either way (the
    neighbour-list check afterwards catches any h beyond what the list covers). With
    ``reevaluate`` the density and Omega are then evaluated at the final h (one more
    loop), so they are exactly consistent with it; without, the last Newton step's
    density is carried to the new h by its first-order Taylor term,
    rho(h') = rho(h) + (d rho / dh)(h' - h), and Omega uses d rho / dh at h: one loop per
    iteration, the constraint met to O((h' - h)^2) (small when h starts from the
    previous step's value). ``residual`` measures how far (rho, h) is from the
    constraint.
    """
    h = smoothing_length_guess
    rho = drho_dh = None
    for _ in range(iterations):
        rho, drho_dh = _density_sums(kernel, mass, h, indices, box, position, batch_size)
        rho_h = mass * (h_fact / h) ** 3
        f = rho - rho_h
        df = drho_dh + 3.0 * rho_h / h
        h_new = jnp.clip(h - f / jnp.where(df > 0, df, jnp.inf), h / 1.2, h * 1.2)
        if not reevaluate:
            rho = rho + drho_dh * (h_new - h)
        h = h_new
    if reevaluate or iterations == 0:
        rho, drho_dh = _density_sums(kernel, mass, h, indices, box, position, batch_size)
    omega = 1.0 + h / (3.0 * rho) * drho_dh
    rho_h = mass * (h_fact / h) ** 3
    return Density(rho, h, omega, jnp.abs(rho - rho_h) / rho_h)


def _operator(kernel, quantity_term, fields, indices, box, position, batch_size):
    """Shared form -(1/(Omega_a rho_a)) sum_b m_b T(q_ab, grad_a W_ab(h_a))."""

    def term(a, b, pair):
        grad_w = kernel.gradient(pair.dx, pair.r, a.smoothing_length)
        q_ab = a.quantity[..., None] - b.quantity
        return b.mass * quantity_term(q_ab, grad_w)

    total = pair_sum(term, fields, indices, box, position, batch_size=batch_size)
    return -total / (fields.omega * fields.density)[:, None]


def divergence(
    kernel,
    vector,
    mass,
    h,
    density,
    omega,
    indices,
    box,
    position,
    batch_size=DEFAULT_BATCH_SIZE,
):
    """(div V)_a = -(1/(Omega_a rho_a)) sum_b m_b V_ab . grad_a W_ab(h_a) (Price 2012,
    Eq. 79 with grad-h); the paper's Eq. 7 for div A is this operator. Shape (N,)."""
    fields = OperatorParticle(vector, mass, h, density, omega)

    def dot(q_ab, grad_w):
        return jnp.sum(q_ab * grad_w, axis=0, keepdims=True)

    return _operator(kernel, dot, fields, indices, box, position, batch_size)[:, 0]


def curl(
    kernel,
    vector,
    mass,
    h,
    density,
    omega,
    indices,
    box,
    position,
    batch_size=DEFAULT_BATCH_SIZE,
):
    """(curl V)_a = (1/(Omega_a rho_a)) sum_b m_b V_ab x grad_a W_ab(h_a) (Price 2012,
    Eq. 80), written as -(1/(Omega rho)) sum m_b grad_a W_ab x V_ab; B = curl A of paper
    Eq. 2 uses it. Shape (N, 3)."""
    fields = OperatorParticle(vector, mass, h, density, omega)

    def cross(q_ab, grad_w):
        return jnp.cross(grad_w, q_ab, axis=0)

    return _operator(kernel, cross, fields, indices, box, position, batch_size)


def gradient(
    kernel,
    scalar,
    mass,
    h,
    density,
    omega,
    indices,
    box,
    position,
    batch_size=DEFAULT_BATCH_SIZE,
):
    """(grad phi)_a = -(1/(Omega_a rho_a)) sum_b m_b phi_ab grad_a W_ab(h_a), exact for
    linear phi up to the kernel's discrete normalisation. Shape (N, 3)."""
    fields = OperatorParticle(scalar, mass, h, density, omega)

    def scale(q_ab, grad_w):
        return q_ab * grad_w

    return _operator(kernel, scale, fields, indices, box, position, batch_size)


def laplacian(
    kernel,
    quantity,
    mass,
    h,
    density,
    indices,
    box,
    position,
    batch_size=DEFAULT_BATCH_SIZE,
):
    """Brookshaw (1985) Laplacian, (lap q)_a = 2 sum_b (m_b/rho_b) q_ab (dW_ab/dr)/r_ab
    with the symmetrised kernel W_ab = (W(h_a) + W(h_b))/2. ``quantity`` is (N,) or
    (N, 3); returns the same shape."""
    vector = quantity.ndim == 2
    q = quantity if vector else quantity[:, None]
    fields = OperatorParticle(q, mass, h, density)

    def term(a, b, pair):
        dw = 0.5 * (
            kernel.radial_derivative(pair.r, a.smoothing_length)
            + kernel.radial_derivative(pair.r, b.smoothing_length)
        )
        return (2.0 * b.mass / b.density * dw / pair.r) * (a.quantity[:, None] - b.quantity)

    out = pair_sum(term, fields, indices, box, position, batch_size=batch_size)
    return out if vector else out[:, 0]


def kernel_smooth(
    kernel, quantity, h, indices, box, position, batch_size=DEFAULT_BATCH_SIZE
):
    """Kernel-weighted average, paper Eq. 10: Q_a = sum_b Q_b W_ab / sum_b W_ab, the
    particle's own term included, W at h_a, no volume weighting. Shape as ``quantity``."""
    vector = quantity.ndim == 2
    q = quantity if vector else quantity[:, None]
    fields = OperatorParticle(q, smoothing_length=h)

    def term(a, b, pair):
        w = kernel.value(pair.r, a.smoothing_length)
        return w * b.quantity, w

    weighted, norm = pair_sum(term, fields, indices, box, position, batch_size=batch_size)
    w_self = kernel.value(jnp.zeros_like(h), h)
    out = (weighted + w_self[:, None] * q) / (norm + w_self)[:, None]
    return out if vector else out[:, 0]
