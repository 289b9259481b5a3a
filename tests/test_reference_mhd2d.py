"""The 2D finite-volume reference against the 1D one and an exact solution: a Brio-Wu
tube along x and along y of the 2D grid equals the 1D solver's at the same spacing, a
circularly polarised Alfven wave (an exact nonlinear solution) comes back after one
period at second order, and the Orszag-Tang vortex conserves energy."""

import numpy as np
import pytest

from jaxspmhd.reference import mhd1d, mhd2d

N, T_END = 200, 0.08  # cells on (0, 1); the waves from x = 0.5 stay inside by T_END


def tube(axis):
    """The 2D state of a periodic double tube on (-1, 1): Brio-Wu's left state on
    -0.5 <= s < 0.5 along ``axis`` (1: x, 0: y), its right state elsewhere."""
    n = 2 * N
    s = -1.0 + (np.arange(n) + 0.5) / N
    inside = (s >= -0.5) & (s < 0.5)
    left, right = np.asarray(mhd1d.BRIO_WU_LEFT), np.asarray(mhd1d.BRIO_WU_RIGHT)
    w1 = np.where(inside[None, :], left[:, None], right[:, None])  # (7, n)
    w = np.zeros((8, 4, n)) if axis == 1 else np.zeros((8, n, 4))
    # 1D rows (rho, v_n, v_t1, v_t2, p, B_t1, B_t2) into the 2D rows of this normal.
    rows, normal = mhd2d._NORMAL[axis]
    for row, values in zip(rows, w1, strict=True):
        w[row] = values[None, :] if axis == 1 else values[:, None]
    w[normal] = mhd1d.BRIO_WU_BX
    return w, s, rows


@pytest.mark.parametrize("axis", [1, 0], ids=["x", "y"])
def test_brio_wu_along_each_axis_equals_the_1d_solver(axis):
    w, s, rows = tube(axis)
    grid = mhd2d.solve(
        w, mhd1d.BRIO_WU_GAMMA, T_END, dx=1.0 / N, cfl=0.4, limiter="minmod"
    )[-1]
    line = grid.w[:, 0, :] if axis == 1 else grid.w[:, :, 0]
    x1, w1 = mhd1d.solve_shock_tube(
        mhd1d.BRIO_WU_LEFT,
        mhd1d.BRIO_WU_RIGHT,
        mhd1d.BRIO_WU_BX,
        mhd1d.BRIO_WU_GAMMA,
        T_END,
        n_cells=N,
        x_range=(0.0, 1.0),
        x0=0.5,
    )
    half = s > 0.0
    np.testing.assert_allclose(s[half], x1)
    for k, row in enumerate(rows):
        error = np.mean(np.abs(line[row][half] - w1[k]))
        scale = np.mean(np.abs(w1[k])) + 1e-3
        print(f"axis {axis} row {row}: L1 {error:.2e} (scale {scale:.2e})")
        # The same reconstruction, limiter and Riemann solver; they differ in the
        # timestep (the 2D bound on the signal speed is larger), at the truncation
        # level: measured at most 3e-4 of the scale.
        assert error < 1e-3 * scale


def alfven_wave(n, amplitude=0.1):
    """A circularly polarised Alfven wave along x on n x 4 cells (rho = 1, p = 0.1,
    B_x = 1): v_perp = amplitude (sin, cos)(2 pi x) and B_perp = -v_perp, which travels
    in +x at v_A = 1 unchanged (|B_perp| is uniform, so the total pressure is), one
    wavelength per period."""
    x = (np.arange(n) + 0.5) / n
    w = np.zeros((8, 4, n))
    w[mhd2d.RHO], w[mhd2d.P], w[mhd2d.BX] = 1.0, 0.1, 1.0
    w[mhd2d.VY] = amplitude * np.sin(2 * np.pi * x)
    w[mhd2d.VZ] = amplitude * np.cos(2 * np.pi * x)
    w[mhd2d.BY], w[mhd2d.BZ] = -w[mhd2d.VY], -w[mhd2d.VZ]
    return w


def alfven_error(n, limiter):
    """Mean |B_y - B_y(t = 0)| after one period (t = 1)."""
    w0 = alfven_wave(n)
    grid = mhd2d.solve(w0, 5.0 / 3.0, 1.0, dx=1.0 / n, limiter=limiter)[-1]
    return float(np.mean(np.abs(grid.w[mhd2d.BY] - w0[mhd2d.BY])))


def test_alfven_wave_returns_after_one_period_at_second_order():
    errors = {lim: [alfven_error(n, lim) for n in (32, 64)] for lim in ("minmod", "mc")}
    for lim, (coarse, fine) in errors.items():
        order = np.log2(coarse / fine)
        print(f"{lim}: L1(B_y) {coarse:.3e} (32), {fine:.3e} (64), order {order:.2f}")
        # Measured 1.59 (minmod) and 1.75 (mc): second order, the limiters clipping
        # the extrema of the wave.
        assert order > 1.5
    # The monotonized-central slope, the Orszag-Tang default, diffuses less: measured
    # 0.31 of minmod's error at 64 cells.
    assert errors["mc"][1] < 0.4 * errors["minmod"][1]


def test_unknown_limiter_is_refused():
    with pytest.raises(ValueError, match="limiter must be one of"):
        mhd2d.solve(alfven_wave(8), 5.0 / 3.0, 0.1, dx=1.0 / 8, limiter="superbee")


def test_orszag_tang_conserves_total_energy():
    grid = mhd2d.orszag_tang(32, 0.2)
    w0, dx = mhd2d.orszag_tang_initial(32)
    gamma = mhd2d.ORSZAG_TANG_GAMMA
    start = mhd2d.Grid2D(0.0, w0, np.zeros(w0.shape[1:]), dx).energies(gamma)
    end = grid[-1].energies(gamma)
    total = [sum(e.values()) for e in (start, end)]
    print(f"total energy change {total[1] / total[0] - 1.0:.2e}")
    # Conservative fluxes on a periodic grid: round-off (measured 0).
    assert abs(total[1] / total[0] - 1.0) < 1e-12
    assert end["E_kin"] < start["E_kin"]  # the vortex converts flow into heat and field
