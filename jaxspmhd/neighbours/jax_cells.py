"""A neighbour list built inside a jitted function: a cell list written in JAX, with
fixed capacities, so a traced run (:func:`jaxspmhd.simulate`) rebuilds its list without
leaving the device.

Particles are binned into cells no smaller than the largest search radius R_max =
support * h_max * (1 + skin), sorted by cell (a stable ``argsort``), and each particle's
candidates are the particles of its own and adjacent cells: ``cell_capacity`` slots per
cell, 27 cells (fewer along axes with under three cells). A candidate b is a neighbour of
a when |r_ab| < max(R_a, R_b), the gather-and-scatter criterion of
:func:`jaxspmhd.neighbours.build_neighbour_list`; the neighbours are packed, in candidate
order, into ``capacity`` slots padded with N.

Nothing is ever dropped silently: the list records what it needed —
``required_capacity`` (the longest row), and in :class:`CellReport` the fullest cell
and whether R_max outgrew the cell size — so the caller sees an overflow after the call
and redoes it with larger capacities (:func:`capacities_exceeded`).

Open axes: cells span ``box.size`` from ``box.lower``; particles beyond are clamped into
the edge cells, which keeps every pair within one cell index of each other (clamping is
monotone and shortens no distance below a cell) at the price of fuller edge cells.
"""

from __future__ import annotations

import itertools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from jaxspmhd.core.box import Box
from jaxspmhd.neighbours.lists import NeighbourList, padded_list


class CellGrid(NamedTuple):
    """Static cell geometry (hashable, part of the compiled function)."""

    shape: tuple[int, int, int]  # cells per axis
    cell_size: tuple[float, float, float]
    lower: tuple[float, float, float]
    periodic: tuple[bool, bool, bool]

    @property
    def n_cells(self) -> int:
        return self.shape[0] * self.shape[1] * self.shape[2]

    def offsets(self) -> np.ndarray:
        """The distinct adjacent-cell offsets (M, 3) (periodic axes with under three
        cells would otherwise visit a cell twice)."""
        per_axis = []
        for n, periodic in zip(self.shape, self.periodic, strict=True):
            if periodic and n < 3:
                per_axis.append(list(range(n)))
            else:
                per_axis.append([-1, 0, 1])
        return np.array(list(itertools.product(*per_axis)), dtype=np.int32)


def cell_grid(box: Box, search_radius: float, position=None) -> CellGrid:
    """Cells of at least ``search_radius`` on each axis of ``box``. Open axes span
    ``box.size``, or with ``position`` (host array) the particles' extent plus one
    radius either side."""
    shape, size, lower = [], [], []
    for axis in range(3):
        lo, length = box.lower[axis], box.size[axis]
        if not box.periodic[axis] and position is not None:
            x = np.asarray(position)[:, axis]
            lo = float(x.min()) - search_radius
            length = float(x.max() - x.min()) + 2.0 * search_radius
        n = max(1, int(math.floor(length / search_radius))) if search_radius > 0 else 1
        shape.append(n)
        size.append(length / n)
        lower.append(lo)
    return CellGrid(tuple(shape), tuple(size), tuple(lower), tuple(box.periodic))


def cell_counts(grid: CellGrid, position) -> np.ndarray:
    """Particles per cell (host, numpy), for sizing ``cell_capacity``."""
    x = np.asarray(position, dtype=np.float64)
    coords = np.floor((x - np.asarray(grid.lower)) / np.asarray(grid.cell_size))
    coords = coords.astype(np.int64)
    shape = np.asarray(grid.shape)
    coords = np.where(grid.periodic, np.mod(coords, shape), np.clip(coords, 0, shape - 1))
    flat = (coords[:, 0] * shape[1] + coords[:, 1]) * shape[2] + coords[:, 2]
    return np.bincount(flat, minlength=grid.n_cells)


class CellReport(NamedTuple):
    """What a build needed, for the host to compare with what it had."""

    required_capacity: jax.Array  # () int32: longest row
    required_cell_capacity: jax.Array  # () int32: fullest cell
    cell_too_small: jax.Array  # () bool: R_max exceeded the cell size


