"""Neighbour management of a run: host-side list builds with stable shapes (so the
step compiles once), the skin that widens when one step outruns it, and the settling
of a fresh state (h solved and rates filled on a list that covers the solved h)."""

from __future__ import annotations

import time as wallclock

import jax

from jaxspmhd.core.errors import SimulationError
from jaxspmhd.core.state import Config, Params, State
from jaxspmhd.integration import initialise
from jaxspmhd.neighbours.lists import (
    NeighbourList,
    build_neighbour_list,
    grown_capacity,
    is_valid,
)


class NeighbourManager:
    """Builds neighbour lists with stable shapes (one compiled step): the row capacity
    is fixed at the first build, the flat overflow list regrows when it overflows, and
    the skin widens when a single step outruns it."""

    def __init__(
        self,
        config: Config,
        capacity: int | None = None,
        extra_capacity: int | None = None,
        predict=None,
    ):
        self.config = config
        self.capacity = capacity
        self.extra_capacity = extra_capacity
        self.skin = config.skin
        self.predict = predict
        self.builds = 0
        self.build_seconds = 0.0

    def build(self, state: State, t_stop=None) -> NeighbourList:
        """A list for ``state`` with the manager's shapes. Shapes change (and the step
        recompiles) only when the spilled pairs outgrow the flat list: then the rows
        grow to the length the counts now call for (neighbours.row_capacity) if that
        is longer, and the flat list grows otherwise, so a deforming flow settles on
        one shape after a few builds.

        With ``t_stop`` (and the manager's ``predict(state, t_stop)``, the next step's
        drift), the list is built at the positions where the next step evaluates its
        rates, so its skin need not cover that step's motion."""
        t0 = wallclock.perf_counter()
        n = int(state.n_particles)
        position = state.position
        if t_stop is not None and self.predict is not None:
            position = self.predict(state, t_stop)

        def search(capacity, extra_capacity):
            return self._search(position, state.smoothing_length, capacity, extra_capacity)

        while True:
            nbr = search(self.capacity, self.extra_capacity)
            spill = int(nbr.extra_pairs)
            if nbr.overflowed and self.capacity is not None:
                best = search(None, None).capacity
                if best > self.capacity:
                    self.capacity = max(best, self.capacity + self._row_step())
                    continue
            self.capacity = nbr.capacity
            if nbr.overflowed or self.extra_capacity is None:
                # Room for the spill to double, and at least 0.625 pairs per particle:
                # every pair loop scans the whole flat list, so a lattice's few
                # spilled pairs keep it short (docs/performance.md).
                self.extra_capacity = max(
                    nbr.extra_capacity,
                    grown_capacity(2 * spill, 1024),
                    grown_capacity(n // 2, 1024),
                )
                if nbr.extra_capacity != self.extra_capacity:
                    continue  # the same list with its lasting shape: one compilation
            break
        self.builds += 1
        self.build_seconds += wallclock.perf_counter() - t0
        return nbr

    def _search(self, position, smoothing_length, capacity, extra_capacity):
        return build_neighbour_list(
            position,
            smoothing_length,
            self.config.box,
            self.config.kernel.support,
            self.skin,
            capacity,
            extra_capacity,
            method=self.config.neighbour_search,
        )

    def search(self, position, smoothing_length, capacity: int, extra_capacity: int):
        """One host search with fixed shapes, counted in ``builds``: the list a compiled
        chunk of the driver rebuilds through ``jax.pure_callback``
        (:func:`~jaxspmhd.neighbours.callback.traced_host_list`) when its steps leave
        the skin. The skin is read at each call, so a widened skin needs no
        recompilation."""
        t0 = wallclock.perf_counter()
        nbr = self._search(position, smoothing_length, capacity, extra_capacity)
        self.builds += 1
        self.build_seconds += wallclock.perf_counter() - t0
        return nbr

    def overflowed(self, nbr: NeighbourList) -> jax.Array:
        """Traced check of a list rebuilt inside a chunk: whether its spill outgrew the
        flat list (the chunk then stops and the host builds with new shapes)."""
        return nbr.extra_pairs > nbr.extra_capacity

    def reset_shapes(self) -> None:
        """Let the next build choose the row and flat-list lengths afresh (after
        settling: lists of the set-up's first guess of h can be much longer than those
        of the solved h, and the step is compiled only for the lists that follow)."""
        self.capacity = None
        self.extra_capacity = None

    def grow(self) -> None:
        """Longer rows and twice the flat list, for a chunk whose traced rebuilds
        outgrew the shapes at positions no host build saw (within a cycle of block
        timesteps, whose substeps rebuild the list at their own positions)."""
        if self.capacity is not None:
            self.capacity += max(8, self._row_step())
        if self.extra_capacity is not None:
            self.extra_capacity *= 2

    def _row_step(self) -> int:
        """The least growth of the rows: 4, or an eighth of them under block timesteps,
        whose step compiles one branch per active-set capacity, so each new shape
        costs several times a global step's compilation (docs/performance.md)."""
        if self.config.timestep_levels and self.capacity is not None:
            return max(4, self.capacity // 8)
        return 4

    def widen_skin(self) -> None:
        self.skin *= 1.5


def settle(
    config: Config,
    params: Params,
    state: State,
    nbrs: NeighbourManager,
    init=None,
    max_rounds: int = 8,
):
    """Solve h and fill the rates, rebuilding the list until it covers the solved h.
    Returns the settled state (the run builds its first list at the first step's
    drifted positions)."""
    init = init or jax.jit(lambda s, p, n: initialise(config, p, s, n))
    nbr = nbrs.build(state)
    for _ in range(max_rounds):
        new = init(state, params, nbr)
        if bool(
            is_valid(
                nbr, new.position, new.smoothing_length, config.box, config.kernel.support
            )
        ):
            nbrs.reset_shapes()
            return new
        state = state.replace(smoothing_length=new.smoothing_length)
        nbr = nbrs.build(state)
    raise SimulationError(
        "smoothing lengths did not converge while settling the initial "
        "state; check the particle distribution and masses"
    )
