"""The rates of one evaluation: h and density, the scheme's field loops, the force loop
(accelerations, du/dt, the viscosity switch, the induction rates) and the timestep they
allow. Terms only: nothing here knows about time integration."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from jaxspmhd.core import eos
from jaxspmhd.core.state import Config, Params, State
from jaxspmhd.neighbours.lists import ActiveRows, NeighbourList
from jaxspmhd.schemes import HYDRO
from jaxspmhd.sph import mhd
from jaxspmhd.sph.hydro import hydro_rates, viscosity_switch_rate
from jaxspmhd.sph.operators import solve_density


class Rates(NamedTuple):
    density: jax.Array
    smoothing_length: jax.Array
    omega: jax.Array
    acceleration: jax.Array
    energy_rate: jax.Array
    alpha_rate: jax.Array
    signal_speed: jax.Array
    magnetic_rate: jax.Array
    cleaning_rate: jax.Array
    magnetic_field: jax.Array
    magnetic_divergence: jax.Array
    collisionless_acceleration: jax.Array | None = None
    raw_magnetic_field: jax.Array | None = None


def viscosity_alpha(config: Config, params: Params, state: State):
    """Per-particle viscosity: the evolved switch value, or the parameter alpha for
    constant viscosity (so alpha can be differentiated and vmapped)."""
    if config.viscosity_switch:
        return state.viscosity_alpha
    return jnp.broadcast_to(params.alpha, state.viscosity_alpha.shape).astype(
        state.viscosity_alpha.dtype
    )


def density_of(config: Config, state: State, nbr: NeighbourList, iterations=None):
    """Density, h and Omega of ``state`` with the configuration's h solve (starting
    from the state's h; ``iterations`` overrides the Newton count)."""
    return solve_density(
        config.kernel,
        state.mass,
        state.smoothing_length,
        nbr,
        config.box,
        state.position,
        h_fact=config.h_fact,
        iterations=config.newton_iterations if iterations is None else iterations,
        batch_size=config.batch_size,
        reevaluate=config.reevaluate_density if iterations is None else True,
    )


def gravity(config: Config, params: Params, state: State, time, rows=None, dark_rows=None):
    """The gravitational accelerations of the gas and of the collisionless particles
    (None without them; each entry None where no gravity acts): the external field
    at each particle, plus the self-gravity of all particles together, gas and
    collisionless, from one call of the solver on both sets.

    ``rows`` (K,) gas ids padded with N and, with collisionless particles,
    ``dark_rows`` (L,) their ids padded with M (a block timestep's active sets):
    self-gravity at those particles only, zero elsewhere."""
    dark = state.collisionless
    gas = dark_acc = None
    if config.external_acceleration is not None:
        gas = config.external_acceleration(state.position, time, params)
        if dark is not None:
            dark_acc = config.external_acceleration(dark.position, time, params)
    if config.self_gravity is not None:
        n = state.n_particles
        if rows is not None and (dark is None or dark_rows is not None):
            # padding targets particle 0 (finite values, derivatives included), dropped
            targets = jnp.where(rows < n, rows, 0)
            if dark is not None:
                m = dark.n_particles
                dark_targets = jnp.where(dark_rows < m, dark_rows + n, 0)
                targets = jnp.concatenate([targets, dark_targets])
            at = config.self_gravity(
                *state.all_particles("position", "mass"), targets=targets
            )[0]
            k = rows.shape[0]
            own = jnp.zeros_like(state.position).at[rows].set(at[:k], mode="drop")
            if dark is not None:
                dark_self = jnp.zeros_like(dark.position)
                dark_self = dark_self.at[dark_rows].set(at[k:], mode="drop")
        else:
            both = config.self_gravity(*state.all_particles("position", "mass"))[0]
            own, dark_self = both[:n], both[n:]
        gas = own if gas is None else gas + own
        if dark is not None:
            dark_acc = dark_self if dark_acc is None else dark_acc + dark_self
    if dark is not None and dark_acc is None:
        dark_acc = jnp.zeros_like(dark.position)
    return gas, dark_acc


