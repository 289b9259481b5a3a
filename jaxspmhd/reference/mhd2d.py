"""Two-dimensional ideal MHD on a periodic uniform grid: second-order finite volumes
(MUSCL reconstruction of primitive variables with the monotonized-central limiter by
default, or minmod; SSP-RK2 in time),
the HLLD Riemann solver of :mod:`jaxspmhd.reference.mhd1d` at every face, and
hyperbolic divergence cleaning (GLM, Dedner et al. 2002, J. Comp. Phys. 175, 645: the
face's normal field and cleaning scalar from the GLM Riemann problem, Eqs. 41-42 of
Mignone & Tzeferacos 2010, J. Comp. Phys. 229, 2117; psi damped by
exp(-alpha c_h dt / dx) each step). numpy only, independent of the SPH code; the
reference for the Orszag-Tang vortex.

Units mu0 = 1. State per cell (rho, vx, vy, vz, p, Bx, By, Bz) and psi, arrays
(ny, nx) with x along the last axis.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from jaxspmhd.reference.mhd1d import LIMITERS, hlld_flux

RHO, VX, VY, VZ, P, BX, BY, BZ = range(8)
# The monotonized-central slope: at a given grid it has 0.31 of minmod's error on an
# exact Alfven wave, and on Orszag-Tang it reaches at 128^2 the magnetic energy minmod
# reaches at 256^2 (docs/validation.md).
DEFAULT_LIMITER = "mc"
# The 1D solver's order (rho, v_n, v_t1, v_t2, p, B_t1, B_t2) for a face normal to x
# and to y (a cyclic permutation, so the tangential pair stays right-handed).
_NORMAL = {
    1: ((RHO, VX, VY, VZ, P, BY, BZ), BX),
    0: ((RHO, VY, VZ, VX, P, BZ, BX), BY),
}


class Grid2D(NamedTuple):
    """A solution at time ``t``: primitive state (8, ny, nx), psi (ny, nx), spacing."""

    t: float
    w: np.ndarray
    psi: np.ndarray
    dx: float

    def energies(self, gamma: float) -> dict[str, float]:
        """Kinetic, thermal and magnetic energy per unit area (sums times dx^2)."""
        w, area = self.w, self.dx**2
        return {
            "E_kin": float(0.5 * np.sum(w[RHO] * (w[VX] ** 2 + w[VY] ** 2 + w[VZ] ** 2)))
            * area,
            "E_therm": float(np.sum(w[P]) / (gamma - 1.0)) * area,
            "E_mag": float(0.5 * np.sum(w[BX] ** 2 + w[BY] ** 2 + w[BZ] ** 2)) * area,
        }


def to_conserved(w, gamma):
    """(rho, rho v, B, E) from the primitive state."""
    kinetic = 0.5 * w[RHO] * (w[VX] ** 2 + w[VY] ** 2 + w[VZ] ** 2)
    magnetic = 0.5 * (w[BX] ** 2 + w[BY] ** 2 + w[BZ] ** 2)
    energy = w[P] / (gamma - 1.0) + kinetic + magnetic
    return np.stack(
        [
            w[RHO],
            w[RHO] * w[VX],
            w[RHO] * w[VY],
            w[RHO] * w[VZ],
            w[BX],
            w[BY],
            w[BZ],
            energy,
        ]
    )


def to_primitive(u, gamma):
    rho = u[0]
    v = u[1:4] / rho
    b = u[4:7]
    p = (gamma - 1.0) * (
        u[7] - 0.5 * rho * np.sum(v * v, axis=0) - 0.5 * np.sum(b * b, axis=0)
    )
    return np.stack([rho, v[0], v[1], v[2], p, b[0], b[1], b[2]])


def fast_speed(w, gamma):
    """sqrt(c^2 + |B|^2 / rho) per cell: the fast speed across the field, which bounds
    it in every direction."""
    return np.sqrt((gamma * w[P] + w[BX] ** 2 + w[BY] ** 2 + w[BZ] ** 2) / w[RHO])


def _faces(q, axis, limiter):
    """MUSCL states either side of the faces i + 1/2 along ``axis`` (periodic)."""
    ahead, behind = np.roll(q, -1, axis=axis), np.roll(q, 1, axis=axis)
    slope = LIMITERS[limiter](q - behind, ahead - q)
    left = q + 0.5 * slope
    right = np.roll(q - 0.5 * slope, -1, axis=axis)
    return left, right


def _face_flux(w, psi, axis, gamma, c_h, limiter):
    """Fluxes (9 rows: the 8 conserved variables and psi) through the faces i + 1/2
    along ``axis`` (1: x, 0: y of the (ny, nx) arrays)."""
    order, normal = _NORMAL[axis]
    wl, wr = _faces(w, axis + 1, limiter)
    pl, pr = _faces(psi, axis, limiter)
    bl, br = wl[normal], wr[normal]
    bn = 0.5 * (bl + br) - 0.5 * (pr - pl) / c_h
    psi_n = 0.5 * (pl + pr) - 0.5 * c_h * (br - bl)
    shape = bn.shape
    flat = lambda a: a.reshape(a.shape[0], -1)  # noqa: E731
    f7 = hlld_flux(flat(wl[list(order)]), flat(wr[list(order)]), bn.ravel(), gamma)
    f7 = f7.reshape(7, *shape)
    flux = np.zeros((9, *shape))
    # f7: mass, momentum (n, t1, t2), B_t1, B_t2, energy.
    flux[0] = f7[0]
    flux[order[1]] = f7[1]  # v rows of the primitive state = momentum rows
    flux[order[2]] = f7[2]
    flux[order[3]] = f7[3]
    flux[_conserved_row(order[5])] = f7[4]
    flux[_conserved_row(order[6])] = f7[5]
    flux[_conserved_row(normal)] = psi_n
    flux[7] = f7[6]
    flux[8] = c_h**2 * bn
    return flux


def _conserved_row(primitive_row: int) -> int:
    """The conserved row of a field component (Bx, By, Bz: rows 4, 5, 6)."""
    return primitive_row - 1


def _rate(u, psi, gamma, dx, c_h, limiter):
    w = to_primitive(u, gamma)
    rate = np.zeros((9, *psi.shape))
    for axis in (1, 0):
        flux = _face_flux(w, psi, axis, gamma, c_h, limiter)
        rate -= (flux - np.roll(flux, 1, axis=axis + 1)) / dx
    return rate[:8], rate[8]


def solve(w0, gamma, t_end, *, dx, cfl=0.3, damping=0.4, times=(), limiter=DEFAULT_LIMITER):
    """Evolve the periodic state ``w0`` (8, ny, nx) to ``t_end``; returns the
    :class:`Grid2D` at each of ``times`` (<= t_end) and at t_end. ``limiter``: the
    slope limiter of the reconstruction, a key of
    :data:`~jaxspmhd.reference.mhd1d.LIMITERS`."""
    if limiter not in LIMITERS:
        raise ValueError(f"limiter must be one of {sorted(LIMITERS)}, got {limiter!r}")
    u = to_conserved(np.asarray(w0, dtype=np.float64), gamma)
    psi = np.zeros(u.shape[1:])
    t, out, pending = 0.0, [], sorted(float(s) for s in times if s < t_end)
    while t < t_end:
        w = to_primitive(u, gamma)
        speed = float(np.max(np.sqrt(w[VX] ** 2 + w[VY] ** 2) + fast_speed(w, gamma)))
        stop = pending[0] if pending else t_end
        dt = min(cfl * dx / speed, stop - t)
        c_h = speed  # the largest signal speed: c_h dt / dx <= cfl
        du, dpsi = _rate(u, psi, gamma, dx, c_h, limiter)
        u1, psi1 = u + dt * du, psi + dt * dpsi
        du1, dpsi1 = _rate(u1, psi1, gamma, dx, c_h, limiter)
        u = 0.5 * (u + u1 + dt * du1)
        psi = 0.5 * (psi + psi1 + dt * dpsi1) * np.exp(-damping * c_h * dt / dx)
        t += dt
        if pending and t >= pending[0] - 1e-12:
            out.append(Grid2D(t, to_primitive(u, gamma), psi.copy(), dx))
            pending.pop(0)
    out.append(Grid2D(t, to_primitive(u, gamma), psi, dx))
    return out


ORSZAG_TANG_GAMMA = 5.0 / 3.0


def orszag_tang_initial(n: int) -> tuple[np.ndarray, float]:
    """The Orszag-Tang vortex on n x n cells of the unit square: rho = 25/(36 pi),
    p = 5/(12 pi), v = (-sin 2 pi y, sin 2 pi x, 0), B = curl A_z with
    A_z = (0.5 cos 2 pi y + 0.25 cos 4 pi x) / (pi sqrt(4 pi)), i.e.
    B = (-sin 2 pi y, sin 4 pi x, 0) / sqrt(4 pi) (cell-centre values)."""
    dx = 1.0 / n
    c = (np.arange(n) + 0.5) * dx
    x, y = np.meshgrid(c, c)  # (ny, nx), x along the last axis
    w = np.zeros((8, n, n))
    w[RHO] = 25.0 / (36.0 * np.pi)
    w[P] = 5.0 / (12.0 * np.pi)
    w[VX] = -np.sin(2 * np.pi * y)
    w[VY] = np.sin(2 * np.pi * x)
    b0 = 1.0 / np.sqrt(4.0 * np.pi)
    w[BX] = -b0 * np.sin(2 * np.pi * y)
    w[BY] = b0 * np.sin(4 * np.pi * x)
    return w, dx


def orszag_tang(n: int = 256, t_end: float = 1.0, times=(), limiter: str = DEFAULT_LIMITER):
    """The Orszag-Tang vortex at ``times`` and ``t_end`` on n^2 cells."""
    w, dx = orszag_tang_initial(n)
    return solve(w, ORSZAG_TANG_GAMMA, t_end, dx=dx, times=times, limiter=limiter)
