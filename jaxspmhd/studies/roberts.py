"""The growth rate of the kinematic Roberts-flow dynamo (``roberts-flow``, paper
Sect. 3.2) as a differentiable, vmappable function of eta and U0.

The run is :func:`jaxspmhd.simulate` with a fixed step, so its step sequence does not
depend on (eta, U0) and the derivative is exact for the discrete run
(docs/method.md). The growth rate is the least-squares slope of log E_B over the
``window`` of times, E_B = sum m |B|^2 / (2 rho): the magnetic energy's rate, twice the
field's (the reference :mod:`jaxspmhd.reference.roberts` gives the field's sigma).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxspmhd._runtime.precision import require
from jaxspmhd.core.errors import InputError
from jaxspmhd.integration.simulate import Capacities, simulate
from jaxspmhd.problems import build_setup
from jaxspmhd.run.setup import settled_dt

DEFAULT_WINDOW = (0.05, 0.2)
_SETUPS: dict = {}


def _setup(n: int, planar: bool, scheme: str, dtype: str, options=()):
    """The set-up, its capacities and its fixed step, built once per resolution and
    set of further ``options`` ((name, value) pairs of ``roberts-flow`` options)."""
    key = (n, planar, scheme, dtype, tuple(sorted(options)))
    if key not in _SETUPS:
        # Concrete arrays even when first called inside a trace (jit of the study).
        with jax.ensure_compile_time_eval():
            _SETUPS[key] = _build(n, planar, scheme, dtype, dict(options))
    return _SETUPS[key]


def _build(n: int, planar: bool, scheme: str, dtype: str, options: dict):
    setup = build_setup(
        "roberts-flow",
        **{
            "n": n,
            "planar": planar,
            "scheme": scheme,
            "dtype": dtype,
            "relax_time": 0.0,
            **options,
        },
    )
    capacities = Capacities.for_state(setup.config, setup.state, margin=1.0)
    return setup, capacities, stable_step(setup)


def stable_step(setup, safety: float = 0.5) -> float:
    """Half the adaptive step of the set-up at its default parameters (U0 = 16 pi,
    eta = 0.04): a fixed dt that stays stable for U0 up to about twice the default.
    The signal speed in kinematic mode is c_s + beta max(-v_ab . r_hat, 0), so it
    grows with U0."""
    return safety * settled_dt(setup)


def roberts_history(
    eta,
    u0,
    *,
    n: int = 16,
    planar: bool = False,
    scheme: str = "vector-potential",
    window: tuple[float, float] = DEFAULT_WINDOW,
    points: int = 16,
    dt: float | None = None,
    dtype: str = "float64",
    batch_axis: str | None = None,
    options: Mapping[str, Any] | None = None,
):
    """The run of :func:`roberts_growth_rate`: (times, E_B at those times, flags),
    the times ``points`` equal steps over ``window`` (t = 0 is the seeding)."""
    extra = tuple((options or {}).items())
    setup, capacities, default_dt = _setup(int(n), bool(planar), scheme, dtype, extra)
    step = default_dt if dt is None else float(dt)
    t0, t1 = float(window[0]), float(window[1])
    if not 0.0 <= t0 < t1:
        raise InputError(f"roberts_growth_rate: window must be 0 <= t0 < t1, got {window}")
    times = np.linspace(t0, t1, int(points))
    gaps = np.diff(np.concatenate([[0.0], times]))
    max_steps = int(math.ceil(gaps.max() / step)) + 1
    params = setup.params.replace(
        eta=jnp.asarray(eta, setup.params.eta.dtype),
        flow_speed=jnp.asarray(u0, setup.params.flow_speed.dtype),
    )
    result = simulate(
        setup.config,
        setup.scheme,
        setup.state,
        params,
        times,
        capacities=capacities,
        max_steps=max_steps,
        dt=step,
        batch_axis=batch_axis,
    )
    return result.history["t"], result.history["E_mag"], result.flags


def roberts_growth_rate(
    eta,
    u0,
    *,
    n: int = 16,
    planar: bool = False,
    scheme: str = "vector-potential",
    window: tuple[float, float] = DEFAULT_WINDOW,
    points: int = 16,
    dt: float | None = None,
    dtype: str = "float64",
    batch_axis: str | None = None,
    options: Mapping[str, Any] | None = None,
):
    """Exponential growth rate of the magnetic energy of the kinematic Roberts flow.

    Runs ``roberts-flow`` at ``n`` particles per unit length (the sign-corrected sine
    seed at t = 0; by default the lattice at rest and the Eulerian induction equation,
    so U0 enters only through the flow) with the fixed step ``dt`` (default
    :func:`stable_step`); ``options`` sets further ``roberts-flow`` options by name
    (``{"particles": "flow"}``, ``{"resistivity": "off"}`` for direct induction),
    and returns the least-squares slope of log E_B against t over ``points`` times
    spanning ``window`` (default 0.05 to 0.2).
    Differentiable in ``eta`` and ``u0`` (reverse and forward mode) and vmappable over
    them. Neighbour capacities are fixed at twice the initial counts (with
    ``particles="flow"`` the flow bunches the particles); a run that needed more
    returns NaN rather than a wrong rate (check
    with :func:`roberts_history`'s flags). Under ``jax.vmap(..., axis_name=name)``
    pass ``batch_axis=name``: the members then share their neighbour list and loop
    predicates (:func:`~jaxspmhd.integration.simulate.simulate`).
    """
    times, energy, flags = roberts_history(
        eta,
        u0,
        n=n,
        planar=planar,
        scheme=scheme,
        window=window,
        points=points,
        dt=dt,
        dtype=dtype,
        batch_axis=batch_axis,
        options=options,
    )
    _, capacities, _ = _setup(
        int(n), bool(planar), scheme, dtype, tuple((options or {}).items())
    )
    log_e = jnp.log(energy)
    t = times - jnp.mean(times)
    slope = jnp.sum(t * (log_e - jnp.mean(log_e))) / jnp.sum(t * t)
    fitted = (
        (flags.required_capacity <= capacities.capacity)
        & (flags.required_cell_capacity <= capacities.cell_capacity)
        & ~flags.cell_too_small
        & ~flags.list_invalid
        & ~flags.not_finite
        & ~flags.steps_exhausted
    )
    return jnp.where(fitted, slope, jnp.nan)


class EtaFit(NamedTuple):
    """Result of :func:`fit_eta`: the fitted eta, its growth rate, and per iteration
    the eta tried, its rate and the loss."""

    eta: float
    rate: float
    iterations: int
    etas: list[float]
    rates: list[float]
    losses: list[float]


def fit_eta(
    target_rate: float,
    eta0: float = 0.06,
    *,
    u0: float = 16 * math.pi,
    iterations: int = 12,
    tolerance: float = 1e-3,
    max_change: float = 0.25,
    **run,
) -> EtaFit:
    """The eta whose :func:`roberts_growth_rate` is ``target_rate``, by optax.

    Minimises L(u) = ((sigma(e^u) - target) / target)^2 / 2 over u = log eta with
    L-BFGS curvature (``optax.scale_by_lbfgs``; in one variable a secant method on dL/du)
    and each update clipped to ``max_change`` in log eta, so a first step taken before
    any curvature is known cannot leave the range where the run is stable. The
    derivative comes from forward mode (``jax.jvp``: one parameter, one pass). Stops when
    |sigma - target| <= ``tolerance`` |target| or after ``iterations`` evaluations.
    ``run``: keyword arguments of :func:`roberts_growth_rate` (n, window, dt, ...).
    """
    import optax

    target = float(target_rate)
    if not math.isfinite(target) or target == 0.0:
        raise InputError(f"fit_eta: target_rate must be finite and non-zero, got {target}")
    if not eta0 > 0.0:
        raise InputError(f"fit_eta: eta0 must be > 0, got {eta0}")

    @jax.jit
    def loss_and_grad(u):
        def residual(u):
            return (roberts_growth_rate(jnp.exp(u), u0, **run) - target) / target

        r, dr = jax.jvp(residual, (u,), (jnp.ones_like(u),))
        return 0.5 * r * r, r * dr, target * (1.0 + r)

    optimiser = optax.chain(
        optax.scale_by_lbfgs(), optax.scale(-1.0), optax.clip(max_change)
    )
    dtype = run.get("dtype", "float64")
    require(dtype)
    u = jnp.log(jnp.asarray(eta0, dtype))
    opt_state = optimiser.init(u)
    etas, rates, losses = [], [], []
    for _ in range(int(iterations)):
        loss, grad, rate = loss_and_grad(u)
        etas.append(float(jnp.exp(u)))
        rates.append(float(rate))
        losses.append(float(loss))
        if not math.isfinite(float(loss)):
            raise InputError(
                f"fit_eta: the run at eta = {etas[-1]:.4g} gave no growth rate"
            )
        if abs(rates[-1] - target) <= tolerance * abs(target):
            break
        updates, opt_state = optimiser.update(grad, opt_state, u)
        u = optax.apply_updates(u, updates)
    return EtaFit(etas[-1], rates[-1], len(etas), etas, rates, losses)
