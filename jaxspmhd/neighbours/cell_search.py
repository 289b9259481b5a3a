"""Cell-list pair search on the host, compiled with numba and run on all cores.

Particles are binned into cells at least ``1 / reach`` of the largest search radius wide
and sorted by cell (a counting sort). Cells are then processed in parallel blocks: for
each cell the particles of the (2 reach + 1)^3 cells around it (fewer along axes with
fewer cells) are copied once, with the periodic image shift of their cell added, into a
contiguous candidate block (runs of cells along z as one slice), and every particle of
the cell scans that block for the b with ``|r_ab| < max(R_a, R_b)``, first marking the
hits (a vectorised loop over the block) and then compacting them without branches,
which is faster than per-cell copies and a branching compaction (docs/performance.md).
Rows longer than the capacity K are scanned again for the pairs beyond K, which go to a
flat overflow list. Far faster than a tree for the near-uniform distributions of most
tests; the tree search stays for strongly clustered sets, where uniform cells hold too
many particles.
"""

from __future__ import annotations

import numba
import numpy as np

# Cells at least half a search radius wide, so the 5^3 around a cell cover it: a
# particle scans 125 (R/2)^3 ~ 16 R^3 of volume for its 4.2 R^3 sphere instead of
# 27 R^3 with cells one radius wide (reach 1). Same pair sets; faster on jittered
# lattices and no slower elsewhere, while reach 3 is slower (docs/performance.md).
REACH = 2

# Hits beyond the row length K that the row scan keeps per row (rows longer than
# K + SPILL_SLOTS are scanned again for the rest). Scanning every spilling row again
# took 36-45% as long as the row scan itself in Orszag-Tang builds at 16^3 and 24^3.
SPILL_SLOTS = 8


@numba.njit(cache=True)
def _bin(coords, boxsize, cells):
    """Counting sort by cell: (start (n_cells + 1,), order (N,), cell of each particle)."""
    n = coords.shape[0]
    flat = np.empty(n, np.int64)
    n_cells = cells[0] * cells[1] * cells[2]
    start = np.zeros(n_cells + 1, np.int64)
    for i in range(n):
        c = 0
        for k in range(3):
            v = int(coords[i, k] / boxsize[k] * cells[k])
            c = c * cells[k] + min(max(v, 0), cells[k] - 1)
        flat[i] = c
        start[c + 1] += 1
    for c in range(n_cells):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        order[fill[flat[i]]] = i
        fill[flat[i]] += 1
    return start, order, flat


@numba.njit(cache=True)
def _axis(c, count, periodic, length, idx, shift, reach):
    """Neighbour cells along one axis: their indices and the image shift to add to
    their coordinates; returns how many. With fewer than 2 reach + 1 cells on a
    periodic axis every cell is listed once, unshifted (the scan then wraps each
    separation with the minimum image)."""
    if periodic and count < 2 * reach + 1:
        for k in range(count):
            idx[k] = k
            shift[k] = 0.0
        return count
    m = 0
    for d in range(-reach, reach + 1):
        k = c + d
        s = 0.0
        if k < 0:
            if not periodic:
                continue
            k += count
            s = -length
        elif k >= count:
            if not periodic:
                continue
            k -= count
            s = length
        idx[m] = k
        shift[m] = s
        m += 1
    return m


@numba.njit(cache=True)
def _wrap(d, length):
    if d > 0.5 * length:
        return d - length
    if d < -0.5 * length:
        return d + length
    return d


