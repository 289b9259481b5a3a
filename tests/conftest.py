"""Test configuration: float64 available everywhere (conservation and gradient tests need
it); tests that exercise float32 make float32 arrays explicitly."""

import jax

jax.config.update("jax_enable_x64", True)
