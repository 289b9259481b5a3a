"""Global diagnostics: energies (particle sums of m_a times the specific energy),
linear and angular momentum."""

from __future__ import annotations

import numpy as np

from jaxspmhd.core.state import State


def global_diagnostics(state: State, scheme=None) -> dict[str, float]:
    """E_kin = sum m v^2/2, E_therm = sum m u, E_mag = sum m B^2/(2 rho), the
    scheme's cleaning energy E_clean (sum m w^2/(2 rho) for direct induction, zero
    otherwise), E_tot their sum, mean |B| (mass weighted), h |div B| / |B| (mean and
    max), momenta sum m v and sum m x cross v.

    B is the state's field: B = curl A for the vector potential, not the kernel average
    of Eq. 10 that the Lorentz force uses (the scheme evolves A, and the energy the
    induction of A and the force's work exchange is that of B = curl A:
    docs/validation.md, "The field's own energy").

    Collisionless particles, where the state has them, count in E_kin and in both
    momenta (the conserved totals are those of all particles); the field terms are the
    gas's.

    Computed in float64 on the host, so the sums add no round-off of their own.
    """
    m = np.asarray(state.mass, dtype=np.float64)
    m_all, v_all, x_all = (
        np.asarray(a, dtype=np.float64)
        for a in state.all_particles("mass", "velocity", "position")
    )
    u = np.asarray(state.internal_energy, dtype=np.float64)
    rho = np.asarray(state.density, dtype=np.float64)
    b = np.asarray(state.magnetic_field, dtype=np.float64)
    b_abs = np.sqrt(np.sum(b * b, axis=1))
    e_mag = float(np.sum(m * b_abs**2 / (2.0 * rho)))
    h = np.asarray(state.smoothing_length, dtype=np.float64)
    div = np.abs(np.asarray(state.magnetic_divergence, dtype=np.float64))
    err = np.where(b_abs > 0, h * div / np.where(b_abs > 0, b_abs, 1.0), 0.0)
    e_kin = 0.5 * float(np.sum(m_all * np.sum(v_all * v_all, axis=1)))
    e_therm = float(np.sum(m * u))
    p = np.sum(m_all[:, None] * v_all, axis=0)
    ang = np.sum(m_all[:, None] * np.cross(x_all, v_all), axis=0)
    e_clean = 0.0 if scheme is None else scheme.cleaning_energy(state)
    return {
        "t": float(state.time),
        "step": int(state.step),
        "dt": float(state.dt),
        "E_kin": e_kin,
        "E_therm": e_therm,
        "E_mag": e_mag,
        "E_tot": e_kin + e_therm + e_mag + e_clean,
        "E_clean": e_clean,
        "mean_B": float(np.sum(m * b_abs) / np.sum(m)),
        "divB_err_mean": float(np.mean(err)),
        "divB_err_max": float(np.max(err)),
        "p_x": float(p[0]),
        "p_y": float(p[1]),
        "p_z": float(p[2]),
        "L_x": float(ang[0]),
        "L_y": float(ang[1]),
        "L_z": float(ang[2]),
    }
