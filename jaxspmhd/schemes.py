"""Magnetic schemes: small objects of pure functions with one interface, so
``make_step(config, scheme)`` swaps the induction method with one argument.

- ``Hydro``: no magnetic field.
- ``DirectInduction``: B evolved with paper Eq. 1 in SPH form, with constrained
  hyperbolic-parabolic cleaning (Tricco & Price 2012; Tricco, Price & Bate 2016).
- ``VectorPotential``: A evolved with paper Eq. 5, the gauge scalar phi with Eq. 6,
  B = curl A smoothed with Eq. 10 before the force, diffusion Eq. 11-12.

Both MHD schemes take an artificial resistivity (on by default for direct induction,
off for the vector potential, ``resistivity``) in the form of Price et al. (2018, PASA
35, e031, Eqs. 32-35), with per-particle coefficients alpha_B = alpha_b or, with
``resistivity_switch``, alpha_B = alpha_b min(h |grad B| / |B|, 1) (Tricco & Price
2013, MNRAS 436, 2810).

Pair differences use ``q_ab = q_a - q_b`` and ``grad_a W_ab``. The paper writes Eq. 5 and
7 with the opposite sign of the kernel-gradient term (its ``A_ab d_i W_ab`` is
``-(A_a - A_b) . grad_a W_ab``); both read the same in the continuum (Eq. 4 and div A),
which is what is implemented. Eq. 12's ``rho_ij`` is the pair average
``(rho_a + rho_b) / 2`` (its i, j are particle labels, a misprint for a, b).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .sph import kernel_smooth, pair_sum


class MagneticField(NamedTuple):
    force_field: jax.Array  # (N, 3) B in the Lorentz force (smoothed for VP)
    raw_field: jax.Array  # (N, 3) B before smoothing
    divergence: jax.Array  # (N,) div B of the raw field
    resistivity_alpha: jax.Array  # (N,) alpha_B of the artificial resistivity


class InductionRates(NamedTuple):
    magnetic_rate: jax.Array  # (N, 3)
    cleaning_rate: jax.Array  # (N,)
    heating: jax.Array  # (N,) du/dt from the artificial resistivity


@dataclass(frozen=True)
class Hydro:
    name: str = "hydro"
    magnetic = False

    def initial_magnetic(self, position, vector_potential, magnetic_field):
        n = len(position)
        return np.zeros((n, 3)), np.zeros(n)

    def field(self, config, params, state, dens, nbr):
        zeros = jnp.zeros_like(state.magnetic)
        scalar = jnp.zeros_like(state.cleaning)
        return MagneticField(zeros, zeros, scalar, scalar)

    def rates(self, config, params, state, dens, nbr, field, velocity_divergence, fast):
        scalar = jnp.zeros_like(state.cleaning)
        return InductionRates(jnp.zeros_like(state.magnetic), scalar, scalar)

    def cleaning_energy(self, state) -> float:
        return 0.0


def _geometry_fields(state, dens):
    return {
        "m": state.mass,
        "h": dens.smoothing_length,
        "rho": dens.density,
        "omega": dens.omega,
    }


def field_derivatives(config, params, state, dens, nbr, b, switch: bool):
    """div B and the resistivity coefficient of the field ``b`` (N, 3).

    Difference forms (Price 2012, Eq. 80): (d_j B_i)_a = -(1/(Omega_a rho_a))
    sum_b m_b (B_a - B_b)_i d_j W_ab(h_a); div B is its trace. With ``switch`` the full
    tensor gives alpha_B = alpha_b min(h |grad B| / |B|, 1), |grad B| the Frobenius norm
    (Tricco & Price 2013, Eq. 42); otherwise alpha_B = alpha_b everywhere."""
    kernel = config.kernel
    fields = {**_geometry_fields(state, dens), "B": b}

    def term(a, b_, pair):
        grad = kernel.gradient(pair.dx, pair.r, a["h"])
        b_ab = a["B"][None, :] - b_["B"]
        if switch:
            return b_["m"][:, None, None] * b_ab[:, :, None] * grad[:, None, :]
        return b_["m"] * jnp.sum(b_ab * grad, axis=-1)

    total = pair_sum(
        term, fields, nbr, config.box, state.position, batch_size=config.batch_size
    )
    norm = dens.omega * dens.density
    alpha_b = jnp.broadcast_to(params.alpha_b, norm.shape).astype(norm.dtype)
    if not switch:
        return -total / norm, alpha_b
    tensor = -total / norm[:, None, None]
    divergence = jnp.trace(tensor, axis1=1, axis2=2)
    grad_norm = jnp.sqrt(jnp.sum(tensor**2, axis=(1, 2)))
    b_abs = jnp.sqrt(jnp.sum(b**2, axis=-1))
    ratio = dens.smoothing_length * grad_norm / jnp.maximum(b_abs, 1e-30)
    return divergence, alpha_b * jnp.minimum(ratio, 1.0)


def _safe_norm(v):
    """|v| along the last axis with a finite derivative at v = 0."""
    s = jnp.sum(v * v, axis=-1)
    positive = s > 0
    return jnp.where(positive, jnp.sqrt(jnp.where(positive, s, 1.0)), 0.0)


def resistive_pair(kernel, a, b, pair, quantity):
    """Artificial resistivity of one pair (Price et al. 2018, Eqs. 32-35):
    dQ_a/dt = rho_a sum_b c_ab Q_ab and du_a/dt = -(1/2) sum_b c_ab |B_ab|^2 with
    c_ab = (m_b / 2) alpha_ab v_sig,B [F_ab(h_a)/(Omega_a rho_a^2)
    + F_ab(h_b)/(Omega_b rho_b^2)], F = dW/dr <= 0, alpha_ab the pair mean of alpha_B
    and v_sig,B = |v_ab x r_ab_hat| (so the resistivity is second order in smooth
    flows). For Q = B the magnetic energy lost equals the heat gained pair by pair.
    Returns (sum terms for Q without rho_a, heating)."""
    r_hat = pair.dx / pair.r[:, None]
    v_ab = a["v"][None, :] - b["v"]
    v_sig = _safe_norm(jnp.cross(v_ab, r_hat))
    alpha = 0.5 * (a["alpha_b"] + b["alpha_b"])
    f_a = kernel.radial_derivative(pair.r, a["h"]) / (a["omega"] * a["rho"] ** 2)
    f_b = kernel.radial_derivative(pair.r, b["h"]) / (b["omega"] * b["rho"] ** 2)
    coeff = 0.5 * b["m"] * alpha * v_sig * (f_a + f_b)
    b_ab = a["Bres"][None, :] - b["Bres"]
    q_ab = a[quantity][None, :] - b[quantity]
    return coeff[:, None] * q_ab, -0.5 * coeff * jnp.sum(b_ab * b_ab, axis=-1)


@dataclass(frozen=True)
class DirectInduction:
    """dB_a/dt = -(1/(Omega_a rho_a)) sum_b m_b [v_ab (B_a . grad_a W)
    - B_a (v_ab . grad_a W)] (paper Eq. 1; Price 2012 Eq. 131) - grad psi, with the
    cleaning scalar w = psi / c_h:
    dw/dt = -c_h div B - w (div v) / 2 - w c_h sigma / h (Tricco, Price & Bate 2016,
    Eq. 13 with sigma = cleaning_damping), c_h = cleaning_speed x fast speed.
    grad psi uses the symmetric form conjugate to the difference div B (Tricco & Price
    2012, Eq. 34), so cleaning conserves energy with E_psi = sum m w^2 / (2 rho)."""

    name: str = "direct-induction"
    resistivity: bool = True
    resistivity_switch: bool = False
    magnetic = True

    def initial_magnetic(self, position, vector_potential, magnetic_field):
        """B from the analytic curl of the problem's A (so both schemes start alike)."""
        return np.asarray(magnetic_field(position)), np.zeros(len(position))

    def field(self, config, params, state, dens, nbr):
        b = state.magnetic
        div, alpha_b = field_derivatives(
            config,
            params,
            state,
            dens,
            nbr,
            b,
            self.resistivity and self.resistivity_switch,
        )
        return MagneticField(b, b, div, alpha_b)

    def cleaning_energy(self, state) -> float:
        """E_psi = sum m w^2 / (2 rho), w = psi / c_h (Tricco, Price & Bate 2016)."""
        m = np.asarray(state.mass, dtype=np.float64)
        w = np.asarray(state.cleaning, dtype=np.float64)
        return float(np.sum(m * w**2 / (2.0 * np.asarray(state.density, np.float64))))

    def rates(self, config, params, state, dens, nbr, field, velocity_divergence, fast):
        kernel = config.kernel
        c_h = params.cleaning_speed * fast
        psi = c_h * state.cleaning
        fields = {
            **_geometry_fields(state, dens),
            "B": state.magnetic,
            "v": state.velocity,
            "psi": psi,
        }
        resistive = self.resistivity
        if resistive:
            fields["Bres"] = state.magnetic
            fields["alpha_b"] = field.resistivity_alpha

        def term(a, b, pair):
            r_hat = pair.dx / pair.r[:, None]
            grad_a = kernel.radial_derivative(pair.r, a["h"])[:, None] * r_hat
            grad_b = kernel.radial_derivative(pair.r, b["h"])[:, None] * r_hat
            v_ab = a["v"][None, :] - b["v"]
            b_dot = jnp.sum(a["B"][None, :] * grad_a, axis=-1)
            v_dot = jnp.sum(v_ab * grad_a, axis=-1)
            induction = b["m"][:, None] * (
                v_ab * b_dot[:, None] - a["B"][None, :] * v_dot[:, None]
            )
            psi_grad = b["m"][:, None] * (
                (a["psi"] / (a["omega"] * a["rho"] ** 2)) * grad_a
                + (b["psi"] / (b["omega"] * b["rho"] ** 2))[:, None] * grad_b
            )
            if resistive:
                return induction, psi_grad, *resistive_pair(kernel, a, b, pair, "B")
            return induction, psi_grad

        sums = pair_sum(
            term, fields, nbr, config.box, state.position, batch_size=config.batch_size
        )
        induction, psi_grad = sums[:2]
        norm = (dens.omega * dens.density)[:, None]
        db = -induction / norm - dens.density[:, None] * psi_grad
        heating = jnp.zeros_like(state.cleaning)
        if resistive:
            db = db + dens.density[:, None] * sums[2]
            heating = sums[3]
        dw = (
            -c_h * field.divergence
            - 0.5 * state.cleaning * velocity_divergence
            - params.cleaning_damping * c_h * state.cleaning / dens.smoothing_length
        )
        return InductionRates(db, dw, heating)


