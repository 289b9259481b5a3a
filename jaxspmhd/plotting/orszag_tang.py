"""Orszag-Tang figures against the 2D finite-volume reference
(:mod:`jaxspmhd.reference.mhd2d`): energies per unit area against time (paper Fig. 5's
quantities) and density maps beside the grid's (Fig. 4). The grid solution is computed
once per run directory, resolution and slope limiter and kept there
(``reference_mhd2d_N_LIMITER.npz``)."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from jaxspmhd.plotting.maps import slice_map  # noqa: E402
from jaxspmhd.reference import mhd2d  # noqa: E402
from jaxspmhd.run import io  # noqa: E402

REFERENCE_CELLS = 128
ENERGIES = {"E_kin": "kinetic", "E_therm": "thermal", "E_mag": "magnetic"}


def grid_reference(times, cache_dir, cells: int = REFERENCE_CELLS):
    """The grid solution at ``times`` (ascending, > 0): a list of
    :class:`~jaxspmhd.reference.mhd2d.Grid2D`, read from or written to ``cache_dir``."""
    times = [float(t) for t in times if t > 0]
    path = Path(cache_dir) / f"reference_mhd2d_{cells}_{mhd2d.DEFAULT_LIMITER}.npz"
    if path.exists():
        data = np.load(path)
        cached = np.asarray(data["t"])
        found = [np.flatnonzero(np.abs(cached - t) < 1e-9) for t in times]
        if all(len(f) for f in found):
            dx = 1.0 / cells
            return [
                mhd2d.Grid2D(
                    float(cached[f[0]]), data["w"][f[0]], np.zeros((cells, cells)), dx
                )
                for f in found
            ]
    grids = mhd2d.orszag_tang(cells, times[-1], times=times[:-1])
    with io.atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, t=np.array([g.t for g in grids]), w=np.stack([g.w for g in grids]))
    return grids


def slab_thickness(run_dir) -> float:
    """The periodic thickness in z of an Orszag-Tang run (its SPH energies are volume
    sums over the slab; the grid's are per unit area)."""
    options = json.loads((Path(run_dir) / "run.json").read_text())["options"]
    n, nz = int(options["n"]), int(options["nz"])
    return (nz if nz else n) / n


def energy_figure(runs, cells: int = REFERENCE_CELLS):
    """E_kin, E_therm and E_mag per unit area against time, each run beside the grid."""
    t_max = max(float(r.columns["t"][-1]) for r in runs)
    times = np.linspace(0.0, t_max, 21)[1:]
    grids = grid_reference(times, runs[0].run_dir, cells)
    w0, dx = mhd2d.orszag_tang_initial(cells)
    start = mhd2d.Grid2D(0.0, w0, np.zeros(w0.shape[1:]), dx)
    reference = [g.energies(mhd2d.ORSZAG_TANG_GAMMA) for g in (start, *grids)]
    t_ref = [0.0, *times]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
    for ax, (key, name) in zip(axes, ENERGIES.items(), strict=True):
        ax.plot(
            t_ref,
            [e[key] for e in reference],
            "k-",
            lw=1.5,
            label=f"grid {cells}^2",
        )
        for i, run in enumerate(runs):
            d = run.columns
            thickness = slab_thickness(run.run_dir)
            ax.plot(d["t"], d[key] / thickness, label=run.label, **run.style(i))
        ax.set_xlabel("t")
        ax.set_ylabel(f"{name} energy per unit area")
    axes[0].legend(fontsize="small")
    fig.suptitle("Orszag-Tang vortex: energies against the 2D grid reference")
    return fig


def density_figure(snapshot, run_dir, cells: int = REFERENCE_CELLS):
    """The SPH density on the mid-plane beside the grid's at the snapshot's time, and a
    cut along y = 0.3125 (a line through the central current sheet)."""
    t = float(snapshot["time"])
    maps, extent = slice_map(snapshot, {"rho": snapshot["density"]}, extent=(0, 1, 0, 1))
    sph = maps["rho"]
    if t > 0:
        grid = grid_reference([t], run_dir, cells)[-1].w[mhd2d.RHO]
    else:
        grid = mhd2d.orszag_tang_initial(cells)[0][mhd2d.RHO]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), constrained_layout=True)
    limits = (min(np.nanmin(sph), grid.min()), max(np.nanmax(sph), grid.max()))
    scheme = snapshot["parameters"].get("scheme", "")
    for ax, image, title in ((axes[0], sph, f"SPH ({scheme})"), (axes[1], grid, "grid")):
        im = ax.imshow(image, origin="lower", extent=extent, cmap="viridis", clim=limits)
        ax.set_title(title)
        ax.set_xlabel("x")
        ax.set_ylabel("y")
    fig.colorbar(im, ax=axes[:2], label=r"$\rho$")
    y_cut = 0.3125
    rows = (np.arange(sph.shape[0]) + 0.5) / sph.shape[0]
    grid_rows = (np.arange(grid.shape[0]) + 0.5) / grid.shape[0]
    xs = (np.arange(sph.shape[1]) + 0.5) / sph.shape[1]
    xg = (np.arange(grid.shape[1]) + 0.5) / grid.shape[1]
    axes[2].plot(xg, grid[np.argmin(np.abs(grid_rows - y_cut))], "k-", label="grid")
    axes[2].plot(xs, sph[np.argmin(np.abs(rows - y_cut))], "--", color="C0", label="SPH")
    axes[2].set_xlabel("x")
    axes[2].set_ylabel(rf"$\rho$ at y = {y_cut}")
    axes[2].legend()
    fig.suptitle(f"Orszag-Tang vortex, t = {t:.3f}")
    return fig
