"""Parallel I/O throughput: reading IC shares and writing snapshots on 1 and 2 ranks.

    python scripts/bench_pio.py --n 1000000 --ranks 1 2 --repeat 3 --dir /tmp/bench_pio

makes N dark-matter particles (float32 positions and velocities, uint32 IDs: 28 bytes each, as
a GADGET snapshot stores them) in GADGET HDF5 (1 and 2 files) and binary format 2, then for each
rank count launches ``mpiexec -n R`` on itself, which times (slowest rank, medians of
``--repeat``) read_share of each IC and write_snapshot with NumFilesPerSnapshot 1 and 2 (and
MaxFilesWithConcurrentIO 1 and all). The files are read back from the page cache (they were
just written) and written without fsync: this measures the code's work (slicing, seeking,
gathering, HDF5), not the disk.
"""
import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np


def make_ics(n, folder):
    from gadgetpy.io import formats
    from gadgetpy.io.snapdata import SnapshotData

    rng = np.random.default_rng(1)
    data = SnapshotData(header={"BoxSize": 1.0, "MassTable": [0, 1.0 / n, 0, 0, 0, 0]},
                        particles={1: {"Coordinates": rng.uniform(0, 1, (n, 3)).astype(np.float32),
                                       "Velocities": rng.normal(0, 1, (n, 3)).astype(np.float32),
                                       "ParticleIDs": np.arange(1, n + 1, dtype=np.uint32)}})
    paths = {"hdf5, 1 file": os.path.join(folder, "ics.hdf5"), "hdf5, 2 files": os.path.join(folder, "ics2"),
             "gadget2, 1 file": os.path.join(folder, "ics.g2")}
    formats.write_file(data, paths["hdf5, 1 file"])
    formats.write_file(data, paths["hdf5, 2 files"], nfiles=2)
    formats.write_file(data, paths["gadget2, 1 file"], fmt=2)
    return paths


def timed(comm, function, repeat):
    times = []
    for _ in range(repeat):
        comm.barrier()
        t0 = time.perf_counter()
        function()
        times.append(comm.max(time.perf_counter() - t0))
    return float(np.median(times))


def worker(args):
    from gadgetpy.parallel import pio
    from gadgetpy.parallel.comm import world

    comm = world()
    paths = json.loads(args.paths)
    results = []
    share = None
    for label, path in paths.items():
        seconds = timed(comm, lambda: pio.read_share(comm, path), args.repeat)
        results.append(("read " + label, seconds))
        share = share or pio.read_share(comm, path)
    for nfiles, concurrent in ((1, 0), (2, 1), (2, 0)):
        base = os.path.join(args.dir, f"out_{comm.size}_{nfiles}_{concurrent}")
        seconds = timed(comm, lambda: pio.write_snapshot(comm, share, base, nfiles, max_concurrent=concurrent),
                        args.repeat)
        results.append((f"write {nfiles} file{'s' if nfiles > 1 else ''}, MaxFilesWithConcurrentIO "
                        f"{concurrent or 'all'}", seconds))
    if comm.is_root:
        print(json.dumps(results))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=1_000_000)
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--dir", default="bench_pio")
    parser.add_argument("--paths", help=argparse.SUPPRESS)  # the worker's IC files
    args = parser.parse_args()
    if args.paths:
        return worker(args)
    os.makedirs(args.dir, exist_ok=True)
    paths = make_ics(args.n, args.dir)
    mpiexec = os.path.join(os.path.dirname(sys.executable), "mpiexec")
    table = {}
    for ranks in args.ranks:
        command = [mpiexec, "-n", str(ranks), sys.executable, os.path.abspath(__file__), "--n", str(args.n),
                   "--repeat", str(args.repeat), "--dir", args.dir, "--paths", json.dumps(paths)]
        env = dict(os.environ, NUMBA_NUM_THREADS="1")
        out = subprocess.run(command, capture_output=True, text=True, env=env, check=True).stdout
        for label, seconds in json.loads(out.strip().splitlines()[-1]):
            table.setdefault(label, {})[ranks] = seconds
    megabytes = args.n * 28 / 1e6
    print(f"{args.n} particles ({megabytes:.0f} MB of data), medians of {args.repeat}, slowest rank")
    print(f"{'operation':52}" + "".join(f"{f'{r} rank' + ('s' if r > 1 else ''):>20}" for r in args.ranks))
    for label, row in table.items():
        print(f"{label:52}" + "".join(f"{f'{row[r]:.3f} s ({megabytes / row[r]:.0f} MB/s)':>20}" for r in args.ranks))


if __name__ == "__main__":
    main()
