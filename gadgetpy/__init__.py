"""gadgetpy: a Gadget-style cosmological N-body + SPH code in Python."""
__version__ = "0.1.0"
