"""Run under mpiexec by tests/mpi/test_mpi_io.py: parallel IC reading and snapshot writing.

    pio_worker.py read IC OUTDIR       each rank saves its share to OUTDIR/share.<rank>.npz, after
                                       checking that header, parameters and config equal the
                                       whole-file reader's
    pio_worker.py ids IC               check_unique_ids of the shares; prints what it raised
    pio_worker.py write IC BASE NFILES MAXCONCURRENT [mixed|fail|times]
                                       read shares of IC, write them as a snapshot; 'mixed' makes
                                       the ranks' dtypes and MassTable choices differ first;
                                       'fail': rank 1's file write fails half-way (a full disk),
                                       and each rank prints what write_snapshot raised;
                                       'times': the root prints when each file was being written
"""
import sys

import numpy as np

from gadgetpy.io import formats
from gadgetpy.parallel import pio
from gadgetpy.parallel.comm import world


def same_header(a, b):
    assert a.header.keys() == b.header.keys()
    for key, value in a.header.items():
        assert np.array_equal(value, b.header[key]), key
    assert a.parameters == b.parameters and a.config == b.config


def main(argv):
    comm = world()
    assert comm.size > 1
    mode, ic = argv[0], argv[1]
    share = pio.read_share(comm, ic)
    if mode == "read":
        same_header(share, formats.read_file(ic))
        np.savez(f"{argv[2]}/share.{comm.rank}.npz",
                 **{f"{t}/{name}": array for t, sets in share.particles.items() for name, array in sets.items()})
        return 0
    if mode == "ids":
        try:
            pio.check_unique_ids(comm, share, ic)
            line = f"rank {comm.rank}: unique"
        except Exception as err:
            line = f"rank {comm.rank} raised {type(err).__name__}: {err}"
        report(comm, line)
        return 0
    base, nfiles, concurrent = argv[2], int(argv[3]), int(argv[4])
    if len(argv) > 5 and argv[5] == "mixed":
        if comm.rank == 1:  # 64-bit IDs here, 32-bit on rank 0: the file must hold 64-bit IDs
            for sets in share.particles.values():
                sets["ParticleIDs"] = sets["ParticleIDs"].astype(np.uint64)
        if comm.rank == 0 and len(share.particles[4]["ParticleIDs"]):
            # constant masses found here (MassTable), a Masses dataset elsewhere
            share.particles[4]["Masses"][:] = share.particles[4]["Masses"][0]
            share.header["MassTable"][4] = share.particles[4].pop("Masses")[0]
    if len(argv) > 5 and argv[5] == "fail":
        return write_failing_on_rank_1(comm, share, base, nfiles, concurrent)
    if len(argv) > 5 and argv[5] == "times":
        return write_timed(comm, share, base, nfiles, concurrent)
    written = pio.write_snapshot(comm, share, base, nfiles, max_concurrent=concurrent)
    if comm.is_root:
        print("\n".join(written))
    return 0


def write_timed(comm, share, base, nfiles, concurrent):
    import json
    import time

    from gadgetpy.io import gadget_hdf5

    real, spans = gadget_hdf5.write_file, []

    def timed(tmp, *args):
        start = time.time()
        real(tmp, *args)
        time.sleep(0.2)  # make any overlap of two files' writing plain to see
        spans.append((tmp, start, time.time()))

    gadget_hdf5.write_file = timed
    pio.write_snapshot(comm, share, base, nfiles, max_concurrent=concurrent)
    everyone = comm.allgather(spans)
    if comm.is_root:
        print(json.dumps([span for spans in everyone for span in spans]))
    return 0


def write_failing_on_rank_1(comm, share, base, nfiles, concurrent):
    from gadgetpy.io import gadget_hdf5

    if comm.rank == 1:
        real = gadget_hdf5._unit_attributes

        def disk_full(dset, field, parameters):  # after the file and its first dataset exist
            real(dset, field, parameters)
            raise OSError(28, "No space left on device")

        gadget_hdf5._unit_attributes = disk_full
    line = None
    try:
        pio.write_snapshot(comm, share, base, nfiles, max_concurrent=concurrent)
    except Exception as err:
        line = f"rank {comm.rank} raised {type(err).__name__}: {err}"
    report(comm, line)
    return 0


def report(comm, line):
    """Every rank's line (None: nothing), printed by rank 0 in rank order: two ranks printing
    at once can interleave their lines on the shared stdout."""
    lines = comm.allgather(line)
    if comm.is_root:
        print("\n".join(x for x in lines if x is not None), flush=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
