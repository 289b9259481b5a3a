"""SPH-interpolated slices onto a pixel grid (the figures' maps): a quantity Q at a
point x is sum_b (m_b / rho_b) Q_b W(|x - x_b|, h_b) / sum_b (m_b / rho_b) W(|x - x_b|,
h_b), with the run's kernel and each particle's own h (the normalised interpolation of
SPLASH, Price 2007), so the map does not depend on where the particles happen to sit."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from jaxspmhd.core.kernels import get_kernel


def slice_map(
    snapshot: dict,
    quantities: dict[str, np.ndarray],
    *,
    axis: int = 2,
    offset: float | None = None,
    extent: tuple[float, float, float, float] | None = None,
    pixels: int = 256,
) -> tuple[dict[str, np.ndarray], tuple[float, float, float, float]]:
    """Maps of ``quantities`` (name -> (N,) per-particle values) on the plane
    ``x[axis] = offset`` (default: the median), over ``extent`` = (lo0, hi0, lo1, hi1)
    of the two other axes (default: the particles' range), ``pixels`` on a side.

    Returns ({name: (pixels, pixels) image, rows along the second axis}, extent).
    Periodic boxes are read from the snapshot (its ``box_*`` parameters when present,
    else the particles' bounds are treated as open)."""
    x = np.asarray(snapshot["position"], dtype=np.float64)
    h = np.asarray(snapshot["smoothing_length"], dtype=np.float64)
    volume = np.asarray(snapshot["mass"], dtype=np.float64) / np.asarray(
        snapshot["density"], dtype=np.float64
    )
    kernel = get_kernel(str(snapshot["parameters"].get("kernel", "cubic")))
    plane = [a for a in range(3) if a != axis]
    if offset is None:
        offset = float(np.median(x[:, axis]))
    if extent is None:
        extent = (
            float(x[:, plane[0]].min()),
            float(x[:, plane[0]].max()),
            float(x[:, plane[1]].min()),
            float(x[:, plane[1]].max()),
        )
    u = np.linspace(extent[0], extent[1], pixels + 1)
    v = np.linspace(extent[2], extent[3], pixels + 1)
    uc, vc = 0.5 * (u[1:] + u[:-1]), 0.5 * (v[1:] + v[:-1])
    grid = np.zeros((pixels * pixels, 3))
    grid[:, plane[0]] = np.tile(uc, pixels)
    grid[:, plane[1]] = np.repeat(vc, pixels)
    grid[:, axis] = offset
    period = _period(snapshot)
    tree = cKDTree(np.mod(x, period) if period is not None else x, boxsize=period)
    reach = kernel.support * float(h.max())
    query = np.mod(grid, period) if period is not None else grid
    values = np.stack([np.asarray(q, dtype=np.float64) for q in quantities.values()], 1)
    weighted = np.zeros((len(grid), values.shape[1]))
    norm = np.zeros(len(grid))
    for start in range(0, len(grid), 4096):
        stop = min(start + 4096, len(grid))
        pairs = tree.query_ball_point(query[start:stop], reach)
        rows = np.repeat(np.arange(start, stop), [len(p) for p in pairs])
        cols = np.concatenate([np.asarray(p, dtype=np.int64) for p in pairs])
        if cols.size == 0:
            continue
        if period is not None:
            dx = query[rows] - np.mod(x[cols], period)
            dx -= period * np.round(dx / period)
        else:
            dx = query[rows] - x[cols]
        r = np.sqrt(np.sum(dx * dx, axis=1))
        w = volume[cols] * np.asarray(kernel.value(r, h[cols]))
        np.add.at(norm, rows, w)
        np.add.at(weighted, rows, w[:, None] * values[cols])
    safe = np.where(norm > 0, norm, 1.0)[:, None]
    images = np.where(norm[:, None] > 0, weighted / safe, np.nan)
    maps = {name: images[:, i].reshape(pixels, pixels) for i, name in enumerate(quantities)}
    return maps, extent


def _period(snapshot: dict) -> np.ndarray | None:
    """The box's periods when every axis is periodic, else None (open)."""
    box = snapshot.get("box")
    if box is None or not all(box["periodic"]):
        return None  # cKDTree's boxsize needs every axis periodic
    return np.asarray(box["size"], dtype=np.float64)
