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
