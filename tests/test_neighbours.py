import jax.numpy as jnp
import numpy as np
import pytest

from jaxspmhd import Box, Config
from jaxspmhd.neighbours.lists import (
    brute_force_pairs,
    build_neighbour_list,
    is_valid,
    row_capacity,
)
from jaxspmhd.run.driver import NeighbourManager

SUPPORT, SKIN = 2.0, 0.1


def listed_pairs(nbr):
    m = np.asarray(nbr.indices)
    n = m.shape[0]
    rows, cols = np.nonzero(m < n)
    pairs = {(int(a), int(m[a, c])) for a, c in zip(rows, cols, strict=True)}
    extra = [
        (int(a), int(b))
        for a, b in zip(np.asarray(nbr.extra_rows), np.asarray(nbr.extra_cols), strict=True)
        if a < n
    ]
    assert not pairs & set(extra), "a pair listed twice"
    return pairs | set(extra)


def uniform(rng, n=1500):
    return rng.random((n, 3)), 0.05 * (1 + rng.random(n))


def clustered(rng, n=1500):
    centres = rng.random((5, 3))
    x = (centres[rng.integers(0, 5, n)] + 0.04 * rng.normal(size=(n, 3))) % 1.0
    return x, np.full(n, 0.02) * (1 + rng.random(n))


def straddling(rng, n=1500):
    # Particles hugging the faces and corners of the periodic cube.
    x = rng.random((n, 3))
    x = np.where(rng.random((n, 3)) < 0.5, x * 0.05, 1 - x * 0.05) % 1.0
    return x, np.full(n, 0.04)


METHODS = pytest.mark.parametrize("method", ["cells", "tree"])


@METHODS
@pytest.mark.parametrize("distribution", [uniform, clustered, straddling])
def test_periodic_list_equals_brute_force(distribution, method):
    x, h = distribution(np.random.default_rng(1))
    box = Box()
    nbr = build_neighbour_list(
        jnp.asarray(x), jnp.asarray(h), box, SUPPORT, SKIN, method=method
    )
    assert not nbr.overflowed
    expected = brute_force_pairs(x, h, box, SUPPORT * (1 + SKIN))
    got = listed_pairs(nbr)
    assert got == expected, f"missing {len(expected - got)}, extra {len(got - expected)}"
    # Symmetric (gather and scatter neighbours) and self-free.
    assert all((b, a) in got for a, b in got)
    assert all(a != b for a, b in got)


@pytest.mark.parametrize("reach", [1, 2, 3])
@pytest.mark.parametrize("h_scale", [1.0, 4.0])
def test_cell_search_reach_gives_brute_force_pairs(reach, h_scale):
    """Every cell width (reach) finds the brute-force pairs, also when an axis has
    fewer than 2 reach + 1 cells (h_scale 4: the scan wraps separations instead)."""
    from jaxspmhd.neighbours.cell_search import cell_search
    from jaxspmhd.neighbours.lists import _tree_coordinates, row_capacity

    x, h = uniform(np.random.default_rng(5), 800)
    h = h * h_scale
    box = Box(periodic=(True, True, False))
    radius = SUPPORT * h * (1 + SKIN)
    coords, boxsize = _tree_coordinates(x, box, float(radius.max()))
    counts, matrix, rows, cols = cell_search(
        coords, boxsize, box.periodic, radius, None, row_capacity, reach=reach
    )
    n = len(h)
    r_idx, c_idx = np.nonzero(matrix < n)
    got = {(int(a), int(matrix[a, c])) for a, c in zip(r_idx, c_idx, strict=True)}
    got |= {(int(a), int(b)) for a, b in zip(rows, cols, strict=True)}
    assert got == brute_force_pairs(x, h, box, SUPPORT * (1 + SKIN))
    assert counts.sum() == len(got)


def test_cell_search_of_non_finite_points_returns_empty_rows():
    """A step gone non-finite reaches the host search before the driver's check: it
    gets empty rows (so the run stops on its own finite check) instead of cells from
    NaN extents."""
    from jaxspmhd.neighbours.cell_search import cell_search

    x, h = uniform(np.random.default_rng(5), 100)
    x[7, 1] = np.nan
    counts, matrix, rows, cols = cell_search(
        x, np.ones(3), (False,) * 3, h, None, lambda c: 16
    )
    assert counts.sum() == 0 and len(rows) == len(cols) == 0
    assert matrix.shape == (100, 16) and (matrix == 100).all()


