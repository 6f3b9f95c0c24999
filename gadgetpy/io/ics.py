"""From a file's content (SnapshotData) to the Particles of a run, and back.

``check_snapshot`` lists everything a run would refuse, and why (``gadgetpy info --check`` prints
it); ``load_particles`` raises the first of those problems and builds the Particles.

Positions outside a periodic box are wrapped into it with a warning, because IC generators
routinely write coordinates a rounding error beyond BoxSize (or slightly below 0) and the wrap
is exact physics in a periodic box. A position more than one box length outside is refused: it
means a unit or BoxSize mismatch, which a silent wrap would hide.
"""
import warnings

import numpy as np
from numba import njit

from gadgetpy import fields as fieldtable
from gadgetpy.errors import InputFileError
from gadgetpy.io.snapdata import NTYPES, SnapshotData
from gadgetpy.particles import Particles


class WrappedPositionsWarning(UserWarning):
    pass


def _first_bad(ids, mask):
    index = int(np.flatnonzero(mask)[0])
    return index, (int(ids[index]) if ids is not None and len(ids) > index else index)


def check_snapshot(data, source, box=None, need_gas_energy=True, init_gas_temp=0.0):
    """(errors, warnings): lists of one-line messages naming the file and dataset."""
    errors, notes = [], []
    mass_table = data.header["MassTable"]
    all_ids = []
    for t in range(NTYPES):
        sets = data.particles.get(t, {})
        n = len(sets["Coordinates"]) if "Coordinates" in sets else 0
        if n == 0:
            continue
        group = f"PartType{t}"
        ids = sets.get("ParticleIDs")
        for required in ("Coordinates", "Velocities", "ParticleIDs"):
            if required not in sets:
                errors.append(f"{source}: dataset {group}/{required} is missing")
        if mass_table[t] == 0 and "Masses" not in sets:
            errors.append(f"{source}: dataset {group}/Masses is missing and MassTable[{t}] is 0")
        if mass_table[t] < 0:
            errors.append(f"{source}: Header MassTable[{t}] = {mass_table[t]} is negative")
        if t == 0 and need_gas_energy and "InternalEnergy" not in sets and init_gas_temp <= 0:
            errors.append(f"{source}: dataset PartType0/InternalEnergy is missing and InitGasTemp is 0")
        for dname, array in sets.items():
            if len(array) != n:
                errors.append(f"{source}: dataset {group}/{dname} has {len(array)} rows, {group}/Coordinates {n}")
                continue
            if array.dtype.kind == "f":
                flat = array.reshape(n, -1)
                bad = ~np.isfinite(flat).all(axis=1)
                if bad.any():
                    i, pid = _first_bad(ids, bad)
                    errors.append(f"{source}: dataset {group}/{dname} has {int(bad.sum())} non-finite values "
                                  f"(first: particle ID {pid}, value {flat[i].tolist()})")
                    continue
                if dname in ("Masses", "InternalEnergy", "Density", "SmoothingLength") and (flat < 0).any():
                    bad = (flat < 0).any(axis=1)
                    i, pid = _first_bad(ids, bad)
                    errors.append(f"{source}: dataset {group}/{dname} has {int(bad.sum())} negative values "
                                  f"(first: particle ID {pid}, value {flat[i].tolist()})")
        if box is not None and "Coordinates" in sets:
            pos = sets["Coordinates"].astype(np.float64)
            outside = ((pos < 0) | (pos >= box)).any(axis=1)
            if outside.any():
                far = ((pos < -box) | (pos >= 2 * box)).any(axis=1)
                if far.any():
                    i, pid = _first_bad(ids, far)
                    errors.append(f"{source}: dataset {group}/Coordinates: particle ID {pid} at {pos[i].tolist()} lies "
                                  f"more than one box length outside the periodic box {box.tolist()} (unit or "
                                  "BoxSize mismatch?)")
                else:
                    notes.append(f"{source}: dataset {group}/Coordinates: {int(outside.sum())} particles lie outside "
                                 f"the periodic box [0, {box.tolist()}); they are wrapped into it")
        if ids is not None:
            all_ids.append(np.asarray(ids, dtype=np.uint64))
    if all_ids:
        count, first = duplicate_ids(np.concatenate(all_ids))
        if count:
            errors.append(duplicate_ids_message(source, count, first))
    if data.header.get("Flag_Entropy_ICs", 0):
        errors.append(f"{source}: Header Flag_Entropy_ICs is set (InternalEnergy holds entropy); gadgetpy reads "
                      "internal energies only")
    return errors, notes


def duplicate_ids(ids):
    """(number of repeated IDs, the smallest of them or None) of an array of IDs."""
    sorted_ids = np.sort(np.asarray(ids, dtype=np.uint64))
    dup = sorted_ids[1:] == sorted_ids[:-1]
    return int(dup.sum()), (int(sorted_ids[1:][dup][0]) if dup.any() else None)


def duplicate_ids_message(source, count, first):
    return (f"{source}: dataset ParticleIDs has {count} duplicate IDs (first: {first}); IDs must be unique over "
            "all types")


