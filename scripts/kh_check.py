"""Kelvin-Helmholtz (McNally et al. 2012): mode amplitude M(t) from the snapshots of a run of
params/kelvin_helmholtz.yml next to M(t) of the linear initial-value problem of the same seed
(gadgetpy.ic.kelvin_helmholtz.linear_mode_amplitude), and the growth rates fitted over the linear
phase, against the linear growth rate of the profile (linear_growth_rate).

Verdict: the growth rate fitted over the linear phase within 10% of the linear IVP's fitted the
same way, and M(t) within a factor 2 of the linear IVP's at every time in the fit window (a
converged code follows the IVP while M is small). At the scene's n = 64 SPH falls short, so the
verdict is FAILED there: with h on the constraint (since 025142f) the mode decays at n = 32 and 64
(docs/benchmarks.md, "Kelvin-Helmholtz growth, session 8"; 0.58 of the IVP's rate before, with
the +-1 window's frozen h).

    python scripts/kh_check.py OUTPUT_DIR [--fit 0.3 0.9]
    python scripts/kh_check.py --run [--n 64] [--pe 0|1] [--tmax 1.5] [--fit 0.3 0.9]
"""
import glob
import os
import sys
import tempfile

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from verdict import refuse, report  # noqa: E402


def amplitudes(outdir):
    from gadgetpy.ic.kelvin_helmholtz import mode_amplitude

    ts, ms = [], []
    for s in sorted(glob.glob(os.path.join(outdir, "snapshot_*.hdf5"))):
        with h5py.File(s, "r") as f:
            g = f["PartType0"]
            ts.append(float(f["Header"].attrs["Time"]))
            ms.append(mode_amplitude(g["Coordinates"][:], g["Velocities"][:], g["Masses"][:], g["Density"][:]))
    return ts, ms


def run(n, pe, tmax, workdir):
    from sph_metrics import run_scene

    return run_scene("kelvin_helmholtz.yml", workdir, InitCondGenerator=f"kelvin_helmholtz --n {n} --z-bits 4",
                     TimeMax=tmax, PRESSURE_ENTROPY_SPH=bool(pe))


def main():
    from gadgetpy.ic.kelvin_helmholtz import growth_rate_fit, linear_growth_rate, linear_mode_amplitude

    from sph_metrics import scene_parser

    ap = scene_parser(64, 1.5)
    ap.add_argument("--pe", type=int, default=1, help="pressure-entropy SPH (1, default) or density-entropy (0)")
    ap.add_argument("--fit", type=float, nargs=2, default=[0.3, 0.9])
    args = ap.parse_args()
    wall = None
    if args.run:
        d = tempfile.mkdtemp()
        outdir, wall, sim = run(args.n, args.pe, args.tmax, d)
        mod = [m for m in sim.modules if m.name.startswith("SPH")][0]
        print(f"run: n = {args.n}, {sim.step} steps, {mod.stats['updates']:.3g} updates, {wall:.1f} s wall")
    elif args.outdir:
        outdir = args.outdir
    else:
        return refuse("give OUTPUT_DIR or --run")
    ts, ms = amplitudes(outdir)
    window = [j for j, t in enumerate(ts) if args.fit[0] <= t <= args.fit[1]]
    if len(window) < 2:
        return refuse(f"{len(window)} snapshot(s) in the fit window {args.fit}: nothing to fit")
    lin = linear_mode_amplitude(ts)
    print("t      M (run)      M (linear IVP)  ratio")
    for t, m, ml in zip(ts, ms, lin):
        print(f"{t:.3f}  {m:.5e}  {ml:.5e}     {m / ml:.3f}")
    sigma = growth_rate_fit(ts, ms, *args.fit)
    sigma_lin = growth_rate_fit(ts, lin, *args.fit)
    ref = linear_growth_rate()
    print(f"growth rate fitted over {args.fit[0]} <= t <= {args.fit[1]}: {sigma:.4f}; the linear IVP's M(t) fitted the "
          f"same way: {sigma_lin:.4f} (ratio {sigma / sigma_lin:.3f}); eigenvalue (incompressible): {ref:.4f}; ratio "
          f"{sigma / ref:.3f}")
    worst = max(abs(np.log(ms[j] / lin[j])) for j in window)
    return report(f"Kelvin-Helmholtz {outdir}", [
        ("growth rate / linear IVP's", f"linear IVP fitted over {args.fit[0]}-{args.fit[1]}", sigma / sigma_lin,
         sigma / sigma_lin - 1, 0.1),
        ("max |ln(M / M_IVP)| in window", "linear IVP M(t), same seed", worst, worst, np.log(2.0))])


if __name__ == "__main__":
    sys.exit(main())
