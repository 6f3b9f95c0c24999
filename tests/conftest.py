"""Fixtures shared by the test folders."""
import numpy as np
import pytest

from testutils import write_hdf5_ics_independently


@pytest.fixture
def ballistic_setup(tmp_path):
    """A periodic box of DM particles with random velocities, ICs written independently."""
    rng = np.random.default_rng(3)
    n = 500
    pos = rng.uniform(0, 1, size=(n, 3))
    vel = rng.normal(0, 0.3, size=(n, 3))
    ids = np.arange(1, n + 1, dtype=np.uint64)
    ics = tmp_path / "ics.hdf5"
    mass_table = [0, 1.0 / n, 0, 0, 0, 0]
    write_hdf5_ics_independently(ics, {1: {"Coordinates": pos, "Velocities": vel, "ParticleIDs": ids}},
                                 mass_table=mass_table, box=1.0)
    return tmp_path, ics, pos, vel, ids