def compute_rates(
    config: Config,
    params: Params,
    state: State,
    nbr: NeighbourList,
    time,
    scheme=HYDRO,
    rows=None,
    raw_field=None,
    dark_rows=None,
    gravity_field=None,
    force_field=None,
) -> Rates:
    """Density and h (Newton–Raphson), the scheme's B, then accelerations, du/dt,
    d alpha/dt and the induction rates.

    ``rows`` (M,) (ids padded with N), optional: the rates of those particles only
    (a block timestep's active set). Their density and force loops run over their own
    rows; every other particle keeps the state's density, h and Omega, which the
    active particles' loops read, and gets meaningless rates. The scheme's field
    loops (B = curl A and its smoothing) still run over every particle, as the active
    ones read their neighbours' B, except that with ``raw_field`` (N, 3), the other
    particles' unsmoothed B, and ``force_field`` (N, 3), their force's B (both or
    neither), the vector potential's curl and smoothing run over the active rows too
    (not with the resistivity switch, whose alpha_B every pair reads). The rates'
    ``magnetic_field`` is the force's B, ``raw_magnetic_field`` the unsmoothed B, which
    the state keeps (:func:`rate_fields`). ``dark_rows`` (L,)
    (collisionless ids padded with M), with ``rows``: the collisionless particles whose
    gravity is wanted; the others get zero. ``gravity_field``, optional: the pair
    :func:`gravity` returns, computed by the caller for these rows."""
    loops = nbr if rows is None else ActiveRows(nbr, rows)
    dens = density_of(config, state, loops)
    if rows is not None:
        active = loops.active()
        dens = type(dens)(
            *(
                jnp.where(active, new, old)
                for new, old in zip(
                    dens,
                    (state.density, state.smoothing_length, state.omega, dens.residual),
                    strict=True,
                )
            )
        )
    partial = (
        rows is not None
        and raw_field is not None
        and force_field is not None
        and not (getattr(scheme, "resistivity", False) and scheme.resistivity_switch)
    )
    if partial:
        field = scheme.field(config, params, state, dens, loops, raw_field, force_field)
    else:
        field = scheme.field(config, params, state, dens, nbr)
    magnetic_field = field.force_field if scheme.magnetic else None
    # The fast speed (sound speed without the Lorentz force) sets c_h; computed here as
    # in hydro_rates (XLA merges the two) so the induction fields exist before the loop.
    fast = eos.sound_speed(config, params, dens.density, state.internal_energy)
    if magnetic_field is not None and config.lorentz_force:
        fast = mhd.fast_speed(fast, magnetic_field, dens.density)
    hydro = hydro_rates(
        config,
        params,
        state.position,
        state.velocity,
        state.mass,
        dens.smoothing_length,
        dens.density,
        dens.omega,
        state.internal_energy,
        viscosity_alpha(config, params, state),
        loops,
        magnetic_field=magnetic_field,
        lorentz_force=config.lorentz_force,
        scheme_fields=scheme.induction_fields(config, params, state, dens, field, fast),
        induction_term=lambda a, b, pair, geom: scheme.induction_term(
            config, a, b, pair, geom
        ),
    )
    acc = hydro.acceleration if config.hydro_forces else jnp.zeros_like(hydro.acceleration)
    du = hydro.energy_rate if config.hydro_forces else jnp.zeros_like(hydro.energy_rate)
    if gravity_field is None:
        gravity_field = gravity(config, params, state, time, rows, dark_rows)
    gas_gravity, dark_gravity = gravity_field
    if gas_gravity is not None:
        acc = acc + gas_gravity
    if config.viscosity_switch:
        alpha_rate = viscosity_switch_rate(
            params,
            state.viscosity_alpha,
            hydro.velocity_divergence,
            dens.smoothing_length,
            hydro.sound_speed,
        )
    else:
        alpha_rate = jnp.zeros_like(state.viscosity_alpha)
    induction = scheme.induction_rates(
        config,
        params,
        state,
        dens,
        field,
        hydro.extra,
        hydro.velocity_divergence,
        hydro.sound_speed,
    )
    if config.eos == "adiabatic":
        du = du + induction.heating
    signal_speed = hydro.signal_speed
    if induction.resistive_rate is not None:
        # the speed for which C_cour h / v_sig = 2 C_cour / D: the explicit resistivity
        # stays stable where large-h neighbours of a dense core raise D past what the
        # hydrodynamic step resolves (their 1 / rho_b^2 weights the pair)
        signal_speed = jnp.maximum(
            signal_speed, 0.5 * dens.smoothing_length * induction.resistive_rate
        )
    return Rates(
        dens.density,
        dens.smoothing_length,
        dens.omega,
        acc,
        du,
        alpha_rate,
        signal_speed,
        induction.magnetic_rate,
        induction.cleaning_rate,
        field.force_field,
        induction.divergence,
        dark_gravity,
        field.raw_field,
    )


def timestep(params: Params, smoothing_length, signal_speed, acceleration):
    """Global dt = min(C_cour h / v_sig, C_force sqrt(h / |a|), C_cour h^2 / eta) over
    particles (v_sig holds the fast magnetosonic speed in MHD; the last limit is the
    explicit diffusion's, active for eta > 0): the minimum of
    :func:`particle_timestep`."""
    return jnp.min(particle_timestep(params, smoothing_length, signal_speed, acceleration))


