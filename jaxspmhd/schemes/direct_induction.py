"""Direct induction: B evolved with paper Eq. 1 in SPH form, with constrained
hyperbolic-parabolic cleaning (Tricco & Price 2012; Tricco, Price & Bate 2016)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxspmhd.core.options import Option
from jaxspmhd.schemes.base import (
    RESISTIVITY_OPTIONS,
    SWITCH,
    InductionRates,
    MagneticField,
    add_dissipation,
    check_flags,
    check_resistivity_speed,
    diffusion_pair,
    field_loop,
    resistive_pair,
    switch_value,
)


class DirectInductionParticle(NamedTuple):
    """Direct induction's per-particle fields in the force loop (B itself is the force
    loop's ``magnetic_field``: this scheme's field of the force is the evolved B)."""

    cleaning_factor: jax.Array  # (N,) psi / (Omega rho^2), psi = c_h w
    resistivity_alpha: jax.Array | None = None  # (N,) alpha_B (artificial resistivity)


@dataclass(frozen=True)
class DirectInduction:
    """dB_a/dt = -(1/(Omega_a rho_a)) sum_b m_b [v_ab (B_a . grad_a W)
    - B_a (v_ab . grad_a W)] (paper Eq. 1; Price 2012 Eq. 131) - grad psi (with
    ``Config.fixed_particles``, kinematic with particles at rest, the Eulerian
    curl (v x B) = -(1/(Omega_a rho_a)) sum_b m_b grad_a W x (E_a - E_b), E = v x B, in
    place of the bracket: the expanded form with -(v_a . grad) B_a added grows at
    about U0 / h on a lattice, docs/validation.md), with the
    cleaning scalar w = psi / c_h:
    dw/dt = -c_h div B - w (div v) / 2 - w c_h sigma / h (Tricco, Price & Bate 2016,
    Eq. 13 with sigma = cleaning_damping), c_h = cleaning_speed x fast speed.
    grad psi uses the symmetric form conjugate to the difference div B (Tricco & Price
    2012, Eq. 34), so cleaning conserves energy with E_psi = sum m w^2 / (2 rho).
    div B and the induction terms share the force loop.

    Explicit diffusion eta lap B, with the Laplacian of the vector potential's Eq. 12
    applied to B: (dB_a/dt)_diff = 2 eta_a rho_a sum_b m_b / rho_ab^2 B_ab (dW/dr)/r,
    rho_ab the pair mean (``diffusion``: summed in the force loop; auto: when eta != 0),
    with its Ohmic heating du_a/dt = -eta_a sum_b m_b / rho_ab^2 |B_ab|^2 (dW/dr)/r
    (:func:`~jaxspmhd.schemes.base.diffusion_pair`).
    The same operator as the vector potential's, so the two schemes diffuse alike: a
    sine field decays at eta k^2 in both."""

    name: str = "direct-induction"
    resistivity: bool = True
    resistivity_switch: bool = False
    resistivity_speed: str = "shear"
    diffusion: bool = True
    magnetic = True
    OPTIONS: ClassVar[dict[str, Option]] = {
        "diffusion": Option(
            str, "auto", "sum eta lap B (Eq. 12 on B); auto: when eta != 0", choices=SWITCH
        ),
        **RESISTIVITY_OPTIONS,
    }

    def __post_init__(self):
        check_flags(self, ("resistivity", "resistivity_switch", "diffusion"))
        check_resistivity_speed(self)

    @classmethod
    def from_options(cls, values, *, eta=0.0, linear_gradient=None) -> DirectInduction:
        """The scheme from its parsed ``OPTIONS``; ``diffusion=auto`` sums eta lap B
        only when some ``eta`` is non-zero (the linear part of A does not change the
        scheme: B is evolved directly)."""
        return cls(
            resistivity=switch_value(values["resistivity"], True),
            resistivity_switch=bool(values["resistivity_switch"]),
            resistivity_speed=str(values["resistivity_speed"]),
            diffusion=switch_value(values["diffusion"], bool(np.any(np.asarray(eta) != 0))),
        )

    def initial_magnetic(self, position, vector_potential, magnetic_field):
        """B from the analytic curl of the problem's A (so both schemes start alike)."""
        return np.asarray(magnetic_field(position)), np.zeros(len(position))

    def field(self, config, params, state, dens, nbr, raw_field=None, force_field=None):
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
        return DirectInductionParticle(
            cleaning_factor=psi_f,
            resistivity_alpha=field.resistivity_alpha if self.resistivity else None,
        )

    def induction_term(self, config, a, b, pair, geom):
        grad_a = geom.dw_a * geom.r_hat
        grad_b = geom.dw_b * geom.r_hat
        b_a = a.magnetic_field[:, None]
        b_ab = b_a - b.magnetic_field
        if config.fixed_particles:
            # Particles at rest: the Eulerian rate curl (v x B), with the SPH curl of
            # the difference form (Price 2012, Eq. 80) acting on E = v x B.
            v_b = a.velocity[:, None] - geom.v_ab
            e_ab = jnp.cross(a.velocity[:, None], b_a, axis=0) - jnp.cross(
                v_b, b.magnetic_field, axis=0
            )
            induction = b.mass * jnp.cross(grad_a, e_ab, axis=0)
        else:
            b_dot = jnp.sum(b_a * grad_a, axis=0)
            v_dot = jnp.sum(geom.v_ab * grad_a, axis=0)
            induction = b.mass * (geom.v_ab * b_dot - b_a * v_dot)
        psi_f_a, psi_f_b = a.scheme.cleaning_factor, b.scheme.cleaning_factor
        psi_grad = b.mass * (psi_f_a * grad_a + psi_f_b * grad_b)
        div = b.mass * jnp.sum(b_ab * grad_a, axis=0)
        lap = diffusion_pair(a, b, geom, b_ab) if self.diffusion else None
        resistive = (
            resistive_pair(a, b, geom, b_ab, self.resistivity_speed)
            if self.resistivity
            else None
        )
        return induction, psi_grad, div, lap, resistive

    def induction_rates(self, config, params, state, dens, field, sums, div_v, fast):
        induction, psi_grad, div, lap, resistive = sums
        norm = dens.omega * dens.density
        db = -induction / norm[:, None] - dens.density[:, None] * psi_grad
        db, heating, resistive_rate = add_dissipation(db, params, dens, lap, resistive)
        divergence = -div / norm if field.divergence is None else field.divergence
        c_h = params.cleaning_speed * fast
        dw = (
            -c_h * divergence
            - 0.5 * state.cleaning * div_v
            - params.cleaning_damping * c_h * state.cleaning / dens.smoothing_length
        )
        return InductionRates(db, dw, heating, divergence, resistive_rate)
