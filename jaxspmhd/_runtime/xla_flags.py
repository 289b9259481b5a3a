"""XLA options the pair loops need on the CPU, set when jaxspmhd is imported.

XLA:CPU (jaxlib 0.10 and later) hands reductions to YNNPACK kernels ("ynn fusions"), so
every pair sum splits into many separate kernels that each write their (chunk, K)
intermediate to memory. With those fusions off, XLA emits the loops itself, and the
pair loops are about twice as fast (docs/performance.md). The flag is added to
``XLA_FLAGS`` unless the user's flags already name it or ``JAXSPMHD_KEEP_XLA_FLAGS=1``;
it only takes effect if JAX has not started its CPU backend before jaxspmhd is
imported.
"""

from __future__ import annotations

import os
from importlib import metadata

YNN_FLAG = "--xla_cpu_experimental_ynn_fusion_type"
FIRST_JAXLIB_WITH_FLAG = (0, 10)  # the oldest release checked to know the flag


def _jaxlib_version() -> tuple[int, ...]:
    try:
        text = metadata.version("jaxlib")
    except metadata.PackageNotFoundError:
        return (0,)
    parts = []
    for piece in text.split(".")[:3]:
        digits = "".join(ch for ch in piece if ch.isdigit())
        parts.append(int(digits) if digits else 0)
    return tuple(parts)


def configure() -> bool:
    """Turn off XLA:CPU's YNNPACK fusions (unknown XLA flags abort the process, so only
    on jaxlib releases known to have the flag). Returns whether the flag was added."""
    if os.environ.get("JAXSPMHD_KEEP_XLA_FLAGS"):
        return False
    flags = os.environ.get("XLA_FLAGS", "")
    if YNN_FLAG in flags or _jaxlib_version() < FIRST_JAXLIB_WITH_FLAG:
        return False
    os.environ["XLA_FLAGS"] = f"{flags} {YNN_FLAG}=".strip()
    return True
