import numpy as np
import pytest

from gadgetpy.ic.plummer import make_plummer


@pytest.fixture(scope="session")
def plummer5k():
    pos, vel, m = make_plummer(5000, seed=3)
    return pos, vel, m
