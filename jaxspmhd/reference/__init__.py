"""Reference solutions, independent of the SPH code (numpy and scipy only)."""

from jaxspmhd.reference.riemann import exact_riemann

__all__ = ["exact_riemann"]
