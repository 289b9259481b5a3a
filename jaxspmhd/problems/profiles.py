"""Errors of a 1D profile carried by 3D particles: per particle, and binned.

Both measures compare on lo <= x <= hi. The per-particle L1 is the mean over the
particles there of |f_SPH - f_ref(x)|; it weights the dense side of a shock tube by its
particle count. The binned L1 is the mean over ``bins`` equal bins of |mean of f_SPH in
the bin - f_ref at the bin centre|, every part of the interval weighted by its length
whatever its particle density; a bin without particles takes the value interpolated
linearly from its nearest filled neighbours.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

BINS = 200


def binned_profile(
    x: ArrayLike, values: ArrayLike, lo: float = -0.5, hi: float = 0.5, bins: int = BINS
) -> tuple[np.ndarray, np.ndarray]:
    """Bin centres and the mean of ``values`` over the particles in each of ``bins``
    equal bins of [lo, hi]; empty bins interpolated from their filled neighbours."""
    x, values = np.asarray(x, dtype=float), np.asarray(values, dtype=float)
    edges = np.linspace(lo, hi, bins + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    sel = (x >= lo) & (x <= hi)
    index = np.clip(np.searchsorted(edges, x[sel], side="right") - 1, 0, bins - 1)
    count = np.bincount(index, minlength=bins)
    total = np.bincount(index, weights=values[sel], minlength=bins)
    filled = count > 0
    if not filled.any():
        raise ValueError(f"no particle in {lo} <= x <= {hi}")
    mean = np.zeros(bins)
    mean[filled] = total[filled] / count[filled]
    mean[~filled] = np.interp(centres[~filled], centres[filled], mean[filled])
    return centres, mean


def binned_l1(
    x: ArrayLike,
    values: ArrayLike,
    reference: Callable[[np.ndarray], np.ndarray],
    lo: float = -0.5,
    hi: float = 0.5,
    bins: int = BINS,
) -> float:
    """Mean over the bins of |binned profile - reference(bin centre)|."""
    centres, mean = binned_profile(x, values, lo, hi, bins)
    return float(np.mean(np.abs(mean - reference(centres))))


def particle_l1(
    x: ArrayLike,
    values: ArrayLike,
    reference: Callable[[np.ndarray], np.ndarray],
    lo: float = -0.5,
    hi: float = 0.5,
) -> float:
    """Mean over the particles with lo <= x <= hi of |value - reference(x)|."""
    x, values = np.asarray(x, dtype=float), np.asarray(values, dtype=float)
    sel = (x >= lo) & (x <= hi)
    return float(np.mean(np.abs(values[sel] - reference(x[sel]))))
