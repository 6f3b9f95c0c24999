"""Restart files: the whole state of a run, so that a resumed run continues to the same bits.

One HDF5 file per rank, ``OutputDir/restartfiles/restart.<rank>.hdf5``, holding every field of the
field table with ``restart=True`` in its in-memory dtype, the integer time, the step and output
counters, and each module's own state (``Module.restart_state()`` / ``restore_state()``). The
previous restart file is kept as ``restart.<rank>.hdf5.bak`` until the new one is complete.
"""
import os
import shutil

import h5py
import numpy as np

from gadgetpy import fields as fieldtable
from gadgetpy.errors import UserError
from gadgetpy.io.atomic import AtomicFiles
from gadgetpy.particles import Particles

# Parameters that fix the timeline and the expansion history; a restart must be resumed with the
# same values (GADGET-4 too prevents changing the cosmology in the middle of a run).
TIMELINE_KEYS = ("TimeBegin", "TimeMax", "MaxSizeTimestep", "ComovingIntegrationOn", "Omega0", "OmegaLambda")


def restart_path(output_dir, rank=0):
    return os.path.join(output_dir, "restartfiles", f"restart.{rank}.hdf5")


def write_restart(sim, rank=0):
    path = restart_path(sim.output_dir, rank)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    if os.path.exists(path):
        shutil.copyfile(path, path + ".bak")
    p = sim.particles
    with AtomicFiles([path]) as (tmp,):
        with h5py.File(tmp, "w") as f:
            f.attrs["ti"] = np.int64(sim.ti)
            f.attrs["step"] = np.int64(sim.step)
            f.attrs["next_output"] = np.int64(sim.next_output)
            f.attrs["snapshot_number"] = np.int64(sim.snapshot_number)
            f.attrs["wall_used"] = np.float64(sim.wall_used())
            last = sim.last_statistics_ti
            f.attrs["last_statistics_ti"] = np.int64(-1 if last is None else last)
            for key in TIMELINE_KEYS:
                f.attrs[key] = sim.params[key]
            f.create_dataset("active", data=sim.active)
            group = f.create_group("particles")
            group.attrs["npart"] = p.npart
            for name in p.field_names():
                if fieldtable.table()[name].restart:
                    group.create_dataset(name, data=getattr(p, name))
            modules = f.create_group("modules")
            for module in sim.modules:
                state = module.restart_state() if hasattr(module, "restart_state") else {}
                g = modules.create_group(module.name)
                for key, value in state.items():
                    g.create_dataset(key, data=np.asarray(value))
    return path


def read_restart(sim, rank=0):
    path = restart_path(sim.output_dir, rank)
    if not os.path.exists(path):
        raise UserError(f"{sim.source}: --restart given but there is no restart file {path}")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise UserError(f"{path}: restart file cannot be read (truncated?); the previous one is {path}.bak") from None
    with f:
        for key in TIMELINE_KEYS:
            stored = f.attrs[key]
            if stored != sim.params[key]:
                raise UserError(f"{sim.source}: {key} = {sim.params[key]} differs from the restart file's {stored} "
                                f"({path}); a restarted run keeps the timeline of the run it continues")
        group = f["particles"]
        p = Particles(group.attrs["npart"])
        for name, dset in group.items():
            if name not in fieldtable.table():
                raise UserError(f"{path}: restart field {name} is unknown to this gadgetpy version")
            p.allocate(name)
            getattr(p, name)[...] = dset[...]
        modules = {name: {k: d[...] for k, d in g.items()} for name, g in f["modules"].items()}
        return {"particles": p, "ti": int(f.attrs["ti"]), "step": int(f.attrs["step"]), "active": f["active"][...],
                "next_output": int(f.attrs["next_output"]), "snapshot_number": int(f.attrs["snapshot_number"]),
                "wall_used": float(f.attrs["wall_used"]), "modules": modules,
                "last_statistics_ti": int(f.attrs["last_statistics_ti"])}


def restore_module_states(sim, states):
    for module in sim.modules:
        if hasattr(module, "restore_state"):
            module.restore_state(states.get(module.name, {}))
