"""Direct induction: B evolved with paper Eq. 1 in SPH form, with constrained
hyperbolic-parabolic cleaning (Tricco & Price 2012; Tricco, Price & Bate 2016)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import jax.numpy as jnp
import numpy as np

from jaxspmhd.core.options import Option
from jaxspmhd.schemes.base import (
    RESISTIVITY_OPTIONS,
    InductionRates,
    MagneticField,
    _resistive_fields,
    check_flags,
    field_loop,
    resistive_pair,
    switch_value,
)
from jaxspmhd.sph.operators import merge_fields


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
    OPTIONS: ClassVar[dict[str, Option]] = RESISTIVITY_OPTIONS

    def __post_init__(self):
        check_flags(self, ("resistivity", "resistivity_switch"))

    @classmethod
    def from_options(cls, values, *, eta=0.0, linear_gradient=None) -> DirectInduction:
        """The scheme from its parsed ``OPTIONS`` (``eta`` and the linear part of A do
        not change it: B is evolved directly)."""
        return cls(
            resistivity=switch_value(values["resistivity"], True),
            resistivity_switch=bool(values["resistivity_switch"]),
        )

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
        own = {"B": state.magnetic, "psi_f": psi_f}
        return merge_fields(own, _resistive_fields(self, field))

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
