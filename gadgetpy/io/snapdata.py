"""The format-neutral content of a GADGET IC or snapshot.

Every reader (HDF5, binary format 1 and 2) returns a ``SnapshotData`` and every writer takes
one, so converting between formats is read + write and no format module knows another.
Datasets keep GADGET-4's HDF5 names (``Coordinates``, ``Velocities``, ``ParticleIDs``,
``Masses``, ``InternalEnergy``, ``Density``, ``SmoothingLength``, ...) and the values stored in
the file (code units, GADGET's velocity convention), in the dtype they were stored with.
"""
from dataclasses import dataclass, field

import numpy as np

NTYPES = 6

# Header attributes every SnapshotData carries (GADGET-4 names); readers fill what the file has.
HEADER_DEFAULTS = {
    "Time": 0.0,
    "Redshift": 0.0,
    "BoxSize": 0.0,
    "Omega0": 0.0,
    "OmegaLambda": 0.0,
    "HubbleParam": 1.0,
    "Flag_Sfr": 0,
    "Flag_Cooling": 0,
    "Flag_Feedback": 0,
    "Flag_StellarAge": 0,
    "Flag_Metals": 0,
    "Flag_Entropy_ICs": 0,
}


@dataclass
class SnapshotData:
    """Particles of types 0..5 and the header, as one whole (all files of a set joined).

    header    : dict with at least the keys of HEADER_DEFAULTS and ``MassTable`` (6 floats).
    particles : {type: {dataset name: array}}, only for types with particles; every array's
                first dimension is that type's particle count.
    parameters, config : the /Parameters and /Config attributes when the file has them.
    """

    header: dict = field(default_factory=dict)
    particles: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)
    config: dict = field(default_factory=dict)

    def __post_init__(self):
        for key, value in HEADER_DEFAULTS.items():
            self.header.setdefault(key, value)
        self.header.setdefault("MassTable", np.zeros(NTYPES))
        self.header["MassTable"] = np.asarray(self.header["MassTable"], dtype=np.float64)

    def npart(self):
        """Particle count of each type (int64 array of 6), from the ParticleIDs or Coordinates rows."""
        counts = np.zeros(NTYPES, dtype=np.int64)
        for ptype, datasets in self.particles.items():
            for name in ("ParticleIDs", "Coordinates"):
                if name in datasets:
                    counts[ptype] = len(datasets[name])
                    break
        return counts

    def types(self):
        return sorted(t for t, n in enumerate(self.npart()) if n > 0)
