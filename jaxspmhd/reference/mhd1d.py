"""One-dimensional ideal MHD on a uniform grid: second-order finite volumes (MUSCL
reconstruction of primitive variables with the minmod limiter, SSP-RK2 in time) with the
HLLD Riemann solver (Miyoshi & Kusano 2005, J. Comp. Phys. 208, 315). numpy only, so it
is independent of the SPH code; used as the reference for MHD shock tubes.

Units: mu0 = 1 (magnetic pressure B^2 / 2), as in the SPH code. Bx is constant.
Primitive state per cell: (rho, vx, vy, vz, p, By, Bz).
"""

from __future__ import annotations

import numpy as np

RHO, VX, VY, VZ, P, BY, BZ = range(7)


def _total_pressure(w, bx):
    return w[P] + 0.5 * (bx**2 + w[BY] ** 2 + w[BZ] ** 2)


def _fast_speed(w, bx, gamma):
    b2 = bx**2 + w[BY] ** 2 + w[BZ] ** 2
    a2 = gamma * w[P] / w[RHO]
    s = a2 + b2 / w[RHO]
    return np.sqrt(0.5 * (s + np.sqrt(np.maximum(s**2 - 4 * a2 * bx**2 / w[RHO], 0.0))))


def primitive_to_conserved(w, bx, gamma):
    """(rho, rho vx, rho vy, rho vz, By, Bz, E)."""
    kinetic = 0.5 * w[RHO] * (w[VX] ** 2 + w[VY] ** 2 + w[VZ] ** 2)
    magnetic = 0.5 * (bx**2 + w[BY] ** 2 + w[BZ] ** 2)
    energy = w[P] / (gamma - 1) + kinetic + magnetic
    return np.stack(
        [w[RHO], w[RHO] * w[VX], w[RHO] * w[VY], w[RHO] * w[VZ], w[BY], w[BZ], energy]
    )


def conserved_to_primitive(u, bx, gamma):
    rho = u[0]
    vx, vy, vz = u[1] / rho, u[2] / rho, u[3] / rho
    by, bz = u[4], u[5]
    p = (gamma - 1) * (
        u[6] - 0.5 * rho * (vx**2 + vy**2 + vz**2) - 0.5 * (bx**2 + by**2 + bz**2)
    )
    return np.stack([rho, vx, vy, vz, p, by, bz])


def _flux(w, u, bx):
    pt = _total_pressure(w, bx)
    vdotb = w[VX] * bx + w[VY] * w[BY] + w[VZ] * w[BZ]
    return np.stack(
        [
            u[1],
            u[1] * w[VX] + pt - bx**2,
            u[2] * w[VX] - bx * w[BY],
            u[3] * w[VX] - bx * w[BZ],
            w[BY] * w[VX] - bx * w[VY],
            w[BZ] * w[VX] - bx * w[VZ],
            (u[6] + pt) * w[VX] - bx * vdotb,
        ]
    )


def hlld_flux(wl, wr, bx, gamma):
    """HLLD flux between primitive states wl, wr (each (7, M))."""
    ul, ur = primitive_to_conserved(wl, bx, gamma), primitive_to_conserved(wr, bx, gamma)
    fl, fr = _flux(wl, ul, bx), _flux(wr, ur, bx)
    cf = np.maximum(_fast_speed(wl, bx, gamma), _fast_speed(wr, bx, gamma))
    sl = np.minimum(wl[VX], wr[VX]) - cf
    sr = np.maximum(wl[VX], wr[VX]) + cf
    ptl, ptr = _total_pressure(wl, bx), _total_pressure(wr, bx)
    dl, dr = (sl - wl[VX]) * wl[RHO], (sr - wr[VX]) * wr[RHO]
    sm = (dr * wr[VX] - dl * wl[VX] - ptr + ptl) / (dr - dl)
    pts = (dr * ptl - dl * ptr + dl * dr * (wr[VX] - wl[VX])) / (dr - dl)

    def star(w, u, s):
        rho_s = w[RHO] * (s - w[VX]) / (s - sm)
        den = w[RHO] * (s - w[VX]) * (s - sm) - bx**2
        degenerate = np.abs(den) < 1e-12 * (w[P] + bx**2 + w[BY] ** 2 + w[BZ] ** 2)
        safe = np.where(degenerate, 1.0, den)
        fac_v = np.where(degenerate, 0.0, (sm - w[VX]) / safe)
        fac_b = np.where(degenerate, 1.0, (w[RHO] * (s - w[VX]) ** 2 - bx**2) / safe)
        vy = w[VY] - bx * w[BY] * fac_v
        vz = w[VZ] - bx * w[BZ] * fac_v
        by, bz = w[BY] * fac_b, w[BZ] * fac_b
        vdotb = w[VX] * bx + w[VY] * w[BY] + w[VZ] * w[BZ]
        vdotb_s = sm * bx + vy * by + vz * bz
        e = (
            (s - w[VX]) * u[6]
            - _total_pressure(w, bx) * w[VX]
            + pts * sm
            + bx * (vdotb - vdotb_s)
        ) / (s - sm)
        return np.stack([rho_s, rho_s * sm, rho_s * vy, rho_s * vz, by, bz, e])

    usl, usr = star(wl, ul, sl), star(wr, ur, sr)
    sql, sqr = np.sqrt(usl[0]), np.sqrt(usr[0])
    ssl, ssr = sm - np.abs(bx) / sql, sm + np.abs(bx) / sqr
    sgn = np.sign(bx)  # 0 where bx = 0 (bx may be an array of face values)
    vyl, vzl, vyr, vzr = usl[2] / usl[0], usl[3] / usl[0], usr[2] / usr[0], usr[3] / usr[0]
    norm = sql + sqr
    vy2 = (sql * vyl + sqr * vyr + (usr[4] - usl[4]) * sgn) / norm
    vz2 = (sql * vzl + sqr * vzr + (usr[5] - usl[5]) * sgn) / norm
    by2 = (sql * usr[4] + sqr * usl[4] + sql * sqr * (vyr - vyl) * sgn) / norm
    bz2 = (sql * usr[5] + sqr * usl[5] + sql * sqr * (vzr - vzl) * sgn) / norm
    vdotb2 = sm * bx + vy2 * by2 + vz2 * bz2

    def double_star(us, sq, side):
        vdotb_s = sm * bx + (us[2] * us[4] + us[3] * us[5]) / us[0]
        e = us[6] + side * sq * (vdotb_s - vdotb2) * sgn
        return np.stack([us[0], us[0] * sm, us[0] * vy2, us[0] * vz2, by2, bz2, e])

    ussl, ussr = double_star(usl, sql, -1.0), double_star(usr, sqr, +1.0)
    fsl = fl + sl * (usl - ul)
    fsr = fr + sr * (usr - ur)
    fssl = fsl + ssl * (ussl - usl)
    fssr = fsr + ssr * (ussr - usr)
    return np.where(
        sl >= 0,
        fl,
        np.where(
            ssl >= 0,
            fsl,
            np.where(sm >= 0, fssl, np.where(ssr >= 0, fssr, np.where(sr >= 0, fsr, fr))),
        ),
    )


