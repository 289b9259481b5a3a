"""The 1D grid MHD reference (HLLD, second order) against independent checks."""

import numpy as np

from jaxspmhd.reference import exact_riemann
from jaxspmhd.reference.mhd1d import (
    brio_wu,
    conserved_to_primitive,
    primitive_to_conserved,
    solve_shock_tube,
)


def test_hydrodynamic_limit_matches_exact_riemann_solution():
    x, w = solve_shock_tube(
        (1, 0, 0, 0, 1, 0, 0), (0.125, 0, 0, 0, 0.1, 0, 0), 0.0, 1.4, 0.2, n_cells=800
    )
    rho, u, p = exact_riemann(x, 0.2, (1, 0, 1), (0.125, 0, 0.1), 1.4)
    window = np.abs(x) < 0.5
    assert np.mean(np.abs(w[0] - rho)[window]) < 0.004
    assert np.mean(np.abs(w[4] - p)[window]) < 0.004


def test_primitive_conserved_round_trip():
    rng = np.random.default_rng(0)
    w = np.abs(rng.normal(size=(7, 50))) + 0.1
    w[1:4] -= 0.5
    back = conserved_to_primitive(primitive_to_conserved(w, 0.75, 2.0), 0.75, 2.0)
    np.testing.assert_allclose(back, w, rtol=1e-12)


def test_brio_wu_converges_and_keeps_known_structure():
    x1, w1 = brio_wu(n_cells=800)
    x2, w2 = brio_wu(n_cells=3200)
    coarse_on_fine = np.array([np.interp(x2, x1, w1[i]) for i in range(7)])
    window = np.abs(x2) < 0.5
    diff = np.mean(np.abs(coarse_on_fine - w2)[:, window], axis=1)
    assert np.all(diff[[0, 1, 2, 4, 5]] < 0.02), diff
    # Plateau between the compound wave and the contact (Brio & Wu 1988, Fig. 2):
    # rho ~ 0.68, v_x ~ 0.60, B_y ~ -0.53; right of the contact rho ~ 0.24.
    i = np.argmin(np.abs(x2 - 0.03))
    assert abs(w2[0, i] - 0.68) < 0.02 and abs(w2[1, i] - 0.60) < 0.02
    assert abs(w2[5, i] + 0.53) < 0.02
    j = np.argmin(np.abs(x2 - 0.1))
    assert abs(w2[0, j] - 0.235) < 0.02
    # Undisturbed states beyond the fast rarefactions.
    assert np.allclose(w2[:, np.argmin(np.abs(x2 + 0.5))], [1, 0, 0, 0, 1, 1, 0])
    assert np.allclose(w2[:, np.argmin(np.abs(x2 - 0.6))], [0.125, 0, 0, 0, 0.1, -1, 0])
