"""Stability at the extremes (issue 16, item 6), the fast cases of gravity: very few particles,
a zero-mass particle, coincident particles. Each runs to its end with finite values and passes
its check (docs/validation.md, "Extremes")."""
import h5py
import numpy as np

from testutils import write_hdf5_ics_independently, write_params
from gadgetpy.simulation import Simulation


def _run(tmp_path, name, pos, vel, mass, t_max=1.0, **extra):
    n = len(pos)
    data = {"Coordinates": np.array(pos, float), "Velocities": np.array(vel, float),
            "ParticleIDs": np.arange(1, n + 1, dtype=np.uint64), "Masses": np.array(mass, float)}
    write_hdf5_ics_independently(tmp_path / f"{name}.hdf5", {1: data})
    params = dict(InitCondFile=str(tmp_path / f"{name}.hdf5"), OutputDir=str(tmp_path / f"out_{name}"),
                  TimeBegin=0.0, TimeMax=t_max, TimeBetSnapshot=t_max, MaxSizeTimestep=0.01, SELFGRAVITY=True,
                  GravityConstantInternal=1.0, SofteningComovingClass1=0.05, SofteningMaxPhysClass1=0.05,
                  SofteningClassOfPartType1=1, UnitLength_in_cm=1.0, UnitMass_in_g=1.0, UnitVelocity_in_cm_per_s=1.0,
                  OUTPUT_IN_DOUBLEPRECISION=True)
    params.update(extra)
    sim = Simulation.from_file(write_params(tmp_path / f"{name}.yml", **params), progress=False)
    sim.run()
    with h5py.File(tmp_path / f"out_{name}" / "snapshot_001.hdf5", "r") as f:
        order = np.argsort(f["PartType1/ParticleIDs"][...])
        x, v = f["PartType1/Coordinates"][...][order], f["PartType1/Velocities"][...][order]
    assert len(x) == n and np.isfinite(x).all() and np.isfinite(v).all()  # none lost, nothing NaN
    return sim, x, v


def test_one_particle_moves_ballistically(tmp_path):
    """N = 1: no force (the tree of one particle has no other mass): x = v t exactly to round-off."""
    _, x, v = _run(tmp_path, "n1", [[0.0, 0.0, 0.0]], [[0.1, 0.0, 0.0]], [1.0])
    assert np.allclose(x, [[0.1, 0, 0]], rtol=0, atol=1e-12) and np.allclose(v, [[0.1, 0, 0]], rtol=0, atol=1e-15)


def test_two_particles_on_a_circular_orbit(tmp_path):
    """N = 2: equal masses 1/2 at separation 1 (beyond the softening's 2.8 eps = 0.14, so Newtonian),
    v = sqrt(G m / (4 r)) x 2 = 1/2 each: a circular orbit of period 2 pi r / v = 2 pi x 0.5 / 0.5.
    After t = 1 (1/6 of an orbit) the separation is still 1 and the phase 1 rad: the leapfrog's
    error with ~100 steps per radian is O(dt^2) ~ 1e-4 (bound 1e-3)."""
    sim, x, v = _run(tmp_path, "n2", [[-0.5, 0, 0], [0.5, 0, 0]], [[0, -0.5, 0], [0, 0.5, 0]], [0.5, 0.5])
    d = x[1] - x[0]
    assert abs(np.linalg.norm(d) - 1.0) < 1e-3
    assert abs(np.arctan2(d[1], d[0]) - 1.0) < 1e-3
    assert np.abs(x.sum(0)).max() < 1e-12  # the centre of mass stays at the origin


def test_zero_mass_particle_is_a_test_particle(tmp_path):
    """A zero-mass particle feels the others and pulls on none: the massive particles move as in
    the run without it (to round-off of the tree's sums), and it moves (it falls)."""
    pos = [[0, 0, 0], [0.7, 0, 0], [0, 0.9, 0]]
    vel = [[0, 0.3, 0], [0, -0.3, 0], [0.1, 0, 0]]
    _, x3, v3 = _run(tmp_path, "zm", pos + [[2.0, 0.5, 0.1]], vel + [[0, 0, 0]], [1.0, 1.0, 0.5, 0.0], t_max=0.5)
    _, x2, v2 = _run(tmp_path, "nozm", pos, vel, [1.0, 1.0, 0.5], t_max=0.5)
    assert np.allclose(x3[:3], x2, rtol=0, atol=1e-9) and np.allclose(v3[:3], v2, rtol=0, atol=1e-9)
    assert np.linalg.norm(x3[3] - [2.0, 0.5, 0.1]) > 0.05


def test_coincident_particles_stay_finite(tmp_path):
    """Two particles at the same point (and a third away): the softened force between them is
    zero at r = 0 (Plummer-equivalent spline softening), so nothing divides by zero; the run ends
    with every particle and finite values (asserted in _run). Not asserted: the total momentum,
    which drifts (0.07 measured, of the 1.4 each particle gains) with the pair on shorter steps than
    the third (individual timesteps kick the pair's partners at different times; docs/validation.md)."""
    _run(tmp_path, "co", [[0, 0, 0], [0, 0, 0], [1, 0, 0]], [[0, 0, 0]] * 3, [1.0, 1.0, 1.0])
