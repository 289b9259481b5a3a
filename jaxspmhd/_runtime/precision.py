"""Floating-point precision switch.

float32 is the default. float64 needs JAX's x64 mode, which must be on before float64
arrays are made: ``jaxspmhd.enable_float64()`` (or ``JAX_ENABLE_X64=1`` in the
environment) turns it on; problems built with ``dtype="float64"`` turn it on themselves.
"""

from __future__ import annotations

import jax


def enable_float64() -> None:
    """Switch JAX to 64-bit mode (idempotent)."""
    jax.config.update("jax_enable_x64", True)


def float64_enabled() -> bool:
    return bool(jax.config.read("jax_enable_x64"))


def require(dtype: str) -> None:
    """Make ``dtype`` ('float32' or 'float64') usable."""
    if dtype == "float64" and not float64_enabled():
        enable_float64()
