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
(:func:`jaxspmhd.sph.hydro.hydro_rates`), and ``induction_rates`` turns those sums into
dB/dt (dA/dt), the cleaning rate, the resistive heating and div B.

Pair differences use ``q_ab = q_a - q_b`` and ``grad_a W_ab``. The paper writes Eq. 5 and
7 with the opposite sign of the kernel-gradient term (its ``A_ab d_i W_ab`` is
``-(A_a - A_b) . grad_a W_ab``); both read the same in the continuum (Eq. 4 and div A),
which is what is implemented. Eq. 12's ``rho_ij`` is the pair average
``(rho_a + rho_b) / 2`` (its i, j are particle labels, a misprint for a, b).
"""

from __future__ import annotations

from typing import Any, ClassVar, NamedTuple, Protocol, runtime_checkable

import jax
import jax.numpy as jnp
import numpy as np

from jaxspmhd.core.errors import InputError
from jaxspmhd.core.options import Option
from jaxspmhd.sph.operators import pair_sum

SWITCH = ("auto", "on", "off")
RESISTIVITY_SPEEDS = ("shear", "fast")
RESISTIVITY_OPTIONS = {
    "resistivity": Option(
        str,
        "auto",
        "artificial resistivity (auto: on for direct induction, off for vector potential)",
        choices=SWITCH,
    ),
    "resistivity_switch": Option(
        bool, False, "scale alpha_b by h |grad B| / |B| (Tricco & Price 2013)"
    ),
    "resistivity_speed": Option(
        str,
        "shear",
        "signal speed of the resistivity: shear |v_ab x r_hat| or fast (magnetosonic)",
        choices=RESISTIVITY_SPEEDS,
    ),
}


def switch_value(choice: str, auto: bool) -> bool:
    """An ``auto``/``on``/``off`` option as a bool, ``auto`` giving ``auto``."""
    return auto if choice == "auto" else choice == "on"


def check_flags(scheme, names: tuple[str, ...]) -> None:
    """Raise :class:`InputError` unless each named field of ``scheme`` is a bool."""
    for name in names:
        value = getattr(scheme, name)
        if not isinstance(value, (bool, np.bool_)):
            raise InputError(f"{scheme.name}: {name} must be True or False, got {value!r}")


def check_choice(scheme, name: str, choices: tuple[str, ...]) -> None:
    """Raise :class:`InputError` unless the field ``name`` of ``scheme`` is one of
    ``choices``."""
    value = getattr(scheme, name)
    if value not in choices:
        raise InputError(f"{scheme.name}: {name} must be one of {choices}, got {value!r}")


def check_resistivity_speed(scheme) -> None:
    """Raise :class:`InputError` unless ``scheme.resistivity_speed`` is a known one."""
    check_choice(scheme, "resistivity_speed", RESISTIVITY_SPEEDS)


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
    # (N,) rho_a sum_b |c_ab| of the artificial resistivity (its diagonal rate, which
    # bounds the explicit step); None without it
    resistive_rate: jax.Array | None = None


class FieldParticle(NamedTuple):
    """Per-particle fields of the loops that differentiate or smooth a vector field
    (the vector potential's curl, :func:`field_loop`)."""

    mass: jax.Array  # (N,)
    inverse_smoothing_length: jax.Array  # (N,) 1 / h
    field: jax.Array  # (N, 3) A or B


def field_particles(state, dens, field) -> FieldParticle:
    """The :class:`FieldParticle` fields of ``field`` at the density loop's h."""
    return FieldParticle(state.mass, 1.0 / dens.smoothing_length, field)


def _has_linear_part(gradient) -> bool:
    return bool(np.any(np.asarray(gradient) != 0.0))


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

    def term(a, b_, pair):
        grad = kernel.gradient_inv(pair.dx, pair.r, a.inverse_smoothing_length)
        b_ab = a.field[:, None] - b_.field
        if switch:
            deriv = b_.mass * b_ab[:, None, :] * grad[None, :, :]
        else:
            deriv = b_.mass * jnp.sum(b_ab * grad, axis=0)
        if not smooth:
            return deriv, None
        w = kernel.value_inv(pair.r, a.inverse_smoothing_length)
        return deriv, (w * b_.field, w)

    deriv, average = pair_sum(
        term,
        field_particles(state, dens, b),
        nbr,
        config.box,
        state.position,
        batch_size=config.batch_size,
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


def diffusion_pair(a, b, geom, q_ab, b_ab=None, heat: bool = True):
    """Explicit diffusion of one pair (paper Eq. 12, rho_ab the pair mean):
    m_b / rho_ab^2 Q_ab (dW/dr)/r for dQ_a/dt = 2 eta_a rho_a sum_b (...), and its Ohmic
    heating m_b / rho_ab^2 |B_ab|^2 (dW/dr)/r, summed into du_a/dt = -eta_a sum_b (...):
    for Q = B and equal h the magnetic energy the diffusion removes is the heat it gives
    (sum_ab K_ab B_a . B_ab = sum_ab K_ab |B_ab|^2 / 2 for the symmetric
    K_ab = m_a m_b F_ab / rho_ab^2); for the vector potential, whose diffusion acts on A,
    it is the same estimate of eta |curl B|^2 / rho from ``b_ab`` (3, K), the pair's
    B = curl A difference (the field whose energy the diagnostics count; default: the
    force's B of ``a`` and ``b``).
    Returns (sum terms for Q without 2 eta rho_a, heating without -eta, or None
    without ``heat``)."""
    rho_ab = 0.5 * (a.density + b.density)
    coeff = b.mass / rho_ab**2 * geom.dw_a * geom.inv_r
    return coeff * q_ab, coeff * _squared_field_jump(a, b, b_ab) if heat else None


def _squared_field_jump(a, b, b_ab=None):
    """|B_a - B_b|^2 (K,) of a pair, from ``b_ab`` (3, K) where given, else from the
    force's B of ``a`` and ``b``."""
    if b_ab is None:
        b_ab = a.magnetic_field[:, None] - b.magnetic_field
    return jnp.sum(b_ab * b_ab, axis=0)


def add_dissipation(rate, params, dens, lap, resistive):
    """The rate of the evolved field (N, 3) with the sums of :func:`diffusion_pair`
    (``lap``) and :func:`resistive_pair` (``resistive``) added where they were summed
    (None: not), the heating they give (of the pair sums that were summed) and the
    resistivity's diagonal rate rho_a sum_b |c_ab| (None without it):
    (rate, du/dt, rate or None)."""
    heat = []
    if lap is not None:
        eta = jnp.broadcast_to(params.eta, dens.density.shape)
        rate = rate + (2.0 * eta * dens.density)[:, None] * lap[0]
        if lap[1] is not None:
            heat.append(-eta * lap[1])  # Ohmic heating of the diffusion
    resistive_rate = None
    if resistive is not None:
        rate = rate + dens.density[:, None] * resistive[0]
        if resistive[1] is not None:
            heat.append(resistive[1])
        resistive_rate = dens.density * resistive[2]
    heating = sum(heat[1:], heat[0]) if heat else jnp.zeros_like(dens.density)
    return rate, heating, resistive_rate


def resistive_pair(a, b, geom, q_ab, speed: str = "shear", b_ab=None, heat: bool = True):
    """Artificial resistivity of one pair (Price et al. 2018, Eqs. 32-35):
    dQ_a/dt = rho_a sum_b c_ab Q_ab and du_a/dt = -(1/2) sum_b c_ab |B_ab|^2 with
    c_ab = (m_b / 2) alpha_ab v_sig,B [F_ab(h_a)/(Omega_a rho_a^2)
    + F_ab(h_b)/(Omega_b rho_b^2)], F = dW/dr <= 0, alpha_ab the pair mean of alpha_B
    and v_sig,B = |v_ab x r_ab_hat| (``speed="shear"``: second order in smooth flows) or
    the larger fast magnetosonic speed of the pair (``speed="fast"``, Price & Monaghan
    2005, MNRAS 364, 384, Eq. 97: first order, it also diffuses a field jump that the
    flow does not shear, as at a contact). For Q = B the magnetic energy lost equals
    the heat gained pair by pair. The third sum, -c_ab >= 0, gives the diagonal rate
    D_a = rho_a sum_b |c_ab| that bounds the explicit step (dt D_a < 1 keeps the
    predictor-corrector stable on this diffusion; the timestep keeps dt <= 2 C_cour /
    D_a).

    ``a`` and ``b`` are the force loop's :class:`~jaxspmhd.sph.hydro.ForceParticle`
    values (B is their ``magnetic_field``, alpha_B their scheme's
    ``resistivity_alpha``); ``q_ab`` (3, K) is Q_a - Q_b; ``b_ab`` (3, K), optional, the
    B difference the heating takes (the vector potential's B = curl A).
    Returns (sum terms for Q without rho_a, heating or None without ``heat``,
    |c_ab|)."""
    if speed == "fast":
        v_sig = jnp.maximum(a.signal_speed, b.signal_speed)
    else:
        v_sig = _safe_norm(jnp.cross(geom.v_ab, geom.r_hat, axis=0), axis=0)
    alpha = 0.5 * (a.scheme.resistivity_alpha + b.scheme.resistivity_alpha)
    f_a = geom.dw_a * a.inverse_omega_density2
    f_b = geom.dw_b * b.inverse_omega_density2
    coeff = 0.5 * b.mass * alpha * v_sig * (f_a + f_b)
    heating = -0.5 * coeff * _squared_field_jump(a, b, b_ab) if heat else None
    return coeff * q_ab, heating, -coeff


@runtime_checkable
class MagneticScheme(Protocol):
    """The interface every scheme implements (one step = density loop, the scheme's
    field loops, one force loop). All methods are pure; array arguments are those of
    the step (``dens`` the density loop's result, ``fast`` the fast magnetosonic speed).

    - ``name``: the scheme's name on the command line; ``magnetic``: whether it carries
      a field; ``OPTIONS``: the scheme's own options (``--set``), by name;
      ``from_options(values, eta=..., linear_gradient=...)``: the scheme built from them.
    - ``initial_magnetic(position, vector_potential, magnetic_field)``: the evolved
      variable and its cleaning scalar at t = 0 from the problem's A(x) and B(x) (numpy).
    - ``field(config, params, state, dens, nbr) -> MagneticField``: the B of the force
      and the unsmoothed B (the vector potential's curl and smoothing loops); a block
      timestep's substep passes ``raw_field`` and ``force_field``, the inactive
      particles' two fields.
    - ``induction_fields(...)`` and ``induction_term(config, a, b, pair, geom)``: the
      scheme's per-particle fields (a NamedTuple, or None) and the pair terms summed
      inside the hydro force loop; ``a`` and ``b`` are
      :class:`~jaxspmhd.sph.hydro.ForceParticle` values (velocity, mass, density,
      the B of the force, ...) whose ``scheme`` field holds the scheme's own.
    - ``induction_rates(...) -> InductionRates``: those sums turned into the rate of the
      evolved variable, the cleaning rate, the resistive heating and div B.
    - ``cleaning_energy(state)``: the energy held by the cleaning scalar.
    """

    name: str
    magnetic: bool
    OPTIONS: ClassVar[dict[str, Option]]

    @classmethod
    def from_options(cls, values: dict[str, Any], *, eta, linear_gradient): ...

    def initial_magnetic(self, position, vector_potential, magnetic_field): ...

    def field(
        self, config, params, state, dens, nbr, raw_field=None, force_field=None
    ) -> MagneticField: ...

    def induction_fields(self, config, params, state, dens, field, fast): ...

    def induction_term(self, config, a, b, pair, geom): ...

    def induction_rates(
        self, config, params, state, dens, field, sums, div_v, fast
    ) -> InductionRates: ...

    def cleaning_energy(self, state) -> float: ...
