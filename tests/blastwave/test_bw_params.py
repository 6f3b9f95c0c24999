"""Bad input to the blastwave module: a clear error naming the file and the key, no traceback."""
import os
import subprocess
import sys

import pytest

import bwbox
from gadgetpy.errors import ParameterError


def test_blastwave_with_the_multiphase_model_is_refused(tmp_path):
    params, _ = bwbox.box(tmp_path, n=4, t_end_myr=1.0, extra=dict(MULTIPHASE=True))
    r = subprocess.run([sys.executable, "-m", "gadgetpy", "run", params, "--quiet"], capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=bwbox.sfbox.ROOT, NUMBA_NUM_THREADS="1"), timeout=600)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert lines[0].startswith(f"gadgetpy: error: {params}: BLASTWAVE_FEEDBACK: ") and "MULTIPHASE: false" in lines[0]


@pytest.mark.parametrize("extra, key", [(dict(STARFORMATION=False), "BLASTWAVE_FEEDBACK"),
                                        (dict(dMSNIImin=40.0, dMSNIImax=20.0), "dMSNIImin"),
                                        (dict(achIMF="Salpeter"), "achIMF"),
                                        (dict(dMSNIImax=120.0), "dMSNIImax")])
def test_bad_blastwave_parameters(tmp_path, extra, key):
    from gadgetpy.params import loader
    from gadgetpy.simulation import Simulation

    params, _ = bwbox.box(tmp_path, n=4, t_end_myr=1.0, extra=extra)
    with pytest.raises(ParameterError) as err:
        Simulation(loader.load(params), progress=False)
    assert f"{key}" in str(err.value) and str(params) in str(err.value), str(err.value)
