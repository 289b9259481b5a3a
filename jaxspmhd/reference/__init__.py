"""Reference solutions, independent of the SPH code (numpy only)."""

from .riemann import exact_riemann

__all__ = ["exact_riemann"]
