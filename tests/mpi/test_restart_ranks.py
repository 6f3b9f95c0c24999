"""Restart files are per rank and resume only on the rank count that wrote them."""
import os
import shutil

import h5py
import pytest

from mpiutil import run_worker
from testutils import run_cli, write_params
from gadgetpy.errors import UserError
from gadgetpy.io import restart

pytestmark = pytest.mark.mpi

BASE = dict(SnapshotFileBase="snap", TimeBegin=0.0, TimeMax=1.0, TimeOfFirstSnapshot=0.0, TimeBetSnapshot=0.5,
            MaxSizeTimestep=1 / 16, BoxSize=1.0, PERIODIC=True, UnitLength_in_cm=1.0, UnitMass_in_g=1.0,
            UnitVelocity_in_cm_per_s=1.0)


@pytest.fixture
def one_rank_restart(ballistic_setup):
    tmp, ics = ballistic_setup[:2]
    params = write_params(tmp / "p.yml", InitCondFile=str(ics), OutputDir=str(tmp / "out"), **BASE)
    result = run_cli("run", params, "--steps", 2, "--quiet")
    assert result.returncode == 0, result.stderr
    return params, str(tmp / "out")


def test_restart_file_records_rank_and_rank_count(one_rank_restart):
    params, out = one_rank_restart
    assert restart.restart_files(out) == [restart.restart_path(out, 0)]
    with h5py.File(restart.restart_path(out, 0), "r") as f:
        assert (int(f.attrs["rank"]), int(f.attrs["nranks"])) == (0, 1)
    restart.check_rank_count(out, 1, params)
    with pytest.raises(UserError, match=r"restart\.0\.hdf5 were written by a run on 1 MPI rank, and this run has 2"):
        restart.check_rank_count(out, 2, params)


def test_one_rank_refuses_restart_files_of_two(one_rank_restart):
    params, out = one_rank_restart
    first, second = restart.restart_path(out, 0), restart.restart_path(out, 1)
    shutil.copyfile(first, second)
    for rank, path in enumerate((first, second)):
        with h5py.File(path, "r+") as f:
            f.attrs["rank"], f.attrs["nranks"] = rank, 2
    restart.check_rank_count(out, 2, params)
    result = run_cli("run", params, "--restart", "--quiet")
    assert result.returncode == 1
    assert (f"{first} .. restart.1.hdf5 were written by a run on 2 MPI ranks, and this run has 1" in result.stderr
            and "mpirun -n 2" in result.stderr), result.stderr
    assert "Traceback" not in result.stderr
    os.remove(second)
    with pytest.raises(UserError, match=r"restart file .*restart\.1\.hdf5 of rank 1 is missing"):
        restart.check_rank_count(out, 2, params)


def test_two_ranks_refuse_restart_files_of_one(one_rank_restart):
    params, out = one_rank_restart
    result = run_worker("restart_worker", out, params, timeout=60)
    assert result.returncode == 1
    assert "were written by a run on 1 MPI rank, and this run has 2" in result.stderr, result.stderr
    assert "(rank " in result.stderr and "Traceback" not in result.stderr
