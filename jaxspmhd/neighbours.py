"""Fixed-capacity neighbour lists as a padded (N, K) matrix, built on the host.

The list holds, for every particle a, the particles b with
``|r_ab| < max(R_a, R_b)`` where ``R = support * h * (1 + skin)`` at build time
(gather-and-scatter neighbours, as the symmetric SPH force needs both W(h_a) and W(h_b)).
Rows are padded with the sentinel ``N`` that every pair sum masks.

The list stays valid while, for every particle a,
``support * (h_a - h_build,a) + d_a + d_max <= skin_a = support * h_build,a * skin``, with
d_a its displacement since the build and d_max the largest one: a pair that interacts now
(|r_ab| < support * h_a, say) had |r_ab| < support * h_a + d_a + d_b <= support * h_build,a
+ skin_a at build time, so it is listed.
:func:`is_valid` checks this inside the jitted step. Building uses scipy's cKDTree
(C++, multi-threaded queries), which measured far faster than a jitted cell list on CPU.
Overflow of the capacity is detected at build time and reported in ``required_capacity``;
the driver regrows and rebuilds, so no pair is ever dropped silently.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from scipy.spatial import cKDTree

from .box import Box


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class NeighbourList:
    """Padded neighbour matrix and the reference state it was built from.

    indices: (N, K) int32, neighbour ids, padded with N.
    reference_position: (N, 3) positions at build.
    reference_smoothing_length: (N,) h at build.
    skin_length: (N,) absolute skin, support * h_build * skin.
    required_capacity: () int32, the largest neighbour count found at build (an array,
      so lists of equal capacity share one compiled step).
    """

    indices: jax.Array
    reference_position: jax.Array
    reference_smoothing_length: jax.Array
    skin_length: jax.Array
    required_capacity: jax.Array

    @property
    def capacity(self) -> int:
        return self.indices.shape[1]

    @property
    def overflowed(self) -> bool:
        return int(self.required_capacity) > self.capacity


def _tree_coordinates(x: np.ndarray, box: Box, rmax: float):
    """Shift positions into [0, boxsize) per axis for cKDTree's periodic topology.

    Open axes get a box larger than the particle extent plus rmax, so no false image
    neighbour can appear across them.
    """
    lower = np.array(box.lower)
    coords = np.empty_like(x)
    boxsize = np.empty(3)
    for axis in range(3):
        if box.periodic[axis]:
            boxsize[axis] = box.size[axis]
            coords[:, axis] = np.mod(x[:, axis] - lower[axis], box.size[axis])
        else:
            lo, hi = x[:, axis].min(), x[:, axis].max()
            coords[:, axis] = x[:, axis] - lo
            boxsize[axis] = (hi - lo) + 2.0 * rmax + 1.0
    # Guard against values equal to the box size after round-off.
    coords = np.minimum(coords, np.nextafter(boxsize, 0.0))
    return coords, boxsize


def _gather_matrix(tree, coords, radius, n_groups: int = 8):
    """Gather neighbours and their scatter partners.

    Returns the padded (N, k) matrix of b with |r_ab| < radius_a, b != a (padded with N),
    and the directed pairs (b, a) with radius_b <= |r_ab| < radius_a that the gather
    rows of b miss. Queries run in groups of similar radius with a scalar bound.
    """
    n = len(radius)
    radius_of = np.append(radius, np.inf)  # sentinel id n never counts as a partner
    order = np.argsort(radius)
    groups = [g for g in np.array_split(order, min(n_groups, n)) if len(g)]
    results, extra_rows, extra_cols = [], [], []
    for group in groups:
        bound = float(radius[group].max())
        expected = 4.0 / 3.0 * math.pi * bound**3 * n / np.prod(tree.boxsize) + 8
        k = int(min(n, max(16, 1.3 * expected)))
        while True:
            dist, idx = tree.query(
                coords[group], k=k, distance_upper_bound=bound, workers=-1
            )
            if k >= n or not np.isfinite(dist[:, -1]).any():
                break
            k = min(n, 2 * k)
        outside = (dist >= radius[group][:, None]) | (idx == group[:, None])
        idx = np.where(outside, n, idx).astype(np.int32)
        scatter = (idx < n) & (dist >= radius_of[idx])
        if scatter.any():
            r_idx, c_idx = np.nonzero(scatter)
            extra_rows.append(idx[r_idx, c_idx])
            extra_cols.append(group[r_idx].astype(np.int32))
        results.append((group, idx))
    width = max(idx.shape[1] for _, idx in results)
    matrix = np.full((n, width), n, dtype=np.int32)
    for group, idx in results:
        matrix[group, : idx.shape[1]] = idx
    empty = np.zeros(0, dtype=np.int32)
    rows = np.concatenate(extra_rows) if extra_rows else empty
    cols = np.concatenate(extra_cols) if extra_cols else empty
    return matrix, rows, cols


def build_neighbour_list(
    position,
    smoothing_length,
    box: Box,
    support: float,
    skin: float = 0.2,
    capacity: int | None = None,
) -> NeighbourList:
    """Build the padded neighbour matrix on the host.

    Args:
      position: (N, 3) positions.
      smoothing_length: (N,) h.
      box: the domain (periodic axes use the minimum image).
      support: kernel support in units of h.
      skin: relative skin; listed radius is support * h * (1 + skin).
      capacity: K; defaults to the needed count rounded up to a multiple of 8. If the
        needed count exceeds it, the returned list has ``overflowed`` True (its rows are
        truncated and must not be used); build again with a larger capacity.
    """
    x = np.asarray(position, dtype=np.float64)
    h = np.asarray(smoothing_length, dtype=np.float64)
    n = x.shape[0]
    radius = support * h * (1.0 + skin)
    coords, boxsize = _tree_coordinates(x, box, float(radius.max()))
    tree = cKDTree(coords, boxsize=boxsize)
    matrix, rows, cols = _gather_matrix(tree, coords, radius)
    counts = (matrix < n).sum(axis=1)
    if len(rows):
        order = np.argsort(rows, kind="stable")
        rows, cols = rows[order], cols[order]
        extra_counts = np.bincount(rows, minlength=n)
        first = np.concatenate([[0], np.cumsum(extra_counts)[:-1]])
        # Extras go past the gather columns; the row sort below compacts them.
        column = matrix.shape[1] + np.arange(len(rows)) - first[rows]
        total = counts + extra_counts
        grown = np.full((n, int(column.max()) + 1), n, dtype=np.int32)
        grown[:, : matrix.shape[1]] = matrix
        grown[rows, column] = cols
        matrix, counts = grown, total
    matrix.sort(axis=1)  # ascending ids: compact rows, better gather locality
    required = int(counts.max()) if n else 0
    if capacity is None:
        capacity = max(8, int(math.ceil(required / 8) * 8))
    if matrix.shape[1] < capacity:
        matrix = np.pad(
            matrix, ((0, 0), (0, capacity - matrix.shape[1])), constant_values=n
        )
    matrix = np.ascontiguousarray(matrix[:, :capacity])
    dtype = jnp.asarray(position).dtype
    return NeighbourList(
        indices=jnp.asarray(matrix),
        reference_position=jnp.asarray(position, dtype=dtype),
        reference_smoothing_length=jnp.asarray(smoothing_length, dtype=dtype),
        skin_length=jnp.asarray(support * h * skin, dtype=dtype),
        required_capacity=jnp.asarray(required, dtype=jnp.int32),
    )


def grown_capacity(required: int) -> int:
    """Capacity to regrow to after an overflow: 25% headroom, a multiple of 8."""
    return int(math.ceil(1.25 * required / 8) * 8)


def is_valid(nbr: NeighbourList, position, smoothing_length, box: Box, support: float):
    """Whether the list still holds every interacting pair (jit-compatible boolean).

    Condition per particle: support * (h_a - h_build,a) + d_a + d_max <= skin_length_a.
    """
    disp = box.minimum_image(position - nbr.reference_position)
    d = jnp.sqrt(jnp.sum(disp * disp, axis=-1))
    growth = support * (smoothing_length - nbr.reference_smoothing_length)
    return jnp.all(growth + d + jnp.max(d) <= nbr.skin_length)


def brute_force_pairs(position, smoothing_length, box: Box, radius_factor: float):
    """Directed pairs with |r_ab| < radius_factor * max(h_a, h_b), O(N^2); for tests."""
    x = np.asarray(position, dtype=np.float64)
    h = np.asarray(smoothing_length, dtype=np.float64)
    dx = box.minimum_image_np(x[:, None, :] - x[None, :, :])
    dist = np.sqrt(np.sum(dx * dx, axis=-1))
    reach = radius_factor * np.maximum(h[:, None], h[None, :])
    close = dist < reach
    np.fill_diagonal(close, False)
    return {(int(a), int(b)) for a, b in zip(*np.nonzero(close), strict=True)}
