"""Kelvin-Helmholtz (McNally et al. 2012): mode amplitude M(t) from the snapshots of a run of
params/kelvin_helmholtz.yml next to M(t) of the linear initial-value problem of the same seed
(gadgetpy.ic.kelvin_helmholtz.linear_mode_amplitude), and the growth rates fitted over the linear
phase, against the linear growth rate of the profile (linear_growth_rate).

    python scripts/kh_check.py OUTPUT_DIR [--fit 0.3 0.9]
    python scripts/kh_check.py --run [--n 64] [--pe 0|1] [--tmax 1.5] [--fit 0.3 0.9]
"""
import glob
import os
import sys
import tempfile

import h5py

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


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
    else:
        outdir = args.outdir
    ts, ms = amplitudes(outdir)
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
    sys.stdout.flush()


if __name__ == "__main__":
    main()
