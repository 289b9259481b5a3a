"""The figure of each problem, keyed by problem name (a snapshot dict from
:func:`jaxspmhd.plotting.figures.load_for_plot` in, a matplotlib figure out)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from jaxspmhd.plotting.figures import profile_figure, shock_tube_figure, sound_wave_figure
from jaxspmhd.problems import brio_wu, sod


def orszag_tang_figure(snapshot):
    """Density, pressure and |B| in the mid-plane slab, coloured per particle."""
    x = np.asarray(snapshot["position"])
    # The set-up is uniform in z: show the particles of a slab around the mid-plane
    # (the nearest 15%, about one lattice layer of the default 8).
    distance = np.abs(x[:, 2] - np.median(x[:, 2]))
    mid = distance <= np.quantile(distance, 0.15)
    b = np.linalg.norm(np.asarray(snapshot["magnetic_field"]), axis=1)
    panels = {
        r"$\rho$": np.asarray(snapshot["density"]),
        r"$P$": np.asarray(snapshot["pressure"]),
        r"$|B|$": b,
    }
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), constrained_layout=True)
    for ax, (label, value) in zip(axes, panels.items(), strict=True):
        sc = ax.scatter(x[mid, 0], x[mid, 1], c=value[mid], s=7, cmap="viridis", lw=0)
        ax.set_aspect("equal")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        fig.colorbar(sc, ax=ax, label=label)
    scheme = snapshot["parameters"].get("scheme", "")
    fig.suptitle(f"Orszag-Tang vortex ({scheme}), t = {snapshot['time']:.3f}")
    return fig


def brio_wu_figure(snapshot):

    x, values = brio_wu.sph_profiles(snapshot, snapshot["pressure"])
    xr, ref = brio_wu.reference_profiles(snapshot["time"])
    labels = {"rho": r"$\rho$", "vx": r"$v_x$", "vy": r"$v_y$", "By": r"$B_y$", "p": r"$P$"}
    return profile_figure(
        x,
        values,
        xr,
        ref,
        labels,
        "1D HLLD grid",
        f"Brio-Wu (3D, {snapshot['parameters']['scheme']})",
        snapshot["time"],
    )


def sod_figure(snapshot):

    return shock_tube_figure(snapshot, sod.exact_profiles, title="Sod shock tube (3D)")


FIGURES = {
    "orszag-tang": orszag_tang_figure,
    "brio-wu": brio_wu_figure,
    "sod": sod_figure,
    "sound-wave": sound_wave_figure,
}
