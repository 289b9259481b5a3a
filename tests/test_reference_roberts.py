"""The Fourier-Galerkin Roberts-flow reference: the planar flow cannot be a dynamo, and
the 3D flow's fastest mode is converged in the truncation."""

import numpy as np
import pytest

from jaxspmhd.reference import roberts

ETA, U0 = 0.04, 16 * np.pi


@pytest.mark.parametrize("symmetry", ["even", "odd"])
def test_planar_flow_decays_at_every_kz(symmetry):
    """The anti-dynamo theorem: no mode of the planar (V_z = 0) flow grows."""
    for m in (1, 2, 3):
        rate = roberts.growth_rate(
            2 * np.pi * m, ETA, U0, truncation=12, planar=True, symmetry=symmetry
        )
        assert rate.sigma < 0.0, (m, symmetry, rate.sigma)


def test_3d_flow_grows_at_the_fastest_kz():
    rate = roberts.growth_rate(6 * np.pi, ETA, U0, truncation=16, intervals=20)
    assert rate.sigma > 10.0  # a dynamo: docs/validation.md gives 26.7 converged


@pytest.mark.slow
def test_fastest_mode_is_converged_in_the_truncation():
    """k_z = 6 pi, even class: sigma at M = 28 and 36 within 1% (docs/validation.md)."""
    coarse, fine = (
        roberts.growth_rate(6 * np.pi, ETA, U0, truncation=m, interval=0.05, intervals=30)
        for m in (28, 36)
    )
    assert abs(coarse.sigma / fine.sigma - 1.0) < 0.01
    assert abs(2 * fine.sigma - 53.4) < 0.5


def test_the_seed_sits_in_the_half_turn_even_part_which_grows_slowly():
    """Every growing mode is odd under the flow's half-turn; the paper's sine seed is
    even. k_z = 4 pi, even class, M = 20: the even part's fastest E_B rate 1.1, the odd
    part's 11.2 (docs/validation.md gives both at M = 28: 1.4 and 19.4)."""
    rates = {
        parity: 2
        * roberts.growth_rate(
            4 * np.pi, ETA, U0, truncation=20, intervals=20, parity=parity
        ).sigma
        for parity in (1, -1)
    }
    assert abs(rates[1] - 1.1) < 0.3 and rates[-1] > 5 * rates[1], rates
    modes = roberts.induction_matrix(4 * np.pi, ETA, U0, truncation=4)[1]
    for name, parity in (("sine", 1), ("dynamo", -1)):
        seed = roberts.seed_coefficients(name, modes)
        assert np.abs(seed).sum() > 0
        np.testing.assert_array_equal(roberts.half_turn(seed, modes), parity * seed)


@pytest.mark.parametrize("seed", ["sine", "dynamo"])
def test_seeded_energy_matches_finite_differences(seed):
    """The Galerkin history of each seed against the grid solver at 64^2, t = 0.05
    (measured: sine -1.3%, dynamo +0.0%; the grid's own error, 2nd order)."""
    reference = roberts.seeded_energy(seed, [0.05], ETA, U0)
    grid = roberts.grid_energy(seed, 64, [0.05], ETA, U0)
    np.testing.assert_allclose(grid, reference, rtol=0.025)


@pytest.mark.slow
@pytest.mark.parametrize("seed", ["sine", "dynamo"])
def test_seeded_energy_matches_finite_differences_to_t_01(seed):
    """At 128^2 to t = 0.1, where the dynamo seed has grown 21-fold."""
    reference = roberts.seeded_energy(seed, [0.05, 0.1], ETA, U0)
    grid = roberts.grid_energy(seed, 128, [0.05, 0.1], ETA, U0)
    np.testing.assert_allclose(grid, reference, rtol=0.03)


def test_planar_decay_on_a_grid_converges_at_second_order():
    """The planar flow from the dynamo seed on the grid solver: E_B(0.05) approaches the
    Galerkin history at second order (measured: 0.1708 at 32^2, 0.1464 at 64^2 against
    0.1386, errors in the ratio 4.1), and too few points decay too slowly."""
    reference = roberts.seeded_energy("dynamo", [0.05], ETA, U0, planar=True)[0]
    coarse, fine = (
        roberts.grid_energy("dynamo", n, [0.05], ETA, U0, planar=True)[0] for n in (32, 64)
    )
    ratio = (coarse - reference) / (fine - reference)
    assert fine > reference and 3.5 < ratio < 4.5, (coarse, fine, reference)
