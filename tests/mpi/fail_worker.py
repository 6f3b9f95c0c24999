"""Run under mpiexec by tests/mpi/test_mpi_failure.py: one rank fails, the other waits in a
collective call (as it would in a particle exchange), and the job must still end at once.

    fail_worker.py missing-ic MISSING   rank 1: `gadgetpy info MISSING` (a UserError)
    fail_worker.py bug FILE             rank 1: `gadgetpy info FILE` with an injected exception
    fail_worker.py bad-args WORD        rank 1: `gadgetpy WORD` (argparse exits with status 2)
    fail_worker.py bad-share IC         both ranks read their share of IC and load it as a run
                                        does; only rank 1's share has the bad value

Each writes ``<unix time>`` to $FAIL_MARK (and ``failing-at <unix time>`` on stdout) just before
the failure.
"""
import os
import sys
import time

from gadgetpy import cli
from gadgetpy.parallel import failure, pio
from gadgetpy.parallel.comm import world


def mark():
    """The time of the failure, in the file $FAIL_MARK (durable even when the launcher drops
    the output of an aborted job) and on stdout."""
    now = f"{time.time():.6f}"
    if os.environ.get("FAIL_MARK"):
        with open(os.environ["FAIL_MARK"], "w") as f:
            f.write(now)
            f.flush()
            os.fsync(f.fileno())
    print(f"failing-at {now}", flush=True)


def main(argv):
    comm = world()
    mode, path = argv
    if mode == "bad-share":
        from gadgetpy.io.ics import load_particles

        try:
            share = pio.read_share(comm, path)
            if comm.rank == 1:
                mark()
            load_particles(share, path)
        except Exception as err:  # as cli.main does
            failure.stop_job(err, comm)
        comm.barrier()
        return 0
    if comm.rank == 0:
        comm.barrier()  # never matched: rank 1 fails first
        return 0
    if mode == "bug":
        def broken(args):
            raise RuntimeError("injected failure on rank 1")

        cli.cmd_info = broken
    mark()
    # what cli.main does on a multi-rank job for a command every rank runs (run_on_every_rank);
    # commands other than `run` go to rank 0 only (cli._on_rank_zero), so the command is called
    # directly here to make rank 1 fail alone
    if mode == "bad-args":
        return failure.run_on_every_rank(lambda: cli._command([path]))
    return failure.run_on_every_rank(lambda: cli._command(["info", path]))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
