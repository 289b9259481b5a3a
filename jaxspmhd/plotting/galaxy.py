"""The isolated galaxy's figures: the field history of the disk (paper Fig. 6), density
slices with field vectors (paper Fig. 7) and the disk's surface density and rotation
curve at the first and last snapshot ("the disk stays a disk")."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from jaxspmhd.core.units import GALACTIC  # noqa: E402
from jaxspmhd.plotting.figures import load_for_plot  # noqa: E402
from jaxspmhd.plotting.maps import slice_map  # noqa: E402
from jaxspmhd.run import io  # noqa: E402

PROFILE_EDGES = np.linspace(0.0, 24.0, 25)  # kpc
KM_S = GALACTIC.velocity_cm_s / 1e5  # the code velocity unit (kpc/Gyr) in km/s


def history_figure(runs):
    """Paper Fig. 6: the disk gas's mass-weighted mean |B| and mean |B_r|, |B_phi|,
    |B_z| against time, in units of the seed B_phi = 1e-12 G (log scale)."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 8), sharex=True)
    for i, run in enumerate(runs):
        d, style = run.columns, run.style(i)
        top.semilogy(d["t"], d["disk_mean_B"], label=run.label, **style)
        for key, marker in (("disk_B_r", "o"), ("disk_B_phi", ""), ("disk_B_z", "s")):
            bottom.semilogy(
                d["t"],
                np.where(d[key] > 0, d[key], np.nan),  # a component that is 0 at t = 0
                marker=marker,
                ms=3,
                label=f"{key[5:]} {run.tag}",
                **style,
            )
    top.set_ylabel(r"$\langle|B|\rangle_{disk}$ ($10^{-12}$ G)")
    top.axhline(1.0, color="0.6", lw=0.8)
    top.legend()
    bottom.set_ylabel(r"$\langle|B_i|\rangle_{disk}$ ($10^{-12}$ G)")
    bottom.set_xlabel("t (Gyr)")
    bottom.legend(ncol=2, fontsize="x-small" if len(runs) > 2 else "small")
    fig.suptitle("Isolated galaxy: the disk's field (R < 20 kpc, |z| < 2 kpc)")
    fig.tight_layout()
    return fig


def slices_figure(snapshot):
    """Paper Fig. 7: log density on the mid-plane (face-on) and on y = 0 (edge-on),
    SPH-interpolated, with the in-plane field direction as arrows."""
    b = np.asarray(snapshot["magnetic_field"], dtype=np.float64)
    rho = np.asarray(snapshot["density"], dtype=np.float64)
    fig, axes = plt.subplots(
        2, 1, figsize=(7, 10), constrained_layout=True, height_ratios=(50, 12)
    )
    views = (
        (2, (-25.0, 25.0, -25.0, 25.0), (0, 1), ("x (kpc)", "y (kpc)"), "face-on, z = 0"),
        (1, (-25.0, 25.0, -6.0, 6.0), (0, 2), ("x (kpc)", "z (kpc)"), "edge-on, y = 0"),
    )
    for ax, (axis, extent, (i, j), (xl, yl), title) in zip(axes, views, strict=True):
        maps, extent = slice_map(
            snapshot,
            {"rho": rho, "bu": b[:, i], "bv": b[:, j]},
            axis=axis,
            offset=0.0,
            extent=extent,
            pixels=200,
        )
        im = ax.imshow(
            np.log10(maps["rho"]),
            origin="lower",
            extent=extent,
            cmap="magma",
            aspect="auto",
        )
        fig.colorbar(im, ax=ax, label=r"$\log_{10}\rho$ (M$_\odot$ kpc$^{-3}$)")
        stride = 10
        u = np.linspace(extent[0], extent[1], 201)
        v = np.linspace(extent[2], extent[3], 201)
        uc, vc = 0.5 * (u[1:] + u[:-1]), 0.5 * (v[1:] + v[:-1])
        bu, bv = maps["bu"][::stride, ::stride], maps["bv"][::stride, ::stride]
        norm = np.hypot(bu, bv)
        # arrows where there is a field (a growing core must not hide the disk's)
        strong = norm > 0.01 * np.nanpercentile(norm, 90)
        with np.errstate(invalid="ignore", divide="ignore"):
            ax.quiver(
                *np.meshgrid(uc[::stride], vc[::stride]),
                np.where(strong, bu / norm, np.nan),
                np.where(strong, bv / norm, np.nan),
                color="c",
                scale=40,
                width=0.003,
            )
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(title)
    scheme = snapshot["parameters"].get("scheme", "")
    fig.suptitle(
        f"Isolated galaxy ({scheme}), t = {snapshot['time']:.3f} Gyr\n"
        "gas density; arrows: the field's direction"
    )
    return fig


def profiles_figure(run_dir):
    """The disk gas's surface density Sigma(R) and rotation velocity v_phi(R) at the
    first and the last snapshot, with the set-up's exponential Sigma."""
    from jaxspmhd.problems.galaxy import disk_profiles, exact_surface_density

    snapshots = io.list_snapshots(Path(run_dir))
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.5))
    centres = 0.5 * (PROFILE_EDGES[1:] + PROFILE_EDGES[:-1])
    for path, style in ((snapshots[0], "o-"), (snapshots[-1], "s--")):
        snap = load_for_plot(path)
        sigma, v_phi = disk_profiles(
            snap["position"], snap["velocity"], snap["mass"], PROFILE_EDGES
        )
        label = f"t = {snap['time']:.3g} Gyr"
        left.semilogy(centres, np.where(sigma > 0, sigma, np.nan), style, ms=4, label=label)
        right.plot(centres, v_phi * KM_S, style, ms=4, label=label)
    radii = np.linspace(0.0, 20.0, 200)
    left.semilogy(radii, exact_surface_density(radii), "k-", lw=1, label="set-up")
    left.set_xlabel("R (kpc)")
    left.set_ylabel(r"$\Sigma_{gas}$ (M$_\odot$ kpc$^{-2}$)")
    left.legend()
    right.set_xlabel("R (kpc)")
    right.set_ylabel(r"$\langle v_\phi\rangle$ (km s$^{-1}$)")
    right.legend()
    fig.suptitle("Isolated galaxy: the gas disk (|z| < 2 kpc)")
    fig.tight_layout()
    return fig
