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


class FileSet:
    """What the headers of an IC or snapshot file set say, read without the particle data.

    Small and picklable, so that one rank can read the headers and send them to the others.
    names    : the files, in order
    counts   : (files, 6) int64, the particles of each type in each file
    datasets : {type: [dataset names]} for the types with particles
    data     : SnapshotData with the header, parameters and config of the set, no particles
    A format module subclasses it with ``read_file_rows``; ``read`` joins the files.
    """

    def __init__(self, names, counts, datasets, data):
        self.names = list(names)
        self.counts = np.asarray(counts, dtype=np.int64).reshape(len(self.names), NTYPES)
        self.datasets = datasets
        self.data = data

    def totals(self):
        return self.counts.sum(axis=0)

    def read_file_rows(self, i, ranges):
        """{type: {dataset: array}} of rows [lo, hi) of each type in ``ranges`` of file i."""
        raise NotImplementedError

    def read(self, ranges=None):
        """SnapshotData of rows [lo, hi) of each type's list over all files in file order
        (``ranges``: {type: (lo, hi)}; None: every particle, as the whole-file readers return)."""
        totals = self.totals()
        if ranges is None:
            ranges = {t: (0, int(totals[t])) for t in range(NTYPES) if totals[t] > 0}
        data = SnapshotData(header=dict(self.data.header), parameters=dict(self.data.parameters),
                            config=dict(self.data.config))
        data.header["MassTable"] = self.data.header["MassTable"].copy()
        starts = np.vstack([np.zeros(NTYPES, dtype=np.int64), np.cumsum(self.counts, axis=0)])
        pieces = {t: [] for t in ranges}
        for i in range(len(self.names)):
            local = {}
            for t, (lo, hi) in ranges.items():
                a, b = max(lo, starts[i, t]), min(hi, starts[i + 1, t])
                if b > a:
                    local[t] = (int(a - starts[i, t]), int(b - starts[i, t]))
            if local:
                for t, sets in self.read_file_rows(i, local).items():
                    pieces[t].append(sets)
        for t in ranges:
            if not pieces[t]:
                if totals[t] == 0:
                    continue
                # an empty share: no rows, but the datasets, dtypes and shapes of the type
                first = int(np.flatnonzero(self.counts[:, t])[0])
                pieces[t].append(self.read_file_rows(first, {t: (0, 0)})[t])
            chunks = pieces[t]
            data.particles[t] = {name: chunks[0][name] if len(chunks) == 1 else np.concatenate([c[name] for c in chunks])
                                 for name in chunks[0]}
        return data
