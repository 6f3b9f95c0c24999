"""Threads inside a rank: one numba thread per rank by default under an MPI launcher.

Several ranks on one node each starting a thread per core would oversubscribe the cores (with
2 ranks on 8 cores, 16 threads). So a multi-rank job runs one numba thread per rank unless the
user sets NUMBA_NUM_THREADS (e.g. 2 ranks x 4 threads on 8 cores: ``NUMBA_NUM_THREADS=4
mpirun -n 2 ...``). On one rank numba's default (all cores) is kept.
"""
import os
import sys

from gadgetpy.parallel.comm import launched_ranks


def one_thread_per_rank():
    """Under an MPI launcher with more than one rank and no NUMBA_NUM_THREADS: one thread.
    Returns the number of threads chosen, or None when nothing was changed."""
    if launched_ranks() <= 1 or "NUMBA_NUM_THREADS" in os.environ:
        return None
    os.environ["NUMBA_NUM_THREADS"] = "1"  # read by numba when it is first imported
    if "numba" in sys.modules:  # imported already: lower the running count instead
        sys.modules["numba"].set_num_threads(1)
    return 1
