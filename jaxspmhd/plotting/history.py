"""Figures of diagnostics against time, for one run or several overlaid
(``jaxspmhd plot --compare DIR DIR ...``, e.g. the two magnetic schemes)."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from jaxspmhd.plotting import galaxy, orszag_tang, shock_tubes  # noqa: E402
from jaxspmhd.plotting.figures import load_for_plot  # noqa: E402
from jaxspmhd.run import io  # noqa: E402

SCHEME_STYLE = {
    "vector-potential": {"color": "k", "ls": "--"},
    "direct-induction": {"color": "tab:red", "ls": "-"},
}
# Further runs of a scheme already drawn (e.g. with and without an option): other
# shades of the scheme's colour and other dashes, in order.
REPEAT_STYLES = {
    "vector-potential": [
        {"color": "tab:blue", "ls": "-."},
        {"color": "0.5", "ls": ":"},
        {"color": "tab:cyan", "ls": "--"},
    ],
    "direct-induction": [
        {"color": "tab:orange", "ls": ":"},
        {"color": "tab:pink", "ls": "-."},
        {"color": "tab:brown", "ls": "--"},
    ],
}


class RunHistory:
    """A run directory's diagnostics.csv and run.json: its problem, scheme and label."""

    def __init__(self, run_dir):
        self.run_dir = Path(run_dir)
        diag = self.run_dir / "diagnostics.csv"
        if not diag.exists():
            raise FileNotFoundError(f"no diagnostics.csv in {self.run_dir}")
        self.columns = io.read_diagnostics(diag)
        meta = json.loads((self.run_dir / "run.json").read_text())
        self.problem = meta.get("problem", "custom")
        self.options = {**meta.get("options", {}), **meta.get("parameters", {})}
        self.scheme = meta.get("scheme") or meta.get("options", {}).get("scheme", "")
        name = self.run_dir.name
        self.label = f"{self.scheme} ({name})" if self.scheme else name
        self.tag = self.scheme  # the short name in a panel's legend
        self.repeat = 0  # how many runs of the same scheme come before this one

    def style(self, index: int) -> dict:
        if self.repeat and self.scheme in REPEAT_STYLES:
            shades = REPEAT_STYLES[self.scheme]
            return shades[(self.repeat - 1) % len(shades)]
        return SCHEME_STYLE.get(self.scheme, {"color": f"C{index}", "ls": "-"})


def distinguish(runs: list[RunHistory]) -> list[RunHistory]:
    """Give the second and later runs of one scheme their own style, and every run of
    a repeated scheme its directory's name in the short legend labels."""
    seen: dict[str, int] = {}
    for run in runs:
        run.repeat = seen.get(run.scheme, 0)
        seen[run.scheme] = run.repeat + 1
    for run in runs:
        if seen.get(run.scheme, 0) > 1:
            run.tag = f"{run.scheme} ({run.run_dir.name})"
    return runs


def rotating_disk_figure(runs: list[RunHistory]):
    """Paper Fig. 1: mean |B| against time and the mean divergence error h |div B| / |B|,
    with the field components' means normalised to the initial mean |B_phi|."""
    fig, axes = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
    for i, run in enumerate(runs):
        d, style = run.columns, run.style(i)
        axes[0].plot(d["t"], d["mean_B"] / d["mean_B"][0], label=run.label, **style)
        axes[1].semilogy(d["t"], d["divB_err_mean"], label=run.label, **style)
        b_phi0 = d["mean_B_phi"][0]
        for key, marker in (("mean_B_r", "o"), ("mean_B_phi", ""), ("mean_B_z", "s")):
            axes[2].semilogy(
                d["t"],
                np.maximum(d[key] / b_phi0, 1e-12),
                marker=marker,
                ms=3,
                label=f"{key[5:]} {run.tag}",
                **style,
            )
    ratios = [r.columns["mean_B"] / r.columns["mean_B"][0] for r in runs]
    if max(float(np.nanmax(q)) for q in ratios) > 10.0:
        axes[0].set_yscale("log")  # a growing run beside a flat one
    axes[0].set_ylabel(r"$\langle|B|\rangle / \langle|B|\rangle_0$")
    axes[0].axhline(1.0, color="0.6", lw=0.8)
    axes[0].legend()
    axes[1].set_ylabel(r"$\langle h\,|\nabla\cdot B| / |B|\rangle$")
    axes[2].set_ylabel(r"$\langle|B_i|\rangle / \langle|B_\phi|\rangle_0$")
    axes[2].legend(ncol=2, fontsize="small")
    axes[2].set_xlabel("t (Gyr)")
    fig.suptitle("Differentially rotating disk: toroidal field (kinematic)")
    fig.tight_layout()
    return fig


# Within 0.3% of the converged 53.4 at eta = 0.04 (docs/validation.md); about 20 s.
REFERENCE_TRUNCATION = 32