def load_particles(data, source, box=None, units=None, gamma=5.0 / 3.0, init_gas_temp=0.0, min_gas_temp=0.0):
    """Particles (float64, uint64 IDs, type-ordered) from the content of an IC file."""
    errors, notes = check_snapshot(data, source, box, init_gas_temp=init_gas_temp)
    if errors:
        raise InputFileError(errors[0] + (f" (and {len(errors) - 1} more problems; see gadgetpy info --check)"
                                          if len(errors) > 1 else ""))
    for note in notes:
        warnings.warn(note, WrappedPositionsWarning, stacklevel=2)
    p = Particles(data.npart())
    mass_table = data.header["MassTable"]
    for t in data.types():
        sets = data.particles[t]
        sl = p.slice(t)
        p.pos[sl] = sets["Coordinates"]
        p.vel[sl] = sets["Velocities"]
        p.ids[sl] = sets["ParticleIDs"]
        p.mass[sl] = sets["Masses"] if mass_table[t] == 0 else mass_table[t]
    if box is not None:
        p.pos[:] = wrap_positions(p.pos, box)
    if p.npart[0] > 0:
        gas = data.particles[0]
        if "InternalEnergy" in gas:
            p.u[:] = gas["InternalEnergy"]
        if init_gas_temp > 0:
            # GADGET-4 init.cc: InitGasTemp replaces u where the ICs give none (u = 0).
            u_init = units.u_from_temperature(init_gas_temp, gamma)
            p.u[p.u == 0] = u_init
        if min_gas_temp > 0:
            p.u[:] = np.maximum(p.u, units.u_from_temperature(min_gas_temp, gamma))
    load_extra_fields(p, data)
    return p


def extra_fields_in(data):
    """Names of the table's from_ics fields that the file has datasets of."""
    names = set()
    for t in data.types():
        for dname in data.particles[t]:
            field = fieldtable.by_dataset(dname)
            if field is not None and field.from_ics and t in field.types:
                names.add(field.name)
    return sorted(names)


def load_extra_fields(p, data, names=None):
    """Allocate the from_ics fields (those the file has, or ``names``: the same set on every
    rank) and fill them from the file's datasets (the field's default where a type has none)."""
    table = fieldtable.table()
    for name in (extra_fields_in(data) if names is None else names):
        field = table[name]
        p.allocate(name)
        for t in data.types():
            if t in field.types and field.dataset in data.particles[t]:
                p.of_type(t, name)[...] = np.asarray(data.particles[t][field.dataset]).reshape(
                    field.shape(int(p.npart[t])))


def wrap_positions(pos, box):
    """Positions wrapped into [0, box) per axis; values that land on box exactly go to 0. The
    same values as np.mod(pos, box) with that fix-up, computed only where a position is not
    already inside (0, box): after a drift, almost none is outside."""
    pos = np.asarray(pos, dtype=np.float64)
    box = np.broadcast_to(np.asarray(box, dtype=np.float64), pos.shape[-1:] if pos.ndim else ())
    if pos.ndim != 2 or box.shape != (pos.shape[1],):
        wrapped = np.mod(pos, box)
        wrapped[wrapped >= box] = 0.0  # np.mod(-tiny, box) can round to box itself
        return wrapped
    wrapped = np.array(pos, order="C")
    _wrap_outside(wrapped, np.ascontiguousarray(box))
    return wrapped


@njit(cache=True)
def _wrap_outside(pos, box):
    """In place: the float remainder for the entries not in (0, box), then box itself -> 0
    (np.mod(-tiny, box) can round to box)."""
    for i in range(pos.shape[0]):
        for d in range(pos.shape[1]):
            x = pos[i, d]
            b = box[d]
            if x > 0.0 and x < b:
                continue
            r = x % b  # (numba: CPython's float remainder, which is numpy's)
            if r >= b:
                r = 0.0
            pos[i, d] = r


def snapshot_data(p, header, parameters, config, double=False, long_ids=False):
    """SnapshotData of Particles for writing: snapshot fields of the table, GADGET dtypes.

    Floats are written in single precision unless ``double`` (GADGET-4's default); IDs as uint32
    when they fit and ``long_ids`` is off, else uint64. A type whose particles all have the same
    mass gets it in the MassTable instead of a Masses dataset, as GADGET-4 does.
    """
    float_type = np.float64 if double else np.float32
    ids_fit = p.n == 0 or int(p.ids.max()) < 2**32
    id_type = np.uint32 if (ids_fit and not long_ids) else np.uint64
    mass_table = np.zeros(NTYPES)
    particles = {}
    for t in range(NTYPES):
        n = int(p.npart[t])
        if n == 0:
            continue
        sets = {}
        masses = p.of_type(t, "mass")
        if masses[0] > 0 and np.all(masses == masses[0]):
            mass_table[t] = masses[0]
        for name in p.field_names():
            field = fieldtable.table()[name]
            if not field.snapshot or field.dataset is None or t not in field.types:
                continue
            if name == "mass" and mass_table[t] > 0:
                continue
            values = p.of_type(t, name)
            if name == "ids":
                sets[field.dataset] = values.astype(id_type)
            elif values.dtype.kind == "f":
                sets[field.dataset] = values.astype(float_type)
            else:
                sets[field.dataset] = values.copy()
        particles[t] = sets
    header = dict(header)
    header["MassTable"] = mass_table
    return SnapshotData(header=header, particles=particles, parameters=dict(parameters), config=dict(config))
