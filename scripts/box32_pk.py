#!/usr/bin/env python3
"""The 32^3 dark-matter box (50 Mpc/h, z = 49 -> 0, TreePM PMGRID 64) against GADGET-4: z = 0 P(k)
and cost (issue 18, item 3).

    python scripts/box32_pk.py --run DIR [--set KEY=VALUE ...]     make the ICs, run, compare
    python scripts/box32_pk.py --snapshot SNAP [--info INFO.TXT]    compare a finished run

The set-up is the one of docs/reference/gadget4_box32_pk.json ("what"): the ICs of
params/cosmo_dm_box.yml at n = 32 (2LPT, z = 49, fixed amplitude, seed 1), PMGRID 64, softening
40 comoving / 20 maximum physical kpc/h, ErrTolForceAcc 0.005, ErrTolIntAccuracy 0.025,
MaxSizeTimestep 0.01 (docs/cosmology.md, "The 32^3 stand-in"), and TREEPM_NOTIMESPLIT as both
GADGET-4 runs had it (the mesh force at every step; `--set TREEPM_NOTIMESPLIT=false` runs
gadgetpy's default, the long-range step). --set overrides parameter-file keys (for
experiments). The run uses one numba thread.

P(k) as the reference's: TSC with interlacing on a 64^3 mesh, window-deconvolved, no shot-noise
subtraction, shells of width k_f = 2 pi / L up to the mesh Nyquist frequency (the mode counts
are checked against the reference's). Two GADGET-4 references: the stored run of the issue
(gadget4_box32_pk.json, whose exact parameter file is not kept) and GADGET-4 rebuilt and rerun
here with the stated set-up, its Config.sh and parameter file stored with it
(gadget4_box32_pk_rerun.json). They differ by -1.5% at k = 1.5, -2.3% at 2, -4.8% at 3.8 h/Mpc
(docs/benchmarks.md, "The 32^3 box against GADGET-4"). Printed per shell: P of both, the ratio
of this run to each, and the stored ratio of gadgetpy 3707ac1. Checked: |P / P_rerun - 1| <= 1%
in every shell up to k = 2 h/Mpc (the particle Nyquist frequency, pi N^(1/3) / L = 2.01 h/Mpc).
The cost: CPU and wall seconds of the run, steps and particle-updates (from info.txt), next to
GADGET-4's: the stored run 1599 steps, 232.8 s on one core (docs/reference/PEERS.md); the rerun
1540 steps, 1.833e7 particle-updates, 313.9 s of CPU at load ~20.
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from verdict import report  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REFERENCE = os.path.join(REPO, "docs", "reference", "gadget4_box32_pk.json")
RERUN = os.path.join(REPO, "docs", "reference", "gadget4_box32_pk_rerun.json")
GADGET4_SECONDS, GADGET4_STEPS = 232.8, 1599  # the stored run (PEERS.md)
RERUN_SECONDS, RERUN_STEPS, RERUN_UPDATES = 313.9, 1540, 1.833e7  # the rerun, CPU at load ~20
KMAX_CHECKED = 2.0  # h/Mpc, the particle Nyquist frequency of 32^3 in 50 Mpc/h
TOLERANCE = 0.01

SUBSTITUTIONS = {  # params/cosmo_dm_box.yml -> the 32^3 stand-in (docs/cosmology.md)
    "PMGRID": "64",
    # both GADGET-4 references were built with TREEPM_NOTIMESPLIT (the mesh force every step; their
    # Config.sh): like for like by default; --set TREEPM_NOTIMESPLIT=false runs the long-range step
    "TREEPM_NOTIMESPLIT": "true",
    "SofteningComovingClass1": "40.0",
    "SofteningMaxPhysClass1": "20.0",
}


def make_params(run_dir, overrides):
    """The 32^3 parameter file in run_dir from params/cosmo_dm_box.yml; returns its path."""
    src = open(os.path.join(REPO, "params", "cosmo_dm_box.yml")).read().splitlines()
    keys = dict(SUBSTITUTIONS, **overrides)
    out, seen = [], set()
    for line in src:
        key = line.split(":", 1)[0].strip() if ":" in line and not line.lstrip().startswith("#") else None
        if key == "InitCondGenerator":
            line = line.replace("--n 64", "--n 32")
        if key in keys:
            line = f"{key}: {keys[key]}"
            seen.add(key)
        out.append(line)
    out += [f"{k}: {v}" for k, v in keys.items() if k not in seen]
    path = os.path.join(run_dir, "box32.yml")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")
    return path


def run_box(run_dir, overrides):
    os.makedirs(run_dir, exist_ok=True)
    param = make_params(run_dir, overrides)
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    gen = [line for line in open(param) if line.startswith("InitCondGenerator:")][0]
    gen_args = gen.split(":", 1)[1].strip().strip('"').split()
    ics = os.path.join(run_dir, "cosmo_dm_ics.hdf5")
    if not os.path.exists(ics):
        subprocess.run([sys.executable, "-m", "gadgetpy", "ic", *gen_args, "-o", ics], check=True, env=env)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "gadgetpy", "run", os.path.basename(param), "--quiet"], check=True,
                   cwd=run_dir, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    out_dir = os.path.join(run_dir, "output_cosmo_dm")
    snaps = sorted(f for f in os.listdir(out_dir) if f.startswith("snapshot_") and f.endswith(".hdf5"))
    return os.path.join(out_dir, snaps[-1]), os.path.join(out_dir, "info.txt"), cpu, wall


def steps_and_updates(info_path):
    steps = updates = 0
    for line in open(info_path):
        if line.startswith("Sync-Point"):
            steps += 1
            updates += int(line.rsplit("active:", 1)[1].split()[0])
    return steps, updates


def power_of(snapshot):
    from gadgetpy.analysis.power import measure_power
    from gadgetpy.io import formats

    data = formats.read_file(snapshot)
    types = data.types()
    pos = np.concatenate([data.particles[t]["Coordinates"] for t in types]).astype(np.float64)
    box = float(data.header["BoxSize"])
    k, pk, nmodes = measure_power(pos, box, 64, scheme="tsc", interlace=True, subtract_shot_noise=False)
    s = box / 50.0  # length units per Mpc/h (the box is 50 Mpc/h)
    return float(data.header["Time"]), k * s, pk / s**3, nmodes


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", metavar="DIR", help="run the box in DIR (ICs made there if missing)")
    ap.add_argument("--snapshot", help="the z = 0 snapshot of a finished run")
    ap.add_argument("--info", help="its info.txt (steps and particle-updates)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a parameter")
    ap.add_argument("--reference", default=REFERENCE)
    ap.add_argument("--rerun", default=RERUN, help="GADGET-4 rerun with its stored parameter file")
    args = ap.parse_args(argv)
    if not (args.run or args.snapshot):
        ap.error("give --run DIR or --snapshot SNAP")
    ref = json.load(open(args.reference))
    rerun = json.load(open(args.rerun))["bins"]
    cpu = wall = None
    if args.run:
        overrides = dict(kv.split("=", 1) for kv in args.set)
        snapshot, info, cpu, wall = run_box(args.run, overrides)
    else:
        snapshot, info = args.snapshot, args.info
    a, k, pk, nmodes = power_of(snapshot)
    bins = ref["bins"]
    if len(bins) != len(k) or any(int(b["modes"]) != int(m) for b, m in zip(bins, nmodes)):
        print(f"the shells differ from the reference's ({len(k)} against {len(bins)} shells, or their mode counts)")
        return 1
    print(f"# {snapshot}: a = {a:.6g}; references {os.path.relpath(args.reference)} (stored), "
          f"{os.path.relpath(args.rerun)} (rerun)")
    print(f"# {'k[h/Mpc]':>9} {'modes':>6} {'P_G4_stored':>11} {'P_G4_rerun':>11} {'P':>11} {'P/stored':>9} "
          f"{'P/rerun':>8} {'3707ac1/stored':>14}")
    checks = []
    for b, g, kk, p in zip(bins, rerun, k, pk):
        r = p / g["P_gadget4_rerun"]
        print(f"  {kk:9.4f} {int(b['modes']):6d} {b['P_gadget4']:11.5g} {g['P_gadget4_rerun']:11.5g} {p:11.5g} "
              f"{p / b['P_gadget4']:9.4f} {r:8.4f} {b['P_gadgetpy'] / b['P_gadget4']:14.4f}")
        if kk <= KMAX_CHECKED:
            checks.append((f"P / P_GADGET-4 rerun, k = {kk:.3f}", "GADGET-4 rerun, same ICs and parameters", r,
                           r - 1.0, TOLERANCE))
    if info and os.path.exists(info):
        steps, updates = steps_and_updates(info)
        print(f"# cost: {steps} steps, {updates:.4g} particle-updates"
              + (f", {cpu:.1f} s CPU, {wall:.1f} s wall" if cpu else "")
              + f" (GADGET-4: stored run {GADGET4_STEPS} steps, {GADGET4_SECONDS} s on one core; rerun {RERUN_STEPS} "
              f"steps, {RERUN_UPDATES:.4g} particle-updates, {RERUN_SECONDS} s CPU)")
    checks.append(("final scale factor", "1", a, a - 1.0, 1e-9))
    return report("32^3 box: z = 0 P(k) against GADGET-4 within 1% up to k = 2 h/Mpc", checks)


if __name__ == "__main__":
    sys.exit(main())