@dataclass(frozen=True)
class VectorPotential:
    """A = A_periodic + G x (G a constant matrix, ``linear_gradient``, so uniform fields
    live in periodic boxes: pair differences add G dx_ab with the minimum image).

    dA_a/dt = -(1/(Omega_a rho_a)) sum_b m_b [v_a . A_ab - phi_ab] grad_a W (paper Eq. 5)
      or, with ``galilean``, [-A_a . v_ab - phi_ab] (gauge phi' = phi - v . A, SWIFT 2024);
      plus eta_a 2 rho_a sum_b m_b / rho_ab^2 A_ab (dW/dr)/r (Eq. 11-12),
    dphi/dt = -c_h^2 div A - cleaning_damping c_h phi / h - (div v) phi / 2 (Eq. 6), with
      c_h = cleaning_speed x fast speed, div A from Eq. 7,
    B = curl A (SPH curl with Omega), smoothed with Eq. 10 for the force when ``smooth``.
    """

    name: str = "vector-potential"
    galilean: bool = False
    smooth: bool = True
    linear_gradient: tuple = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    resistivity: bool = False
    resistivity_switch: bool = False
    magnetic = True

    def _gradient(self, dtype):
        return jnp.asarray(np.asarray(self.linear_gradient, dtype=np.float64), dtype=dtype)

    def initial_magnetic(self, position, vector_potential, magnetic_field):
        """The periodic part A(x) - G x of the problem's vector potential."""
        x = np.asarray(position, dtype=np.float64)
        total = np.asarray(vector_potential(x))
        return total - x @ np.asarray(self.linear_gradient).T, np.zeros(len(x))

    def _difference(self, a, b, pair, gradient):
        return a["A"][None, :] - b["A"] + pair.dx @ gradient.T

    def field(self, config, params, state, dens, nbr):
        kernel = config.kernel
        gradient = self._gradient(state.magnetic.dtype)
        fields = {**_geometry_fields(state, dens), "A": state.magnetic}

        def term(a, b, pair):
            grad = kernel.gradient(pair.dx, pair.r, a["h"])
            return b["m"][:, None] * jnp.cross(grad, self._difference(a, b, pair, gradient))

        raw = (
            -pair_sum(
                term, fields, nbr, config.box, state.position, batch_size=config.batch_size
            )
            / (dens.omega * dens.density)[:, None]
        )
        div, alpha_b = field_derivatives(
            config,
            params,
            state,
            dens,
            nbr,
            raw,
            self.resistivity and self.resistivity_switch,
        )
        force_field = raw
        if self.smooth:
            force_field = kernel_smooth(
                kernel,
                raw,
                dens.smoothing_length,
                nbr,
                config.box,
                state.position,
                batch_size=config.batch_size,
            )
        return MagneticField(force_field, raw, div, alpha_b)

    def cleaning_energy(self, state) -> float:
        """The gauge scalar phi carries no energy."""
        return 0.0

    def rates(self, config, params, state, dens, nbr, field, velocity_divergence, fast):
        kernel = config.kernel
        gradient = self._gradient(state.magnetic.dtype)
        eta = jnp.broadcast_to(params.eta, dens.density.shape)
        fields = {
            **_geometry_fields(state, dens),
            "A": state.magnetic,
            "v": state.velocity,
            "phi": state.cleaning,
        }
        galilean = self.galilean
        if galilean:
            # -A_a . v_ab needs A itself, not a difference: the linear part G x_a enters
            # with the particle's (wrapped) position, a gauge choice that jumps by G L at
            # periodic faces (B is unaffected).
            fields["A_total"] = state.magnetic + state.position @ gradient.T
        resistive = self.resistivity
        if resistive:
            # Diffusing the periodic part only is exact for the linear part G x.
            fields["Bres"] = field.force_field
            fields["alpha_b"] = field.resistivity_alpha

        def term(a, b, pair):
            grad = kernel.gradient(pair.dx, pair.r, a["h"])
            a_ab = self._difference(a, b, pair, gradient)
            phi_ab = a["phi"] - b["phi"]
            if galilean:
                v_ab = a["v"][None, :] - b["v"]
                advect = -jnp.sum(a["A_total"][None, :] * v_ab, axis=-1)
            else:
                advect = jnp.sum(a["v"][None, :] * a_ab, axis=-1)
            rate = b["m"][:, None] * (advect - phi_ab)[:, None] * grad
            div = b["m"] * jnp.sum(a_ab * grad, axis=-1)
            rho_ab = 0.5 * (a["rho"] + b["rho"])
            dw = kernel.radial_derivative(pair.r, a["h"])
            lap = (b["m"] / rho_ab**2 * dw / pair.r)[:, None] * (a["A"][None, :] - b["A"])
            if resistive:
                return rate, div, lap, *resistive_pair(kernel, a, b, pair, "A")
            return rate, div, lap

        sums = pair_sum(
            term, fields, nbr, config.box, state.position, batch_size=config.batch_size
        )
        rate, div, lap = sums[:3]
        norm = dens.omega * dens.density
        div_a = -div / norm
        da = -rate / norm[:, None] + (2.0 * eta * dens.density)[:, None] * lap
        heating = jnp.zeros_like(state.cleaning)
        if resistive:
            # Heating from the B differences: the Ohmic loss of the same diffusion to
            # leading order (eta |curl B|^2 with eta = alpha v_sig |r| / 2).
            da = da + dens.density[:, None] * sums[3]
            heating = sums[4]
        # The state holds A_periodic = A - G x: as the particle moves, G x changes by
        # G v dt on its own, so dA_periodic/dt = dA/dt - G v.
        da = da - state.velocity @ gradient.T
        c_h = params.cleaning_speed * fast
        dphi = (
            -(c_h**2) * div_a
            - params.cleaning_damping * c_h * state.cleaning / dens.smoothing_length
            - 0.5 * velocity_divergence * state.cleaning
        )
        return InductionRates(da, dphi, heating)


HYDRO = Hydro()

SCHEMES = {
    "hydro": Hydro,
    "direct-induction": DirectInduction,
    "vector-potential": VectorPotential,
}


def get_scheme(name: str, **options):
    """Scheme object by name (``--scheme`` on the command line)."""
    try:
        cls = SCHEMES[name]
    except KeyError:
        raise ValueError(
            f"unknown scheme {name!r}; valid schemes: {sorted(SCHEMES)}"
        ) from None
    return cls(**options)
