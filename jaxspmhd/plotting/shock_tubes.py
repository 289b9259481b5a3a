"""Shock-tube figures (Sod; Brio-Wu, paper Fig. 2): the profiles of one run or several
overlaid against the reference solution, each run's particles faint and its 200-bin
mean profile as a line, and each run's binned L1 of the field written in its panel
(:func:`jaxspmhd.problems.profiles.binned_l1`)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from jaxspmhd.problems import brio_wu, profiles, sod  # noqa: E402

LO, HI = -0.5, 0.5
STYLE = {
    "vector-potential": {"color": "tab:blue"},
    "direct-induction": {"color": "tab:red"},
    "hydro": {"color": "tab:blue"},
}
BRIO_WU_LABELS = {
    "rho": r"$\rho$",
    "vx": r"$v_x$",
    "vy": r"$v_y$",
    "By": r"$B_y$",
    "p": r"$P$",
}
SOD_LABELS = {"rho": r"$\rho$", "vx": r"$v_x$", "p": r"$P$", "u": r"$u$"}


def _sod_profiles(snapshot):
    x = snapshot["position"][:, 0]
    values = {
        "rho": snapshot["density"],
        "vx": snapshot["velocity"][:, 0],
        "p": snapshot["pressure"],
        "u": snapshot["internal_energy"],
    }
    gamma = float(snapshot["parameters"]["gamma"])
    t = snapshot["time"]

    def reference(xs):
        return dict(zip(SOD_LABELS, sod.exact_profiles(xs, t, gamma), strict=True))

    return x, values, reference


def _brio_wu_profiles(snapshot):
    x, values = brio_wu.sph_profiles(snapshot, snapshot["pressure"])
    xr, ref = brio_wu.reference_profiles(snapshot["time"])

    def reference(xs):
        return {k: np.interp(xs, xr, ref[k]) for k in BRIO_WU_LABELS}

    return x, values, reference


PROBLEMS = {
    "sod": (_sod_profiles, SOD_LABELS, "exact Riemann solution", "Sod shock tube (3D)"),
    "brio-wu": (_brio_wu_profiles, BRIO_WU_LABELS, "1D HLLD grid", "Brio-Wu (3D)"),
}


def _label(snapshot) -> str:
    params = snapshot["parameters"]
    scheme = params.get("scheme", "")
    n = params.get("n")
    return f"{scheme}, n = {n}" if n is not None else scheme


def profiles_figure(snapshots: list[dict], problem: str, labels: list[str] | None = None):
    """The profiles of ``snapshots`` (dicts from
    :func:`jaxspmhd.plotting.figures.load_for_plot`, all of ``problem`` at one time)
    against the reference over -0.5 <= x <= 0.5."""
    extract, fields, ref_label, title = PROBLEMS[problem]
    labels = labels or [_label(s) for s in snapshots]
    keys = list(fields)
    cols = 3 if len(keys) > 4 else 2
    rows = int(np.ceil(len(keys) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.3 * cols, 3.3 * rows), sharex=True)
    fine = np.linspace(LO, HI, 2001)
    handles = []
    errors = {key: [] for key in keys}
    for index, (snapshot, label) in enumerate(zip(snapshots, labels, strict=True)):
        x, values, reference = extract(snapshot)
        ref_fine = reference(fine)
        style = STYLE.get(snapshot["parameters"].get("scheme", ""), {})
        color = style.get("color", f"C{index}") if len(snapshots) < 3 else f"C{index}"
        sel = (x >= LO) & (x <= HI)
        for ax, key in zip(axes.flat, keys, strict=False):
            if index == 0:
                (ref_line,) = ax.plot(fine, ref_fine[key], "k-", lw=1.2, label=ref_label)
            centres, mean = profiles.binned_profile(x, values[key], LO, HI)
            if key == keys[0]:
                ref_bins = reference(centres)  # every field's bins share the centres
            l1 = float(np.mean(np.abs(mean - ref_bins[key])))
            errors[key].append((l1, color))
            ax.plot(x[sel], values[key][sel], ".", ms=1.0, alpha=0.15, color=color)
            (line,) = ax.plot(centres, mean, "-", lw=1.0, color=color, label=label)
        if index == 0:
            handles.append(ref_line)
        handles.append(line)
    for ax, key in zip(axes.flat, keys, strict=False):
        ax.set_ylabel(fields[key])
        ax.set_xlabel("x")
        for row, (l1, color) in enumerate(errors[key]):
            ax.text(
                0.02,
                0.04 + 0.08 * (len(errors[key]) - 1 - row),
                f"L1 {l1:.3g}",
                color=color,
                fontsize=8,
                transform=ax.transAxes,
            )
    for ax in list(axes.flat)[len(keys) :]:
        ax.axis("off")
    spare = list(axes.flat)[len(keys) :]
    if spare:
        spare[0].legend(handles=handles, loc="center", frameon=False)
    else:
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False)
    t = snapshots[0]["time"]
    fig.suptitle(f"{title}, t = {t:.3g}: particles (dots), 200-bin means (lines)")
    fig.tight_layout(rect=(0, 0 if spare else 0.06, 1, 1))
    return fig
