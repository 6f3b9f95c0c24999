"""One numba thread per rank by default under mpiexec; NUMBA_NUM_THREADS overrides it."""
import pytest

from mpiutil import run_mpi

pytestmark = pytest.mark.mpi

PROBE = ("from gadgetpy.parallel import threads; threads.one_thread_per_rank(); import numba; "
         "print('threads', numba.get_num_threads())")


def test_one_thread_per_rank_by_default():
    result = run_mpi(["-c", PROBE], env={"NUMBA_NUM_THREADS": None}, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["threads", "1"] * 2


def test_numba_num_threads_overrides():
    result = run_mpi(["-c", PROBE], env={"NUMBA_NUM_THREADS": "2"}, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["threads", "2"] * 2
