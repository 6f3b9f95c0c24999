#!/usr/bin/env python
"""Error and cost of each AccuracyPreset (fast | default | precise; gadgetpy/params/presets.py) on
the Sedov blast and the Plummer sphere (the validation scenes of gadgetpy/validate/scenes.py,
with the scene files' own accuracy keys removed so that the preset sets them).

Errors: Sedov, the shock radius (peak of the smoothed profile) against the Sedov-Taylor
R(t) and the total energy's drift; Plummer, r_half against the analytic equilibrium value and the
energy drift over one crossing time. Cost: CPU seconds of the run (time.process_time, every
thread), wall seconds and particle-steps, all measured in the same invocation; --repeat takes
the median CPU time over repeats. For a count that does not depend on the machine's load, run
one preset at a time under perf: perf stat -e instructions:u python scripts/presets.py --scenes
sedov --presets fast (the instructions include Python's start and the kernels' loading, ~1e10).

    python scripts/presets.py [--sedov-n 16] [--plummer-n 2000] [--repeat 1] [--scenes sedov,plummer]
"""
import argparse
import os
import statistics
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from gadgetpy.validate import runner  # noqa: E402
from gadgetpy.validate.scenes import SCENES  # noqa: E402

KNOBS = ("ErrTolForceAcc", "ErrTolTheta", "ErrTolIntAccuracy", "CourantFac", "DesNumNgb", "MaxNumNgbDeviation",
         "TypeOfOpeningCriterion")
PRESETS = ("fast", "default", "precise")
ERRORS = {"sedov": ("R_smooth_err", "energy_drift"), "plummer": ("r_half_err", "energy_err")}


def measure(scene, n, preset, repeat, work):
    runs = []
    for k in range(repeat):
        # TypeOfOpeningCriterion stays the scene's (1, relative) so that ErrTolForceAcc acts
        drop = tuple(key for key in KNOBS if key != "TypeOfOpeningCriterion")
        runs.append(runner.run(ROOT, SCENES[scene], n, True, os.path.join(work, f"{scene}_{preset}_{k}"),
                               extra={"AccuracyPreset": preset}, drop=drop))
    cpu = statistics.median(r.cost["cpu_s"] for r in runs)
    wall = statistics.median(r.cost["wall_s"] for r in runs)
    return runs[0], cpu, wall


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sedov-n", type=int, default=16)
    ap.add_argument("--plummer-n", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--scenes", default="sedov,plummer", help="comma-separated: sedov, plummer (default both)")
    ap.add_argument("--presets", default="fast,default,precise", help="comma-separated presets to run")
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as work:
        chosen = args.scenes.split(",")
        for scene, n in (("sedov", args.sedov_n), ("plummer", args.plummer_n)):
            if scene not in chosen:
                continue
            for preset in args.presets.split(","):
                r, cpu, wall = measure(scene, n, preset, args.repeat, work)
                rows.append((scene, n, preset, r, cpu, wall))
                e = ", ".join(f"{k} {r.metrics[k]:+.4g}" for k in ERRORS[scene])
                print(f"{scene} {n} {preset}: {e}; CPU {cpu:.3g} s, wall {wall:.3g} s, {r.cost['steps']} steps, "
                      f"{r.cost['particle_steps']} particle-steps", flush=True)
    print()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"| scene | N | preset | {' | '.join(['error 1', 'error 2'])} | CPU s | wall s | particle-steps | "
          "CPU / precise's |")
    print("|---|---|---|---|---|---|---|---|---|")
    for scene, n, preset, r, cpu, wall in rows:
        ref = next((c for s, _, p, _, c, _ in rows if s == scene and p == "precise"), float("nan"))
        e = " | ".join(f"{k} {r.metrics[k]:+.3g}" for k in ERRORS[scene])
        print(f"| {scene} | {r.npart} | {preset} | {e} | {cpu:.3g} | {wall:.3g} | {r.cost['particle_steps']} | "
              f"{cpu / ref:.2f} |")
    print(f"\n(load average {load:.1f} at the end, {os.cpu_count()} cores; CPU median of {args.repeat} run(s))")
    return 0


if __name__ == "__main__":
    sys.exit(main())
