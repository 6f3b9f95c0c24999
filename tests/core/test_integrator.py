"""Hierarchical timesteps: exact bookkeeping of kicks and drifts, the neighbour limiter with
wake-up, MinSizeTimestep, restarts with mixed bins, comoving drift against the analytic orbit."""
import glob
import math

import h5py
import numpy as np
import pytest

from testutils import write_hdf5_ics_independently, write_params
from gadgetpy import simulation
from gadgetpy.errors import UserError
from gadgetpy import modules
from gadgetpy.modules import Module, ModuleSpec
from gadgetpy.params import loader

G_FIELD = np.array([0.5, -0.25, 0.125])  # dyadic: the leapfrog of a constant force is exact


class ConstantForce(Module):
    """A test module: a uniform acceleration and a prescribed timestep per particle ID.

    Particle ID 1 ("A") wants 1/4 until t = 0.25 and 1/256 after; ID 2 ("B") wants 1/2;
    ID 3 ("C", far away) wants 1/2; others 1/8, 1/32, 1/128 by ID modulo 3.
    """

    name = "constant force (test)"
    evolves_gas = True

    def setup(self, sim, resumed):
        self.active_log = []
        if sim.particles.npart[0]:
            sim.particles.allocate("hsml")[:] = 0.5

    def compute_forces(self, sim, active):
        active = active.index
        sim.particles.acc[active] += G_FIELD
        self.active_log.append((sim.time.t, sorted(int(i) for i in sim.particles.ids[active])))

    def timestep_limit(self, sim, active):
        ids = sim.particles.ids[active.index]
        t = sim.time.t
        dt = np.choose((ids % 3).astype(int), [1 / 8, 1 / 32, 1 / 128]).astype(float)
        dt[ids == 1] = 1 / 256 if t >= 0.25 else 1 / 4
        dt[ids == 2] = 0.5
        dt[ids == 3] = 0.5
        dt[ids == 7] = sim.params["MinSizeTimestep"] / 2 if sim.params["MinSizeTimestep"] > 0 else dt[ids == 7]
        return dt


@pytest.fixture
def with_test_module(monkeypatch):
    spec = ModuleSpec("test", "test_integrator:ConstantForce", "HydrodynamicsOn", order=0)
    monkeypatch.setattr(modules, "specs", lambda: [spec])


def make_run(tmp_path, gas=False, **extra):
    rng = np.random.default_rng(4)
    n = 40
    pos = rng.integers(0, 64, size=(n, 3)) / 64.0
    pos[3:] += 5.0  # the others, out of reach of A and B (h = 0.5)
    pos[0], pos[1], pos[2] = [0.5, 0.5, 0.5], [0.5, 0.5, 0.625], [20.0, 20.0, 20.0]  # A, B close; C far
    vel = rng.integers(-16, 17, size=(n, 3)) / 16.0
    vel[0] = vel[1] = [1 / 16, 0, 0]  # A and B stay neighbours
    ids = np.arange(1, n + 1, dtype=np.uint64)
    sets = {"Coordinates": pos, "Velocities": vel, "ParticleIDs": ids}
    if gas:
        sets["InternalEnergy"] = np.ones(n)
    ptype = 0 if gas else 1
    table = [0.0] * 6
    table[ptype] = 1.0
    write_hdf5_ics_independently(tmp_path / "ics.hdf5", {ptype: sets}, mass_table=table)
    values = dict(InitCondFile=str(tmp_path / "ics.hdf5"), OutputDir=str(tmp_path / "out"), TimeBegin=0.0,
                  TimeMax=1.0, TimeBetSnapshot=0.125, MaxSizeTimestep=0.5, OUTPUT_IN_DOUBLEPRECISION=True,
                  UnitLength_in_cm=1.0, UnitMass_in_g=1.0, UnitVelocity_in_cm_per_s=1.0)
    values.update(extra)
    return write_params(tmp_path / "p.yml", **values), pos, vel, ids, ptype


def read_state(snap, ptype):
    """Time, positions and velocities of a snapshot, in ID order."""
    with h5py.File(snap, "r") as f:
        order = np.argsort(f[f"PartType{ptype}/ParticleIDs"][...])
        return (f["Header"].attrs["Time"], f[f"PartType{ptype}/Coordinates"][...][order],
                f[f"PartType{ptype}/Velocities"][...][order])


def check_exact(tmp_path, pos, vel, ids, ptype, count, ulps=0):
    snaps = sorted(glob.glob(str(tmp_path / "out" / "snapshot_*.hdf5")))
    assert len(snaps) == count
    for snap in snaps:
        t, spos, svel = read_state(snap, ptype)
        if ulps == 0:
            np.testing.assert_array_equal(spos, pos + vel * t + 0.5 * G_FIELD * t * t)
            np.testing.assert_array_equal(svel, vel + G_FIELD * t)
        else:
            # terms up to ~20 in size (particle C): an ulp there is 3.6e-15
            np.testing.assert_allclose(spos, pos + vel * t + 0.5 * G_FIELD * t * t, rtol=0, atol=ulps * 3.6e-15)
            np.testing.assert_allclose(svel, vel + G_FIELD * t, rtol=0, atol=ulps * 2.2e-16)


