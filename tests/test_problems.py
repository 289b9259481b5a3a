"""Hydrodynamics validation against independent references: the exact Riemann solution
(Sod) and linear theory (sound wave)."""

import numpy as np
import pytest

from jaxspmhd import build_setup, run
from jaxspmhd.problems.sod import density_l1_error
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


def sod_l1(n):
    setup = build_setup("sod", n=n, n_outputs=1)
    state = run(setup, None, progress=False).state
    gamma = float(setup.params.gamma)
    return density_l1_error(state.position, state.density, float(state.time), gamma)


def test_sod_density_l1_at_n32():
    # Measured 0.0170 (Wendland C4, h_fact 1.6, 32 particles per unit length left).
    err = sod_l1(32)
    assert err < 0.02, f"Sod L1(rho) over -0.5 <= x <= 0.5 = {err:.4f} at n = 32"


@pytest.mark.slow
def test_sod_density_l1_converges():
    errs = {n: sod_l1(n) for n in (32, 48, 64)}
    print("Sod L1(rho):", errs)
    assert errs[32] > errs[48] > errs[64], errs
    assert errs[64] < 0.75 * errs[32], errs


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
