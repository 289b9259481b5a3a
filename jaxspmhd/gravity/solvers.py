"""Self-gravity solvers as static, hashable objects for ``Config.self_gravity``: called
inside the step as ``solver(position, mass) -> (acceleration (N, 3), potential (N,))``,
so gravity is part of the traced run (``jit``, ``vmap``, ``grad`` through it). With
``targets`` (M,) indices, the values at those particles only, (M, 3) and (M,): a block
timestep's active set."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from jaxspmhd.gravity.direct import DEFAULT_CHUNK, direct_gravity
from jaxspmhd.gravity.tree import tree_gravity


def _check_softening_and_constant(softening: float, gravitational_constant: float):
    """The checks every solver makes of its softening and G."""
    if not softening > 0:
        raise ValueError(f"softening must be > 0, got {softening}")
    if not gravitational_constant > 0:
        raise ValueError(
            f"gravitational_constant must be > 0, got {gravitational_constant}"
        )


@dataclass(frozen=True)
class DirectGravity:
    """Direct summation (:func:`~jaxspmhd.gravity.direct.direct_gravity`) with one
    Plummer-equivalent ``softening`` for every particle and the gravitational constant
    in code units; O(N^2), the reference and the solver for small N."""

    softening: float
    gravitational_constant: float = 1.0
    chunk: int = DEFAULT_CHUNK

    def __post_init__(self):
        _check_softening_and_constant(self.softening, self.gravitational_constant)

    def __call__(self, position, mass, targets=None):
        # O(M N): only the targets' rows are summed
        return direct_gravity(
            position,
            mass,
            self.softening,
            self.gravitational_constant,
            targets=targets,
            chunk=self.chunk,
        )


@dataclass(frozen=True)
class TreeGravity:
    """Barnes-Hut tree with quadrupoles and group walks
    (:func:`~jaxspmhd.gravity.tree.tree_gravity`), O(N log N): opening angle ``theta``,
    ``leaf_size`` particles per leaf, targets walked in groups of ``group_size``, and
    per-group list capacities. A group whose lists overflow gets non-finite
    accelerations, so a run stops on it; raise the capacities then."""

    softening: float
    gravitational_constant: float = 1.0
    theta: float = 0.6
    leaf_size: int = 8
    group_size: int = 32
    far_capacity: int = 4096
    near_capacity: int = 4096
    # its cost follows the groups holding a target, not the length of ``targets``
    cost_follows_targets: ClassVar[bool] = True

    def __post_init__(self):
        _check_softening_and_constant(self.softening, self.gravitational_constant)
        if not 0 < self.theta < 1:
            raise ValueError(f"theta must be in (0, 1), got {self.theta}")
        for name in ("leaf_size", "group_size", "far_capacity", "near_capacity"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")

    def __call__(self, position, mass, targets=None):
        # only the groups holding a target are walked and evaluated
        return tree_gravity(
            position,
            mass,
            self.softening,
            self.gravitational_constant,
            theta=self.theta,
            leaf_size=self.leaf_size,
            group_size=self.group_size,
            far_capacity=self.far_capacity,
            near_capacity=self.near_capacity,
            targets=targets,
        )
