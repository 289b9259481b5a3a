"""Orszag-Tang vortex set-up: the field from A_z matches the analytic B, and the run keeps
the problem's point symmetry (x, y) -> (1 - x, 1 - y), under which rho and P are even
and v and B odd."""

import jax
import numpy as np
import pytest

from jaxspmhd import Run, build_setup
from jaxspmhd.problems.orszag_tang import magnetic_field


def mirror_partner(x):
    """Index of the particle at (1 - x, 1 - y, z) for each particle (lattice set-up)."""
    key = {tuple(np.round(p * 1e6).astype(np.int64)): i for i, p in enumerate(x)}
    mirrored = np.stack([1.0 - x[:, 0], 1.0 - x[:, 1], x[:, 2]], axis=-1)
    return np.array([key[tuple(np.round(p * 1e6).astype(np.int64))] for p in mirrored])


def raw_field(run, state):
    """B before kernel smoothing (the SPH curl for the vector potential)."""
    from jaxspmhd.integration import density_of

    nbr = run.nbrs.build(state)

    @jax.jit  # one compiled program, not one per operation
    def field(state, nbr):
        dens = density_of(run.config, state, nbr, iterations=3)
        return run.scheme_obj.field(run.config, run.params, state, dens, nbr).raw_field

    return field(state, nbr)


def test_vector_potential_field_converges_to_the_analytic_b():
    """The SPH curl of A_z against the analytic B: second order (B_y = sin 4 pi x has
    8 particles per wavelength at n = 16)."""
    errors = []
    for n in (16, 32):
        setup = build_setup("orszag-tang", n=n, nz=6, dtype="float64")
        run = Run(setup, None, progress=False)
        start = run.steps(0)
        exact = magnetic_field(np.asarray(start.position))
        diff = np.asarray(raw_field(run, start)) - exact
        errors.append(float(np.sqrt(np.mean(diff**2) / np.mean(exact**2))))
    print(f"rms error of curl A: n = 16 {errors[0]:.2e}, n = 32 {errors[1]:.2e}")
    assert errors[1] < 0.03
    assert errors[0] / errors[1] > 3.0


@pytest.mark.parametrize("scheme", ["vector-potential", "direct-induction"])
def test_orszag_tang_keeps_point_symmetry(scheme):
    setup = build_setup("orszag-tang", n=16, nz=6, scheme=scheme, dtype="float64")
    partner = mirror_partner(np.asarray(setup.state.position))
    run = Run(setup, None, progress=False)
    end = run.steps(10)
    rho, v, b = (
        np.asarray(getattr(end, k)) for k in ("density", "velocity", "magnetic_field")
    )
    print(
        f"{scheme}: after 10 steps (t = {float(end.time):.3f}) asymmetry "
        f"rho {np.max(np.abs(rho - rho[partner])):.1e}, "
        f"v {np.max(np.abs(v + v[partner])):.1e}, B {np.max(np.abs(b + b[partner])):.1e}"
    )
    assert np.all(np.isfinite(rho)) and float(end.time) > 0.05
    assert np.max(np.abs(rho - rho[partner])) < 1e-9 * np.max(rho)
    assert np.max(np.abs(v + v[partner])) < 1e-9
    assert np.max(np.abs(b + b[partner])) < 1e-9
