#!/usr/bin/env python
"""Energy conservation of artificial conduction (ArtCondConst) in the Sedov hot spot: the drift of
the total energy (the energy log's last line over its first, which is the ICs' energy) and the
steps, for each CourantFac given (docs/benchmarks.md, "Conduction's energy in the Sedov hot spot").

    python scripts/sedov_conduction_energy.py [--n 16] [--courant 0.075 0.15 0.3] [--alpha 1]
"""
import argparse
import os
import sys
import tempfile

import numpy as np
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def drift(n, courant, alpha, t_end, work):
    from gadgetpy.ic import make_from_command
    from gadgetpy.simulation import Simulation

    ics = os.path.join(work, f"ics_{n}.hdf5")
    if not os.path.exists(ics):
        make_from_command(f"sedov --n {n} --ninject 32", ics, 3)
    with open(os.path.join(ROOT, "params", "sedov.yml")) as f:
        params = yaml.safe_load(f)
    out = os.path.join(work, f"out_{n}_{courant}_{alpha}")
    params.update(InitCondFile=ics, OutputDir=out, CourantFac=courant, ArtCondConst=alpha, TimeMax=t_end,
                  TimeBetSnapshot=t_end, MaxNumNgbDeviation=1.0)
    path = os.path.join(work, "params.yml")
    with open(path, "w") as f:
        yaml.safe_dump(params, f)
    sim = Simulation.from_file(path, progress=False)
    sim.run()
    e = np.loadtxt(os.path.join(out, "energy.txt"))
    return e[0, 1], e[-1, 1] / e[0, 1] - 1, sim.step, sim.particle_updates


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=16)
    ap.add_argument("--courant", type=float, nargs="+", default=[0.0375, 0.075, 0.1, 0.15, 0.2, 0.25, 0.3])
    ap.add_argument("--alpha", type=float, default=1.0, help="ArtCondConst (0: no conduction)")
    ap.add_argument("--t-end", type=float, default=0.1)
    a = ap.parse_args()
    print(f"Sedov {a.n}^3, ArtCondConst {a.alpha:g}, to t = {a.t_end:g}")
    print(f"{'CourantFac':>10} {'E(0)':>12} {'drift':>11} {'steps':>6} {'particle-steps':>15}")
    with tempfile.TemporaryDirectory() as work:
        for c in a.courant:
            e0, d, steps, updates = drift(a.n, c, a.alpha, a.t_end, work)
            print(f"{c:10g} {e0:12.8f} {d:+11.4e} {steps:6d} {updates:15d}", flush=True)


if __name__ == "__main__":
    main()
