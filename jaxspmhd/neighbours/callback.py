"""The host (numba) cell search called from inside a traced function through
``jax.pure_callback``: the other way for a traced run to rebuild its list, measured
against the JAX cell list (docs/performance.md).

The callback returns fixed shapes — ``capacity`` neighbours per particle and the
longest row it found — so an overflow is reported, never dropped, as with the JAX cell
list. ``vmap_method="sequential"``: under ``jax.vmap`` with batched positions the host
search runs once per member (a search has no batch dimension to share); positions that
are not batched (kinematic runs batched over eta) call it once for all members.
Positions and h enter under ``stop_gradient``, so the callback needs no derivative rule.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from jaxspmhd.core.box import Box
from jaxspmhd.neighbours.lists import NeighbourList, build_neighbour_list, padded_list


def build_callback_list(
    position, smoothing_length, box: Box, support: float, skin: float, *, capacity: int
) -> tuple[NeighbourList, jax.Array]:
    """The neighbour list of the host search as a traced value; returns the list (no
    overflow pairs) and the longest row the search found (> ``capacity``: the rows
    were cut and the call must be redone with a larger capacity)."""
    n = position.shape[0]
    position = lax.stop_gradient(position)
    h = lax.stop_gradient(smoothing_length)

    def host(x, h_host):
        nbr = build_neighbour_list(
            np.asarray(x), np.asarray(h_host), box, support, skin, capacity=capacity
        )
        required = max(int(nbr.required_capacity), 0)
        return np.asarray(nbr.indices, np.int32), np.int32(required)

    shapes = (
        jax.ShapeDtypeStruct((n, capacity), jnp.int32),
        jax.ShapeDtypeStruct((), jnp.int32),
    )
    indices, required = jax.pure_callback(
        host, shapes, position, h, vmap_method="sequential"
    )
    nbr = padded_list(indices, position, h, support, skin, required)
    return nbr, required
