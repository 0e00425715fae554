"""Keep freed heap memory in the process (glibc), so per-step arrays are not faulted in anew.

A kinetic step allocates and frees the same few megabytes every time (facet rings, the flip
stack, the geometry's outputs). With glibc's default, dynamic thresholds the freed top of the
heap goes back to the kernel after each step and the next step's arrays page-fault it in again:
at N = 4096 that costs 5.3 s of system time in 45 s, 30.1 ms per step against 22.9 ms with
the thresholds fixed (``python benchmarks/profile_step.py --n 4096 --warmup 1500 --steps 10
--repeat 3``, run with and without ``MALLOC_MMAP_THRESHOLD_`` / ``MALLOC_TRIM_THRESHOLD_``).
:func:`retain_freed_memory` fixes them through ``mallopt``, once per process, when a kinetic
engine is made. The cost is that up to ``TRIM_BYTES`` of freed memory stays with the process.
Set the environment variable ``HITGEOM_MALLOPT=0`` to leave the allocator alone; on other C
libraries (macOS, musl, Windows) this does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os

#: allocations below this come from the heap (glibc's ceiling for the setting on 64-bit)
MMAP_BYTES = 32 * 1024 * 1024
#: freed memory at the top of the heap is returned to the kernel only beyond this
TRIM_BYTES = 256 * 1024 * 1024

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
_done = False


def retain_freed_memory() -> bool:
    """Fix glibc's mmap and trim thresholds (once); True if they were set."""
    global _done
    if _done:
        return True
    if os.environ.get("HITGEOM_MALLOPT", "1") == "0":
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    _done = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_BYTES)) and bool(mallopt(_M_TRIM_THRESHOLD, TRIM_BYTES))
    return _done