@METHODS
def test_mixed_periodicity_and_open_box(method):
    rng = np.random.default_rng(2)
    x, h = uniform(rng, 1200)
    for periodic in [(True, False, True), (False, False, False)]:
        box = Box(periodic=periodic)
        nbr = build_neighbour_list(
            jnp.asarray(x), jnp.asarray(h), box, SUPPORT, SKIN, method=method
        )
        assert listed_pairs(nbr) == brute_force_pairs(x, h, box, SUPPORT * (1 + SKIN))


@METHODS
def test_rows_hold_distinct_neighbours_then_the_sentinel(method):
    x, h = uniform(np.random.default_rng(3), 500)
    nbr = build_neighbour_list(
        jnp.asarray(x), jnp.asarray(h), Box(), SUPPORT, SKIN, method=method
    )
    m = np.asarray(nbr.indices)
    n = len(x)
    padded = m == n
    # Once a row reaches the sentinel it stays there: neighbours first, padding last.
    assert np.all(np.diff(padded.astype(int), axis=1) >= 0)
    assert m.max() == n  # sentinel present in padded slots
    assert not np.any(m == np.arange(n)[:, None])  # no self pairs
    for row in m:
        ids = row[row < n]
        assert len(np.unique(ids)) == len(ids)


@METHODS
def test_long_rows_spill_into_flat_list_and_regrow(method):
    x, h = clustered(np.random.default_rng(4), 800)
    box = Box()
    expected = brute_force_pairs(x, h, box, SUPPORT * (1 + SKIN))

    def short_rows(extra_capacity):
        return build_neighbour_list(
            jnp.asarray(x),
            jnp.asarray(h),
            box,
            SUPPORT,
            SKIN,
            capacity=8,
            extra_capacity=extra_capacity,
            method=method,
        )

    # Short rows: most pairs spill over; too small a flat list is an overflow.
    small = short_rows(16)
    assert small.overflowed and int(small.extra_pairs) > 16
    fitted = short_rows(int(small.extra_pairs))
    assert not fitted.overflowed and listed_pairs(fitted) == expected
    # The manager regrows a small flat list and keeps the rows while the counts call
    # for no longer ones; else it widens the rows to the length they call for. Either
    # way no pair is lost.
    from jaxspmhd.problems.base import make_state

    state = make_state(
        x, np.zeros_like(x), np.ones(len(x)), np.ones(len(x)), h, dtype="float64"
    )
    counts = np.sort(brute_count(x, h, box))
    config = Config(skin=SKIN, neighbour_search=method)
    k = int(counts[-len(x) // 20])  # about 5% of the rows spill, a few pairs each
    manager = NeighbourManager(config, capacity=k, extra_capacity=16)
    nbr = manager.build(state)
    assert int(nbr.extra_pairs) < len(x) // 2
    assert not nbr.overflowed and nbr.capacity == k
    assert manager.extra_capacity >= int(nbr.extra_pairs) > 16
    assert listed_pairs(nbr) == expected
    manager = NeighbourManager(config, capacity=8, extra_capacity=16)
    nbr = manager.build(state)
    # Grown to what the counts call for (at least one step of 4), the flat list
    # regrown to hold the rest.
    assert nbr.capacity == max(row_capacity(counts), 12)
    assert not nbr.overflowed and listed_pairs(nbr) == expected


def brute_count(x, h, box):
    pairs = brute_force_pairs(x, h, box, SUPPORT * (1 + SKIN))
    return np.bincount([a for a, _ in pairs], minlength=len(x))


def test_sums_identical_with_and_without_spill():
    from jaxspmhd import CubicSpline
    from jaxspmhd.sph import operators as sph

    x, h = clustered(np.random.default_rng(6), 600)
    box, kernel = Box(), CubicSpline()
    full = build_neighbour_list(
        jnp.asarray(x),
        jnp.asarray(h),
        box,
        SUPPORT,
        SKIN,
        capacity=int(np.max(np.asarray(brute_count(x, h, box)))) + 8,
    )
    spilled = build_neighbour_list(
        jnp.asarray(x), jnp.asarray(h), box, SUPPORT, SKIN, capacity=16
    )
    assert int(spilled.extra_pairs) > 0 and int(full.extra_pairs) == 0
    m = jnp.ones(len(x))
    for nbr_a, nbr_b in [(full, spilled)]:
        da = sph.solve_density(
            kernel, m, jnp.asarray(h), nbr_a, box, jnp.asarray(x), h_fact=1.2
        )
        db = sph.solve_density(
            kernel, m, jnp.asarray(h), nbr_b, box, jnp.asarray(x), h_fact=1.2
        )
        np.testing.assert_allclose(da.density, db.density, rtol=1e-12)
        np.testing.assert_allclose(da.omega, db.omega, rtol=1e-12)
        # Sums and maxima of the force loop agree too.
        from jaxspmhd.core.state import Params
        from jaxspmhd.sph.hydro import hydro_rates

        v = jnp.asarray(np.random.default_rng(0).normal(size=x.shape))
        u = jnp.ones(len(x))
        args = (
            Config(),
            Params().astype("float64"),
            jnp.asarray(x),
            v,
            m,
            da.smoothing_length,
            da.density,
            da.omega,
            u,
            u,
        )
        ra, rb = hydro_rates(*args, nbr_a), hydro_rates(*args, nbr_b)
        for name in ("acceleration", "energy_rate", "signal_speed"):
            np.testing.assert_allclose(
                getattr(ra, name), getattr(rb, name), rtol=1e-10, atol=1e-12, err_msg=name
            )


def test_flat_list_pages_of_padding_are_skipped_without_changing_the_sums():
    """The flat list in pages of 256 with 3077 entries of headroom (whole pages of
    padding, and a last page cut short), and under an active set whose other rows are
    padded: the densities equal those of a list that spills nothing."""
    from jaxspmhd import CubicSpline
    from jaxspmhd.neighbours.lists import ActiveRows
    from jaxspmhd.sph import operators as sph

    x, h = clustered(np.random.default_rng(6), 600)
    box, kernel = Box(), CubicSpline()
    xj, hj, m = jnp.asarray(x), jnp.asarray(h), jnp.ones(len(x))
    widest = int(np.max(np.asarray(brute_count(x, h, box)))) + 8
    full = build_neighbour_list(xj, hj, box, SUPPORT, SKIN, capacity=widest)
    probe = build_neighbour_list(xj, hj, box, SUPPORT, SKIN, capacity=16)
    spilled = build_neighbour_list(
        xj,
        hj,
        box,
        SUPPORT,
        SKIN,
        capacity=16,
        extra_capacity=int(probe.extra_pairs) + 3077,
    )
    assert spilled.extra_capacity - int(spilled.extra_pairs) == 3077

    def density(nbr):
        return sph.solve_density(
            kernel, m, hj, nbr, box, xj, h_fact=1.2, iterations=0, batch_size=256
        ).density

    reference = np.asarray(density(full))
    np.testing.assert_allclose(density(spilled), reference, rtol=1e-12)
    rows = np.arange(0, len(x), 7)
    padded = jnp.asarray(np.concatenate([rows, np.full(14, len(x))]), jnp.int32)
    part = np.asarray(density(ActiveRows(spilled, padded)))
    np.testing.assert_allclose(part[rows], reference[rows], rtol=1e-12)


def test_validity_tracks_displacement_and_h_growth():
    x, h = uniform(np.random.default_rng(5), 400)
    box = Box()
    nbr = build_neighbour_list(jnp.asarray(x), jnp.asarray(h), box, SUPPORT, SKIN)
    skin = np.asarray(nbr.skin_length)
    assert bool(is_valid(nbr, jnp.asarray(x), jnp.asarray(h), box, SUPPORT))
    # The particle with the smallest skin moved by just under / over half of it.
    i = int(np.argmin(skin))
    for factor, expect in [(0.49, True), (0.51, False)]:
        moved = x.copy()
        moved[i, 0] += factor * skin[i]
        assert (
            bool(is_valid(nbr, jnp.asarray(moved), jnp.asarray(h), box, SUPPORT)) is expect
        )
    grown = h.copy()
    grown[i] += 1.01 * skin[i] / SUPPORT
    assert not bool(is_valid(nbr, jnp.asarray(x), jnp.asarray(grown), box, SUPPORT))
    # Moving the whole set across the periodic boundary by a tiny shift stays valid.
    shifted = (x + 1e-4 * skin.min()) % 1.0
    assert bool(is_valid(nbr, jnp.asarray(shifted), jnp.asarray(h), box, SUPPORT))


def test_run_lists_keep_one_shape_after_settling():
    """Every list of a run (built on the host, or rebuilt inside a compiled chunk
    through the callback) has one shape, so the chunk compiles once; K stays within one
    step of 4 above the longest row, and each list holds every interacting pair."""
    from jaxspmhd import Run, build_setup

    setup = build_setup("orszag-tang", n=8, nz=0, dtype="float64")
    run = Run(setup, None, progress=False)
    shapes = []
    build, search = run.nbrs.build, run.nbrs.search

    def check(nbr, position, h):
        shapes.append((nbr.capacity, nbr.extra_capacity))
        # K follows the counts: the longest row rounded up to 4, plus at most a step.
        assert nbr.capacity <= int(np.ceil(int(nbr.required_capacity) / 4)) * 4 + 4
        pairs = brute_force_pairs(
            np.asarray(position), np.asarray(h), run.config.box, SUPPORT
        )
        assert listed_pairs(nbr) >= pairs
        return nbr

    def recording_build(state, t_stop=None):
        position = state.position if t_stop is None else run.nbrs.predict(state, t_stop)
        return check(build(state, t_stop), position, state.smoothing_length)

    def recording_search(position, h, capacity, extra_capacity):
        return check(search(position, h, capacity, extra_capacity), position, h)

    start = run.steps(0)
    run.nbrs.build, run.nbrs.search = recording_build, recording_search
    run.steps(4, start)
    assert len(shapes) >= 4 and len(set(shapes)) == 1, shapes


def test_list_outgrowing_its_shapes_inside_a_chunk_is_rebuilt_on_the_host():
    """A list rebuilt inside a compiled chunk that needs more room than its shapes
    (rows exactly as long as the first list's longest, no flat list) stops the chunk
    (LIST_OVERFLOW) before the step; the host builds it with grown shapes and the run
    goes on, equal to the run that never overflowed."""
    from jaxspmhd import Run, build_setup

    setup = build_setup("orszag-tang", n=8, nz=0, dtype="float64")
    free = Run(setup, None, progress=False)
    start = free.steps(0)
    reference = free.steps(12, start)

    tight = Run(setup, None, progress=False)
    first = tight.nbrs.build(start, float("inf"))
    tight.nbrs.capacity = int(first.required_capacity)
    tight.nbrs.extra_capacity = 0
    host_shapes, build = [], tight.nbrs.build

    def recording_build(state, t_stop=None):
        nbr = build(state, t_stop)
        host_shapes.append((nbr.capacity, nbr.extra_capacity))
        return nbr

    tight.nbrs.build = recording_build
    result = tight.steps(12, start)
    # the first list had no flat list; at least one later host build grew it
    assert host_shapes[0] == (int(first.required_capacity), 0)
    assert len(host_shapes) >= 2 and host_shapes[-1] != host_shapes[0], host_shapes
    assert int(result.step) == int(reference.step)
    for name in ("position", "velocity", "magnetic", "internal_energy"):
        a, b = np.asarray(getattr(result, name)), np.asarray(getattr(reference, name))
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(b).max(), err_msg=name)


def test_row_capacity_follows_the_counts_in_steps_of_four():
    # Optimum 68 (10 rows spill 8 pairs each, 4 slots a pair), plus one step of 4.
    assert row_capacity(np.array([68] * 990 + [76] * 10)) == 72
    # Equal counts: the longest row rounded up to a multiple of 4, plus one step.
    assert row_capacity(np.full(100, 56)) == 60
    assert row_capacity(np.full(100, 59)) == 64
    # No neighbours at all (isolated particles): the shortest row, plus one step.
    assert row_capacity(np.zeros(10, dtype=int)) == 8
    # Many long rows: K covers them rather than spilling.
    assert row_capacity(np.array([60] * 500 + [76] * 500)) == 80
    # A few very long rows (sparse particles reaching into a dense core): K follows
    # the bulk and their pairs spill, 4 slots each against 1000 slots a step of K.
    assert row_capacity(np.array([60] * 990 + [3000] * 10)) == 64
