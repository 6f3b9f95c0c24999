"""The process heap of a run: freed arrays are reused, not handed back to the kernel each time.

glibc's malloc serves allocations above its mmap threshold (128 KB, rising to at most 32 MB
with use) by fresh mmap()s and unmaps them when freed, and gives the top of the heap back to the
kernel beyond its trim threshold. A run allocates the same large temporaries every step (the
mesh of TreePM: ~2 MB arrays at 64^3, a dozen per mesh computation; the tree and the walk's
outputs), so each step paid their pages again in page faults and zeroing in the kernel: the
32^3 box spent 8-18 s of system time per run (docs/benchmarks.md, "The cosmological box's
cost"). GADGET keeps one block of MaxMemSize for the run; here glibc is told (mallopt) to serve
allocations below MMAP_THRESHOLD from its heap and to keep up to TRIM_THRESHOLD of free memory:
a run's memory stays at its peak instead of being returned between steps. Nothing else changes
(allocation does not change any value). Elsewhere than on glibc this does nothing.
"""
import ctypes
import ctypes.util

MMAP_THRESHOLD = 256 << 20  # bytes: allocations below this come from the heap
TRIM_THRESHOLD = 1 << 30  # bytes of free memory at the heap's top kept for reuse
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc's malloc.h
_done = False


def reuse_freed_memory():
    """Once per process: glibc's mallopt as the module docstring says. Returns whether it applied."""
    global _done
    if _done:
        return True
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    _done = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD))
    return _done
