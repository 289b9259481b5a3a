"""Fixed-capacity neighbour lists as a padded (N, K) matrix, built on the host
(a numba cell list by default, scipy's cKDTree on request).

The list holds, for every particle a, the particles b with
``|r_ab| < max(R_a, R_b)`` where ``R = support * h * (1 + skin)`` at build time
(gather-and-scatter neighbours, as the symmetric SPH force needs both W(h_a) and W(h_b)).
Rows are padded with the sentinel ``N`` that every pair sum masks.

The list stays valid while, for every particle a,
``support * (h_a - h_build,a) + d_a + d_max <= skin_a = support * h_build,a * skin``, with
d_a its displacement since the build and d_max the largest one: a pair that interacts now
(|r_ab| < support * h_a, say) had |r_ab| < support * h_a + d_a + d_b <= support * h_build,a
+ skin_a at build time, so it is listed.
:func:`is_valid` checks this inside the jitted step. The numba cell list is the
default: on CPU it is several times faster than a tree or a jitted cell list
(docs/performance.md).
Overflow of the capacity is detected at build time and reported in ``required_capacity``;
the driver regrows and rebuilds, so no pair is ever dropped silently.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from jaxspmhd.core.batch import every_member
from jaxspmhd.core.box import Box
from jaxspmhd.neighbours.cell_search import aligned_empty, cell_search, shift_into_box


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class NeighbourList:
    """Neighbour pairs as a padded matrix plus a flat list of the pairs that overflow it.

    indices: (N, K) int32, neighbour ids, padded with N.
    extra_rows, extra_cols: (E,) int32, further pairs (a, b) of rows holding more than K
      neighbours (near a density jump, gather-scatter rows are several times longer than
      typical ones); padded with row N, which the sums drop.
    reference_position: (N, 3) positions at build.
    reference_smoothing_length: (N,) h at build.
    skin_length: (N,) absolute skin, support * h_build * skin.
    required_capacity: () int32, the largest neighbour count found at build.
    extra_pairs: () int32, pairs beyond K found at build; the list is usable only when
      ``extra_pairs <= E`` (arrays, so lists of equal shapes share one compiled step).
    """

    indices: jax.Array
    extra_rows: jax.Array
    extra_cols: jax.Array
    reference_position: jax.Array
    reference_smoothing_length: jax.Array
    skin_length: jax.Array
    required_capacity: jax.Array
    extra_pairs: jax.Array

    @property
    def capacity(self) -> int:
        return self.indices.shape[1]

    @property
    def extra_capacity(self) -> int:
        return self.extra_rows.shape[0]

    @property
    def overflowed(self) -> bool:
        return int(self.extra_pairs) > self.extra_capacity


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class ActiveRows:
    """The rows of ``neighbours`` for a subset of the particles: the pair sums over it
    (``sph.operators.pair_sum``) compute only the particles in ``rows`` and give zeros
    elsewhere (the compacted active set of a block timestep).

    neighbours: the full list (its rows are gathered for the active particles).
    rows: (M,) int32 ids of the active particles, padded with N (a static capacity M).
    """

    neighbours: NeighbourList
    rows: jax.Array

    def active(self) -> jax.Array:
        """(N,) bool: which particles ``rows`` holds."""
        n = self.neighbours.indices.shape[0]
        return jnp.zeros(n, bool).at[self.rows].set(True, mode="drop")


def _tree_coordinates(x: np.ndarray, box: Box, rmax: float):
    """Shift positions into [0, boxsize) per axis for cKDTree's periodic topology.

    Open axes get a box larger than the particle extent plus rmax, so no false image
    neighbour can appear across them.
    """
    lower = np.array(box.lower, dtype=np.float64)
    boxsize = np.array(box.size, dtype=np.float64)
    periodic = np.array(box.periodic, dtype=np.bool_)
    for axis in np.flatnonzero(~periodic):
        lo, hi = x[:, axis].min(), x[:, axis].max()
        lower[axis] = lo
        boxsize[axis] = (hi - lo) + 2.0 * rmax + 1.0
    # One numba pass over the particles (faster than np.mod per axis and a clip),
    # kept below the box size against round-off.
    top = np.nextafter(boxsize, 0.0)
    coords = shift_into_box(
        np.ascontiguousarray(x, np.float64), lower, boxsize, top, periodic
    )
    return coords, boxsize


def _query_all(tree, points, bound, rng, sample: int = 1024):
    """All tree points within ``bound`` of each point, as a padded (M, k) query.

    k comes from counting around a random sample; rows that fill all k slots (so may
    have more) are queried again with a larger k, so the result is always complete."""
    n = tree.n
    pick = points[rng.choice(len(points), size=min(sample, len(points)), replace=False)]
    counts = tree.query_ball_point(pick, bound, workers=-1, return_length=True)
    k = int(min(n, 1.2 * counts.max() + 8))
    dist, idx = tree.query(points, k=k, distance_upper_bound=bound, workers=-1)
    dist, idx = dist.reshape(len(points), k), idx.reshape(len(points), k)
    full = np.isfinite(dist[:, -1]) if k < n else np.zeros(len(points), bool)
    if full.any():
        more_dist, more_idx = _query_all(tree, points[full], bound, rng, sample)
        width = more_dist.shape[1]
        dist, idx = _pad_columns(dist, idx, width, n)
        dist[full], idx[full] = more_dist, more_idx
    return dist, idx


def _pad_columns(dist, idx, width, n):
    extra = width - dist.shape[1]
    return (
        np.pad(dist, ((0, 0), (0, extra)), constant_values=np.inf),
        np.pad(idx, ((0, 0), (0, extra)), constant_values=n),
    )


def _gather_matrix(tree, coords, radius, n_groups: int = 8):
    """Gather neighbours and their scatter partners.

    Returns the padded (N, k) matrix of b with |r_ab| < radius_a, b != a (padded with N,
    rows sorted by id so the valid entries come first), and the directed pairs (b, a)
    with radius_b <= |r_ab| < radius_a that the gather rows of b miss. Queries run in
    groups of similar radius with a scalar bound; a counting pass sizes each query.
    """
    n = len(radius)
    radius_of = np.append(radius, np.inf)  # sentinel id n never counts as a partner
    order = np.argsort(radius)
    groups = [g for g in np.array_split(order, min(n_groups, n)) if len(g)]
    rng = np.random.default_rng(0)
    results, extra_rows, extra_cols = [], [], []
    for group in groups:
        bound = float(radius[group].max())
        dist, idx = _query_all(tree, coords[group], bound, rng)
        outside = (dist >= radius[group][:, None]) | (idx == group[:, None])
        idx = np.where(outside, n, idx).astype(np.int32)
        scatter = (idx < n) & (dist >= radius_of[idx])
        if scatter.any():
            r_idx, c_idx = np.nonzero(scatter)
            extra_rows.append(idx[r_idx, c_idx])
            extra_cols.append(group[r_idx].astype(np.int32))
        idx.sort(axis=1)
        width = max(1, int((idx < n).sum(axis=1).max()))
        results.append((group, idx[:, :width]))
    width = max(idx.shape[1] for _, idx in results)
    matrix = np.full((n, width), n, dtype=np.int32)
    for group, idx in results:
        matrix[group, : idx.shape[1]] = idx
    empty = np.zeros(0, dtype=np.int32)
    rows = np.concatenate(extra_rows) if extra_rows else empty
    cols = np.concatenate(extra_cols) if extra_cols else empty
    return matrix, rows, cols


def build_neighbour_list(
    position: ArrayLike,
    smoothing_length: ArrayLike,
    box: Box,
    support: float,
    skin: float = 0.2,
    capacity: int | None = None,
    extra_capacity: int | None = None,
    method: str = "cells",
) -> NeighbourList:
    """Build the padded neighbour matrix on the host.

    Args:
      position: (N, 3) positions.
      smoothing_length: (N,) h.
      box: the domain (periodic axes use the minimum image).
      support: kernel support in units of h.
      skin: relative skin; listed radius is support * h * (1 + skin).
      capacity: K, the row length of the padded matrix; default from the distribution
        of neighbour counts (:func:`row_capacity`).
      extra_capacity: E, the length of the flat list of pairs beyond K; default the
        number found plus headroom. If more pairs than E spill over, the list has
        ``overflowed`` True and must not be used: build again with a larger E.
      method: ``"cells"`` (numba cell list, :mod:`jaxspmhd.neighbours.cell_search`;
        fastest for near-uniform sets) or ``"tree"`` (scipy cKDTree; for strongly
        clustered sets).
    """
    x = np.asarray(position, dtype=np.float64)
    h = np.asarray(smoothing_length, dtype=np.float64)
    n = x.shape[0]
    radius = support * h * (1.0 + skin)
    coords, boxsize = _tree_coordinates(x, box, float(radius.max()))
    if method == "cells":
        counts, matrix, extra_a, extra_b = cell_search(
            coords, boxsize, box.periodic, radius, capacity, row_capacity
        )
    elif method == "tree":
        counts, matrix, extra_a, extra_b = _tree_rows(coords, boxsize, radius, capacity)
    else:
        raise ValueError(f"unknown neighbour search {method!r}; valid: cells, tree")
    required = int(counts.max()) if n else 0
    n_extra = len(extra_a)
    if extra_capacity is None:
        extra_capacity = grown_capacity(n_extra, multiple=1024) if n_extra else 0
    keep = min(n_extra, extra_capacity)
    order = np.argsort(extra_a[:keep], kind="stable")
    extra_rows = aligned_empty(extra_capacity, np.int32)
    extra_cols = aligned_empty(extra_capacity, np.int32)
    extra_rows[:keep] = extra_a[:keep][order]
    extra_cols[:keep] = extra_b[:keep][order]
    extra_rows[keep:] = n
    extra_cols[keep:] = n
    dtype = jnp.asarray(position).dtype
    # Every array goes to the device in one batched transfer (a dispatch per array and
    # a device copy of the reference fields took about 0.7 ms of a 16^3 build under
    # cProfile). The aligned host arrays are taken without a copy on the CPU; the
    # reference fields are copies, never the caller's buffers, which the driver donates
    # to the step while the list lives on.
    fields = jax.device_put(
        (
            matrix,
            extra_rows,
            extra_cols,
            _aligned_copy(x, dtype),
            _aligned_copy(h, dtype),
            _aligned_copy(support * skin * h, dtype),
            np.int32(required),
            np.int32(n_extra),
        )
    )
    return NeighbourList(*fields)


def padded_list(indices, position, smoothing_length, support: float, skin: float, required):
    """A :class:`NeighbourList` of padded rows only (no overflow pairs), as the traced
    builds make it: reference fields from ``position`` and ``smoothing_length``,
    ``required`` the longest row the search found."""
    empty = jnp.zeros((0,), jnp.int32)
    return NeighbourList(
        indices=indices,
        extra_rows=empty,
        extra_cols=empty,
        reference_position=position,
        reference_smoothing_length=smoothing_length,
        skin_length=support * skin * smoothing_length,
        required_capacity=required,
        extra_pairs=jnp.asarray(0, jnp.int32),
    )


def _aligned_copy(values: np.ndarray, dtype) -> np.ndarray:
    """``values`` cast to ``dtype`` in a fresh host array that ``jax.device_put`` can
    take without a copy."""
    out = aligned_empty(values.shape, dtype)
    out[...] = values
    return out


def _tree_rows(coords, boxsize, radius, capacity):
    """Tree search: (counts, padded matrix, overflow rows, overflow cols)."""
    n = len(radius)
    tree = cKDTree(coords, boxsize=boxsize)
    gather, rows, cols = _gather_matrix(tree, coords, radius)
    gather_counts = (gather < n).sum(axis=1)
    # Scatter partners (rows, cols), grouped by row, ranked after the gather entries.
    order = np.argsort(rows, kind="stable")
    rows, cols = rows[order], cols[order]
    scatter_counts = np.bincount(rows, minlength=n)
    first = np.concatenate([[0], np.cumsum(scatter_counts)[:-1]]).astype(np.int64)
    slot = gather_counts[rows] + np.arange(len(rows)) - first[rows]
    counts = gather_counts + scatter_counts
    if capacity is None:
        capacity = row_capacity(counts)
    matrix = np.full((n, capacity), n, dtype=np.int32)
    width = min(capacity, gather.shape[1])
    matrix[:, :width] = gather[:, :width]
    fits = slot < capacity
    matrix[rows[fits], slot[fits]] = cols[fits]
    matrix.sort(axis=1)  # ascending ids: better gather locality, padding last
    # Everything beyond K spills into the flat list.
    g_rows, g_slot = np.nonzero(gather[:, width:] < n)
    extra_a = np.concatenate([g_rows, rows[~fits]]).astype(np.int32)
    extra_b = np.concatenate([gather[g_rows, width + g_slot], cols[~fits]]).astype(np.int32)
    return counts, matrix, extra_a, extra_b


def row_capacity(
    counts: np.ndarray, spill_cost: float = 4.0, multiple: int = 4, headroom: int = 1
) -> int:
    """Row length K for the padded matrix minimising N K + spill_cost * (pairs beyond K),
    plus ``headroom`` steps of ``multiple`` for the counts to drift into (a lattice's
    equal counts spread as soon as the particles move).

    A padded slot costs one pair evaluation whether used or not; a spilled pair costs
    about ``spill_cost`` of them (its own gather and a segment sum). The pair loops cost
    in proportion to K, so K follows the counts in steps of 4 instead of rounding up
    with a blanket margin (the measured costs are in docs/performance.md). Nothing else
    bounds the spill: where a few rows are very long (sparse particles whose
    gather-scatter rows reach into a dense core), K follows the bulk and the long rows'
    pairs go to the flat list, which the cost model prices."""
    if len(counts) == 0:
        return multiple
    top = int(counts.max())
    candidates = np.arange(multiple, top + multiple + 1, multiple)  # >= 1 entry
    sorted_counts = np.sort(counts)
    tail = np.concatenate([np.cumsum(sorted_counts[::-1])[::-1], [0]])
    first_above = np.searchsorted(sorted_counts, candidates, side="right")
    spilled = tail[first_above] - candidates * (len(counts) - first_above)
    cost = len(counts) * candidates + spill_cost * spilled
    return int(candidates[int(np.argmin(cost))]) + headroom * multiple


def grown_capacity(required: int, multiple: int = 8) -> int:
    """Capacity to grow to for ``required`` entries: 25% headroom, rounded up."""
    return int(math.ceil(1.25 * required / multiple) * multiple)


def is_valid(nbr: NeighbourList, position, smoothing_length, box: Box, support: float):
    """Whether the list still holds every interacting pair (jit-compatible boolean).

    Condition per particle: support * (h_a - h_build,a) + d_a + d_max <= skin_length_a.
    """
    disp = box.minimum_image(position - nbr.reference_position)
    d = jnp.sqrt(jnp.sum(disp * disp, axis=-1))
    growth = support * (smoothing_length - nbr.reference_smoothing_length)
    return jnp.all(growth + d + jnp.max(d) <= nbr.skin_length)


def covering_list(
    nbr: NeighbourList,
    aux,
    position,
    smoothing_length,
    box: Box,
    support: float,
    rebuild,
    reuse=True,
    batch_axis: str | None = None,
):
    """The list if it covers ``position`` at ``smoothing_length`` (:func:`is_valid`)
    and ``reuse`` holds, else ``rebuild(aux, position, smoothing_length)``: a traced
    choice (``lax.cond``) that returns (list, aux) either way. Over a ``batch_axis``
    every member rebuilds when one must (:func:`~jaxspmhd.core.batch.every_member`)."""
    keep = every_member(
        is_valid(nbr, position, smoothing_length, box, support) & reuse, batch_axis
    )
    return jax.lax.cond(
        keep,
        lambda n, a: (n, a),
        lambda n, a: rebuild(a, position, smoothing_length),
        nbr,
        aux,
    )


def neighbour_min(values, nbr: NeighbourList):
    """(N,) the smallest of ``values`` (N,) over each particle and its listed
    neighbours, the overflow pairs included (padded ids read the particle itself)."""
    n = nbr.indices.shape[0]
    own = jnp.arange(n, dtype=nbr.indices.dtype)[:, None]
    ids = jnp.where(nbr.indices < n, nbr.indices, own)
    lowest = jnp.minimum(values, jnp.min(values[ids], axis=1))
    if nbr.extra_rows.shape[0] == 0:
        return lowest
    rows = jnp.clip(nbr.extra_rows, 0, n - 1)
    cols = jnp.where(nbr.extra_cols < n, nbr.extra_cols, rows)
    spill = jax.ops.segment_min(values[cols], nbr.extra_rows, num_segments=n)
    return jnp.minimum(lowest, spill)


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
