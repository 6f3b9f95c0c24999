"""gadgetpy.heap: a run asks glibc to keep freed memory for reuse (docs/benchmarks.md, "The
cosmological box's cost")."""
import platform

import pytest

from gadgetpy import heap


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="mallopt is glibc's")
def test_mallopt_applies_on_glibc_and_once():
    """mallopt returns 1 for a parameter it accepts and 0 otherwise (glibc manual): a wrong
    parameter number or argument type would return 0 or raise."""
    assert heap.reuse_freed_memory() is True
    assert heap.reuse_freed_memory() is True  # a second call does nothing more
