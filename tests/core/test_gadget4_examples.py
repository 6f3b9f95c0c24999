"""The parameter files GADGET-4 ran (shared/reference/gadget4-examples) run unchanged, given an
IC file at the path they name."""
import os
import shutil

import h5py
import numpy as np
import pytest

from testutils import ROOT, run_cli

EXAMPLES = os.path.join(ROOT, "tests", "data", "gadget4-examples")


def test_plummer_param_and_config_run_as_they_are(tmp_path):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    for name in ("plummer.param", "plummer.Config.sh"):
        shutil.copy(os.path.join(EXAMPLES, name), run_dir / name)
    made = run_cli("ic", "plummer", "-o", tmp_path / "ic_plummer32k.hdf5", "--n", 2000, "--seed", 3)
    assert made.returncode == 0, made.stderr
    result = run_cli("run", "plummer.param", "--config", "plummer.Config.sh", "--steps", 3, "--quiet", cwd=run_dir)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    assert "MaxMemSize" in result.stderr and "ignored" in result.stderr  # known to GADGET, not used here
    with h5py.File(run_dir / "output" / "snapshot_000.hdf5", "r") as f:
        assert f["Header"].attrs["NumPart_Total"][1] == 2000
        assert f["Config"].attrs["SELFGRAVITY"] == 1
        assert f["Parameters"].attrs["ErrTolForceAcc"] == 0.005
        assert "tree gravity" in f["Header"].attrs["Schemes"].decode()
    assert os.path.exists(run_dir / "output" / "restartfiles" / "restart.0.hdf5")
    resumed = run_cli("run", "plummer.param", "--config", "plummer.Config.sh", "--restart", "--steps", 2,
                      "--quiet", cwd=run_dir)
    assert resumed.returncode == 0, resumed.stderr
