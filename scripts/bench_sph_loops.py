"""The two SPH loops alone, on one captured step: runs a scene until the first call of the density
loop and of the force loop with all gas active from the ``--call``-th call on, keeps their
arguments, stops the run, and times each loop on them again and again (process time, the least
of ``--repeats`` calls), printing us per target. Resolves changes to the loops of a few per cent
where whole runs scatter by more on a shared machine; the loops' outputs are hashed, so two code trees can be checked for the same bits on the same input
(docs/benchmarks.md, "SPH step, session 10").

    python scripts/bench_sph_loops.py [--scene sod|sedov] [--call 40] [--repeats 5]
"""
import argparse
import hashlib
import os
import sys
import tempfile
import time

import numpy as np
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = {"sod": ("sod.yml", {}), "sedov": ("sedov.yml", {"InitCondGenerator": "sedov --n 24 --ninject 32"})}


class _Captured(Exception):
    pass


def capture(scene, first_call, workdir):
    """(density_loop arguments, force_loop arguments) of the first all-active calls."""
    import gadgetpy.sph.density as density
    import gadgetpy.sph.forces as forces
    from gadgetpy.simulation import Simulation

    yml, over = SCENES[scene]
    with open(os.path.join(ROOT, "params", yml)) as f:
        params = yaml.safe_load(f)
    params.update(over, InitCondFile=os.path.join(workdir, "ics.hdf5"), OutputDir=os.path.join(workdir, "out"))
    path = os.path.join(workdir, "params.yml")
    with open(path, "w") as f:
        yaml.safe_dump(params, f)
    got = {}
    calls = {"density": 0, "force": 0}
    loops = {"density": density.density_loop, "force": forces.force_loop}
    active_arg = {"density": 16, "force": 25}  # position of the sorted active mask

    def wrap(name):
        def loop(*args):
            calls[name] += 1
            if name not in got and calls[name] >= first_call and args[active_arg[name]].all():
                got[name] = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
            loops[name](*args)
            if len(got) == 2:
                raise _Captured
        return loop

    density.density_loop, forces.force_loop = wrap("density"), wrap("force")
    try:
        Simulation.from_file(path, progress=False).run()
    except _Captured:
        pass
    finally:
        density.density_loop, forces.force_loop = loops["density"], loops["force"]
    if len(got) < 2:
        raise SystemExit(f"{scene}: no all-active call of both loops from call {first_call} on")
    return got


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", choices=sorted(SCENES), default="sod")
    ap.add_argument("--call", type=int, default=40, help="capture from this call of each loop on (default 40)")
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    sys.path.insert(0, ROOT)
    import gadgetpy.sph.density as density
    import gadgetpy.sph.forces as forces

    with tempfile.TemporaryDirectory() as d:
        got = capture(a.scene, a.call, d)
    # (position of the active mask, range of the output arrays in the loop's arguments)
    for name, loop, active, outs in (("density", density.density_loop, 16, slice(25, 36)),
                                     ("force", forces.force_loop, 25, slice(34, 41))):
        args = got[name]
        loop(*args)
        times = []
        for _ in range(a.repeats):
            c0 = time.process_time()
            loop(*args)
            times.append(time.process_time() - c0)
        targets = int(args[active].sum())
        digest = hashlib.sha1(b"".join(x.tobytes() for x in args[outs])).hexdigest()[:12]
        print(f"{a.scene} {name} loop: {targets} targets, least of {a.repeats} {1e3 * min(times):.1f} ms, "
              f"{1e6 * min(times) / targets:.3f} us per target (median {1e3 * np.median(times):.1f} ms); "
              f"outputs sha1 {digest}")


if __name__ == "__main__":
    main()
