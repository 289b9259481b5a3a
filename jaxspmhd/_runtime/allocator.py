"""Keep freed memory in the process instead of returning it to the system.

glibc's malloc serves every block above 32 MiB with its own ``mmap`` and unmaps it on
``free``, so each neighbour build and each call of a compiled step touches fresh pages
again. On virtual machines a page fault is expensive: a 92 MB neighbour matrix at 64^3
took 0.21-0.28 s to allocate and fill with fresh pages against 0.01 s with recycled
memory, and the step's XLA buffers pay the same (``benchmarks/``). Turning off mmap for
large blocks and the trimming of the heap top lets those blocks be reused; peak memory
is unchanged, only not returned to the system before exit.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

M_TRIM_THRESHOLD = -1  # glibc mallopt parameters (malloc.h)
M_MMAP_MAX = -4


def retain_freed_memory() -> bool:
    """Ask glibc malloc to recycle large blocks (Linux only; a no-op elsewhere or when
    ``JAXSPMHD_SYSTEM_MALLOC=1``). Returns whether the setting took effect."""
    if not sys.platform.startswith("linux") or os.environ.get("JAXSPMHD_SYSTEM_MALLOC"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # not glibc
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    ok = mallopt(M_MMAP_MAX, 0) == 1
    return ok and mallopt(M_TRIM_THRESHOLD, 2**31 - 1) == 1
