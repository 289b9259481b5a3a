"""Barnes-Hut tree gravity with quadrupoles and group walks, under ``jit`` with fixed
shapes (Barnes & Hut 1986; the group walk of Barnes 1990; GADGET-2's tree, Springel
2005, Sect. 3.1).

The octree is a linear (Morton-ordered) tree over the particles' bounding cube with
``LEVELS`` = 20 levels below the root:

1. particles are sorted by the Morton key of their level-20 cell (20 bits per axis, in
   two int32 words); the cube holds all but the farthest 0.1% of them, which sit in its
   edge cells;
   a node of level l is a run of particles sharing the key's first 3 l bits, so every
   node is a contiguous range [start, end) of the sorted particles;
2. a node exists when its parent holds more than ``leaf_size`` particles; it is a leaf
   when it holds at most ``leaf_size`` (or sits at level 20). Ordered by (start, level)
   the nodes are in depth-first preorder, so the node after a subtree is the first
   with start >= end (its skip pointer) and a walk needs no stack;
3. each node carries its mass M, centre of mass and traceless quadrupole
   Q_ij = sum m (3 y_i y_j - |y|^2 delta_ij), y = x - x_com, from per-level segment
   sums about the cell centre (no cancellation of large moments in float32).

Targets are walked in groups of up to ``group_size`` consecutive sorted particles, cut
from the smallest nodes of at most 4 ``group_size``, so each group is compact. A node is
accepted for a group when the distance d from its centre of mass to the group's
bounding box obeys d > b_max / theta and d > b_max + h, with b_max the radius about the
centre of mass that holds the node's cell (or its farthest particle, where an outlier
in an edge cell is beyond) and h = 2.8 epsilon the softening support:
every pair it stands for is then Newtonian, and its field is the quadrupole expansion

    Phi = -G [M / r + r.Q.r / (2 r^5)],
    a = G [-M r / r^3 + Q r / r^5 - 5 (r.Q.r) r / (2 r^7)],     r = x - x_com.

A leaf that is not accepted is summed particle by particle with the softened pair law
of :mod:`jaxspmhd.gravity.softening`. The walk writes each group's accepted nodes and
leaves into lists of static capacity (``far_capacity``, ``near_capacity``); a group
whose list overflows gets non-finite accelerations, so a run stops on it rather than
use a truncated force. The structure (sort, nodes, lists) is integer-valued and built
under ``stop_gradient``; the moments and the interactions are differentiable in
positions and masses, so ``grad`` and ``jvp`` pass through (the tree's decisions are
piecewise constant). Forces are not pairwise antisymmetric: momentum is conserved only
to the multipole error.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jax import lax

from jaxspmhd.gravity.softening import (
    SUPPORT_PER_EPSILON,
    softened_force_factor,
    softened_potential,
)

OUTLIER_QUANTILE = 0.999
"""The tree's cube holds this fraction of the particles; the rest sit in edge cells."""

KEY_LEVELS = 10
"""Levels per 30-bit word of the Morton key (an int32 without 64-bit mode)."""

LEVELS = 2 * KEY_LEVELS
"""Levels below the root: the smallest cell is 2^-20 of the cube."""


def _spread_bits(v):
    """The 10 low bits of v moved to every third bit (bit k to bit 3 k)."""
    v = v & 0x3FF
    v = (v | (v << 16)) & 0x030000FF
    v = (v | (v << 8)) & 0x0300F00F
    v = (v | (v << 4)) & 0x030C30C3
    return (v | (v << 2)) & 0x09249249


def _quadrupole_field(r, mass, quad):
    """Acceleration / G (..., 3) and potential / G (...) at separations ``r`` (..., 3)
    from nodes of ``mass`` (...) and traceless quadrupole ``quad`` (..., 6: xx, yy, zz,
    xy, xz, yz); the expansion of the module docstring."""
    r2 = jnp.sum(r * r, axis=-1)
    inv_r = lax.rsqrt(r2)
    inv_r2 = inv_r * inv_r
    inv_r3 = inv_r * inv_r2
    inv_r5 = inv_r3 * inv_r2
    qxx, qyy, qzz, qxy, qxz, qyz = (quad[..., k] for k in range(6))
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    qr = jnp.stack(
        [
            qxx * x + qxy * y + qxz * z,
            qxy * x + qyy * y + qyz * z,
            qxz * x + qyz * y + qzz * z,
        ],
        axis=-1,
    )
    rqr = jnp.sum(r * qr, axis=-1)
    potential = -(mass * inv_r + 0.5 * rqr * inv_r5)
    acc = (
        -(mass * inv_r3)[..., None] * r
        + inv_r5[..., None] * qr
        - (2.5 * rqr * inv_r5 * inv_r2)[..., None] * r
    )
    return acc, potential


