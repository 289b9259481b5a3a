"""The host (numba) cell search called from inside a traced function through
``jax.pure_callback``: the other way for a traced run to rebuild its list, measured
against the JAX cell list (docs/performance.md), and the way the driver rebuilds its
lists inside its compiled chunks of steps.

The callback returns fixed shapes — ``capacity`` neighbours per particle and
``extra_capacity`` overflow pairs — with the longest row and the number of overflow
pairs it found, so an overflow is reported, never dropped, as with the JAX cell list.
``vmap_method="sequential"``: under ``jax.vmap`` with batched positions the host search
runs once per member (a search has no batch dimension to share); positions that are not
batched (kinematic runs batched over eta) call it once for all members. Positions and h
enter under ``stop_gradient``, so the callback needs no derivative rule.
"""

from __future__ import annotations

from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from jaxspmhd.core.box import Box
from jaxspmhd.neighbours.lists import NeighbourList, build_neighbour_list

HostSearch = Callable[[np.ndarray, np.ndarray, int, int], NeighbourList]


def traced_host_list(
    search: HostSearch, position, smoothing_length, *, capacity: int, extra_capacity: int
) -> NeighbourList:
    """``search(x, h, capacity, extra_capacity)`` (a host function returning a
    :class:`NeighbourList` of those shapes) called from a traced function; the list's
    ``required_capacity`` and ``extra_pairs`` say whether it fitted."""
    n = position.shape[0]
    dtype = position.dtype

    def host(x, h):
        nbr = search(np.asarray(x), np.asarray(h), capacity, extra_capacity)
        return jax.tree_util.tree_map(np.asarray, nbr)

    def shape(dims, kind):
        return jax.ShapeDtypeStruct(dims, kind)

    shapes = NeighbourList(
        indices=shape((n, capacity), jnp.int32),
        extra_rows=shape((extra_capacity,), jnp.int32),
        extra_cols=shape((extra_capacity,), jnp.int32),
        reference_position=shape((n, 3), dtype),
        reference_smoothing_length=shape((n,), dtype),
        skin_length=shape((n,), dtype),
        required_capacity=shape((), jnp.int32),
        extra_pairs=shape((), jnp.int32),
    )
    return jax.pure_callback(
        host,
        shapes,
        lax.stop_gradient(position),
        lax.stop_gradient(smoothing_length),
        vmap_method="sequential",
    )


def build_callback_list(
    position, smoothing_length, box: Box, support: float, skin: float, *, capacity: int
) -> tuple[NeighbourList, jax.Array]:
    """The neighbour list of the host search as a traced value, rows only (no overflow
    pairs); returns the list and the longest row the search found (> ``capacity``: the
    rows were cut and the call must be redone with a larger capacity)."""

    def search(x, h, capacity, extra_capacity):
        return build_neighbour_list(x, h, box, support, skin, capacity, extra_capacity)

    nbr = traced_host_list(
        search, position, smoothing_length, capacity=capacity, extra_capacity=0
    )
    return nbr, nbr.required_capacity