def reference_energy_rate(eta: float, u0: float, truncation: int | None = None) -> float:
    """The Fourier-Galerkin E_B growth rate 2 sigma of the fastest mode of the unit box
    (k_z = 6 pi and 8 pi, even class; :mod:`jaxspmhd.reference.roberts`)."""
    truncation = truncation or REFERENCE_TRUNCATION
    from jaxspmhd.reference import roberts

    return 2.0 * max(
        roberts.growth_rate(kz, eta, u0, truncation=truncation, intervals=20).sigma
        for kz in (6.0 * np.pi, 8.0 * np.pi)
    )


def _reference_curve(run: RunHistory, t: np.ndarray):
    """The reference's E_B(t) / E_B(0) for the run's seed and flow, with its label:
    the exact evolution of the seed for "sine" and "dynamo", the fastest mode's rate
    for a random seed (which holds every mode)."""
    from jaxspmhd.reference import roberts

    eta, u0 = float(run.options["eta"]), float(run.options["flow_speed"])
    planar = str(run.options.get("planar", False)).lower() == "true"
    seed = str(run.options.get("seed", "sine"))
    if seed in roberts.SEEDS:
        energy = roberts.seeded_energy(seed, t - t[0], eta, u0, planar=planar)
        flow = "planar" if planar else "3D"
        return energy, f"reference, {seed} seed, {flow}"
    rate = reference_energy_rate(eta, u0)
    return np.exp(rate * (t - t[0])), f"reference, E_B rate {rate:.1f}"


def _scheme_line(scheme: str) -> str:
    """The line style of a scheme (vector potential dashed, direct induction solid)."""
    return SCHEME_STYLE.get(scheme, {}).get("ls", "-")


def roberts_flow_figure(runs: list[RunHistory]):
    """Paper Fig. 3: the magnetic energy against time, each run normalised to its first
    output, with the reference for each distinct (seed, flow) among the runs (dotted for
    the planar flow)."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    drawn = set()
    for i, run in enumerate(runs):
        d = run.columns
        planar = str(run.options.get("planar", False)).lower() == "true"
        # A colour per run (a resolution series has one scheme), the line per flow
        # and scheme.
        style = {"color": f"C{i}", "ls": ":" if planar else _scheme_line(run.scheme)}
        n = run.options.get("n", "?")
        label = f"{run.scheme}, {'planar' if planar else '3D'}, {n}^3 ({run.run_dir.name})"
        ax.semilogy(d["t"], d["E_mag"] / d["E_mag"][0], label=label, **style)
        key = (run.options.get("seed", "sine"), planar)
        if key not in drawn:
            t = np.asarray(d["t"], dtype=np.float64)
            t = np.linspace(t[0], t[-1], 41)
            energy, ref_label = _reference_curve(run, t)
            ls = ":" if planar else "-"
            ax.semilogy(t, energy, color="0.5", lw=3, alpha=0.5, ls=ls, label=ref_label)
            drawn.add(key)
    ax.axhline(1.0, color="0.6", lw=0.8)
    ax.set_xlabel("t")
    ax.set_ylabel(r"$E_B / E_B(0)$")
    ax.set_title("Kinematic Roberts flow, Rm = 200")
    ax.legend(fontsize="small")
    fig.tight_layout()
    return fig


def energy_figure(runs: list[RunHistory]):
    """Magnetic energy and relative total-energy change against time."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for i, run in enumerate(runs):
        d, style = run.columns, run.style(i)
        ax1.plot(d["t"], d["E_mag"], label=run.label, **style)
        e0 = d["E_tot"][0]
        ax2.plot(d["t"], (d["E_tot"] - e0) / abs(e0) if e0 else d["E_tot"], **style)
    ax1.set_ylabel(r"$E_{mag}$")
    ax1.legend()
    ax2.set_ylabel(r"$\Delta E_{tot} / E_{tot}(0)$")
    ax2.set_xlabel("t")
    fig.tight_layout()
    return fig


# The history figures that first compute a reference solution (a minute or more).
NEEDS_REFERENCE = frozenset({"orszag-tang"})

HISTORY_FIGURES = {
    "rotating-disk": rotating_disk_figure,
    "roberts-flow": roberts_flow_figure,
    "orszag-tang": orszag_tang.energy_figure,
    "galaxy": galaxy.history_figure,
}


def history_figure(runs: list[RunHistory]):
    """The problem's history figure (energies where it has none of its own)."""
    return HISTORY_FIGURES.get(runs[0].problem, energy_figure)(runs)


def compare_runs(run_dirs, out=None) -> Path:
    """One figure overlaying the diagnostics of ``run_dirs`` (the same problem; for a
    shock tube, the final profiles), written
    to ``out`` (default ``compare_PROBLEM.png`` beside the first run directory)."""
    runs = distinguish([RunHistory(d) for d in run_dirs])
    problems = sorted({r.problem for r in runs})
    if len(problems) > 1:
        raise ValueError(f"plot --compare: the runs are of different problems: {problems}")
    if problems[0] in shock_tubes.PROBLEMS:
        # A shock tube's result is its final profile: overlay the last snapshots.
        last = [load_for_plot(io.list_snapshots(r.run_dir)[-1]) for r in runs]
        fig = shock_tubes.profiles_figure(last, problems[0], [r.label for r in runs])
    else:
        fig = history_figure(runs)
    path = Path(out) if out else runs[0].run_dir.parent / f"compare_{problems[0]}.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
