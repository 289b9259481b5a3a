"""The figure of each problem, keyed by problem name (a snapshot dict from
:func:`jaxspmhd.plotting.figures.load_for_plot` in, a matplotlib figure out)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from jaxspmhd.plotting import galaxy, orszag_tang, shock_tubes
from jaxspmhd.plotting.figures import sound_wave_figure
from jaxspmhd.plotting.maps import slice_map


def orszag_tang_figure(snapshot):
    """Density, pressure and |B| on the mid-plane, SPH-interpolated onto 256^2 pixels."""
    b = np.linalg.norm(np.asarray(snapshot["magnetic_field"]), axis=1)
    labels = {"rho": r"$\rho$", "p": r"$P$", "B": r"$|B|$"}
    maps, extent = slice_map(
        snapshot,
        {"rho": snapshot["density"], "p": snapshot["pressure"], "B": b},
        extent=(0.0, 1.0, 0.0, 1.0),
    )
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), constrained_layout=True)
    for ax, (key, image) in zip(axes, maps.items(), strict=True):
        im = ax.imshow(image, origin="lower", extent=extent, cmap="viridis")
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        fig.colorbar(im, ax=ax, label=labels[key])
    scheme = snapshot["parameters"].get("scheme", "")
    fig.suptitle(f"Orszag-Tang vortex ({scheme}), mid-plane, t = {snapshot['time']:.3f}")
    return fig


def rotating_disk_figure(snapshot):
    """|B| and B_phi on the mid-plane of the disk, SPH-interpolated."""
    from jaxspmhd.problems.rotating_disk import cylindrical_components

    x, field = np.asarray(snapshot["position"]), np.asarray(snapshot["magnetic_field"])
    b_r, b_phi, b_z = cylindrical_components(x, field)
    labels = {"B_phi": r"$B_\phi$", "B_r": r"$B_r$", "B_z": r"$B_z$"}
    maps, extent = slice_map(
        snapshot,
        {"B_phi": b_phi, "B_r": b_r, "B_z": b_z},
        extent=(-3.0, 3.0, -3.0, 3.0),
        offset=0.0,
        pixels=200,
    )
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), constrained_layout=True)
    for ax, (key, image) in zip(axes, maps.items(), strict=True):
        im = ax.imshow(image, origin="lower", extent=extent, cmap="RdBu_r")
        limit = np.nanmax(np.abs(image)) or 1.0
        im.set_clim(-limit, limit)
        ax.set_xlabel("x (kpc)")
        ax.set_ylabel("y (kpc)")
        fig.colorbar(im, ax=ax, label=labels[key])
    scheme = snapshot["parameters"].get("scheme", "")
    fig.suptitle(f"Rotating disk ({scheme}), z = 0, t = {snapshot['time']:.3f} Gyr")
    return fig


def brio_wu_figure(snapshot):
    """rho, v_x, v_y, B_y and P against x with the 1D HLLD solution (paper Fig. 2)."""
    return shock_tubes.profiles_figure([snapshot], "brio-wu")


def sod_figure(snapshot):
    """rho, v_x, P and u against x with the exact Riemann solution."""
    return shock_tubes.profiles_figure([snapshot], "sod")


REFERENCE_FIGURES = {"orszag-tang": orszag_tang.density_figure}

FIGURES = {
    "orszag-tang": orszag_tang_figure,
    "rotating-disk": rotating_disk_figure,
    "brio-wu": brio_wu_figure,
    "sod": sod_figure,
    "sound-wave": sound_wave_figure,
    "galaxy": galaxy.slices_figure,
}

# Figures drawn from the whole run directory (first and last snapshot).
RUN_FIGURES = {"galaxy": galaxy.profiles_figure}
