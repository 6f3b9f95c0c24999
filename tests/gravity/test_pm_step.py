"""TreePM with the mesh force on its own long-range step (gadgetpy/gravity/pmstep.py; GADGET's
PM step; TREEPM_NOTIMESPLIT computes it every step instead).

- The Zel'dovich pancake (Zel'dovich 1970) with TreePM: the plane wave's force is almost all
  long-range (wavelength = box = 12.8 r_s at PMGRID 16), so the mesh force's kicks, its leapfrog
  and the predicted velocities of the drifted outputs are what the comparison with the analytic
  solution checks, to issue 4's standard (positions 1e-3 of the wavelength, velocities 2% of the
  peak velocity; tests/core/test_zeldovich_pancake.py explains why a = 0.25 is the last time at
  which 16^3 particles model the continuous sheets).
- With every particle on the long-range step, the scheme is the every-step leapfrog (to rounding).
- The long-range steps: each is a power of two of ticks at most MaxSizeTimestep's bin that begins
  where the previous ends, the mesh is computed once per long-range step (not at every step), and
  every particle's step nests in the long-range step.
- A run stopped and resumed from its restart files ends on the bits of the uninterrupted run
  (the long-range step's state and the mesh force travel in the restart files).
"""
import glob
import os
import re

import h5py
import numpy as np

from gadgetpy.params import loader
from gadgetpy.simulation import Simulation
from testutils import pancake_errors, write_params

BOX, Z_I = 64000.0, 50.0
TIMES = [0.1, 0.175]


def _pancake(tmp_path, n=16, **extra):
    """The pancake of tests/core/test_zeldovich_pancake.py with TreePM at PMGRID 2n (at PMGRID n the
    lattice's planes sit on the mesh and the TreePM force of the ICs is 4% off the Ewald sum;
    at 2n, 0.6%), ErrTolIntAccuracy 0.002 so that the particles take two timestep bins inside
    the long-range step (at the default all share it)."""
    (tmp_path / "outputs.txt").write_text("\n".join(map(str, TIMES)) + "\n")
    values = dict(
        InitCondFile=str(tmp_path / "ics.hdf5"),
        InitCondGenerator=f"zeldovich --n {n} --box {BOX} --redshift {Z_I} --caustic-redshift 1 --dark-matter",
        OutputDir=str(tmp_path / "out"), ComovingIntegrationOn=1, TimeBegin=1 / (1 + Z_I), TimeMax=TIMES[-1],
        OutputListOn=1, OutputListFilename=str(tmp_path / "outputs.txt"), MaxSizeTimestep=0.05, Omega0=1.0,
        OmegaLambda=0.0, HubbleParam=1.0, BoxSize=BOX, PERIODIC=True, SELFGRAVITY=True, PMGRID=2 * n,
        ErrTolIntAccuracy=0.002, TypeOfOpeningCriterion=0, ErrTolTheta=0.5, SofteningClassOfPartType1=1,
        SofteningComovingClass1=BOX / n / 30, SofteningMaxPhysClass1=BOX / n / 30, OUTPUT_IN_DOUBLEPRECISION=True,
        UnitLength_in_cm=3.085678e21, UnitMass_in_g=1.989e43, UnitVelocity_in_cm_per_s=1e5)
    values.update(extra)
    return write_params(tmp_path / "p.yml", **values)


def _long_range_steps(out):
    """(step, time, ticks) of each long-range step begun, from info.txt."""
    text = open(os.path.join(out, "info.txt")).read()
    return [(int(s), float(t), int(k)) for s, t, k in
            re.findall(r"long-range \(PM\) step at step (\d+), time (\S+): (\d+) ticks", text)]


def test_treepm_pancake_follows_zeldovich(tmp_path):
    sim = Simulation.from_file(_pancake(tmp_path), progress=False)
    sim.run()
    for a, position_error, velocity_error in pancake_errors(tmp_path / "out", TIMES, 16, BOX, sim.units.H0):
        assert position_error < 1e-3
        assert velocity_error < 0.02
    steps = _long_range_steps(tmp_path / "out")
    lr = sim.long_range
    # one mesh computation per long-range step begun, and the steps tile the timeline from tick 0
    assert lr.computations == len(steps) >= 2
    assert lr.ti_begin == sum(ticks for _, _, ticks in steps[:-1])
    max_ticks = sim.integrator.max_step_ticks
    assert all(ticks & (ticks - 1) == 0 and 0 < ticks <= max_ticks for _, _, ticks in steps)
    # the particles took more steps than the mesh was computed, on more than one bin
    assert sim.step > len(steps)
    p = sim.particles
    assert len(set(p.ti_step.tolist())) >= 2
    # every particle's step nests in the current long-range step
    assert (p.ti_step <= lr.ti_step).all()
    assert (p.ti_begin >= lr.ti_begin).all() and (p.ti_begin + p.ti_step <= lr.ti_begin + lr.ti_step).all()


def test_own_step_is_the_every_step_leapfrog_when_all_particles_take_the_long_range_step(tmp_path):
    """With every particle on the long-range step (the default ErrTolIntAccuracy here), the two
    schemes are the same kick-drift-kick leapfrog of the same force: they differ only by the
    rounding of the force's sum (short + long range added before or after the kick), ~1e-16
    relative per step over ~50 steps: 1e-10 of the values is a bound with room."""
    out = {}
    for split in (False, True):
        d = tmp_path / str(split)
        d.mkdir()
        sim = Simulation.from_file(_pancake(d, n=8, ErrTolIntAccuracy=0.025, TREEPM_NOTIMESPLIT=split),
                                   progress=False)
        sim.run()
        assert len(set(sim.particles.ti_step.tolist())) == 1
        assert (sim.long_range is None) == split
        with h5py.File(d / "out" / "snapshot_001.hdf5", "r") as f:
            order = np.argsort(f["PartType1/ParticleIDs"][...])
            out[split] = [f["PartType1"][k][...][order] for k in ("Coordinates", "Velocities")]
    for own, every in zip(out[False], out[True]):
        assert np.abs(own - every).max() <= 1e-10 * np.abs(every).max()


def test_treepm_restart_equals_continuous_run(tmp_path):
    params = _pancake(tmp_path, n=8)
    sim = Simulation.from_file(params, progress=False)
    sim.run()
    steps = sim.step

    def snapshots():
        out = {}
        for s in sorted(glob.glob(str(tmp_path / "out" / "snapshot_*.hdf5"))):
            with h5py.File(s, "r") as f:
                out[os.path.basename(s)] = {k: f["PartType1"][k][...].tobytes() for k in ("Coordinates", "Velocities")}
        return out

    full = snapshots()
    assert len(_long_range_steps(tmp_path / "out")) >= 2 and len(set(sim.particles.ti_step.tolist())) >= 2
    for s in glob.glob(str(tmp_path / "out" / "snapshot_*.hdf5")):
        os.remove(s)
    chunk = max(steps // 3, 1)
    status = Simulation.from_file(params, progress=False, max_steps=chunk).run()
    segments = 1
    while status == "stopped":
        status = Simulation(loader.load(params), restart_run=True, progress=False, max_steps=chunk).run()
        segments += 1
    assert segments >= 3
    assert snapshots() == full
