"""Evrard collapse: energy curves (total, kinetic, thermal, potential) from energy.txt of a run
of params/evrard.yml, the total-energy error against E0 = -0.617, the time of the thermal peak,
and the wall time.

    python scripts/evrard_check.py OUTPUT_DIR
    python scripts/evrard_check.py --run [--n 10000] [--tmax 3]
"""
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


def report(outdir, wall=None):
    with open(os.path.join(outdir, "energy.txt")) as f:
        header = [line for line in f if line.startswith("#")]
    e = np.loadtxt(os.path.join(outdir, "energy.txt"))
    print(header[-1].strip() if header else "")
    step = max(len(e) // 15, 1)
    for row in e[::step]:
        print("  ".join(f"{v: .5f}" for v in row))
    t, tot, kin, th = e[:, 0], e[:, 1], e[:, 2], e[:, 3]
    e0 = tot[0]
    print(f"E0 = {e0:.5f} (analytic -0.617 for the continuous sphere); max |E - E0| / |E0| = "
          f"{np.abs(tot - e0).max() / abs(e0):.3e}, at the end {abs(tot[-1] - e0) / abs(e0):.3e}")
    print(f"thermal energy peaks at t = {t[np.argmax(th)]:.3f} with {th.max():.4f} (literature: t ~ 1.1-1.2)")
    if wall is not None:
        print(f"wall {wall:.1f} s")


def main():
    from sph_metrics import scene_parser

    args = scene_parser(10000, 3.0).parse_args()
    if not args.run:
        report(args.outdir)
        return
    from sph_metrics import run_scene

    out, wall, sim = run_scene("evrard.yml", tempfile.mkdtemp(), InitCondGenerator=f"evrard --n {args.n}",
                               TimeMax=args.tmax)
    print(f"run: {sim.particles.npart[0]} particles, {sim.step} steps")
    report(out, wall)


if __name__ == "__main__":
    main()
