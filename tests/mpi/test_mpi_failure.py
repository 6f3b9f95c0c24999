"""A failing rank stops the whole job under mpiexec -n 2, with its message, within seconds."""
import re
import time

import numpy as np
import pytest

from mpiutil import run_mpi, run_worker
from gadgetpy.io import formats
from gadgetpy.io.snapdata import SnapshotData

pytestmark = pytest.mark.mpi

LIMIT = 20.0  # seconds from the failure to the end of the job; measured: well under 1 s


def failing(mode, arg, tmp_path):
    """Run fail_worker; returns the result and the seconds from the failure to the job's end
    (the worker writes the time of the failure to a file: the launcher may drop the stdout of
    an aborted job)."""
    mark = tmp_path / "failing_at.txt"
    result = run_worker("fail_worker", mode, arg, timeout=60, env={"FAIL_MARK": str(mark)})
    ended = time.time()
    assert mark.exists(), (result.stdout, result.stderr)
    return result, ended - float(mark.read_text())


def test_user_error_on_one_rank_stops_the_job(tmp_path):
    missing = tmp_path / "no_such_ics.hdf5"
    result, after = failing("missing-ic", missing, tmp_path)
    assert result.returncode != 0
    assert f"gadgetpy: error: (rank 1) {missing}: file not found" in result.stderr
    assert "Traceback" not in result.stderr
    assert after < LIMIT, after
    print(f"job ended {after:.2f} s after rank 1 failed ({result.seconds:.2f} s in all)")


def test_unexpected_exception_on_one_rank_stops_the_job_with_its_traceback(tmp_path):
    result, after = failing("bug", tmp_path / "any.hdf5", tmp_path)
    assert result.returncode != 0
    assert "Traceback" in result.stderr and "in broken" in result.stderr
    assert "gadgetpy: error: (rank 1) RuntimeError: injected failure on rank 1" in result.stderr
    assert after < LIMIT, after


def test_an_exit_status_on_one_rank_stops_the_job(tmp_path):
    """A rank that only exits (here argparse's status 2) would leave the other waiting forever."""
    result, after = failing("bad-args", "frobnicate", tmp_path)
    assert result.returncode != 0
    assert "invalid choice: 'frobnicate'" in result.stderr
    assert after < LIMIT, after


def test_bad_value_in_one_ranks_share_stops_the_job(tmp_path):
    n = 64
    rng = np.random.default_rng(2)
    pos = rng.uniform(0, 1, (n, 3))
    pos[n - 3, 1] = np.nan  # in the second half: rank 1's share
    ids = np.arange(1, n + 1, dtype=np.uint64)
    data = SnapshotData(header={"MassTable": [0, 1.0 / n, 0, 0, 0, 0]},
                        particles={1: {"Coordinates": pos, "Velocities": np.zeros((n, 3)), "ParticleIDs": ids}})
    path = str(tmp_path / "ics.hdf5")
    formats.write_file(data, path)
    result, after = failing("bad-share", path, tmp_path)
    assert result.returncode != 0
    assert re.search(rf"gadgetpy: error: \(rank 1\) {re.escape(path)}: dataset PartType1/Coordinates has 1 "
                     rf"non-finite values \(first: particle ID {n - 2}", result.stderr), result.stderr
    assert "(rank 0)" not in result.stderr and "Traceback" not in result.stderr
    assert after < LIMIT, after


def test_gadgetpy_run_under_mpiexec_fails_cleanly_on_every_rank(tmp_path):
    """The user's command with an IC file that does not exist: an error line, exit status 1."""
    params = tmp_path / "p.yml"
    params.write_text(f"InitCondFile: {tmp_path / 'missing_ics'}\nOutputDir: {tmp_path / 'out'}\n"
                      "TimeBegin: 0.0\nTimeMax: 1.0\nTimeBetSnapshot: 0.5\nMaxSizeTimestep: 0.01\n"
                      "UnitLength_in_cm: 1.0\nUnitMass_in_g: 1.0\nUnitVelocity_in_cm_per_s: 1.0\n"
                      "GravityConstantInternal: 1.0\n")
    result = run_mpi(["-m", "gadgetpy", "run", params, "--quiet"], timeout=120)
    assert result.returncode == 1, result.stderr
    assert re.search(r"gadgetpy: error: \(rank [01]\) ", result.stderr), result.stderr
    assert "Traceback" not in result.stderr
    assert result.seconds < 60
