"""Kinematic dynamo of the Roberts flow: a Fourier–Galerkin eigenvalue solution of the
induction equation, independent of the SPH code (numpy only).

The flow (paper Eq. 13; Roberts 1972, Phil. Trans. R. Soc. A 271, 411) is

    V = U0 [-sin(ky) cos(kx), sin(kx) cos(ky), cos(kx) cos(ky) / sqrt(2)],

steady and independent of z, with k = 2 pi / L. The kinematic induction equation
dB/dt = curl(V x B) + eta lap B is linear with coefficients independent of z and periodic
in x and y, so its solutions separate into B = exp(i k_z z + s t) sum_{p,q} b_pq
exp(i k (p x + q y)) (a periodic box of side L allows k_z = 2 pi m / L and integer p, q;
the box-periodic, zero-Bloch-wavenumber family is the one a periodic simulation holds).
Truncating to |p|, |q| <= M gives a linear system db/dt = L b; the largest real part
of L's eigenvalues is the field's growth rate sigma (the magnetic energy grows at
2 sigma), found by evolving b with exp(L t) until one mode dominates.

The flow's modes sit at (p, q) = (+-1, +-1), so it couples (p, q) only to
(p +- 1, q +- 1): the problem splits into two classes that never mix, *even*
(p + q even) and *odd* (p + q odd). div B obeys d(div B)/dt = eta lap div B, so
non-solenoidal eigenvectors decay and never set the growth rate.

The flow is also invariant under the half-turn about the z-axis, (x, y) -> (-x, -y)
with (V_x, V_y) -> (-V_x, -V_y) (:func:`half_turn`), which commutes with L and splits
each class again into half-turn-even and half-turn-odd fields. Every growing mode of the
unit box is half-turn odd (E_B rates at M = 28: k_z = 2 pi 14.2 / 12.1, 4 pi 19.4,
6 pi 52.9 in the odd part, against -3.2 / -6.3, +1.4 and -28.4 in the even part;
docs/validation.md). The paper's seed, B = (2 sin(2ky) sin(2kz), 0, 0), is half-turn
even, so in exact arithmetic it never excites the dynamo: its energy rises 4.4-fold by
t = 0.05 and then grows at about 1.5 (:func:`seeded_energy`). A cubic lattice centred
on the cells is invariant under the same half-turn, so an SPH run on it cannot couple
the two parts either.

With V_z = 0 (``planar``) the field cannot grow: the anti-dynamo theorem for planar
flows (Zeldovich 1957) — every eigenvalue has a negative real part.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy import sparse
from scipy.sparse import linalg as sparse_linalg

CLASSES = ("even", "odd")


def flow(position, u0: float, k: float = 2.0 * np.pi, planar: bool = False):
    """The Roberts-flow velocity at ``position`` (N, 3), shape (N, 3)."""
    x, y = position[..., 0], position[..., 1]
    vz = 0.0 if planar else np.cos(k * x) * np.cos(k * y) / np.sqrt(2.0)
    return u0 * np.stack(
        [-np.sin(k * y) * np.cos(k * x), np.sin(k * x) * np.cos(k * y), vz + 0.0 * x],
        axis=-1,
    )


def _cross_matrix(v):
    """[v]_x with [v]_x b = v x b (complex 3-vector v)."""
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]], dtype=complex)


def _flow_modes(u0: float, planar: bool):
    """Fourier coefficients of V at (dp, dq) in {-1, 1}^2:
    sin(k y) cos(k x) -> sign(dq) / (4i), sin(k x) cos(k y) -> sign(dp) / (4i),
    cos(k x) cos(k y) -> 1/4."""
    modes = {}
    for dp in (-1, 1):
        for dq in (-1, 1):
            vx = -u0 * dq / 4j
            vy = u0 * dp / 4j
            vz = 0.0 if planar else u0 / (4.0 * np.sqrt(2.0))
            modes[(dp, dq)] = np.array([vx, vy, vz], dtype=complex)
    return modes


def induction_matrix(
    kz: float,
    eta: float,
    u0: float,
    *,
    truncation: int,
    k: float = 2.0 * np.pi,
    planar: bool = False,
    symmetry: str = "even",
) -> tuple[np.ndarray, np.ndarray]:
    """The Galerkin matrix (sparse CSR) of dB/dt = curl(V x B) + eta lap B for
    B ~ exp(i kz z) on the modes |p|, |q| <= ``truncation`` of one symmetry class;
    returns (matrix, modes), modes (n, 2) integer (p, q), the unknowns ordered (mode,
    component).

    In Fourier space (V x B)_P = sum_d V_d x b_{P-d} and curl E = i K x E with
    K_P = (k p, k q, kz), so the block coupling mode Q to P = Q + d is [i K_P]_x [V_d]_x,
    and the diagonal adds -eta |K_P|^2.
    """
    if symmetry not in CLASSES:
        raise ValueError(f"symmetry must be one of {CLASSES}, got {symmetry!r}")
    m = truncation
    grid = [(p, q) for p in range(-m, m + 1) for q in range(-m, m + 1)]
    parity = 0 if symmetry == "even" else 1
    modes = np.array([pq for pq in grid if (pq[0] + pq[1]) % 2 == parity])
    index = {tuple(pq): i for i, pq in enumerate(modes)}
    n = len(modes)
    flow_modes = {d: _cross_matrix(v) for d, v in _flow_modes(u0, planar).items()}
    rows, cols, values = [], [], []
    block_r, block_c = np.meshgrid(np.arange(3), np.arange(3), indexing="ij")

    def add(i, j, block):
        rows.append(3 * i + block_r.ravel())
        cols.append(3 * j + block_c.ravel())
        values.append(block.ravel())

    for i, (p, q) in enumerate(modes):
        wave = np.array([k * p, k * q, kz])
        curl = _cross_matrix(1j * wave)
        add(i, i, -eta * (wave @ wave) * np.eye(3, dtype=complex))
        for (dp, dq), v_cross in flow_modes.items():
            j = index.get((p - dp, q - dq))
            if j is not None:
                add(i, j, curl @ v_cross)
    matrix = sparse.csr_matrix(
        (np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))),
        shape=(3 * n, 3 * n),
    )
    return matrix, modes


class GrowthRate(NamedTuple):
    """The fastest-growing mode of one (k_z, symmetry class)."""

    kz: float
    symmetry: str
    sigma: float  # growth rate of the field (energy: 2 sigma)
    change: float  # |sigma - sigma over the first half of the fit window|: convergence
    mode: np.ndarray  # (n, 3) complex b_pq of the grown field, unit norm
    modes: np.ndarray  # (n, 2) integer (p, q)


def growth_rate(
    kz: float,
    eta: float,
    u0: float,
    *,
    truncation: int = 24,
    k: float = 2.0 * np.pi,
    planar: bool = False,
    symmetry: str = "even",
    interval: float = 0.05,
    intervals: int = 40,
    seed: int = 0,
    parity: int | None = None,
) -> GrowthRate:
    """Growth rate of the fastest mode of one k_z and symmetry class.

    The field is evolved exactly in the truncated space, b(t + tau) = exp(L tau) b(t)
    (``scipy.sparse.linalg.expm_multiply``), from a random start, for ``intervals``
    intervals ``tau`` (normalised after each): the fastest-growing mode takes over
    whatever its frequency, which Arnoldi iterations for the rightmost eigenvalue of
    this strongly non-normal operator do not find reliably. sigma is the least-squares
    slope of log |b| over the second half of the run; ``change`` compares it with the
    slope over the first half of that window (small once one mode dominates).
    ``parity`` +1 or -1 keeps the field in the half-turn-even or -odd part
    (:func:`half_turn`; projected after every interval, so round-off cannot bring the
    other part back); None lets the whole class compete.
    """
    matrix, modes = induction_matrix(
        kz, eta, u0, truncation=truncation, k=k, planar=planar, symmetry=symmetry
    )
    if parity not in (None, 1, -1):
        raise ValueError(f"parity must be None, 1 or -1, got {parity!r}")

    def project(b):
        if parity is None:
            return b
        return 0.5 * (b + parity * half_turn(b.reshape(-1, 3), modes).ravel())

    rng = np.random.default_rng(seed)
    b = rng.normal(size=matrix.shape[0]) + 1j * rng.normal(size=matrix.shape[0])
    b = project(b)
    b /= np.linalg.norm(b)
    log_norm = [0.0]
    for _ in range(intervals):
        b = project(sparse_linalg.expm_multiply(matrix * interval, b))
        norm = np.linalg.norm(b)
        log_norm.append(log_norm[-1] + np.log(norm))
        b /= norm
    times = interval * np.arange(intervals + 1)
    half = intervals // 2
    sigma = float(np.polyfit(times[half:], log_norm[half:], 1)[0])
    quarter = half + (intervals - half) // 2
    early = float(np.polyfit(times[half : quarter + 1], log_norm[half : quarter + 1], 1)[0])
    return GrowthRate(
        float(kz), symmetry, sigma, abs(sigma - early), b.reshape(-1, 3), modes
    )


def box_growth_rates(
    eta: float,
    u0: float,
    *,
    max_m: int = 4,
    box: float = 1.0,
    truncation: int = 24,
    planar: bool = False,
) -> list[GrowthRate]:
    """Growth rates of every k_z = 2 pi m / box (m = 0 .. ``max_m``) and class that a
    periodic box of side ``box`` allows (k = 2 pi / box), fastest first."""
    k = 2.0 * np.pi / box
    rates = [
        growth_rate(
            2.0 * np.pi * m / box,
            eta,
            u0,
            truncation=truncation,
            k=k,
            planar=planar,
            symmetry=symmetry,
        )
        for m in range(max_m + 1)
        for symmetry in CLASSES
    ]
    return sorted(rates, key=lambda r: -r.sigma)


def half_turn(b: np.ndarray, modes: np.ndarray) -> np.ndarray:
    """The flow's half-turn symmetry on Fourier coefficients b (n, 3) of ``modes``:
    B'(x, y) = (-B_x, -B_y, B_z)(-x, -y), i.e. b'_pq = diag(-1, -1, 1) b_(-p,-q)."""
    index = {tuple(pq): i for i, pq in enumerate(np.asarray(modes).tolist())}
    mirror = np.array([index[(-p, -q)] for p, q in np.asarray(modes).tolist()])
    return b[mirror] * np.array([-1.0, -1.0, 1.0])


SEEDS = {
    # name: (m of k_z = 2 pi m, (p, q) -> complex B coefficient at +k_z)
    # B = 2 sin(2ky) sin(2kz) x: sin(2kz) -> 1/(2i) at +k_z, sin(2ky) -> +-1/(2i).
    "sine": (2, {(0, 2): np.array([-0.5, 0, 0]), (0, -2): np.array([0.5, 0, 0])}),
    # B = 2 cos(2ky) sin(3kz) x: cos(2ky) -> 1/2 at q = +-2, sin(3kz) -> 1/(2i).
    "dynamo": (3, {(0, 2): np.array([-0.5j, 0, 0]), (0, -2): np.array([-0.5j, 0, 0])}),
}


def seed_coefficients(seed: str, modes: np.ndarray) -> np.ndarray:
    """The (n, 3) complex coefficients at +k_z of the seed ``seed`` (a key of
    :data:`SEEDS`) on ``modes`` (n, 2), zero outside its own (p, q)."""
    coefficients = SEEDS[seed][1]
    return np.array(
        [coefficients.get(tuple(pq), np.zeros(3)) for pq in np.asarray(modes).tolist()],
        dtype=complex,
    )


def seeded_energy(
    seed: str,
    times,
    eta: float,
    u0: float,
    *,
    truncation: int = 36,
    k: float = 2.0 * np.pi,
    planar: bool = False,
) -> np.ndarray:
    """E_B(t) / E_B(0) of the exact (truncated) evolution of one of the problem's seed
    fields (``roberts-flow`` option ``seed``: "sine" or "dynamo") at ``times``
    (increasing, >= 0): b(t) = exp(L t) b(0) on the seed's k_z and class; the seed's
    -k_z half is the complex conjugate and has the same energy. At the default
    truncation E_B(0.1) is converged to 0.2% (M = 36 against 44, docs/validation.md)."""
    if seed not in SEEDS:
        raise ValueError(f"seed must be one of {sorted(SEEDS)}, got {seed!r}")
    matrix, modes = induction_matrix(
        SEEDS[seed][0] * k,
        eta,
        u0,
        truncation=truncation,
        k=k,
        planar=planar,
        symmetry="even",
    )
    b = seed_coefficients(seed, modes).ravel()
    e0 = np.vdot(b, b).real
    out, now = [], 0.0
    for t in np.asarray(times, dtype=np.float64):
        if t < now:
            raise ValueError("seeded_energy: times must be increasing")
        if t > now:
            b = sparse_linalg.expm_multiply(matrix * (t - now), b)
            now = float(t)
        out.append(np.vdot(b, b).real / e0)
    return np.array(out)


def grid_energy(
    seed: str,
    n: int,
    times,
    eta: float,
    u0: float,
    *,
    k: float = 2.0 * np.pi,
    planar: bool = False,
    courant: float = 0.2,
) -> np.ndarray:
    """E_B(t) / E_B(0) of a seed from a second, independent solver: dB/dt =
    curl(V x B) + eta lap B with second-order central differences on an n x n grid in
    (x, y) (cell centres), B = b(x, y) exp(i k_z z) with the seed's k_z exact, and
    classical RK4 at dt = courant dx / u0. Its error is second order in 1/n: at n = 64,
    E_B(0.05) is within 1.3% of :func:`seeded_energy` (docs/validation.md); at the
    SPH runs' own n it measures what a second-order method resolves on that many
    points per length."""
    if seed not in SEEDS:
        raise ValueError(f"seed must be one of {sorted(SEEDS)}, got {seed!r}")
    kz = SEEDS[seed][0] * k
    x = (np.arange(n) + 0.5) / n
    grid_x, grid_y = np.meshgrid(x, x, indexing="ij")
    dx = 1.0 / n
    position = np.stack([grid_x, grid_y, 0.0 * grid_x], -1)
    v = np.moveaxis(flow(position, u0, k, planar=planar), -1, 0)

    def d(f, axis):
        return (np.roll(f, -1, axis) - np.roll(f, 1, axis)) / (2 * dx)

    def rate(b):
        e = np.cross(v, b, axis=0)
        curl = np.stack(
            [
                d(e[2], 1) - 1j * kz * e[1],
                1j * kz * e[0] - d(e[2], 0),
                d(e[1], 0) - d(e[0], 1),
            ]
        )
        lap = sum(np.roll(b, s, a) for s in (1, -1) for a in (1, 2)) / dx**2
        return curl + eta * (lap - (4 / dx**2 + kz**2) * b)

    # The seed's x-component at +k_z, from its (0, +-2) coefficients.
    coefficients = SEEDS[seed][1]
    b = np.zeros((3, n, n), complex)
    for (p, q), c in coefficients.items():
        b += c[:, None, None] * np.exp(1j * k * (p * grid_x + q * grid_y))
    e0, now, out = np.vdot(b, b).real, 0.0, []
    for t in np.asarray(times, dtype=np.float64):
        if t < now:
            raise ValueError("grid_energy: times must be increasing")
        steps = int(np.ceil((t - now) / (courant * dx / u0)))
        dt = (t - now) / max(steps, 1)
        for _ in range(steps):
            k1 = rate(b)
            k2 = rate(b + 0.5 * dt * k1)
            k3 = rate(b + 0.5 * dt * k2)
            b = b + dt * (k1 + 2 * k2 + 2 * k3 + rate(b + dt * k3)) / 6
        now = float(t)
        out.append(np.vdot(b, b).real / e0)
    return np.array(out)


def seed_field(position, k: float = 2.0 * np.pi):
    """B = curl A of the default seed A = (0, sin(2ky) cos(2kz), -sin(2kz) cos(2ky))/(2k):
    B = (2 sin(2ky) sin(2kz), 0, 0), the (p, q) = (0, +-2) modes at k_z = +-2k (even
    class). The seed printed in the paper (+ sign on A_z) is a gradient with zero curl."""
    y, z = position[..., 1], position[..., 2]
    bx = 2.0 * np.sin(2 * k * y) * np.sin(2 * k * z)
    return np.stack([bx, 0.0 * bx, 0.0 * bx], axis=-1)
