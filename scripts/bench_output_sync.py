"""What outputs cost the timeline (issue 17, item 7): GADGET-4's own Sedov files
(tests/data/gadget4-examples/sedov.param + sedov.Config.sh: snapshots every 0.02, not binary
fractions of the timeline; MaxSizeTimestep 0.001) run unchanged on an n^3 Sedov lattice (E = 1 in
32 particles), and the steps counted from info.txt: all steps, steps shorter than 1e-5, and the
particle-updates (the sum of the active counts). A code that synchronises every particle at each
output takes a geometric run of short all-active steps before it (the binary expansion of the
output tick); one that drifts and predicts to the output time (GADGET-4) takes none. Runs the
installed gadgetpy, or that of --tree (e.g. an older commit), one numba thread.

    python scripts/bench_output_sync.py [--n 16] [--tree DIR]
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PRELUDE = ("import sys; sys.meta_path[:] = [f for f in sys.meta_path if 'editable' not in repr(f)]; "
           "sys.path.insert(0, {tree!r}); import runpy; sys.argv[0] = 'gadgetpy'; "
           "runpy.run_module('gadgetpy', run_name='__main__')")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=16, help="lattice particles per side (default 16)")
    ap.add_argument("--tree", default=None, help="repository root of the gadgetpy to run (default: the installed one)")
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="bench_output_sync_")
    ex = os.path.join(ROOT, "tests", "data", "gadget4-examples")
    shutil.copy(os.path.join(ex, "sedov.Config.sh"), work)
    text = open(os.path.join(ex, "sedov.param")).read()
    lines = []
    for line in text.splitlines():
        key = line.split()[0] if line.split() else ""
        if key == "InitCondFile":
            line = "InitCondFile ic_sedov"
        elif key == "OutputListFilename":
            line = "OutputListFilename empty.txt"
        lines.append(line)
    open(os.path.join(work, "sedov.param"), "w").write("\n".join(lines) + "\n")
    open(os.path.join(work, "empty.txt"), "w").close()
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    gadgetpy = ["-c", PRELUDE.format(tree=os.path.abspath(a.tree))] if a.tree else ["-m", "gadgetpy"]
    subprocess.run([sys.executable, *gadgetpy, "ic", "sedov", "--n", str(a.n), "--ninject", "32", "-o",
                    os.path.join(work, "ic_sedov.hdf5")], cwd=work, env=env, check=True, capture_output=True)
    r = subprocess.run([sys.executable, *gadgetpy, "run", "sedov.param", "--config", "sedov.Config.sh", "--quiet"],
                       cwd=work, env=env, capture_output=True, text=True)
    if r.returncode:
        raise SystemExit(r.stderr)
    steps, short, updates = 0, 0, 0
    with open(os.path.join(work, "output", "info.txt")) as f:
        for line in f:
            if line.startswith("Sync-Point"):
                fields = line.replace(",", " ").split()
                dt = float(fields[fields.index("Systemstep:") + 1])
                steps += 1
                short += dt < 1e-5
                updates += int(fields[fields.index("active:") + 1])
    snaps = len([s for s in os.listdir(os.path.join(work, "output")) if s.startswith("snapshot_")])
    print(f"Sedov {a.n}^3, GADGET-4's sedov.param (snapshots every 0.02), gadgetpy of {a.tree or 'the installed tree'}: "
          f"{steps} steps, {short} shorter than 1e-5, {updates} particle-updates, {snaps} snapshots")
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
