"""Snapshots between sync points (issue 17, item 7; GADGET-4's way): a Kepler orbit (e = 0.9, a = 1,
G M = 1, test mass 1e-10, softening 0.01, ErrTolIntAccuracy 0.025) with 24 output times that are
no binary fractions of the timeline. Each snapshot must hold the particle drifted from its last
synchronised state (t_i, x_i, v_i, a_i), with step dt, to the output time t = t_i + tau by the
leapfrog: x = x_i + (v_i + a_i dt / 2) tau, v = v_i + a_i tau. Against the exact orbit through that
state (solve_ivp, rtol 1e-12), Taylor's theorem bounds the difference:

    |x - x_exact(t)| <= |a_i| tau (dt - tau) / 2 + J tau^3 / 6,    |v - v_exact(t)| <= J tau^2 / 2,

J the largest |da/dt| on the exact arc (jerk of Kepler's force, G M [-v / r^3 + 3 r (r.v) / r^5]);
r >= 0.1 > 2.8 softening lengths, so the force is Newtonian. Plus 1e-9 for the ODE and the
central mass's motion (1e-10 of the test particle's). And the run must take the steps it takes
without those outputs (tests/core/test_integrator.py checks the bits of that on mixed bins)."""
import math

import h5py
import numpy as np
from scipy.integrate import solve_ivp

from testutils import write_hdf5_ics_independently, write_params
from gadgetpy import simulation


def _kepler(t, s):
    r = s[:3]
    return np.concatenate([s[3:], -r / np.linalg.norm(r) ** 3])


def test_snapshots_between_sync_points_are_the_drifted_leapfrog_state(tmp_path, monkeypatch):
    e, a = 0.9, 1.0
    r_peri = a * (1 - e)
    v_peri = math.sqrt((1 + e) / r_peri)
    period = 2 * math.pi
    sets = {1: {"Coordinates": np.zeros((1, 3)), "Velocities": np.zeros((1, 3)),
                "ParticleIDs": np.array([1], np.uint64), "Masses": np.array([1.0])},
            2: {"Coordinates": np.array([[r_peri, 0.0, 0.0]]), "Velocities": np.array([[0.0, v_peri, 0.0]]),
                "ParticleIDs": np.array([2], np.uint64), "Masses": np.array([1e-10])}}
    write_hdf5_ics_independently(tmp_path / "ics.hdf5", sets)
    soft = {f"SofteningComovingClass{k}": 0.01 for k in range(6)}
    soft.update({f"SofteningMaxPhysClass{k}": 0.01 for k in range(6)})
    soft.update({f"SofteningClassOfPartType{k}": 0 for k in range(6)})
    times = [(k + 0.37) * period / 24 for k in range(24)]
    (tmp_path / "outputs.txt").write_text("".join(f"{t!r}\n" for t in times))
    params = write_params(tmp_path / "p.yml", InitCondFile=str(tmp_path / "ics.hdf5"), OutputDir=str(tmp_path / "out"),
                          TimeBegin=0.0, TimeMax=period, OutputListOn=1, OutputListFilename=str(tmp_path / "outputs.txt"),
                          MaxSizeTimestep=0.1, ErrTolIntAccuracy=0.025, SELFGRAVITY=True, TypeOfOpeningCriterion=0,
                          ErrTolTheta=0.5, GravityConstantInternal=1.0, UnitLength_in_cm=1.0, UnitMass_in_g=1.0,
                          UnitVelocity_in_cm_per_s=1.0, OUTPUT_IN_DOUBLEPRECISION=True, TimeBetStatistics=1e9, **soft)
    states = []
    original = simulation.Simulation._half_kick_forward

    def record(sim):  # the synchronised state and the new step, before the opening half kick
        p = sim.particles
        if 1 in sim.active.index:
            states.append((sim.time.t, p.pos[1] - p.pos[0], p.vel[1] - p.vel[0], p.acc[1] - p.acc[0],
                           float(p.ti_step[1]) * sim.timeline.interval))
        original(sim)

    monkeypatch.setattr(simulation.Simulation, "_half_kick_forward", record)
    sim = simulation.Simulation.from_file(params, progress=False)
    sim.run()
    inside = 0
    for number, t_want in enumerate(times):
        with h5py.File(tmp_path / "out" / f"snapshot_{number:03d}.hdf5", "r") as f:
            t = float(f["Header"].attrs["Time"])
            x = f["PartType2/Coordinates"][0] - f["PartType1/Coordinates"][0]
            v = f["PartType2/Velocities"][0] - f["PartType1/Velocities"][0]
        assert abs(t - t_want) < 1e-7
        t_i, x_i, v_i, a_i, dt = [s for s in states if s[0] <= t][-1]
        tau = t - t_i
        assert 0 <= tau <= dt
        inside += tau > 0
        if tau == 0:
            np.testing.assert_array_equal(x, x_i)
            continue
        sol = solve_ivp(_kepler, (0.0, tau), np.concatenate([x_i, v_i]), rtol=1e-12, atol=1e-14, dense_output=True,
                        method="DOP853")
        arc = sol.sol(np.linspace(0.0, tau, 65))
        r = arc[:3].T
        w = arc[3:].T
        rn = np.linalg.norm(r, axis=1)
        jerk = -w / rn[:, None] ** 3 + 3 * r * np.einsum("ij,ij->i", r, w)[:, None] / rn[:, None] ** 5
        J = np.linalg.norm(jerk, axis=1).max()
        x_exact, v_exact = sol.y[:3, -1], sol.y[3:, -1]
        bound_x = np.linalg.norm(a_i) * tau * (dt - tau) / 2 + J * tau**3 / 6 + 1e-9
        bound_v = J * tau**2 / 2 + 1e-9
        assert np.linalg.norm(x - x_exact) <= bound_x, (number, np.linalg.norm(x - x_exact), bound_x)
        assert np.linalg.norm(v - v_exact) <= bound_v, (number, np.linalg.norm(v - v_exact), bound_v)
        # and the drift is not a synchronised state: the interpolant's own term is there
        assert np.linalg.norm(x - (x_i + v_i * tau + a_i * tau**2 / 2)) > 0
    assert inside >= 20  # (the output times fall inside the particle's steps)
