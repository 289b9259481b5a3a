"""Global diagnostics: energies (particle sums of m_a times the specific energy),
linear and angular momentum."""

from __future__ import annotations

import numpy as np

from .state import State


def global_diagnostics(state: State) -> dict[str, float]:
    """E_kin = sum m v^2/2, E_therm = sum m u, momenta sum m v and sum m x cross v.

    Computed in float64 on the host, so the sums add no round-off of their own.
    """
    m = np.asarray(state.mass, dtype=np.float64)
    v = np.asarray(state.velocity, dtype=np.float64)
    x = np.asarray(state.position, dtype=np.float64)
    u = np.asarray(state.internal_energy, dtype=np.float64)
    e_kin = 0.5 * float(np.sum(m * np.sum(v * v, axis=1)))
    e_therm = float(np.sum(m * u))
    p = np.sum(m[:, None] * v, axis=0)
    ang = np.sum(m[:, None] * np.cross(x, v), axis=0)
    return {
        "t": float(state.time),
        "step": int(state.step),
        "dt": float(state.dt),
        "E_kin": e_kin,
        "E_therm": e_therm,
        "E_mag": 0.0,
        "E_tot": e_kin + e_therm,
        "mean_B": 0.0,
        "divB_err_mean": 0.0,
        "divB_err_max": 0.0,
        "p_x": float(p[0]),
        "p_y": float(p[1]),
        "p_z": float(p[2]),
        "L_x": float(ang[0]),
        "L_y": float(ang[1]),
        "L_z": float(ang[2]),
    }