def _step_of(ids, t):
    """The step of each particle of ConstantForce at time t (A's step is 1/4 until its sync point
    at 0.25, 1/256 after; MaxSizeTimestep 0.5 caps nothing)."""
    dt = np.choose((ids % 3).astype(int), [1 / 8, 1 / 32, 1 / 128]).astype(float)
    dt[ids == 1] = 1 / 256 if t >= 0.25 else 1 / 4
    dt[(ids == 2) | (ids == 3)] = 0.5
    return dt


@pytest.mark.parametrize("between", [0.125, 0.3])
def test_outputs_are_drifted_not_synchronised(tmp_path, with_test_module, between):
    """Outputs every 1/8 (or at 0.3, 0.6, 0.9, off the power-of-two grid) do not cut the steps
    (GADGET-4): the run takes exactly the force computations of a run with no output between 0
    and 1, and ends in the same bits. A snapshot inside a particle's step [t_i, t_i + dt] holds it
    drifted with the leapfrog's velocity v(t_i) + a dt / 2 and its velocity predicted to the output
    time: for a constant force x(t) + a tau (dt - tau) / 2 (tau = t - t_i; the leapfrog's
    interpolant) and v(t) exactly. Dyadic values leave no round-off at 1/8; 0.3 is rounded to the
    2^-29 timeline, where products need up to ~60 bits: a few ulps remain. With outputs at 0.3,
    0.6, 0.9 a fifth snapshot is written at TimeMax = 1, as GADGET does."""
    runs = {}
    for name, every in (("outputs", between), ("none", 1.0)):
        d = tmp_path / name
        d.mkdir()
        params, pos, vel, ids, ptype = make_run(d, TimeBetSnapshot=every)
        sim = simulation.Simulation.from_file(params, progress=False)
        sim.run()
        runs[name] = (sim.modules[0].active_log, sim.particles.pos.copy(), sim.particles.vel.copy())
    assert runs["outputs"][0] == runs["none"][0]  # the same steps, the same active sets
    np.testing.assert_array_equal(runs["outputs"][1], runs["none"][1])
    np.testing.assert_array_equal(runs["outputs"][2], runs["none"][2])
    snaps = sorted(glob.glob(str(tmp_path / "outputs" / "out" / "snapshot_*.hdf5")))
    assert len(snaps) == (9 if between == 0.125 else 5)
    ulps = 0 if between == 0.125 else 8
    drifted = 0
    for snap in snaps:
        t, spos, svel = read_state(snap, ptype)
        dt = _step_of(ids, t - 1e-12)  # the step the particle is in (A's is 1/4 up to 0.25)
        tau = t - np.floor(t / dt + 1e-9) * dt
        drifted += int(np.count_nonzero(tau > 0))
        want = pos + vel * t + 0.5 * G_FIELD * t * t + G_FIELD * (tau * (dt - tau) / 2)[:, None]
        np.testing.assert_allclose(spos, want, rtol=0, atol=max(ulps, 1) * 3.6e-15 if ulps else 0)
        np.testing.assert_allclose(svel, vel + G_FIELD * t, rtol=0, atol=ulps * 2.2e-16)
    assert drifted > 0  # (particles inside their steps at some outputs: B and C at 1/8, ...)
    with h5py.File(snaps[-1], "r") as f:
        assert f["Header"].attrs["Time"] == 1.0


def test_mixed_bins_keep_the_leapfrog_exact(tmp_path, with_test_module):
    """Steps of 1/2 .. 1/256 side by side; every particle's kicks and drifts must add up to the
    exact uniformly accelerated motion at every output (dyadic values: no round-off at all)."""
    params, pos, vel, ids, ptype = make_run(tmp_path, TimeBetSnapshot=0.5)
    sim = simulation.Simulation.from_file(params, progress=False)
    sim.run()
    check_exact(tmp_path, pos, vel, ids, ptype, 3)
    log = sim.modules[0].active_log
    times_b = [t for t, active in log if 2 in active]
    assert times_b == [0.0, 0.5, 1.0]  # B (step 1/2) sleeps: no limiter without SPH smoothing lengths
    times_a = [t for t, active in log if 1 in active]
    assert 0.25 + 1 / 256 in times_a and 0.125 not in times_a


def test_limiter_wakes_a_sleeping_neighbour(tmp_path, with_test_module):
    """A drops to 1/256 at t = 0.25 while its neighbour B is half-way through a step of 1/2:
    the limiter (factor 4) must wake B at the next multiple of 1/64 after 0.25, i.e. 17/64, and B's
    motion must stay exact (the take-back of its half kick is right). C, far away, sleeps on."""
    params, pos, vel, ids, ptype = make_run(tmp_path, gas=True, TimeBetSnapshot=0.5)
    sim = simulation.Simulation.from_file(params, progress=False)
    sim.run()
    log = sim.modules[0].active_log
    times_b = [t for t, active in log if 2 in active]
    assert times_b[:3] == [0.0, 0.25 + 1 / 64, 0.25 + 2 / 64]
    assert max(np.diff(times_b[1:])) <= 1 / 64 + 1e-15  # kept within 4x of A's step afterwards
    assert [t for t, active in log if 3 in active] == [0.0, 0.5, 1.0]
    check_exact(tmp_path, pos, vel, ids, ptype, 3)


