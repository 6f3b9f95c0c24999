"""Accuracy of the time integration against its cost: a Kepler orbit (e = 0.9, a = 1, G M = 1,
softening 0.01, MaxSizeTimestep 0.1, 20 orbits; GADGET-4's set-up in docs/reference/PEERS.md) for a range of
ErrTolIntAccuracy. Prints, side by side, the force evaluations (steps of the test particle) and
the errors: energy after 20 periods, peak energy error (pericentre passages), and the distance
from the starting pericentre after 20 periods. Writes a table to docs/benchmarks.md
(section "## Time integration") unless --no-write.

    NUMBA_NUM_THREADS=1 python scripts/bench_timestep.py
"""
import argparse
import math
import os
import re
import sys
import tempfile
import time

import h5py
import numpy as np
import yaml

from gadgetpy import simulation
from gadgetpy.ic import make_from_command

GADGET4 = {0.025: (7736, 9.6e-3, 1.60), 0.0025: (26438, 6.5e-4, 0.18)}
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(eta, workdir):
    period = 2 * math.pi
    ics = os.path.join(workdir, "kepler.hdf5")
    if not os.path.exists(ics):
        make_from_command("kepler --e 0.9 --a 1.0", ics)
    with open(os.path.join(workdir, "outputs.txt"), "w") as f:
        f.write(f"{20 * period!r}\n")
    params = {"InitCondFile": ics, "OutputDir": os.path.join(workdir, f"out_{eta}"), "TimeBegin": 0.0,
              "TimeMax": 20 * period, "OutputListOn": 1, "OutputListFilename": os.path.join(workdir, "outputs.txt"),
              "MaxSizeTimestep": 0.1, "ErrTolIntAccuracy": eta, "SELFGRAVITY": True, "TypeOfOpeningCriterion": 0,
              "GravityConstantInternal": 1.0, "UnitLength_in_cm": 1.0, "UnitMass_in_g": 1.0,
              "UnitVelocity_in_cm_per_s": 1.0, "OUTPUT_IN_DOUBLEPRECISION": True, "TimeBetStatistics": 1e9}
    for k in range(6):
        params.update({f"SofteningComovingClass{k}": 0.01, f"SofteningMaxPhysClass{k}": 0.01,
                       f"SofteningClassOfPartType{k}": 0})
    path = os.path.join(workdir, f"kepler_{eta}.yml")
    with open(path, "w") as f:
        yaml.safe_dump(params, f)
    energies = []
    original = simulation.Simulation._half_kick_to_now

    def record(sim):  # the test particle's synchronised state, right after its closing half kick
        original(sim)
        if 1 in sim.active.index:
            p = sim.particles
            dx, dv = p.pos[1] - p.pos[0], p.vel[1] - p.vel[0]
            energies.append(0.5 * dv @ dv - 1.0 / math.sqrt(dx @ dx))

    simulation.Simulation._half_kick_to_now = record
    try:
        t0 = time.perf_counter()
        sim = simulation.Simulation.from_file(path, progress=False)
        sim.run()
        wall = time.perf_counter() - t0
    finally:
        simulation.Simulation._half_kick_to_now = original
    errors = np.abs(np.array(energies) / -0.5 - 1)
    with h5py.File(os.path.join(params["OutputDir"], "snapshot_000.hdf5"), "r") as f:
        x = f["PartType2/Coordinates"][0] - f["PartType1/Coordinates"][0]
    offset = float(np.linalg.norm(x - [0.1, 0.0, 0.0]))
    return sim.step, errors[-1], errors.max(), offset, wall


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--eta", type=float, nargs="+", default=[0.1, 0.05, 0.025, 0.01, 0.005, 0.0025, 0.001])
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as workdir:
        for eta in args.eta:
            steps, final, peak, offset, wall = run(eta, workdir)
            g4 = GADGET4.get(eta)
            rows.append(f"| {eta} | {steps} | {final:.3g} | {peak:.3g} | {offset:.3g} | {wall:.1f} | "
                        + (f"{g4[0]} / {g4[1]:.2g} / {g4[2]:.2f}" if g4 else "–") + " |")
            print(rows[-1], flush=True)
    table = ["## Time integration", "",
             "`NUMBA_NUM_THREADS=1 python scripts/bench_timestep.py`: Kepler orbit e = 0.9, a = 1, G M = 1, softening",
             "0.01, MaxSizeTimestep 0.1, 20 orbits, hierarchical bins (GADGET-4's set-up in docs/reference/PEERS.md). Steps = force",
             "evaluations of the test particle. Energy errors are relative, of the test particle's orbital energy",
             "in its synchronised states; offset = distance from the starting pericentre after 20 periods (units of",
             "a). Wall time on the shared 2-vCPU machine (loaded: other jobs), for orientation only.", "",
             "| ErrTolIntAccuracy | steps | energy error after 20 periods | peak energy error | offset | wall [s] | "
             "GADGET-4 steps / energy error / offset |",
             "|---|---|---|---|---|---|---|"] + rows
    if not args.no_write:
        path = os.path.join(ROOT, "docs", "benchmarks.md")
        text = open(path).read() if os.path.exists(path) else ""
        text = re.sub(r"\n## Time integration\n.*?(?=\n## |\Z)", "", text, flags=re.S).rstrip() + "\n\n"
        with open(path, "w") as f:
            f.write(text + "\n".join(table) + "\n")
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