@numba.njit(cache=True)
def _candidates(c, grid, block, ids, axes, shifts, reach):
    """Copy the particles of the cells around cell ``c`` into ``block`` (x, y, z, R with
    image shifts) and ``ids``; returns how many. Cells adjacent along z with the same
    image shift are adjacent in the sorted order, so each run of them is copied as one
    slice (5 cell visits become 1-2 at reach 2)."""
    sorted_, order, start, cells, boxsize, periodic = grid
    c0 = c // (cells[1] * cells[2])
    c1 = (c // cells[2]) % cells[1]
    c2 = c % cells[2]
    nx = _axis(c0, cells[0], periodic[0], boxsize[0], axes[0], shifts[0], reach)
    ny = _axis(c1, cells[1], periodic[1], boxsize[1], axes[1], shifts[1], reach)
    nz = _axis(c2, cells[2], periodic[2], boxsize[2], axes[2], shifts[2], reach)
    m = 0
    for i in range(nx):
        for j in range(ny):
            row = (axes[0, i] * cells[1] + axes[1, j]) * cells[2]
            k = 0
            while k < nz:
                last = k
                while (
                    last + 1 < nz
                    and axes[2, last + 1] == axes[2, last] + 1
                    and shifts[2, last + 1] == shifts[2, k]
                ):
                    last += 1
                sx, sy, sz = shifts[0, i], shifts[1, j], shifts[2, k]
                for s in range(start[row + axes[2, k]], start[row + axes[2, last] + 1]):
                    block[0, m] = sorted_[0, s] + sx
                    block[1, m] = sorted_[1, s] + sy
                    block[2, m] = sorted_[2, s] + sz
                    block[3, m] = sorted_[3, s]
                    ids[m] = order[s]
                    m += 1
                k = last + 1
    return m


@numba.njit(cache=True)
def _mark(s, grid, block, m, wrap, inside):
    """inside[t] = |r_st| < max(R_s, R_t) for the first m candidates of sorted slot s
    (a branch-free loop, vectorised when no axis needs the minimum image)."""
    sorted_, boxsize = grid[0], grid[4]
    xa, ya, za, ra = sorted_[0, s], sorted_[1, s], sorted_[2, s], sorted_[3, s]
    if wrap[3]:
        lx, ly, lz = boxsize[0], boxsize[1], boxsize[2]
        for t in range(m):
            dx = xa - block[0, t]
            dy = ya - block[1, t]
            dz = za - block[2, t]
            if wrap[0]:
                dx = _wrap(dx, lx)
            if wrap[1]:
                dy = _wrap(dy, ly)
            if wrap[2]:
                dz = _wrap(dz, lz)
            rb = max(ra, block[3, t])
            inside[t] = dx * dx + dy * dy + dz * dz < rb * rb
        return
    for t in range(m):
        dx = xa - block[0, t]
        dy = ya - block[1, t]
        dz = za - block[2, t]
        rb = max(ra, block[3, t])
        inside[t] = dx * dx + dy * dy + dz * dz < rb * rb


@numba.njit(cache=True)
def _hits(a, ids, inside, m, out):
    """Compact the marked candidates other than a into ``out`` (in candidate order,
    without branches: every id is written and the count advances by the mark);
    returns how many."""
    count = 0
    for t in range(m):
        out[count] = ids[t]
        count += inside[t] & (ids[t] != a)
    return count


@numba.njit(cache=True)
def _buffers(max_candidates, reach):
    """Work arrays of one scan: candidate block, ids, hit marks, the compacted hits,
    neighbour cells and their image shifts."""
    return (
        np.empty((4, max_candidates)),
        np.empty(max_candidates, np.int64),
        np.empty(max_candidates, np.bool_),
        np.empty(max_candidates, np.int64),
        np.empty((3, 2 * reach + 1), np.int64),
        np.empty((3, 2 * reach + 1)),
    )


def _wrap_flags(cells, periodic, reach):
    wrap = np.zeros(4, np.bool_)
    for ax in range(3):
        wrap[ax] = periodic[ax] and cells[ax] < 2 * reach + 1
    wrap[3] = wrap[:3].any()
    return wrap


@numba.njit(parallel=True, cache=True)
def _rows(grid, wrap, matrix, spill, max_candidates, n_blocks, reach):
    """Fill ``matrix`` (N, k) with each row's neighbours in candidate order, padded with
    N (every row is written, so it may come uninitialised), and ``spill`` (N, S) with
    the next S hits of the rows longer than k (only those rows are written); returns
    the full counts."""
    sorted_, order, start, cells = grid[0], grid[1], grid[2], grid[3]
    n = sorted_.shape[1]
    k = matrix.shape[1]
    k_spill = k + spill.shape[1]
    n_cells = cells[0] * cells[1] * cells[2]
    counts = np.zeros(n, np.int64)
    n_blocks = min(n_cells, n_blocks)
    for blk in numba.prange(n_blocks):
        block, ids, inside, hits, axes, shifts = _buffers(max_candidates, reach)
        for c in range(blk * n_cells // n_blocks, (blk + 1) * n_cells // n_blocks):
            if start[c] == start[c + 1]:
                continue
            m = _candidates(c, grid, block, ids, axes, shifts, reach)
            for s in range(start[c], start[c + 1]):
                a = order[s]
                _mark(s, grid, block, m, wrap, inside)
                count = _hits(a, ids, inside, m, hits)
                for t in range(min(count, k)):
                    matrix[a, t] = hits[t]
                for t in range(count, k):
                    matrix[a, t] = n
                for t in range(k, min(count, k_spill)):
                    spill[a, t - k] = hits[t]
                counts[a] = count
    return counts


@numba.njit(parallel=True, cache=True)
def _overflow(grid, wrap, k, max_candidates, cell_of, slot_of, over, first, reach):
    """The pairs beyond the first k of each row in ``over``, in the order ``_rows``
    found them, written from ``first[i]`` on for ``over[i]``."""
    rows = np.empty(first[-1], np.int32)
    cols = np.empty(first[-1], np.int32)
    for i in numba.prange(len(over)):
        a = over[i]
        block, ids, inside, hits, axes, shifts = _buffers(max_candidates, reach)
        m = _candidates(cell_of[a], grid, block, ids, axes, shifts, reach)
        _mark(slot_of[a], grid, block, m, wrap, inside)
        count = _hits(a, ids, inside, m, hits)
        for t in range(k, count):
            rows[first[i] + t - k] = a
            cols[first[i] + t - k] = hits[t]
    return rows, cols


def aligned_empty(shape, dtype, alignment: int = 64) -> np.ndarray:
    """An uninitialised array whose data start on an ``alignment``-byte boundary:
    ``jax.device_put`` then hands it to the CPU device without a copy (a 75 MB
    neighbour matrix at 64^3: 0.023-0.030 s to copy)."""
    dtype = np.dtype(dtype)
    nbytes = int(np.prod(shape)) * dtype.itemsize
    raw = np.empty(nbytes + alignment, np.uint8)
    offset = (-raw.ctypes.data) % alignment
    return raw[offset : offset + nbytes].view(dtype).reshape(shape)


@numba.njit(cache=True)
def _shift_particle(x, i, lower, size, top, periodic, out):
    for k in range(3):
        c = x[i, k] - lower[k]
        if periodic[k]:
            c -= size[k] * np.floor(c / size[k])
        out[i, k] = min(c, top[k])


@numba.njit(parallel=True, cache=True)
def _shift_parallel(x, lower, size, top, periodic):
    out = np.empty((x.shape[0], 3))
    for i in numba.prange(x.shape[0]):
        _shift_particle(x, i, lower, size, top, periodic, out)
    return out


@numba.njit(cache=True)
def _shift_serial(x, lower, size, top, periodic):
    out = np.empty((x.shape[0], 3))
    for i in range(x.shape[0]):
        _shift_particle(x, i, lower, size, top, periodic, out)
    return out


# Below this many particles the shift runs on one thread: waking the others cost more
# than the pass (0.4 ms for 4096 particles against 0.02 ms serial).
PARALLEL_SHIFT_MIN = 1 << 16


def shift_into_box(x, lower, size, top, periodic):
    """x - lower with periodic axes wrapped into [0, size) (a particle's image
    index is any integer), every value at most ``top``; float64 (N, 3)."""
    if x.shape[0] < PARALLEL_SHIFT_MIN:
        return _shift_serial(x, lower, size, top, periodic)
    return _shift_parallel(x, lower, size, top, periodic)


def cell_search(
    coords, boxsize, periodic, radius, capacity=None, capacity_of=None, reach=REACH
):
    """Padded neighbour rows and overflow pairs for points in [0, boxsize).

    Args:
      coords: (N, 3) float64 coordinates shifted into [0, boxsize) per axis.
      boxsize: (3,) extent per axis; periodic axes wrap with the minimum image.
      periodic: (3,) bools.
      radius: (N,) search radius R_a; a pair is kept when |r_ab| < max(R_a, R_b).
      capacity: the row length K; without it a counting pass first gives the counts to
        ``capacity_of(counts)``, which returns K.
      reach: cells are at least max(R) / reach wide and each particle scans the
        (2 reach + 1)^3 cells around its own.
    Returns:
      counts (N,), matrix (N, K) int32 padded with N (each row's neighbours
      first, in cell order: sorting them by id makes the pair loops no faster),
      and the pairs beyond K as (rows, cols) int32 arrays, grouped by row.
    """
    coords = np.ascontiguousarray(coords, dtype=np.float64)
    boxsize = np.asarray(boxsize, dtype=np.float64)
    periodic_arr = np.asarray(periodic, dtype=np.bool_)
    radius = np.ascontiguousarray(radius, dtype=np.float64)
    n = len(radius)
    if not (np.isfinite(coords).all() and np.isfinite(radius).all()):
        # A step already gone non-finite: no search (its cells would be undefined);
        # empty rows, and the caller's finite check stops the run on that step.
        k = int(capacity if capacity is not None else capacity_of(np.zeros(n, np.int64)))
        empty = np.zeros(0, np.int32)
        return np.zeros(n, np.int64), np.full((n, k), n, np.int32), empty, empty
    rmax = float(radius.max()) if n else 1.0
    cells = np.maximum(np.floor(reach * boxsize / rmax), 1).astype(np.int64)
    # Keep the cell count bounded for sparse open boxes.
    while int(np.prod(cells)) > 8 * max(n, 1) and cells.max() > 1:
        cells = np.maximum(cells // 2, 1)
    start, order, cell_of = _bin(coords, boxsize, cells)
    sorted_ = np.ascontiguousarray(np.stack([*coords[order].T, radius[order]]))
    grid = (sorted_, order, start, cells, boxsize, periodic_arr)
    wrap = _wrap_flags(cells, periodic_arr, reach)
    occupancy = np.diff(start)
    # The most candidates any cell can see: the fullest cells around it.
    around = (2 * reach + 1) ** 3
    max_candidates = max(
        1, int(occupancy.max(initial=0)) * min(around, int(np.prod(cells)))
    )
    blocks = 64 * numba.get_num_threads()
    if capacity is None:
        none = np.empty((n, 0), np.int32)
        counts = _rows(grid, wrap, none, none, max_candidates, blocks, reach)
        capacity = int(capacity_of(counts))
    matrix = aligned_empty((n, int(capacity)), np.int32)
    spill = np.empty((n, SPILL_SLOTS), np.int32)
    counts = _rows(grid, wrap, matrix, spill, max_candidates, blocks, reach)
    over = np.nonzero(counts > capacity)[0]
    beyond = counts[over] - capacity
    # Rows at most SPILL_SLOTS beyond K come from the spill slots; longer ones (rare
    # outside tests with short rows) are scanned again.
    fits = beyond <= SPILL_SLOTS
    short, long_ = over[fits], over[~fits]
    rows = np.repeat(short, beyond[fits]).astype(np.int32)
    cols = spill[short][np.arange(SPILL_SLOTS) < beyond[fits][:, None]]
    if len(long_) == 0:
        return counts, matrix, rows, cols
    first = np.zeros(len(long_) + 1, np.int64)
    np.cumsum(beyond[~fits], out=first[1:])
    slot_of = np.empty(n, np.int64)
    slot_of[order] = np.arange(n)
    more_rows, more_cols = _overflow(
        grid, wrap, int(capacity), max_candidates, cell_of, slot_of, long_, first, reach
    )
    return (
        counts,
        matrix,
        np.concatenate([rows, more_rows]),
        np.concatenate([cols, more_cols]),
    )
