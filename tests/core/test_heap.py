"""gadgetpy.heap: a run asks glibc to keep freed memory for reuse (docs/benchmarks.md, "The
cosmological box's cost")."""
import ctypes
import platform

import numpy as np
import pytest

from gadgetpy import heap


class _Mallinfo2(ctypes.Structure):  # glibc >= 2.33, malloc.h
    _fields_ = [(name, ctypes.c_size_t) for name in ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks",
                                                     "fsmblks", "uordblks", "fordblks", "keepcost")]


def _mmapped_bytes():
    libc = ctypes.CDLL("libc.so.6")
    libc.mallinfo2.restype = _Mallinfo2
    return libc.mallinfo2().hblkhd


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc" or
                    tuple(int(x) for x in platform.libc_ver()[1].split(".")[:2]) < (2, 33),
                    reason="mallopt is glibc's; mallinfo2 needs glibc 2.33")
def test_large_arrays_come_from_the_heap():
    """A 64 MB array is above glibc's largest dynamic mmap threshold (32 MB): without the mallopt
    it is a fresh mmap, and the bytes in mmapped blocks (mallinfo2's hblkhd) grow by 64 MB while
    it lives. With MMAP_THRESHOLD 256 MB it comes from the heap: they do not grow."""
    assert heap.reuse_freed_memory() is True
    before = _mmapped_bytes()
    a = np.ones(64 << 17)
    during = _mmapped_bytes()
    del a
    assert during - before < (64 << 20)
