"""gadgetpy: a Gadget-style cosmological N-body + SPH code in Python."""
__version__ = "0.1.0"

from gadgetpy import kernel_cache as _kernel_cache

_kernel_cache.configure()  # before any kernel is defined: numba's cache keyed by the package's source
