"""Error metric of an SPH scene's snapshot against its reference (used by the *_check scripts
and bench_sph.py)."""
import h5py


def snapshot_argument(doc, argv, what):
    """(snapshot, time) from the command line of a check (``what``: help of the argument); a
    snapshot at t = 0 is the initial state, nothing to compare: the verdict is FAILED (exit 1)."""
    import argparse

    from verdict import refuse

    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("snapshot", help=what)
    snapshot = ap.parse_args(argv).snapshot
    with h5py.File(snapshot, "r") as f:
        t = float(f["Header"].attrs["Time"])
    if t <= 0:
        raise SystemExit(refuse(f"{snapshot} is at t = {t}: the initial state, nothing to compare"))
    return snapshot, t


def metric(scene, snapshot):
    """The scene's error metric (gadgetpy.validate.metrics.sph_metric: shared with gadgetpy validate)."""
    from gadgetpy.validate.metrics import sph_metric

    return sph_metric(scene, snapshot)


def run_scene(yml, workdir, **overrides):
    """Run params/<yml> in workdir with overrides (ICs made there); returns (output dir, wall
    seconds, the Simulation)."""
    import os
    import time

    import yaml

    from gadgetpy.simulation import Simulation

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with open(os.path.join(root, "params", yml)) as f:
        params = yaml.safe_load(f)
    params.update({"InitCondFile": os.path.join(workdir, "ics.hdf5"), "OutputDir": os.path.join(workdir, "out")})
    params.update(overrides)
    path = os.path.join(workdir, "p.yml")
    with open(path, "w") as f:
        yaml.safe_dump(params, f)
    t0 = time.perf_counter()
    sim = Simulation.from_file(path, progress=False)
    sim.run()
    return os.path.join(workdir, "out"), time.perf_counter() - t0, sim


def scene_parser(n, tmax):
    """Command line of the scene checks: an output directory to read, or --run [--n] [--tmax]."""
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("outdir", nargs="?", help="output directory of a finished run")
    ap.add_argument("--run", action="store_true", help="run the scene first (in a temporary directory)")
    ap.add_argument("--n", type=int, default=n, help=f"resolution (default {n})")
    ap.add_argument("--tmax", type=float, default=tmax, help=f"end time (default {tmax})")
    return ap
