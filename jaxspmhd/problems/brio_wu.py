"""Brio & Wu (1988) MHD shock tube in 3D (paper Sect. 3.3): gamma = 2,
(rho, P, B_y) = (1, 1, 1) for x < 0 and (0.125, 0.1, -1) for x > 0, B_x = 0.75,
t_end = 0.1; the particle layout of the Sod tube (periodic in all axes, a mirrored
interface at x = +-1 whose waves stay outside -0.5 <= x <= 0.5 by t = 0.1).

The field is given by a vector potential, A_z = |x| (periodic over [-1, 1)) and
A_y = -0.75 z (the non-periodic part, A = A_periodic + G x with G_yz = -0.75), so
B = curl A = (0.75, -sign(x), 0); the direct-induction scheme starts from that B.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from jaxspmhd.problems import profiles
from jaxspmhd.problems.base import Problem, Setup, make_setup, t_end_option
from jaxspmhd.problems.sod import ShockTubeOptions, shock_tube_state, tube_resolution
from jaxspmhd.reference import mhd1d

LEFT = mhd1d.BRIO_WU_LEFT
RIGHT = mhd1d.BRIO_WU_RIGHT
BX = mhd1d.BRIO_WU_BX


@dataclass(frozen=True)
class BrioWuOptions(ShockTubeOptions):
    """Options of the Brio-Wu shock tube (the Sod tube's lattice): n = 192 by default,
    where the vector potential's 200-bin L1 of the density is 0.0103
    (docs/validation.md)."""

    n: int = tube_resolution(192)
    t_end: float = t_end_option(0.1)


SHARED_DEFAULTS = {
    "gamma": 2.0,
    "alpha": 1.0,
    "alpha_u": 1.0,
    # The cubic spline at h_fact 1.2 (about 58 neighbours) has a lower L1 in every
    # field than Wendland C4 at 1.6 (about 137) at n = 96 and 192, at under half the
    # cost (docs/validation.md).
    "kernel": "cubic",
    "h_fact": 1.2,
    "scheme": "vector-potential",
    # The vector potential without the gauge cleaning of Eq. 6, as in the disk and the
    # galaxy: A = (0, -0.75 z, A_z(x)) in a flow with v_z = 0 keeps div A = 0, so the
    # cleaning acts only on the SPH estimate of div A. With it, the contact's lattice
    # plane leaves the plane at n = 384 (|v_z| 0.89 at t = 0.1) and every L1 is higher;
    # at n = 48 and 192 the two agree to four digits (docs/validation.md).
    "gauge_cleaning": False,
    # Explicit diffusion eta lap A (paper Eq. 11-12), the paper's cure for Orszag-Tang's
    # late instabilities, in both schemes (the same equations): without it the vector
    # potential's contact goes unstable out of the plane at n = 768 (|v_z| 5.8 at
    # t = 0.075), with or without the gauge cleaning; with it the run keeps |v_z| < 0.09
    # there, and at n = 192 no L1 is more than 1% (vector potential) or 2% (direct
    # induction) above the ideal run's (docs/validation.md).
    "eta": 1e-4,
}
FIELDS = ("rho", "vx", "vy", "By", "p")


def vector_potential(x):
    a = np.zeros_like(x)
    a[:, 1] = -BX * x[:, 2]
    a[:, 2] = np.abs(x[:, 0])
    return a


def magnetic_field(x):
    b = np.zeros_like(x)
    b[:, 0] = BX
    b[:, 1] = -np.sign(x[:, 0])
    return b


def build(options) -> Setup:
    state, config = shock_tube_state(options, LEFT[0], RIGHT[0], LEFT[4], RIGHT[4])
    gradient = ((0.0, 0.0, 0.0), (0.0, 0.0, -BX), (0.0, 0.0, 0.0))
    return make_setup(
        state,
        config,
        options,
        vector_potential=vector_potential,
        magnetic_field=magnetic_field,
        linear_gradient=gradient,
    )


@functools.lru_cache(maxsize=8)
def reference_profiles(t, n_cells=2000):
    """Cell centres and (rho, vx, vy, By, p) of the 1D HLLD grid solution (cached: each
    error measure and figure of a run at time t asks for the same solve; read only)."""
    x, w = mhd1d.solve_shock_tube(LEFT, RIGHT, BX, mhd1d.BRIO_WU_GAMMA, t, n_cells=n_cells)
    return x, {"rho": w[0], "vx": w[1], "vy": w[2], "By": w[5], "p": w[4]}


def sph_profiles(snap_or_state, pressure):
    get = (
        (lambda k: np.asarray(snap_or_state[k]))
        if isinstance(snap_or_state, dict)
        else (lambda k: np.asarray(getattr(snap_or_state, k)))
    )
    x = get("position")[:, 0]
    v = get("velocity")
    b = get("magnetic_field")
    return x, {
        "rho": get("density"),
        "vx": v[:, 0],
        "vy": v[:, 1],
        "By": b[:, 1],
        "p": np.asarray(pressure),
    }


def l1_errors(x, values, t, lo=-0.5, hi=0.5, *, binned: bool = False):
    """L1 error of each field on lo <= x <= hi against the HLLD solution: the mean over
    particles, or with ``binned`` over 200 equal bins
    (:mod:`jaxspmhd.problems.profiles`)."""
    xr, ref = reference_profiles(t)
    measure = profiles.binned_l1 if binned else profiles.particle_l1
    return {
        k: measure(x, values[k], lambda xs, k=k: np.interp(xs, xr, ref[k]), lo, hi)
        for k in FIELDS
    }


PROBLEM = Problem(
    "brio-wu",
    "3D Brio-Wu MHD shock tube, gamma = 2, t_end = 0.1",
    BrioWuOptions,
    build,
    SHARED_DEFAULTS,
)
