"""Particles: one structure of arrays for all types, stored type by type.

All particles live in flat arrays ordered by type (all of type 0, then type 1, ... 5), so a type
is a contiguous slice and the gravity tree sees every particle at once. Every array is a row of
the field table (``gadgetpy.fields``): a field carried by one type only (``u`` for gas, ...) is an
array of that type's length, aligned with its slice; a field of several types spans all
particles.

    p.npart        int64[6] particle count per type
    p.offsets      int64[7] start of each type; type t is p.offsets[t]:p.offsets[t+1]
    p.pos, p.vel   (N,3) float64      p.mass (N,) float64     p.ids (N,) uint64
    p.ptype        (N,) int8          p.acc (N,3) float64     p.u (N_gas,) float64, ...
    p.of_type(t, "pos")  the view of a field for type t

One primitive changes the particle set, ``rebuild(source, ptype, new=...)``: each new row is an
old particle (``source`` >= 0, possibly of another type now) or a new one (``source`` = -1,
values from ``new`` or the fields' defaults). ``take`` (reorder, select), ``remove``, ``add``
and ``change_type`` are rebuilds; the particle lifecycle (``gadgetpy.lifecycle``) batches a
step's births, deaths and conversions into one.
"""
import numpy as np

from gadgetpy import fields as fieldtable
from gadgetpy.io.snapdata import NTYPES

CORE_FIELDS = ("pos", "vel", "ids", "mass", "u", "acc")


