"""Test configuration: float64 available everywhere (conservation and gradient tests need
it); tests that exercise float32 make float32 arrays explicitly."""

import jax

jax.config.update("jax_enable_x64", True)


import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from jaxspmhd.cli import main  # noqa: E402

WAVE = ["sound-wave", "--n", "8", "--t-end", "0.12", "--dtype", "float64"]
QUIET = ["--quiet", "--no-plot"]


@pytest.fixture(scope="session")
def wave_run(tmp_path_factory):
    """A float64 sound-wave run directory with snapshots 0-3 (t = 0, 0.04, 0.08, 0.12)."""
    out = tmp_path_factory.mktemp("runs") / "wave"
    sets = ["--set", "n_outputs=3", "--set", "amplitude=0.01"]
    assert main(["run", *WAVE, *sets, "--out", str(out), *QUIET]) == 0
    return out


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_code():
    """Drop JAX's compiled executables after each test module: one process compiles
    thousands of programs over the suite, and their code mappings otherwise accumulate
    until XLA's compiler aborts late in the run."""
    yield
    jax.clear_caches()


def hernquist_halo_in_child(n, mass, scale, g, seed=0, r_max=None):
    """``jaxspmhd.problems.halo.hernquist_halo`` (galpy's sample) drawn in a child
    process: galpy loads its own OpenMP and GSL libraries, which the long-lived test
    process (numba, XLA) is kept free of. Same arguments and results."""
    code = (
        "import sys, numpy as np; from jaxspmhd.problems.halo import hernquist_halo; "
        f"x, v, m = hernquist_halo({n}, {mass!r}, {scale!r}, {g!r}, seed={seed}, "
        f"r_max={r_max!r}); np.savez(sys.argv[1], x=x, v=v, m=m)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        out = f"{tmp}/halo.npz"
        subprocess.run([sys.executable, "-c", code, out], check=True)
        data = np.load(out)
        return data["x"], data["v"], data["m"]


NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("*.ipynb"))
# One notebook per test of the paper (docs/index.md), run from test_notebooks_paper.py;
# the rest, which show the Python API, from test_notebooks.py: two files, so that the
# two halves can run in different test processes.
PAPER_TESTS = ("brio_wu", "galaxy", "orszag_tang", "roberts_flow", "rotating_disk")


def execute_notebook(path):
    """Run a notebook top to bottom in a fresh kernel (its cells assert its checks)."""
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    notebook = nbformat.read(path, as_version=4)
    nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3").execute()
