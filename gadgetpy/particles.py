"""Particles: one structure of arrays for all types, stored type by type.

All particles live in flat arrays ordered by type (all of type 0, then type 1, ... 5), so a type
is a contiguous slice and the gravity tree sees every particle at once. Fields carried by one
type only (``u`` for gas, ...) are arrays of that type's length, aligned with its slice.

    p.npart        int64[6] particle count per type
    p.offsets      int64[7] start of each type; type t is p.offsets[t]:p.offsets[t+1]
    p.pos, p.vel   (N,3) float64      p.mass (N,) float64     p.ids (N,) uint64
    p.ptype        (N,) int8          p.acc (N,3) float64     p.u (N_gas,) float64, ...
    p.of_type(t, "pos")  the view of a field for type t
"""
import numpy as np

from gadgetpy import fields as fieldtable
from gadgetpy.io.snapdata import NTYPES


class Particles:
    def __init__(self, npart):
        self.npart = np.asarray(npart, dtype=np.int64).copy()
        if self.npart.shape != (NTYPES,):
            raise ValueError("npart must have 6 entries")
        self.offsets = np.zeros(NTYPES + 1, dtype=np.int64)
        self.offsets[1:] = np.cumsum(self.npart)
        self.ptype = np.repeat(np.arange(NTYPES, dtype=np.int8), self.npart)
        self._fields = []
        for field in fieldtable.table().values():
            if field.name in ("pos", "vel", "ids", "mass", "u", "acc"):
                self.allocate(field.name)

    @property
    def n(self):
        return int(self.offsets[-1])

    def slice(self, ptype):
        return slice(int(self.offsets[ptype]), int(self.offsets[ptype + 1]))

    def count_for(self, field):
        if field.per_type():
            return int(self.npart[field.types[0]])
        return self.n

    def allocate(self, name):
        """Create a field from the table (zeros), if it does not exist yet; return the array."""
        if name in self._fields:
            return getattr(self, name)
        field = fieldtable.table()[name]
        array = np.zeros(field.shape(self.count_for(field)), dtype=field.dtype)
        setattr(self, name, array)
        self._fields.append(name)
        return array

    def has(self, name):
        return name in self._fields

    def field_names(self):
        return list(self._fields)

    def of_type(self, ptype, name):
        """The part of a field that belongs to particle type ``ptype`` (a view)."""
        field = fieldtable.table()[name]
        array = getattr(self, name)
        if ptype not in field.types:
            raise KeyError(f"field {name} is not carried by particle type {ptype}")
        if field.per_type():
            return array
        return array[self.slice(ptype)]
