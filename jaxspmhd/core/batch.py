"""Choices that the members of a batch make together.

Under ``jax.vmap`` a value computed from a batched one is batched, and a ``lax.cond``
or ``lax.switch`` on a batched predicate becomes a select that runs every branch for
every member. A run whose members take one step sequence (``simulate(...,
batch_axis=...)``) names the vmap's ``axis_name``; these helpers then reduce a choice
over the members, so it is one unbatched value and the branch is taken once. Without
an axis name they return their argument unchanged, and the program is that of a single
run.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jax import lax


def every_member(flag, batch_axis: str | None):
    """``flag``, or over ``batch_axis`` whether it holds for every member."""
    if batch_axis is None:
        return flag
    return lax.pmin(jnp.asarray(flag).astype(jnp.int32), batch_axis) > 0


def shared_min(values, batch_axis: str | None):
    """``values``, or over ``batch_axis`` their elementwise minimum over the members
    (a per-particle timestep bin that suits all of them)."""
    if batch_axis is None:
        return values
    return lax.pmin(values, batch_axis)


def keep_valid(valid, first, second):
    """``first`` where ``valid`` holds, else ``second`` (pytrees of one structure):
    inside a branch that every member of a batch takes because one of them needed
    it, each member whose own ``valid`` holds keeps what it had."""
    return jax.tree_util.tree_map(lambda a, b: jnp.where(valid, a, b), first, second)
