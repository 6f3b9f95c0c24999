"""Shared reading for the black-hole scene checks (scripts/bh_bondi_check.py, bh_eddington_check.py,
galaxy_collision_check.py): the details log, the run's parameters and its snapshots (the functions
live in gadgetpy/validate/metrics.py, which `gadgetpy validate` uses too)."""
import glob
import os

from gadgetpy.validate.metrics import bh_details as details  # noqa: F401
from gadgetpy.validate.metrics import bh_masses as masses  # noqa: F401
from gadgetpy.validate.metrics import run_parameters as parameters  # noqa: F401


def snapshots(out):
    return sorted(glob.glob(os.path.join(out, "snapshot_*.hdf5")))