def minmod(a, b):
    """Minmod slope of the one-sided differences a, b: the smaller in magnitude where
    they agree in sign, else 0 (the most diffusive TVD limiter)."""
    return np.where(a * b > 0, np.sign(a) * np.minimum(np.abs(a), np.abs(b)), 0.0)


def monotonized_central(a, b):
    """Monotonized-central slope (van Leer 1977, J. Comp. Phys. 23, 276): the central
    difference (a + b) / 2, limited to twice the smaller one-sided difference, and 0
    where a and b differ in sign (the least diffusive of the common TVD limiters)."""
    limit = 2.0 * np.minimum(np.abs(a), np.abs(b))
    return np.where(a * b > 0, np.sign(a) * np.minimum(0.5 * np.abs(a + b), limit), 0.0)


LIMITERS = {"minmod": minmod, "mc": monotonized_central}


def _rate(u, bx, gamma, dx):
    """-dF/dx with outflow (zero-gradient) boundaries, two ghost cells each side."""
    w = conserved_to_primitive(u, bx, gamma)
    w = np.concatenate([w[:, :1], w[:, :1], w, w[:, -1:], w[:, -1:]], axis=1)
    slope = minmod(w[:, 1:-1] - w[:, :-2], w[:, 2:] - w[:, 1:-1])
    centre = w[:, 1:-1]
    left_face = centre + 0.5 * slope  # right edge of each cell
    right_face = centre - 0.5 * slope  # left edge of each cell
    flux = hlld_flux(left_face[:, :-1], right_face[:, 1:], bx, gamma)
    return -(flux[:, 1:] - flux[:, :-1]) / dx


def solve_shock_tube(
    left, right, bx, gamma, t_end, *, n_cells=4000, x_range=(-1.0, 1.0), x0=0.0, cfl=0.4
):
    """Evolve the Riemann problem (primitive left/right states, 7 values each: rho, vx,
    vy, vz, p, By, Bz) to t_end. Returns cell centres and the primitive state (7, n)."""
    x = x_range[0] + (np.arange(n_cells) + 0.5) * (x_range[1] - x_range[0]) / n_cells
    dx = x[1] - x[0]
    w = np.where(
        x[None, :] < x0, np.asarray(left, float)[:, None], np.asarray(right, float)[:, None]
    )
    u = primitive_to_conserved(w, bx, gamma)
    t = 0.0
    while t < t_end:
        w = conserved_to_primitive(u, bx, gamma)
        speed = np.max(np.abs(w[VX]) + _fast_speed(w, bx, gamma))
        dt = min(cfl * dx / speed, t_end - t)
        u1 = u + dt * _rate(u, bx, gamma, dx)
        u = 0.5 * (u + u1 + dt * _rate(u1, bx, gamma, dx))
        t += dt
    return x, conserved_to_primitive(u, bx, gamma)


BRIO_WU_LEFT = (1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0)
BRIO_WU_RIGHT = (0.125, 0.0, 0.0, 0.0, 0.1, -1.0, 0.0)
BRIO_WU_BX = 0.75
BRIO_WU_GAMMA = 2.0


def brio_wu(t_end=0.1, n_cells=4000):
    """Brio & Wu (1988) shock tube (gamma = 2, Bx = 0.75), interface at x = 0."""
    return solve_shock_tube(
        BRIO_WU_LEFT, BRIO_WU_RIGHT, BRIO_WU_BX, BRIO_WU_GAMMA, t_end, n_cells=n_cells
    )
