"""Hydrodynamics validation against independent references: the exact Riemann solution
(Sod) and linear theory (sound wave)."""

import numpy as np
import pytest

from jaxspmhd import build_setup, run
from jaxspmhd.problems.sod import density_l1_error, exact_profiles
from jaxspmhd.problems.sound_wave import wave_phase
from jaxspmhd.reference.riemann import exact_riemann, star_state


def test_exact_riemann_solver_matches_toro():
    # Toro (2009) Table 4.2, test 1 (Sod, gamma = 1.4): p* = 0.30313, u* = 0.92745.
    p_star, u_star = star_state((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4)
    assert p_star == pytest.approx(0.30313, abs=1e-5)
    assert u_star == pytest.approx(0.92745, abs=1e-5)
    rho, u, p = exact_riemann(
        np.array([-0.5, 0.05, 0.3, 0.5]), 0.2, (1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4
    )
    np.testing.assert_allclose(rho, [1.0, 0.42632, 0.26557, 0.125], atol=1e-5)
    # Conservation across the star region: mass flux through the fan is consistent.
    assert p[1] == pytest.approx(p_star) and u[2] == pytest.approx(u_star)


def sod_state(n):
    setup = build_setup("sod", n=n, n_outputs=1)
    state = run(setup, None, progress=False).state
    return state, setup


def sod_l1(state, setup, binned=True):
    t, gamma = float(state.time), float(setup.params.gamma)
    return density_l1_error(state.position, state.density, t, gamma, binned=binned)


def test_sod_density_and_plateau_pressure_at_n32():
    # Measured at n = 32 (M6 quintic, h_fact 1.2): binned L1(rho) 0.0282 (per particle
    # 0.0212); the plateau behind the rarefaction at P 0.2971 against the exact
    # p* = 0.2939 (+1.1%). Wendland C4 at h_fact 1.6 kept it at 0.328 (+11%).
    from jaxspmhd.core import eos

    state, setup = sod_state(32)
    err = sod_l1(state, setup)
    assert err < 0.035, f"Sod binned L1(rho) = {err:.4f} at n = 32"
    x = np.asarray(state.position)[:, 0]
    plateau = (x > 0.03) & (x < 0.12)
    gamma = float(setup.params.gamma)
    p = np.asarray(
        eos.pressure(setup.config, setup.params, state.density, state.internal_energy)
    )
    p_star = float(exact_profiles(np.array([0.08]), float(state.time), gamma)[2][0])
    assert abs(np.mean(p[plateau]) / p_star - 1) < 0.03, (np.mean(p[plateau]), p_star)


@pytest.mark.slow
def test_sod_density_l1_converges_to_one_percent_at_the_default():
    errs = {n: sod_l1(*sod_state(n)) for n in (48, 96, 160)}
    print("Sod binned L1(rho):", errs)
    assert errs[48] > errs[96] > errs[160], errs
    assert errs[160] <= 0.01, errs


def test_sound_wave_phase_speed_within_one_percent():
    setup = build_setup("sound-wave", n=16, t_end=0.3, n_outputs=1, dtype="float64")
    amp0, phase0 = wave_phase(setup.state.position, setup.state.velocity)
    state = run(setup, None, progress=False).state
    amp1, phase1 = wave_phase(state.position, state.velocity)
    c = np.sqrt(float(setup.params.gamma) * 1.0)
    t = float(state.time)
    speed = -(phase1 - phase0) / (2 * np.pi * t)  # unwrapped: k c t < pi here
    assert abs(speed / c - 1) < 0.01, f"phase speed {speed:.5f} vs sound speed {c:.5f}"
    # Inviscid: the amplitude stays within 1% over 0.4 periods (measured +0.5%).
    assert abs(amp1 / amp0 - 1) < 0.01, f"amplitude ratio {amp1 / amp0:.4f}"
