"""Scenes of the blastwave tests, built on the star formation tests' lattice box
(tests/starformation/sfbox.py): primordial gas in a periodic 1 kpc box, no gravity, no UV
background, free-fall star formation (MULTIPHASE: false) and blastwave feedback."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "starformation"))

import sfbox  # noqa: E402
from sfbox import UNITS, assert_same_bits, read, run  # noqa: E402,F401

MYR = sfbox.SEC_PER_MEGAYEAR / UNITS.time  # 1 Myr in code time


def box(tmp_path, n=8, nh=4.0, t_end_myr=20.0, dt_myr=1.0, snap_myr=None, jitter=0.3, extra=None):
    """sfbox's lattice with star formation at SfrEfficiency rho / t_ff above CritPhysDensity = 1
    cm^-3 and BLASTWAVE_FEEDBACK on (``extra`` overrides)."""
    values = dict(MULTIPHASE=False, CritPhysDensity=1.0, SfrEfficiency=0.1, BLASTWAVE_FEEDBACK=True)
    values.update(extra or {})
    return sfbox.box(tmp_path, n=n, nh=nh, t_end_myr=t_end_myr, dt_myr=dt_myr, snap_myr=snap_myr, jitter=jitter,
                     extra=values)
