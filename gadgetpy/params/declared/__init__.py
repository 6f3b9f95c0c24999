"""Every parameter declaration, one file per owning module (plain data, no kernels)."""
from gadgetpy.params.declared import core, gravity, sph  # noqa: F401