def _cell_coordinates(grid: CellGrid, position):
    lower = jnp.asarray(grid.lower, position.dtype)
    size = jnp.asarray(grid.cell_size, position.dtype)
    shape = jnp.asarray(grid.shape, jnp.int32)
    coords = jnp.floor((position - lower) / size).astype(jnp.int32)
    periodic = jnp.asarray(grid.periodic)
    return jnp.where(periodic, jnp.mod(coords, shape), jnp.clip(coords, 0, shape - 1))


def _flat(grid: CellGrid, coords):
    ny, nz = grid.shape[1], grid.shape[2]
    return (coords[..., 0] * ny + coords[..., 1]) * nz + coords[..., 2]


def build_cell_list(
    position,
    smoothing_length,
    box: Box,
    support: float,
    skin: float,
    *,
    grid: CellGrid,
    capacity: int,
    cell_capacity: int,
    batch_size: int = 2048,
) -> tuple[NeighbourList, CellReport]:
    """The neighbour list of ``position`` and ``smoothing_length`` (traceable; every
    shape is fixed by ``grid``, ``capacity`` and ``cell_capacity``). Returns the list
    (no overflow pairs: ``extra_capacity`` 0) and the :class:`CellReport`; the list is
    complete only if nothing in the report exceeds what was given."""
    n = position.shape[0]
    position = lax.stop_gradient(position)
    h = lax.stop_gradient(smoothing_length)
    radius = support * h * (1.0 + skin)
    coords = _cell_coordinates(grid, position)
    cell = _flat(grid, coords)
    order = jnp.argsort(cell, stable=True).astype(jnp.int32)
    sorted_cell = cell[order]
    cells = jnp.arange(grid.n_cells, dtype=cell.dtype)
    start = jnp.searchsorted(sorted_cell, cells, side="left").astype(jnp.int32)
    count = jnp.searchsorted(sorted_cell, cells, side="right").astype(jnp.int32) - start
    offsets = jnp.asarray(grid.offsets())
    shape = jnp.asarray(grid.shape, jnp.int32)
    periodic = jnp.asarray(grid.periodic)
    slots = jnp.arange(cell_capacity, dtype=jnp.int32)
    sorted_position = position[order]
    sorted_radius = radius[order]

    def row(args):
        a, x_a, c_a, r_a = args
        near = c_a[None, :] + offsets
        inside = jnp.all(periodic | ((near >= 0) & (near < shape)), axis=-1)
        near_cell = _flat(grid, jnp.mod(near, shape))
        first = start[near_cell][:, None] + slots[None, :]
        listed = inside[:, None] & (slots[None, :] < count[near_cell][:, None])
        first = jnp.where(listed, first, 0).reshape(-1)
        listed = listed.reshape(-1)
        dx = box.minimum_image(x_a[None, :] - sorted_position[first])
        r2 = jnp.sum(dx * dx, axis=-1)
        reach = jnp.maximum(r_a, sorted_radius[first])
        ids = order[first]
        hit = listed & (ids != a) & (r2 < reach * reach)
        slot = jnp.cumsum(hit) - 1
        packed = jnp.full((capacity,), n, jnp.int32)
        packed = packed.at[jnp.where(hit, slot, capacity)].set(ids, mode="drop")
        return packed, jnp.sum(hit).astype(jnp.int32)

    ids = jnp.arange(n, dtype=jnp.int32)
    indices, counts = lax.map(
        row, (ids, position, coords, radius), batch_size=min(batch_size, n)
    )
    nbr = padded_list(indices, position, h, support, skin, jnp.max(counts))
    # Axes whose offsets visit every cell cannot miss a pair, whatever the radius.
    bounded = [
        size
        for size, n_axis, per in zip(grid.cell_size, grid.shape, grid.periodic, strict=True)
        if not (per and n_axis < 3)
    ]
    too_small = jnp.max(radius) > (min(bounded) if bounded else np.inf)
    report = CellReport(jnp.max(counts), jnp.max(count), too_small)
    return nbr, report


def capacities_exceeded(report: CellReport, capacity: int, cell_capacity: int) -> bool:
    """Host check: whether a build (or any build of a run, with the reports' maxima)
    needed more than it had."""
    return bool(
        int(report.required_capacity) > capacity
        or int(report.required_cell_capacity) > cell_capacity
        or bool(report.cell_too_small)
    )