def test_limiter_off_lets_the_neighbour_sleep(tmp_path, with_test_module):
    params, pos, vel, ids, ptype = make_run(tmp_path, gas=True, TimestepLimiter=False, TimeBetSnapshot=0.5)
    sim = simulation.Simulation.from_file(params, progress=False)
    sim.run()
    assert [t for t, active in sim.modules[0].active_log if 2 in active] == [0.0, 0.5, 1.0]
    check_exact(tmp_path, pos, vel, ids, ptype, 3)


def test_steps_nest_on_the_timeline(tmp_path, with_test_module):
    params, *_ = make_run(tmp_path, TimeBetSnapshot=0.3)
    sim = simulation.Simulation.from_file(params, progress=False)
    sim.run()
    p = sim.particles
    assert np.all(p.ti_begin % p.ti_step == 0)
    assert np.all((p.ti_step & (p.ti_step - 1)) == 0)  # powers of two


def test_min_size_timestep_names_the_particle(tmp_path, with_test_module):
    params, *_ = make_run(tmp_path, MinSizeTimestep=1e-3)
    with pytest.raises(UserError) as err:
        simulation.Simulation.from_file(params, progress=False).run()
    message = str(err.value)
    for word in ("particle ID 7", "type 1", "position", "constant force (test)", "MinSizeTimestep"):
        assert word in message


def test_restart_with_mixed_bins_and_wakeups_is_bit_identical(tmp_path, with_test_module):
    params, *_ = make_run(tmp_path, gas=True)
    simulation.Simulation.from_file(params, progress=False).run()
    full = {s: h5py.File(s, "r")["PartType0/Coordinates"][...].tobytes()
            for s in sorted(glob.glob(str(tmp_path / "out" / "snapshot_*.hdf5")))}
    for s in full:
        import os

        os.remove(s)
    status = simulation.Simulation.from_file(params, progress=False, max_steps=23).run()
    assert status == "stopped"
    segments = 1
    while status == "stopped":
        status = simulation.Simulation(loader.load(params), restart_run=True, progress=False, max_steps=17).run()
        segments += 1
    assert segments > 3
    again = {s: h5py.File(s, "r")["PartType0/Coordinates"][...].tobytes()
             for s in sorted(glob.glob(str(tmp_path / "out" / "snapshot_*.hdf5")))}
    assert again == full


def test_comoving_free_particles_follow_the_analytic_drift(tmp_path):
    """Without forces the canonical momentum p = a^2 dx/dt is constant, so in an Einstein-de
    Sitter universe x(a) = x0 + p * 2 (a0^-1/2 - a^-1/2) / H0 and the snapshot velocity
    sqrt(a) dx/dt = p / a^1.5 (GADGET's convention)."""
    rng = np.random.default_rng(8)
    n = 100
    pos = rng.uniform(0, 1000, (n, 3))
    vel = rng.normal(0, 50, (n, 3))  # snapshot convention at a0
    ids = np.arange(1, n + 1, dtype=np.uint64)
    a0 = 0.25
    write_hdf5_ics_independently(tmp_path / "ics.hdf5", {1: {"Coordinates": pos, "Velocities": vel,
                                                             "ParticleIDs": ids}}, mass_table=[0, 1, 0, 0, 0, 0],
                                 time=a0)
    params = write_params(tmp_path / "p.yml", InitCondFile=str(tmp_path / "ics.hdf5"), OutputDir=str(tmp_path / "out"),
                          ComovingIntegrationOn=1, TimeBegin=a0, TimeMax=1.0, TimeOfFirstSnapshot=a0,
                          TimeBetSnapshot=2.0, MaxSizeTimestep=0.02, Omega0=1.0, OmegaLambda=0.0, HubbleParam=0.7,
                          OUTPUT_IN_DOUBLEPRECISION=True)
    sim = simulation.Simulation.from_file(params, progress=False)
    sim.run()
    h0 = sim.units.H0
    p_can = vel * a0**1.5
    snaps = sorted(glob.glob(str(tmp_path / "out" / "snapshot_*.hdf5")))
    assert len(snaps) == 3  # a = 0.25, 0.5 and 1.0
    for snap in snaps:
        with h5py.File(snap, "r") as f:
            a = f["Header"].attrs["Time"]
            assert abs(f["Header"].attrs["Redshift"] - (1 / a - 1)) < 1e-12
            x = f["PartType1/Coordinates"][...]
            v = f["PartType1/Velocities"][...]
            assert f["PartType1/Coordinates"].attrs["a_scaling"] == 1.0
        expected = pos + p_can * 2.0 * (a0**-0.5 - a**-0.5) / h0
        np.testing.assert_allclose(x, expected, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(v, p_can / a**1.5, rtol=1e-13)
