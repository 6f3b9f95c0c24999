"""The built-in demo: ICs made on the spot, a parameter file written beside them, a full run.

``gadgetpy demo`` needs nothing to download; it is the README's first command.
"""
import os

from gadgetpy import simulation

DEMO_PARAMETERS = """\
# gadgetpy demo: a periodic box of dark-matter particles moving ballistically
InitCondFile: {outdir}/ics_demo.hdf5
InitCondGenerator: lattice --n 16 --box 1.0 --type 1 --velocity-dispersion 0.1 --seed 7
OutputDir: {outdir}/output
SnapshotFileBase: snapshot
TimeBegin: 0.0
TimeMax: 1.0
TimeBetSnapshot: 0.25
TimeOfFirstSnapshot: 0.0
MaxSizeTimestep: 0.01
BoxSize: 1.0
PERIODIC: true
UnitLength_in_cm: 3.085678e21
UnitMass_in_g: 1.989e43
UnitVelocity_in_cm_per_s: 1.0e5
"""


def run_demo(outdir, quiet=False):
    os.makedirs(outdir, exist_ok=True)
    path = os.path.join(outdir, "demo.yml")
    with open(path, "w") as f:
        f.write(DEMO_PARAMETERS.format(outdir=outdir))
    status = simulation.run(path, progress=not quiet)
    print(f"gadgetpy demo: {status}; parameter file {path}, snapshots in {outdir}/output "
          f"(inspect one with: gadgetpy info {outdir}/output/snapshot_004.hdf5)")
    return 0