def particle_timestep(params: Params, smoothing_length, signal_speed, acceleration):
    """(N,) each particle's own dt: the smallest of C_cour h / v_sig,
    C_force sqrt(h / |a|) and, for eta > 0, C_cour h^2 / eta. With the artificial
    resistivity v_sig is at least h D / 2, D its diagonal rate
    (:func:`~jaxspmhd.schemes.base.resistive_pair`): dt <= 2 C_cour / D."""
    acc = jnp.sqrt(jnp.sum(acceleration**2, axis=-1))
    tiny = jnp.finfo(acc.dtype).tiny
    dt = jnp.minimum(
        params.c_courant * (smoothing_length / signal_speed),
        params.c_force * jnp.sqrt(smoothing_length / jnp.maximum(acc, tiny)),
    )
    eta = jnp.maximum(jnp.max(jnp.asarray(params.eta)), 0.0)
    dt_diffusion = params.c_courant * smoothing_length**2 / jnp.where(eta > 0, eta, 1.0)
    return jnp.where(eta > 0, jnp.minimum(dt, dt_diffusion), dt)


def collisionless_particle_timestep(params: Params, softening, acceleration):
    """(M,) dt = C_force sqrt(epsilon / |a|) of each collisionless particle (the
    gravity-only form of the force criterion, with the softening length for h, as in
    GADGET-2, Springel 2005)."""
    acc = jnp.sqrt(jnp.sum(acceleration**2, axis=-1))
    tiny = jnp.finfo(acc.dtype).tiny
    return params.c_force * jnp.sqrt(softening / jnp.maximum(acc, tiny))


def collisionless_timestep(params: Params, softening, acceleration):
    """The smallest :func:`collisionless_particle_timestep`."""
    return jnp.min(collisionless_particle_timestep(params, softening, acceleration))


def collisionless_softening(config: Config) -> float:
    """The softening length of ``config``'s self-gravity, which sets the collisionless
    particles' timestep; an error without one."""
    softening = getattr(config.self_gravity, "softening", None)
    if softening is None:
        raise ValueError(
            "collisionless particles need Config.self_gravity, a solver with a "
            "softening (their timestep is C_force sqrt(softening / |a|))"
        )
    return softening


def run_timestep(
    config: Config,
    params: Params,
    smoothing_length,
    signal_speed,
    acceleration,
    collisionless_acceleration=None,
):
    """The run's dt: :func:`timestep` over the gas and, given the collisionless
    particles' accelerations, the smaller of it and :func:`collisionless_timestep`."""
    dt = timestep(params, smoothing_length, signal_speed, acceleration)
    if collisionless_acceleration is None:
        return dt
    softening = collisionless_softening(config)
    return jnp.minimum(
        dt, collisionless_timestep(params, softening, collisionless_acceleration)
    )


def _with_rates(state: State, rates: Rates, params: Params, config: Config) -> State:
    dark = state.collisionless
    if dark is not None:
        dark = dark.replace(acceleration=rates.collisionless_acceleration)
    dt = run_timestep(
        config,
        params,
        rates.smoothing_length,
        rates.signal_speed,
        rates.acceleration,
        None if dark is None else dark.acceleration,
    )
    return state.replace(**rate_fields(rates), dt=dt, collisionless=dark)


def rate_fields(rates: Rates) -> dict[str, jax.Array]:
    """The :class:`~jaxspmhd.core.state.State` fields that hold ``rates``, by name.
    The state keeps the unsmoothed B (B = curl A for the vector potential, the field
    the scheme evolves), not the force's kernel average of Eq. 10: the diagnostics,
    snapshots and maps report the field itself."""
    return dict(
        density=rates.density,
        smoothing_length=rates.smoothing_length,
        omega=rates.omega,
        acceleration=rates.acceleration,
        energy_rate=rates.energy_rate,
        alpha_rate=rates.alpha_rate,
        signal_speed=rates.signal_speed,
        magnetic_rate=rates.magnetic_rate,
        cleaning_rate=rates.cleaning_rate,
        magnetic_field=rates.raw_magnetic_field,
        magnetic_divergence=rates.magnetic_divergence,
    )


def initialise(
    config: Config, params: Params, state: State, nbr: NeighbourList, scheme=HYDRO
) -> State:
    """Fill the rates and the first dt of a freshly built state (solves h first).

    Imposes the prescribed velocity in kinematic mode.
    """
    if config.prescribed_velocity is not None:
        state = state.replace(
            velocity=config.prescribed_velocity(state.position, state.time, params)
        )
    rates = compute_rates(config, params, state, nbr, state.time, scheme)
    return _with_rates(state, rates, params, config)