def build_tree(position, mass, leaf_size: int, group_size: int):
    """The linear octree of the module docstring: a dict of the sort ``order`` (N,),
    the sorted ``position`` and ``mass``, the target groups (``group_start``,
    ``group_end``, ``n_groups``), and per node (static capacity, real nodes first):
    ``start``, ``end``, ``skip``, ``leaf``, ``node_mass``, ``com``, ``quad``, ``b_max``,
    with ``n_nodes``."""
    n = position.shape[0]
    dtype = position.dtype
    levels = LEVELS
    fixed = lax.stop_gradient(position)
    # The cube holds all but the farthest 0.1% of the particles (in max-norm about the
    # median), which fall into its edge cells: a few distant particles (an untruncated
    # halo's tail) must not make every cell so large that the depth runs out.
    middle = jnp.median(fixed, axis=0)
    reach = jnp.quantile(jnp.max(jnp.abs(fixed - middle), axis=1), OUTLIER_QUANTILE)
    size = 2.0 * reach * (1.0 + 1e-5) + jnp.finfo(dtype).tiny
    lo = middle - 0.5 * size
    cells = 2**levels
    q = jnp.clip(((fixed - lo) / size * cells).astype(jnp.int32), 0, cells - 1)
    # The 60-bit Morton key as two 30-bit words: the first and the last 10 levels.
    high, low = (
        (_spread_bits(b[:, 0]) << 2) | (_spread_bits(b[:, 1]) << 1) | _spread_bits(b[:, 2])
        for b in (q >> KEY_LEVELS, q & (2**KEY_LEVELS - 1))
    )
    order = jnp.lexsort((low, high))
    high, low, q = high[order], low[order], q[order]
    x = position[order]
    m = jnp.asarray(mass, dtype)[order]
    index = jnp.arange(n)

    # Each particle's block at every level, all levels at once: a level-l block is a
    # run of equal key prefixes. Up to KEY_LEVELS the prefix is the first word shifted;
    # below, the first word whole and the second shifted (a shift by 30 empties a word).
    every_level = jnp.arange(levels + 1)
    high_shift = 3 * jnp.maximum(KEY_LEVELS - every_level, 0)
    low_shift = jnp.where(
        every_level <= KEY_LEVELS, 3 * KEY_LEVELS, 3 * (levels - every_level)
    )
    changes = jnp.zeros((levels + 1, n - 1), bool)
    for word, shift in ((high, high_shift), (low, low_shift)):
        prefix = word[None, :] >> shift[:, None]
        changes = changes | (prefix[:, 1:] != prefix[:, :-1])
    ones = jnp.ones((levels + 1, 1), bool)
    opens = jnp.concatenate([ones, changes], axis=1)
    closes = jnp.concatenate([changes, ones], axis=1)
    starts = lax.cummax(jnp.where(opens, index, 0), axis=1)
    ends = lax.cummin(jnp.where(closes, index + 1, n), axis=1, reverse=True)
    start = starts.T  # (N, L + 1): the block holding each particle
    count = ends.T - start
    first = start == index[:, None]
    parent_open = jnp.concatenate(
        [jnp.ones((n, 1), bool), count[:, :-1] > leaf_size], axis=1
    )
    valid = (first & parent_open).ravel()  # (start, level) row-major: preorder
    capacity = n + (levels + 1) * n // (leaf_size + 1) + 1
    rank = jnp.cumsum(valid) - 1
    n_nodes = (rank[-1] + 1).astype(jnp.int32)
    flat = jnp.nonzero(valid, size=capacity, fill_value=valid.shape[0])[0]
    real = flat < valid.shape[0]
    flat = jnp.where(real, flat, 0)
    node_start = jnp.where(real, flat // (levels + 1), n)
    node_level = flat % (levels + 1)
    node_end = jnp.where(real, node_start + count.ravel()[flat], n)
    node_leaf = (node_end - node_start <= leaf_size) | (node_level == levels)
    node_start, node_end = node_start.astype(jnp.int32), node_end.astype(jnp.int32)
    skip = jnp.searchsorted(node_start, node_end, side="left").astype(jnp.int32)

    # Target groups: runs of group_size particles cut from each particle's shallowest
    # block of at most 4 group_size (its level-20 block where that one is larger), so
    # groups are compact and nearly full.
    small = count <= 4 * group_size
    group_level = jnp.where(jnp.any(small, axis=1), jnp.argmax(small, axis=1), levels)
    block = jnp.take_along_axis(start, group_level[:, None], axis=1)[:, 0]
    opens = (index - block) % group_size == 0
    group_capacity = 3 * n // group_size + 64
    n_groups = jnp.sum(opens)
    group_start = jnp.nonzero(opens, size=group_capacity, fill_value=n)[0]
    group_start = group_start.astype(jnp.int32)
    group_end = jnp.concatenate([group_start[1:], jnp.array([n], jnp.int32)])

    def node_of(level):
        """The node (N,) that holds each particle at ``level``; ``capacity`` where its
        block there is not a node."""
        flat_of = start[:, level] * (levels + 1) + level
        return jnp.where(valid[flat_of], rank[flat_of], capacity)

    def add_level(level, moments):
        """Moments about each particle's cell centre at ``level``, summed into its
        node (one loop body for every level keeps the compiled program small)."""
        width = size / jnp.left_shift(1, level).astype(dtype)  # exact: a power of 2
        centre = lo + ((q >> (levels - level)).astype(dtype) + 0.5) * width
        y = x - lax.stop_gradient(centre)
        row = jnp.concatenate(
            [
                m[:, None],
                m[:, None] * y,
                m[:, None] * y * y,
                m[:, None] * y[:, [0, 0, 1]] * y[:, [1, 2, 2]],
            ],
            axis=1,
        )
        return moments + jax.ops.segment_sum(row, node_of(level), num_segments=capacity)

    moments = lax.fori_loop(0, levels + 1, add_level, jnp.zeros((capacity, 10), dtype))
    node_mass = moments[:, 0]
    safe_mass = jnp.where(node_mass > 0, node_mass, 1.0)
    offset = moments[:, 1:4] / safe_mass[:, None]  # centre of mass - cell centre
    second = moments[:, 4:10] - node_mass[:, None] * jnp.concatenate(
        [offset * offset, offset[:, [0, 0, 1]] * offset[:, [1, 2, 2]]], axis=1
    )
    trace = jnp.sum(second[:, :3], axis=1, keepdims=True)
    quad = jnp.concatenate([3.0 * second[:, :3] - trace, 3.0 * second[:, 3:]], axis=1)
    width = size / 2.0**node_level
    cell_centre = (
        lo
        + (
            (q[node_start.clip(0, n - 1)] >> (levels - node_level)[:, None]).astype(dtype)
            + 0.5
        )
        * width[:, None]
    )
    com = cell_centre + offset
    # b_max: the radius about the centre of mass that holds the node's cell, or its
    # farthest particle where that is beyond (the outliers in the edge cells).
    b_max = jnp.linalg.norm(offset, axis=1) + 0.5 * 3.0**0.5 * width
    fixed_sorted, fixed_com = fixed[order], lax.stop_gradient(com)

    def reach_level(level, b_max):
        """b_max raised to the farthest particle of each node at ``level``."""
        node = node_of(level)
        reach = jnp.linalg.norm(fixed_sorted - fixed_com[node], axis=1)
        return jnp.maximum(b_max, jax.ops.segment_max(reach, node, num_segments=capacity))

    b_max = lax.stop_gradient(lax.fori_loop(0, levels + 1, reach_level, b_max))
    return dict(
        order=order,
        group_start=group_start,
        group_end=group_end,
        n_groups=n_groups,
        position=x,
        mass=m,
        n_nodes=n_nodes,
        start=node_start,
        end=node_end,
        skip=skip,
        leaf=node_leaf,
        node_mass=node_mass,
        com=com,
        quad=quad,
        b_max=b_max,
    )


def group_members(tree, group_size: int):
    """(groups, group_size) sorted ids of each target group's particles, the slots
    past a group's end repeating the last particle, and the (groups, group_size) mask
    of the real ones."""
    n = tree["position"].shape[0]
    members = tree["group_start"][:, None] + jnp.arange(group_size)[None]
    member = members < tree["group_end"][:, None]
    return jnp.where(member, members, n - 1), member


def walk_groups(
    tree,
    theta,
    support,
    leaf_size: int,
    group_size: int,
    far_capacity: int,
    near_capacity: int,
):
    """Each group's accepted nodes and the particles of its opened leaves: far
    (groups, far_capacity) and near (groups, near_capacity) indices with their counts
    (groups,); a count above its capacity means the group's list overflowed.

    All groups advance together, one node each per iteration, with their lists updated
    by one scatter; the loop runs until every group has passed the last node (a vmapped
    loop would select whole carried lists per iteration instead)."""
    x = lax.stop_gradient(tree["position"])
    members, member = group_members(tree, group_size)
    x_members = x[members]
    lo = jnp.min(jnp.where(member[..., None], x_members, jnp.inf), axis=1)
    hi = jnp.max(jnp.where(member[..., None], x_members, -jnp.inf), axis=1)
    empty = ~member[:, 0]
    centre = jnp.where(empty[:, None], 0.0, 0.5 * (lo + hi))
    half = jnp.where(empty[:, None], 0.0, 0.5 * (hi - lo))
    com = lax.stop_gradient(tree["com"])
    b_max, start, end = tree["b_max"], tree["start"], tree["end"]
    skip, leaf, n_nodes = tree["skip"], tree["leaf"], tree["n_nodes"]
    groups = members.shape[0]
    lane = jnp.arange(groups)

    def body(carry):
        i, off, n_far, n_near, far, near_s, near_e = carry
        active = i < n_nodes
        node = jnp.minimum(i, n_nodes - 1)
        gap = jnp.maximum(jnp.abs(com[node] - centre) - half, 0.0)
        d = jnp.sqrt(jnp.sum(gap * gap, axis=1))
        accept = active & (d * theta > b_max[node]) & (d > b_max[node] + support)
        is_leaf = leaf[node]
        opened_leaf = active & ~accept & is_leaf
        far = far.at[lane, jnp.where(accept, n_far, far_capacity)].set(node, mode="drop")
        s = start[node] + off
        e = jnp.minimum(end[node], s + leaf_size)
        slot = jnp.where(opened_leaf, n_near, near_capacity)
        near_s = near_s.at[lane, slot].set(s, mode="drop")
        near_e = near_e.at[lane, slot].set(e, mode="drop")
        leaf_done = e >= end[node]
        next_i = jnp.where(
            accept | (opened_leaf & leaf_done),
            skip[node],
            jnp.where(is_leaf, i, i + 1),
        )
        next_off = jnp.where(opened_leaf & ~leaf_done, off + leaf_size, 0)
        return (
            jnp.where(active, next_i, i),
            next_off,
            n_far + accept,
            n_near + opened_leaf,
            far,
            near_s,
            near_e,
        )

    zero = jnp.zeros(groups, jnp.int32)
    init = (
        jnp.where(empty, n_nodes, 0).astype(jnp.int32),
        zero,
        zero,
        zero,
        jnp.zeros((groups, far_capacity), jnp.int32),
        jnp.zeros((groups, near_capacity), jnp.int32),
        jnp.zeros((groups, near_capacity), jnp.int32),
    )
    out = lax.while_loop(lambda c: jnp.any(c[0] < n_nodes), body, init)
    _, _, n_far, n_near, far, near_s, near_e = out

    def particles(near_s, near_e, n_near):
        """The opened leaves' ranges as one list of particles: slot j holds particle
        j - (entries before its range) of the range whose cumulative length passes j."""
        length = jnp.where(jnp.arange(near_capacity) < n_near, near_e - near_s, 0)
        last = jnp.cumsum(length)
        slot = jnp.arange(near_capacity)
        r = jnp.minimum(jnp.searchsorted(last, slot, side="right"), near_capacity - 1)
        source = near_s[r] + slot - (last[r] - length[r])
        count = jnp.where(n_near > near_capacity, near_capacity + 1, last[-1])
        return jnp.where(slot < last[-1], source, 0).astype(jnp.int32), count

    near, n_source = jax.vmap(particles)(near_s, near_e, n_near)
    return (far, near, n_far, n_source), (members, member)


PAGE = 64
"""Interactions per page: each group's lists are cut into pages of this many entries."""


def _pages(count, capacity: int):
    """Page table of lists with ``count`` (groups,) entries (capped at ``capacity``):
    the total number of pages, and for every possible page its group and first entry."""
    groups = count.shape[0]
    per_group = -(-jnp.minimum(count, capacity) // PAGE)
    last = jnp.cumsum(per_group)
    slots = groups * (-(-capacity // PAGE))
    page = jnp.arange(slots)
    group = jnp.minimum(jnp.searchsorted(last, page, side="right"), groups - 1)
    first = (page - (last[group] - per_group[group])) * PAGE
    return last[-1], group.astype(jnp.int32), first.astype(jnp.int32)


def evaluate_groups(tree, lists, groups, softening, batch: int):
    """Accelerations / G (N, 3) and potentials / G (N,), in the particles' input order,
    from the walk's lists:
    quadrupoles of the accepted nodes plus softened pairs with the opened leaves'
    particles (the self pair left out); non-finite in groups whose lists overflowed.

    The lists are evaluated a page (``PAGE`` entries) at a time, ``batch`` pages per
    iteration of a loop of static length whose iterations past the last page are
    skipped by ``lax.cond``: the work follows the lists' true lengths, not their
    capacities, and the loop stays reverse-differentiable."""
    far, near, n_far, n_near = lists
    members, member = groups
    x, m = tree["position"], tree["mass"]
    n = x.shape[0]
    count, size = members.shape
    entry = jnp.arange(PAGE)

    def far_page(g, first):
        nodes = far[g, jnp.minimum(first + entry, far.shape[1] - 1)]
        # Padding targets and entries get r = 1: a padding slot repeats a particle,
        # which may be a one-particle node's centre of mass (r = 0).
        use = member[g][:, None] & (first + entry < n_far[g])[None]
        r = x[members[g]][:, None, :] - tree["com"][nodes][None]
        r = jnp.where(use[..., None], r, 1.0)
        acc, phi = _quadrupole_field(
            r, tree["node_mass"][nodes][None], tree["quad"][nodes][None]
        )
        acc = jnp.sum(jnp.where(use[..., None], acc, 0.0), axis=1)
        phi = jnp.sum(jnp.where(use, phi, 0.0), axis=1)
        return jnp.concatenate([acc, phi[:, None]], axis=1)

    def near_page(g, first):
        source = near[g, jnp.minimum(first + entry, near.shape[1] - 1)]
        use = first + entry < n_near[g]
        ids = members[g]
        dx = x[ids][:, None, :] - x[source][None]
        pair = use[None] & member[g][:, None] & (ids[:, None] != source[None])
        dist = jnp.sqrt(jnp.where(pair, jnp.sum(dx * dx, axis=-1), 1.0))
        weight = jnp.where(pair, m[source][None], 0.0)
        acc = -jnp.einsum("ts,tsk->tk", softened_force_factor(dist, softening) * weight, dx)
        phi = jnp.sum(softened_potential(dist, softening) * weight, axis=1)
        return jnp.concatenate([acc, phi[:, None]], axis=1)

    def accumulate(total, page_fn, counts, capacity):
        n_pages, group, first = _pages(counts, capacity)
        steps = -(-group.shape[0] // batch)
        pad = steps * batch - group.shape[0]
        group = jnp.concatenate([group, jnp.zeros(pad, jnp.int32)]).reshape(steps, batch)
        first = jnp.concatenate([first, jnp.zeros(pad, jnp.int32)]).reshape(steps, batch)

        @jax.checkpoint
        def pages(k):
            live = k * batch + jnp.arange(batch) < n_pages
            out = jax.vmap(page_fn)(group[k], first[k])
            return jnp.where(live[:, None, None], out, 0.0)

        def step(k, total):
            # Pages are recomputed in the backward pass: only k is kept per iteration.
            return lax.cond(
                k * batch < n_pages,
                lambda t: t.at[group[k]].add(pages(k)),
                lambda t: t,
                total,
            )

        return lax.fori_loop(0, steps, step, total)

    total = jnp.zeros((count, size, 4), x.dtype)
    total = accumulate(total, far_page, n_far, far.shape[1])
    total = accumulate(total, near_page, n_near, near.shape[1])
    overflow = (n_far > far.shape[1]) | (n_near > near.shape[1])
    total = jnp.where(overflow[:, None, None], jnp.nan, total)
    # Straight back to the input order: each sorted slot's particle is order[slot].
    slot = jnp.where(member, tree["order"][members], n).ravel()
    out = jnp.zeros((n, 4), x.dtype).at[slot].set(total.reshape(-1, 4), mode="drop")
    bad = jnp.where(tree["n_groups"] > count, jnp.nan, 0.0)
    return out[:, :3] + bad, out[:, 3] + bad


TARGET_SHARES = 3
"""Target groups are gathered into capacities of 1/4, 1/16 and 1/64 of all groups."""


def target_groups(tree, targets, group_size: int):
    """(groups,) bool: the target groups that hold one of ``targets`` (input ids)."""
    n = tree["position"].shape[0]
    wanted = jnp.zeros(n, bool).at[targets].set(True)[tree["order"]]
    members, member = group_members(tree, group_size)
    return jnp.any(member & wanted[members], axis=1)


def _gathered(tree, chosen, size: int):
    """``tree`` with its target groups cut to the ``chosen`` ones, gathered into
    ``size`` slots (the rest empty); a group count past the capacity stays one, so
    that overflow is still reported."""
    n = tree["position"].shape[0]
    groups = chosen.shape[0]
    index = jnp.nonzero(chosen, size=size, fill_value=groups)[0]
    pick = jnp.minimum(index, groups - 1)
    real = index < groups
    start = jnp.where(real, tree["group_start"][pick], n).astype(jnp.int32)
    end = jnp.where(real, tree["group_end"][pick], n).astype(jnp.int32)
    n_groups = jnp.where(tree["n_groups"] > groups, size + 1, jnp.sum(real))
    return dict(tree, group_start=start, group_end=end, n_groups=n_groups)


def tree_gravity(
    position,
    mass,
    softening,
    gravitational_constant=1.0,
    *,
    theta: float = 0.6,
    leaf_size: int = 8,
    group_size: int = 32,
    far_capacity: int = 4096,
    near_capacity: int = 4096,
    batch: int = 256,
    targets=None,
):
    """Accelerations (N, 3) and potentials (N,) of every particle by the tree of the
    module docstring, with one Plummer-equivalent ``softening``; same conventions as
    :func:`~jaxspmhd.gravity.direct.direct_gravity` (self term left out of Phi).

    ``targets`` (M,) indices, optional: the values (M, 3) and (M,) at those particles
    only. The groups that hold a target are gathered into the smallest of the
    capacities G, G/4, G/16, G/64 (G all groups; ``lax.switch``) that holds them and
    only those are walked and evaluated, so the work after the build follows the
    targets (a block timestep's active set). Under a plain ``jax.vmap`` with batched
    positions the choice is batched too and every capacity's walk runs."""
    position = jnp.asarray(position)
    n = position.shape[0]
    tree = build_tree(position, mass, leaf_size, group_size)
    # No list can be longer than the nodes or the particles there are.
    far_capacity = min(far_capacity, tree["start"].shape[0])
    near_capacity = min(near_capacity, n)
    support = SUPPORT_PER_EPSILON * softening

    def walked(tree):
        lists, groups = walk_groups(
            tree, theta, support, leaf_size, group_size, far_capacity, near_capacity
        )
        return evaluate_groups(tree, lists, groups, softening, batch)

    if targets is None:
        acc, phi = walked(tree)
    else:
        chosen = target_groups(tree, targets, group_size)
        groups = chosen.shape[0]
        sizes = [-(-groups // 4**k) for k in range(1, TARGET_SHARES + 1)]
        count = jnp.sum(chosen)
        branches = [walked] + [
            lambda tree, size=size: walked(_gathered(tree, chosen, size)) for size in sizes
        ]
        index = sum((count <= size).astype(jnp.int32) for size in sizes)
        acc, phi = lax.switch(index, branches, tree)
        acc, phi = acc[targets], phi[targets]
    g_const = jnp.asarray(gravitational_constant, position.dtype)
    return g_const * acc, g_const * phi