class Particles:
    def __init__(self, npart, allocate_core=True):
        self.npart = np.asarray(npart, dtype=np.int64).copy()
        if self.npart.shape != (NTYPES,):
            raise ValueError("npart must have 6 entries")
        self.offsets = np.zeros(NTYPES + 1, dtype=np.int64)
        self.offsets[1:] = np.cumsum(self.npart)
        self.ptype = np.repeat(np.arange(NTYPES, dtype=np.int8), self.npart)
        self._fields = []
        if allocate_core:
            for name in CORE_FIELDS:
                self.allocate(name)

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
        """Create a field from the table (its default value), if it does not exist yet; return the array."""
        if name in self._fields:
            return getattr(self, name)
        field = fieldtable.table()[name]
        array = np.full(field.shape(self.count_for(field)), field.default, dtype=field.dtype)
        setattr(self, name, array)
        self._fields.append(name)
        return array

    def set_field(self, name, array):
        """Attach an array as field ``name`` (shape checked against the table)."""
        field = fieldtable.table()[name]
        array = np.asarray(array, dtype=field.dtype)
        if array.shape != field.shape(self.count_for(field)):
            raise ValueError(f"field {name}: shape {array.shape}, expected {field.shape(self.count_for(field))}")
        setattr(self, name, array)
        if name not in self._fields:
            self._fields.append(name)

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

    # ------------------------------------------------------------------ changes of the set
    def rebuild(self, source, ptype, new=None):
        """A new Particles whose row k is old particle ``source[k]`` now of type ``ptype[k]``, or,
        where source[k] = -1, a new particle whose fields come from ``new`` ({name: values of
        the new rows, in order}; fields not given: the old row's values if the new particle
        clones one -- see ``add`` -- else the field's default). Rows must be ordered by type.

        A field keeps a particle's value when both its old and its new type carry it (unless the
        table says on_type_change="reset"); a field the new type carries and the old did not
        starts at the default. The set of fields stays the same (a per-type field of a type
        that had no particles is kept, empty)."""
        source = np.asarray(source, dtype=np.int64)
        ptype = np.asarray(ptype, dtype=np.int8)
        if len(ptype) and np.any(np.diff(ptype) < 0):
            raise ValueError("rebuild: rows must be ordered by type")
        new = new or {}
        npart = np.bincount(ptype, minlength=NTYPES).astype(np.int64)
        out = Particles(npart, allocate_core=False)
        old_type = np.where(source >= 0, self.ptype[np.maximum(source, 0)], -1) if len(source) else \
            np.zeros(0, dtype=np.int8)
        fresh = np.flatnonzero(source < 0)
        table = fieldtable.table()
        carried_by = {}  # field.types -> (new row's type carries it, old row's type carried it)
        for name in self._fields:
            field = table[name]
            old = getattr(self, name)
            if field.per_type():
                t = field.types[0]
                rows = slice(int(out.offsets[t]), int(out.offsets[t + 1]))
                src = source[rows]
                keep = old_type[rows] == t  # carried before and after (a per-type field has one type)
                array = np.full(field.shape(int(npart[t])), field.default, dtype=field.dtype)
                if keep.all():
                    array[...] = old[src - self.offsets[t]]
                elif keep.any():
                    array[keep] = old[src[keep] - self.offsets[t]]
                if name in new and len(fresh):
                    array[src < 0] = _rows_for(new[name], fresh, int(out.offsets[t]), int(out.offsets[t + 1]))
            else:
                types = tuple(field.types)
                if types not in carried_by:
                    carried_by[types] = (np.isin(ptype, types), (source >= 0) & np.isin(old_type, types))
                carried, carried_before = carried_by[types]
                keep = carried & carried_before
                if field.on_type_change == "reset":
                    keep &= old_type == ptype
                if keep.all():
                    array = old[source] if len(source) else np.zeros_like(old[:0])
                else:
                    array = np.full(field.shape(len(source)), field.default, dtype=field.dtype)
                    array[keep] = old[source[keep]]
                if name in new and len(fresh):
                    array[fresh] = new[name]
            out.set_field(name, array)
        for name in new:
            if name not in self._fields:
                raise KeyError(f"rebuild: new values for field {name}, which these particles do not have")
        return out

    def take(self, index):
        """The particles ``index`` (any order within a type; types must stay in order)."""
        index = np.asarray(index, dtype=np.int64)
        return self.rebuild(index, self.ptype[index])

    def remove(self, index):
        keep = np.ones(self.n, dtype=np.bool_)
        keep[np.asarray(index, dtype=np.int64)] = False
        return self.take(np.flatnonzero(keep))

    def change_type(self, index, new_type):
        """Particles ``index`` become type ``new_type`` (each moves to the end of its new type's
        block, in the order given)."""
        index = np.asarray(index, dtype=np.int64)
        ptype = self.ptype.copy()
        ptype[index] = new_type
        moved = np.zeros(self.n, dtype=np.bool_)
        moved[index] = True
        rank = np.empty(self.n, dtype=np.int64)  # stayers first (in order), then the converted
        rank[~moved] = np.arange(self.n - len(index))
        rank[index] = self.n + np.arange(len(index))
        order = np.lexsort((rank, ptype))
        return self.rebuild(order, ptype[order])

    def clone_values(self, parents, ptype):
        """{field: values} for new particles of type ``ptype`` cloned from ``parents`` (indices):
        every field the new type carries takes the parent's value where the parent's type
        carries it too (a star spawned from gas takes its position, velocity, accelerations,
        timestep, ...); the others their default."""
        parents = np.asarray(parents, dtype=np.int64)
        ptypes = self.ptype[parents]
        values = {}
        for name in self._fields:
            field = fieldtable.table()[name]
            if ptype not in field.types:
                continue
            v = np.full(field.shape(len(parents)), field.default, dtype=field.dtype)
            ok = np.isin(ptypes, field.types)
            if field.on_type_change == "reset":
                ok &= ptypes == ptype
            if ok.any():
                offset = self.offsets[ptype] if field.per_type() else 0
                v[ok] = getattr(self, name)[parents[ok] - offset]
            values[name] = v
        return values

    def add(self, ptype, values, clone=None):
        """Append particles of type ``ptype`` (at the end of its block): ``values`` {name: array}
        for the new rows; with ``clone`` (one old index per new particle) the fields not in
        ``values`` come from ``clone_values``."""
        n_new = len(next(iter(values.values()))) if values else len(clone)
        if clone is not None:
            values = {**self.clone_values(clone, ptype), **values}
        end = int(self.offsets[ptype + 1])
        source = np.concatenate((np.arange(end), np.full(n_new, -1, dtype=np.int64), np.arange(end, self.n)))
        types = np.concatenate((self.ptype[:end], np.full(n_new, ptype, dtype=np.int8), self.ptype[end:]))
        return self.rebuild(source, types, values)


def _rows_for(values, fresh, start, stop):
    """The entries of ``values`` (one per fresh row, in order) that fall in rows [start, stop)."""
    values = np.asarray(values)
    sel = (fresh >= start) & (fresh < stop)
    return values[sel]
