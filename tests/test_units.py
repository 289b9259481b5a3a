"""Physical units against published constants (independent of the code's own)."""

import math

import pytest

from jaxspmhd.core.units import CODE, GALACTIC, UnitSystem


def test_galactic_units_give_the_published_constants():
    # G = 4.30091e-6 kpc (km/s)^2 / Msun (IAU/CODATA values) and 1 km/s = 1.02271 kpc/Gyr
    assert GALACTIC.gravitational_constant == pytest.approx(
        4.30091e-6 * 1.02271**2, rel=1e-4
    )
    assert GALACTIC.velocity_cm_s / 1e5 == pytest.approx(1 / 1.02271, rel=1e-5)
    # the paper's eta = 6e24 cm^2/s in kpc^2/Gyr, and 1e-12 G in code units
    assert GALACTIC.diffusivity_to_code(6e24) == pytest.approx(
        6e24 * 3.15576e16 / 3.0856776e21**2, rel=1e-7
    )
    b = GALACTIC.gauss_to_code(1e-12)
    # B_G^2 / (8 pi) equals B^2 / 2 in pressure units (Msun / (kpc Gyr^2) in erg/cm^3)
    pressure = 1.98841e33 / (3.0856776e21 * 3.15576e16**2)
    assert (1e-12) ** 2 / (8 * math.pi) == pytest.approx(b**2 / 2 * pressure, rel=1e-5)


def test_snapshot_in_galactic_units_reads_back_in_kpc_and_gauss(tmp_path):
    """A run with GALACTIC units: swiftsimio gives positions in kpc and B in tesla equal
    to the code B times its Gauss value (1 G = 1e-4 T)."""
    import dataclasses

    import numpy as np
    import swiftsimio

    import jaxspmhd as jsm
    from jaxspmhd.run import io

    setup = jsm.build_setup(
        "alfven-wave", n=8, t_end=0.001, n_outputs=1, scheme="direct-induction"
    )
    jsm.run(dataclasses.replace(setup, units=GALACTIC), run_dir=tmp_path, progress=False)
    path = io.list_snapshots(tmp_path)[-1]
    data = swiftsimio.load(str(path))
    state, _ = io.read_snapshot(path)
    np.testing.assert_allclose(
        np.asarray(data.gas.coordinates.to("kpc")), np.asarray(state.position), rtol=1e-6
    )
    tesla = np.asarray(data.gas.magnetic_flux_densities.to("T"))
    gauss = np.asarray(state.magnetic_field) * GALACTIC.magnetic_field_gauss
    np.testing.assert_allclose(
        tesla * 1e4, gauss, rtol=1e-5, atol=1e-6 * np.abs(gauss).max()
    )
    assert CODE.gravitational_constant == pytest.approx(6.6743e-8)


def test_bad_unit_is_refused():
    with pytest.raises(ValueError, match="length_cm must be > 0"):
        UnitSystem(length_cm=0.0)
