"""Cell-list pair search on the host, compiled with numba and run on all cores.

Particles are binned into cells at least as wide as the largest search radius and
sorted by cell (a counting sort); each particle then visits the 27 cells around its own
(fewer along axes with fewer than three cells) and keeps the b with
``|r_ab| < max(R_a, R_b)``. Two passes over the same candidates: one counts each row,
one writes it, so the padded matrix and the overflow list are filled without a sort of
the pairs. Far faster than a tree for the near-uniform distributions of most tests
(measured in ``benchmarks/``); the tree search stays for strongly clustered sets, where
uniform cells hold too many particles.
"""

from __future__ import annotations

import numba
import numpy as np

REACH = 2  # cells of half the largest radius: 5^3 cells cover the search sphere


@numba.njit(cache=True)
def _bin(coords, boxsize, cells):
    n = coords.shape[0]
    cell_of = np.empty((n, 3), np.int64)
    flat = np.empty(n, np.int64)
    n_cells = cells[0] * cells[1] * cells[2]
    start = np.zeros(n_cells + 1, np.int64)
    for i in range(n):
        for k in range(3):
            c = int(coords[i, k] / boxsize[k] * cells[k])
            cell_of[i, k] = min(max(c, 0), cells[k] - 1)
        flat[i] = (cell_of[i, 0] * cells[1] + cell_of[i, 1]) * cells[2] + cell_of[i, 2]
        start[flat[i] + 1] += 1
    for c in range(n_cells):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        order[fill[flat[i]]] = i
        fill[flat[i]] += 1
    return cell_of, start, order


@numba.njit(cache=True)
def _axis_cells(c, count, periodic, out):
    """Neighbour cell indices along one axis into ``out`` (cells are half the largest
    radius wide, so two either side); returns how many."""
    if periodic and count < 2 * REACH + 1:
        for k in range(count):
            out[k] = k
        return count
    m = 0
    for d in range(-REACH, REACH + 1):
        k = c + d
        if periodic:
            k = k % count
        elif k < 0 or k >= count:
            continue
        out[m] = k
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
def _visit(a, grid, row, cap):
    """Neighbours of ``a``: the first ``cap`` go to ``row``; returns the count.
    ``grid`` = (coords, boxsize, periodic, radius, cells, cell_of, start, order,
    sorted_): the binned particles, ``sorted_`` holding (x, y, z, R) in cell order."""
    coords, boxsize, periodic, radius, cells, cell_of, start, order, sorted_ = grid
    ax = np.empty(2 * REACH + 1, np.int64)
    ay = np.empty(2 * REACH + 1, np.int64)
    az = np.empty(2 * REACH + 1, np.int64)
    nx = _axis_cells(cell_of[a, 0], cells[0], periodic[0], ax)
    ny = _axis_cells(cell_of[a, 1], cells[1], periodic[1], ay)
    nz = _axis_cells(cell_of[a, 2], cells[2], periodic[2], az)
    count = 0
    ra = radius[a]
    xa, ya, za = coords[a, 0], coords[a, 1], coords[a, 2]
    lx, ly, lz = boxsize[0], boxsize[1], boxsize[2]
    px, py, pz = periodic[0], periodic[1], periodic[2]
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                c = (ax[i] * cells[1] + ay[j]) * cells[2] + az[k]
                for s in range(start[c], start[c + 1]):
                    # sorted[s] holds (x, y, z, R) of particle order[s]
                    dx = xa - sorted_[s, 0]
                    dy = ya - sorted_[s, 1]
                    dz = za - sorted_[s, 2]
                    if px:
                        dx = _wrap(dx, lx)
                    if py:
                        dy = _wrap(dy, ly)
                    if pz:
                        dz = _wrap(dz, lz)
                    r2 = dx * dx + dy * dy + dz * dz
                    rb = max(ra, sorted_[s, 3])
                    if r2 < rb * rb:
                        b = order[s]
                        if b == a:
                            continue
                        if count < cap:
                            row[count] = b
                        count += 1
    return count


@numba.njit(parallel=True, cache=True)
def _count_rows(grid):
    n = grid[0].shape[0]
    counts = np.empty(n, np.int64)
    for a in numba.prange(n):
        counts[a] = _visit(a, grid, np.empty(0, np.int32), 0)
    return counts


@numba.njit(parallel=True, cache=True)
def _fill_rows(grid, k):
    """One pass writing up to k neighbours per row (sorted by id) and counting them;
    rows with more than k are visited again for the pairs beyond k."""
    n = grid[0].shape[0]
    matrix = np.full((n, k), n, np.int32)
    counts = np.empty(n, np.int64)
    for a in numba.prange(n):
        row = np.empty(k, np.int32)
        m = _visit(a, grid, row, k)
        counts[a] = m
        w = min(m, k)
        part = row[:w]
        part.sort()
        matrix[a, :w] = part
    spill_first = np.zeros(n + 1, np.int64)
    for a in range(n):
        spill_first[a + 1] = spill_first[a] + max(counts[a] - k, 0)
    extra_rows = np.empty(spill_first[n], np.int32)
    extra_cols = np.empty(spill_first[n], np.int32)
    over = np.nonzero(counts > k)[0]
    for i in numba.prange(len(over)):
        a = over[i]
        row = np.empty(counts[a], np.int32)
        _visit(a, grid, row, counts[a])
        row.sort()
        matrix[a, :] = row[:k]
        for s in range(k, counts[a]):
            extra_rows[spill_first[a] + s - k] = a
            extra_cols[spill_first[a] + s - k] = row[s]
    return counts, matrix, extra_rows, extra_cols


def cell_search(coords, boxsize, periodic, radius, capacity=None, capacity_of=None):
    """Padded neighbour rows and overflow pairs for points in [0, boxsize).

    Args:
      coords: (N, 3) float64 coordinates shifted into [0, boxsize) per axis.
      boxsize: (3,) extent per axis; periodic axes wrap with the minimum image.
      periodic: (3,) bools.
      radius: (N,) search radius R_a; a pair is kept when |r_ab| < max(R_a, R_b).
      capacity: the row length K; without it a counting pass first gives the counts to
        ``capacity_of(counts)``, which returns K.
    Returns:
      counts (N,), matrix (N, K) int32 padded with N and sorted by id, and the pairs
      beyond K as (rows, cols) int32 arrays, grouped by row.
    """
    coords = np.ascontiguousarray(coords, dtype=np.float64)
    boxsize = np.asarray(boxsize, dtype=np.float64)
    periodic_arr = np.asarray(periodic, dtype=np.bool_)
    radius = np.ascontiguousarray(radius, dtype=np.float64)
    rmax = float(radius.max()) if len(radius) else 1.0
    cells = np.maximum(np.floor(REACH * boxsize / rmax), 1).astype(np.int64)
    # Keep the cell count bounded for sparse open boxes.
    while int(np.prod(cells)) > 8 * max(len(radius), 1) and cells.max() > 1:
        cells = np.maximum(cells // 2, 1)
    cell_of, start, order = _bin(coords, boxsize, cells)
    sorted_ = np.concatenate([coords[order], radius[order, None]], axis=1)
    grid = (coords, boxsize, periodic_arr, radius, cells, cell_of, start, order, sorted_)
    if capacity is None:
        capacity = int(capacity_of(_count_rows(grid)))
    return _fill_rows(grid, int(capacity))
