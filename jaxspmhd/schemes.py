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

Interface (one step = density loop, the scheme's field loops, one force loop):
``field`` gives the B of the force (the vector potential's curl and smoothing loops);
``induction_fields`` and ``induction_term`` are summed inside the hydro force loop
(:func:`jaxspmhd.hydro.hydro_rates`), and ``induction_rates`` turns those sums into
dB/dt (dA/dt), the cleaning rate, the resistive heating and div B.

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

from .sph import pair_sum


class MagneticField(NamedTuple):
    force_field: jax.Array  # (N, 3) B in the Lorentz force (smoothed for VP)
    raw_field: jax.Array  # (N, 3) B before smoothing
    divergence: jax.Array | None  # (N,) div B of the raw field (None: from the rates)
    resistivity_alpha: jax.Array  # (N,) alpha_B of the artificial resistivity


class InductionRates(NamedTuple):
    magnetic_rate: jax.Array  # (N, 3)
    cleaning_rate: jax.Array  # (N,)
    heating: jax.Array  # (N,) du/dt from the artificial resistivity
    divergence: jax.Array  # (N,) div B of the raw field


def _geometry_fields(state, dens):
    return {"m": state.mass, "inv_h": 1.0 / dens.smoothing_length}


def _has_linear_part(gradient) -> bool:
    return bool(np.any(np.asarray(gradient) != 0.0))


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

    def induction_fields(self, config, params, state, dens, field, fast):
        return {}

    def induction_term(self, kernel, a, b, pair, geom):
        return None

    def induction_rates(self, config, params, state, dens, field, sums, div_v, fast):
        scalar = jnp.zeros_like(state.cleaning)
        return InductionRates(jnp.zeros_like(state.magnetic), scalar, scalar, scalar)

    def cleaning_energy(self, state) -> float:
        return 0.0


def _safe_norm(v, axis=-1):
    """|v| along ``axis`` with a finite derivative at v = 0."""
    s = jnp.sum(v * v, axis=axis)
    positive = s > 0
    return jnp.where(positive, jnp.sqrt(jnp.where(positive, s, 1.0)), 0.0)


def field_loop(config, params, state, dens, nbr, b, *, smooth: bool, switch: bool):
    """One loop over the pairs for the field ``b`` (N, 3): the kernel average of paper
    Eq. 10 (``smooth``: Q_a = sum_b Q_b W_ab / sum_b W_ab over b and a itself, W at
    h_a), div B, and the artificial-resistivity coefficient.

    Derivatives in the difference form (Price 2012, Eq. 80): (d_j B_i)_a =
    -(1/(Omega_a rho_a)) sum_b m_b (B_a - B_b)_i d_j W_ab(h_a); div B is its trace. With
    ``switch`` the full tensor gives alpha_B = alpha_b min(h |grad B| / |B|, 1), |grad B|
    the Frobenius norm (Tricco & Price 2013, Eq. 42); otherwise alpha_B = alpha_b.
    Returns (smoothed or unchanged B, div B, alpha_B)."""
    kernel = config.kernel
    fields = {**_geometry_fields(state, dens), "B": b}

    def term(a, b_, pair):
        grad = kernel.gradient_inv(pair.dx, pair.r, a["inv_h"])
        b_ab = a["B"][:, None] - b_["B"]
        if switch:
            deriv = b_["m"] * b_ab[:, None, :] * grad[None, :, :]
        else:
            deriv = b_["m"] * jnp.sum(b_ab * grad, axis=0)
        if not smooth:
            return deriv, None
        w = kernel.value_inv(pair.r, a["inv_h"])
        return deriv, (w * b_["B"], w)

    deriv, average = pair_sum(
        term, fields, nbr, config.box, state.position, batch_size=config.batch_size
    )
    norm = dens.omega * dens.density
    force_field = b
    if smooth:
        weighted, weights = average
        h = dens.smoothing_length
        w_self = kernel.value(jnp.zeros_like(h), h)
        force_field = (weighted + w_self[:, None] * b) / (weights + w_self)[:, None]
    alpha_b = jnp.broadcast_to(params.alpha_b, norm.shape).astype(norm.dtype)
    if not switch:
        return force_field, -deriv / norm, alpha_b
    tensor = -deriv / norm[:, None, None]
    divergence = jnp.trace(tensor, axis1=1, axis2=2)
    grad_norm = jnp.sqrt(jnp.sum(tensor**2, axis=(1, 2)))
    b_abs = jnp.sqrt(jnp.sum(b**2, axis=-1))
    ratio = dens.smoothing_length * grad_norm / jnp.maximum(b_abs, 1e-30)
    return force_field, divergence, alpha_b * jnp.minimum(ratio, 1.0)


def resistive_pair(a, b, geom, quantity):
    """Artificial resistivity of one pair (Price et al. 2018, Eqs. 32-35):
    dQ_a/dt = rho_a sum_b c_ab Q_ab and du_a/dt = -(1/2) sum_b c_ab |B_ab|^2 with
    c_ab = (m_b / 2) alpha_ab v_sig,B [F_ab(h_a)/(Omega_a rho_a^2)
    + F_ab(h_b)/(Omega_b rho_b^2)], F = dW/dr <= 0, alpha_ab the pair mean of alpha_B
    and v_sig,B = |v_ab x r_ab_hat| (so the resistivity is second order in smooth
    flows). For Q = B the magnetic energy lost equals the heat gained pair by pair.
    Returns (sum terms for Q without rho_a, heating)."""
    v_sig = _safe_norm(jnp.cross(geom.v_ab, geom.r_hat, axis=0), axis=0)
    alpha = 0.5 * (a["alpha_b"] + b["alpha_b"])
    f_a = geom.dw_a * a["f"]  # f = 1 / (Omega rho^2), from the hydro loop's fields
    f_b = geom.dw_b * b["f"]
    coeff = 0.5 * b["m"] * alpha * v_sig * (f_a + f_b)
    b_ab = a["Bres"][:, None] - b["Bres"]
    q_ab = a[quantity][:, None] - b[quantity]
    return coeff * q_ab, -0.5 * coeff * jnp.sum(b_ab * b_ab, axis=0)


def _resistive_fields(scheme, field):
    if not scheme.resistivity:
        return {}
    return {"Bres": field.force_field, "alpha_b": field.resistivity_alpha}


@dataclass(frozen=True)
class DirectInduction:
    """dB_a/dt = -(1/(Omega_a rho_a)) sum_b m_b [v_ab (B_a . grad_a W)
    - B_a (v_ab . grad_a W)] (paper Eq. 1; Price 2012 Eq. 131) - grad psi, with the
    cleaning scalar w = psi / c_h:
    dw/dt = -c_h div B - w (div v) / 2 - w c_h sigma / h (Tricco, Price & Bate 2016,
    Eq. 13 with sigma = cleaning_damping), c_h = cleaning_speed x fast speed.
    grad psi uses the symmetric form conjugate to the difference div B (Tricco & Price
    2012, Eq. 34), so cleaning conserves energy with E_psi = sum m w^2 / (2 rho).
    div B and the induction terms share the force loop."""

    name: str = "direct-induction"
    resistivity: bool = True
    resistivity_switch: bool = False
    magnetic = True

    def initial_magnetic(self, position, vector_potential, magnetic_field):
        """B from the analytic curl of the problem's A (so both schemes start alike)."""
        return np.asarray(magnetic_field(position)), np.zeros(len(position))

    def field(self, config, params, state, dens, nbr):
        b = state.magnetic
        if self.resistivity and self.resistivity_switch:
            _, div, alpha_b = field_loop(
                config, params, state, dens, nbr, b, smooth=False, switch=True
            )
            return MagneticField(b, b, div, alpha_b)
        alpha_b = jnp.broadcast_to(params.alpha_b, state.cleaning.shape)
        return MagneticField(b, b, None, alpha_b.astype(state.cleaning.dtype))

    def cleaning_energy(self, state) -> float:
        """E_psi = sum m w^2 / (2 rho), w = psi / c_h (Tricco, Price & Bate 2016)."""
        m = np.asarray(state.mass, dtype=np.float64)
        w = np.asarray(state.cleaning, dtype=np.float64)
        return float(np.sum(m * w**2 / (2.0 * np.asarray(state.density, np.float64))))

    def induction_fields(self, config, params, state, dens, field, fast):
        psi = params.cleaning_speed * fast * state.cleaning
        psi_f = psi / (dens.omega * dens.density**2)
        return {"B": state.magnetic, "psi_f": psi_f, **_resistive_fields(self, field)}

    def induction_term(self, kernel, a, b, pair, geom):
        grad_a = geom.dw_a * geom.r_hat
        grad_b = geom.dw_b * geom.r_hat
        b_a = a["B"][:, None]
        b_ab = b_a - b["B"]
        b_dot = jnp.sum(b_a * grad_a, axis=0)
        v_dot = jnp.sum(geom.v_ab * grad_a, axis=0)
        induction = b["m"] * (geom.v_ab * b_dot - b_a * v_dot)
        psi_grad = b["m"] * (a["psi_f"] * grad_a + b["psi_f"] * grad_b)
        div = b["m"] * jnp.sum(b_ab * grad_a, axis=0)
        resistive = resistive_pair(a, b, geom, "B") if self.resistivity else None
        return induction, psi_grad, div, resistive

    def induction_rates(self, config, params, state, dens, field, sums, div_v, fast):
        induction, psi_grad, div, resistive = sums
        norm = dens.omega * dens.density
        db = -induction / norm[:, None] - dens.density[:, None] * psi_grad
        heating = jnp.zeros_like(state.cleaning)
        if resistive is not None:
            db = db + dens.density[:, None] * resistive[0]
            heating = resistive[1]
        divergence = -div / norm if field.divergence is None else field.divergence
        c_h = params.cleaning_speed * fast
        dw = (
            -c_h * divergence
            - 0.5 * state.cleaning * div_v
            - params.cleaning_damping * c_h * state.cleaning / dens.smoothing_length
        )
        return InductionRates(db, dw, heating, divergence)


@dataclass(frozen=True)
class VectorPotential:
    """A = A_periodic + G x (G a constant matrix, ``linear_gradient``, so uniform fields
    live in periodic boxes: pair differences add G dx_ab with the minimum image).

    dA_a/dt = -(1/(Omega_a rho_a)) sum_b m_b [v_a . A_ab - phi_ab] grad_a W (paper Eq. 5)
      or, with ``galilean``, [-A_a . v_ab - phi_ab] (gauge phi' = phi - v . A, SWIFT 2024);
      plus eta_a 2 rho_a sum_b m_b / rho_ab^2 A_ab (dW/dr)/r (Eq. 11-12),
    dphi/dt = -c_h^2 div A - cleaning_damping c_h phi / h - (div v) phi / 2 (Eq. 6), with
      c_h = cleaning_speed x fast speed, div A from Eq. 7,
    B = curl A (SPH curl with Omega), smoothed with Eq. 10 for the force when ``smooth``
    (one loop for the curl, one for the smoothing and div B).

    ``diffusion``: whether the force loop sums the Laplacian of Eq. 11-12. Default on,
    so the rates stay differentiable in eta at eta = 0; off only for runs without
    diffusion (the set-ups' ``diffusion=auto`` with eta = 0, where the term is zero):
    its three sums measured 4-9% of the Orszag-Tang rates at 32^3 and 10% at 64^3
    (float32, min of alternating calls: 0.1274 -> 0.1218 s and 0.783 -> 0.702 s).
    :class:`jaxspmhd.driver.Run` refuses a run with it off and eta non-zero.
    """

    name: str = "vector-potential"
    galilean: bool = False
    smooth: bool = True
    linear_gradient: tuple = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    resistivity: bool = False
    resistivity_switch: bool = False
    diffusion: bool = True
    magnetic = True

    def _gradient(self, dtype):
        return jnp.asarray(np.asarray(self.linear_gradient, dtype=np.float64), dtype=dtype)

    def initial_magnetic(self, position, vector_potential, magnetic_field):
        """The periodic part A(x) - G x of the problem's vector potential."""
        x = np.asarray(position, dtype=np.float64)
        total = np.asarray(vector_potential(x))
        return total - x @ np.asarray(self.linear_gradient).T, np.zeros(len(x))

    def _difference(self, a, b, dx, gradient):
        """A_a - A_b (3, K) including the linear part G dx_ab (skipped when G = 0)."""
        a_ab = a["A"][:, None] - b["A"]
        if _has_linear_part(self.linear_gradient):
            a_ab = a_ab + gradient @ dx
        return a_ab

    def field(self, config, params, state, dens, nbr):
        kernel = config.kernel
        gradient = self._gradient(state.magnetic.dtype)
        fields = {**_geometry_fields(state, dens), "A": state.magnetic}

        def term(a, b, pair):
            grad = kernel.gradient_inv(pair.dx, pair.r, a["inv_h"])
            a_ab = self._difference(a, b, pair.dx, gradient)
            return b["m"] * jnp.cross(grad, a_ab, axis=0)

        raw = (
            -pair_sum(
                term, fields, nbr, config.box, state.position, batch_size=config.batch_size
            )
            / (dens.omega * dens.density)[:, None]
        )
        force_field, div, alpha_b = field_loop(
            config,
            params,
            state,
            dens,
            nbr,
            raw,
            smooth=self.smooth,
            switch=self.resistivity and self.resistivity_switch,
        )
        return MagneticField(force_field, raw, div, alpha_b)

    def cleaning_energy(self, state) -> float:
        """The gauge scalar phi carries no energy."""
        return 0.0

    def induction_fields(self, config, params, state, dens, field, fast):
        fields = {"A": state.magnetic, "phi": state.cleaning}
        if self.galilean:
            # -A_a . v_ab needs A itself, not a difference: the linear part G x_a enters
            # with the particle's (wrapped) position, a gauge choice that jumps by G L at
            # periodic faces (B is unaffected).
            gradient = self._gradient(state.magnetic.dtype)
            fields["A_total"] = state.magnetic + state.position @ gradient.T
        return {**fields, **_resistive_fields(self, field)}

    def induction_term(self, kernel, a, b, pair, geom):
        gradient = self._gradient(pair.dx.dtype)
        grad = geom.dw_a * geom.r_hat
        a_ab = self._difference(a, b, pair.dx, gradient)
        phi_ab = a["phi"] - b["phi"]
        if self.galilean:
            advect = -jnp.sum(a["A_total"][:, None] * geom.v_ab, axis=0)
        else:
            advect = jnp.sum(a["v"][:, None] * a_ab, axis=0)
        rate = b["m"] * (advect - phi_ab) * grad
        div = b["m"] * jnp.sum(a_ab * grad, axis=0)
        lap = None
        if self.diffusion:
            rho_ab = 0.5 * (a["rho"] + b["rho"])
            # Diffusion acts on the periodic part only: exact for the linear part G x.
            lap = (b["m"] / rho_ab**2 * geom.dw_a * geom.inv_r) * (a["A"][:, None] - b["A"])
        resistive = resistive_pair(a, b, geom, "A") if self.resistivity else None
        return rate, div, lap, resistive

    def induction_rates(self, config, params, state, dens, field, sums, div_v, fast):
        rate, div, lap, resistive = sums
        gradient = self._gradient(state.magnetic.dtype)
        eta = jnp.broadcast_to(params.eta, dens.density.shape)
        norm = dens.omega * dens.density
        div_a = -div / norm
        da = -rate / norm[:, None]
        if lap is not None:
            da = da + (2.0 * eta * dens.density)[:, None] * lap
        heating = jnp.zeros_like(state.cleaning)
        if resistive is not None:
            # Heating from the B differences: the Ohmic loss of the same diffusion to
            # leading order (eta |curl B|^2 with eta = alpha v_sig |r| / 2).
            da = da + dens.density[:, None] * resistive[0]
            heating = resistive[1]
        # The state holds A_periodic = A - G x: as the particle moves, G x changes by
        # G v dt on its own, so dA_periodic/dt = dA/dt - G v.
        da = da - state.velocity @ gradient.T
        c_h = params.cleaning_speed * fast
        dphi = (
            -(c_h**2) * div_a
            - params.cleaning_damping * c_h * state.cleaning / dens.smoothing_length
            - 0.5 * div_v * state.cleaning
        )
        return InductionRates(da, dphi, heating, field.divergence)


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
