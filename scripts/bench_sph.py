"""SPH accuracy against cost: runs scenes (each in a subprocess with NUMBA_NUM_THREADS set),
prints a markdown table of the error metric, the wall seconds of the SPH module and of the
whole run, particle-updates (sum of active gas over steps), us per update, and neighbour
interactions per second. Compile time is measured apart (a first run with an empty cache dir).

    python scripts/bench_sph.py [--threads 1 2] [--quick]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

CASES = [  # (label, scene yml, metric scene, overrides)
    ("Sod n=16 (9216)", "sod.yml", "sod", {"InitCondGenerator": "sod --n 16 --gamma 1.4"}),
    ("Sod n=24 (31104)", "sod.yml", "sod", {}),
    ("Sod n=24, Wendland C2 100", "sod.yml", "sod", {"SPHKernel": "wendland_c2", "DesNumNgb": 100}),
    ("Sod n=24, 48 neighbours", "sod.yml", "sod", {"DesNumNgb": 48}),
    ("Sod n=24, TIMEDEP_ART_VISC", "sod.yml", "sod", {"TIMEDEP_ART_VISC": True}),
    ("Gresho 32x32x4", "gresho.yml", "gresho", {}),
    ("Sedov 32^3 (limiter on)", "sedov.yml", "sedov", {}),
]

RUNNER = """
import json, sys, time
t0 = time.time()
from gadgetpy.simulation import Simulation
sim = Simulation.from_file(sys.argv[1], progress=False)
sim.run()
sph = [v for k, v in sim.timings.items() if k.startswith("SPH")][0]
mod = [m for m in sim.modules if m.name.startswith("SPH")][0]
print(json.dumps({"wall": time.time() - t0, "sph": sph, "updates": mod.stats["updates"],
                  "interactions": mod.stats["interactions"], "steps": sim.step}))
"""


def run_case(yml, overrides, threads, workdir):
    with open(os.path.join(ROOT, "params", yml)) as f:
        params = yaml.safe_load(f)
    params.update(overrides)
    params["InitCondFile"] = os.path.join(workdir, "ics.hdf5")
    params["OutputDir"] = os.path.join(workdir, "out")
    params["OUTPUT_IN_DOUBLEPRECISION"] = True
    path = os.path.join(workdir, "params.yml")
    with open(path, "w") as f:
        yaml.safe_dump(params, f)
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
    out = subprocess.run([sys.executable, "-c", RUNNER, path], env=env, capture_output=True, text=True, check=True)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    snaps = sorted(p for p in os.listdir(params["OutputDir"]) if p.startswith("snapshot_"))
    return res, os.path.join(params["OutputDir"], snaps[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--cases", type=int, nargs="*", help="indices into CASES")
    args = ap.parse_args()
    sys.path.insert(0, HERE)
    from sph_metrics import metric

    cases = CASES if not args.cases else [CASES[i] for i in args.cases]
    print("| case | threads | steps | updates | SPH wall [s] | run wall [s] | us/update (SPH) | us/update (run) | "
          "interactions/s (SPH) | metric |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for label, yml, scene, over in cases:
        for th in args.threads:
            with tempfile.TemporaryDirectory() as d:
                res, snap = run_case(yml, over, th, d)
                m = metric(scene, snap)
            upd = res["updates"]
            ms = ", ".join(f"{k} {v:.4g}" for k, v in m.items())
            print(f"| {label} | {th} | {res['steps']} | {upd:.3g} | {res['sph']:.1f} | {res['wall']:.1f} | "
                  f"{1e6 * res['sph'] / upd:.2f} | {1e6 * res['wall'] / upd:.2f} | "
                  f"{res['interactions'] / res['sph']:.3g} | {ms} |", flush=True)


if __name__ == "__main__":
    main()
