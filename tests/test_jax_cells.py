"""The neighbour list built in JAX (traced) against brute force and the host build."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxspmhd import Box
from jaxspmhd.neighbours.jax_cells import build_cell_list, cell_counts, cell_grid
from jaxspmhd.neighbours.lists import brute_force_pairs

SUPPORT, SKIN = 2.0, 0.1


def listed_pairs(indices):
    m = np.asarray(indices)
    n = m.shape[0]
    rows, cols = np.nonzero(m < n)
    pairs = [(int(a), int(m[a, c])) for a, c in zip(rows, cols, strict=True)]
    assert len(pairs) == len(set(pairs)), "a pair listed twice"
    return set(pairs)


def build(x, h, box, capacity=96, cell_capacity=64, grow=1.0):
    radius = SUPPORT * float(np.max(h)) * (1 + SKIN)
    grid = cell_grid(box, grow * radius, x)
    fn = jax.jit(
        lambda x, h: build_cell_list(
            x,
            h,
            box,
            SUPPORT,
            SKIN,
            grid=grid,
            capacity=capacity,
            cell_capacity=cell_capacity,
        )
    )
    return fn(jnp.asarray(x), jnp.asarray(h)), grid


@pytest.mark.parametrize(
    "box",
    [
        Box(),
        Box(lower=(0.0, 0.0, 0.0), size=(1.0, 1.0, 0.25), periodic=(True, False, True)),
    ],
    ids=["periodic", "open-y-thin-z"],
)
def test_cell_list_equals_brute_force(box):
    rng = np.random.default_rng(3)
    n = 1200
    x = rng.random((n, 3)) * np.asarray(box.size)
    h = 0.04 * (1 + rng.random(n))
    expected = brute_force_pairs(x, h, box, SUPPORT * (1 + SKIN))
    longest = max(np.bincount([a for a, _ in expected]))
    (nbr, report), grid = build(x, h, box, capacity=longest + 8, cell_capacity=128)
    assert int(report.required_capacity) == longest
    assert int(report.required_cell_capacity) == int(np.max(cell_counts(grid, x))) <= 128
    assert not bool(report.cell_too_small)
    assert listed_pairs(nbr.indices) == expected


def test_cell_list_reports_what_it_needed():
    rng = np.random.default_rng(4)
    x = rng.random((800, 3))
    h = np.full(800, 0.06)
    expected = brute_force_pairs(x, h, Box(), SUPPORT * (1 + SKIN))
    longest = max(np.bincount([a for a, _ in expected]))
    (nbr, report), grid = build(x, h, Box(), capacity=8, cell_capacity=4)
    assert int(report.required_capacity) > 8
    assert int(report.required_cell_capacity) == int(np.max(cell_counts(grid, x))) > 4
    # Cells smaller than the search radius are reported, never used silently.
    (_, small), _ = build(x, h, Box(), grow=0.5)
    assert bool(small.cell_too_small)
    (nbr, report), _ = build(x, h, Box(), capacity=longest, cell_capacity=64)
    assert int(report.required_capacity) == longest
    assert listed_pairs(nbr.indices) == expected
