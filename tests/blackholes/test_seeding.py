"""Seeding in FOF groups: three compact clumps of dark matter and gas in a periodic box, far apart
(0.3 against a linking length of 0.035): A (mass 0.077) and B (0.077, holding a black hole already)
above MinFoFMassForNewSeed = 0.01, C (0.0019) below it."""
import numpy as np
import pytest

import bhbox
from testutils import write_hdf5_ics_independently, write_params

CENTRES = np.array([[0.2, 0.2, 0.2], [0.5, 0.5, 0.5], [0.8, 0.8, 0.8]])


def _ics(d):
    rng = np.random.default_rng(11)
    g = (np.arange(4) - 1.5) * 0.004
    cube = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    dm = np.concatenate([c + cube for c in CENTRES])
    dm_mass = np.concatenate([np.full(64, m) for m in (1e-3, 1e-3, 1e-5)])
    gas = np.concatenate([c + rng.uniform(-0.01, 0.01, (125, 3)) for c in CENTRES])
    gas_mass = np.concatenate([np.full(125, m) for m in (1e-4, 1e-4, 1e-5)])
    ng = len(gas)
    parts = {0: {"Coordinates": gas, "Velocities": np.zeros((ng, 3)), "ParticleIDs": np.arange(1, ng + 1, dtype=np.uint64),
                 "Masses": gas_mass, "InternalEnergy": np.full(ng, 1e-2)},
             1: {"Coordinates": dm, "Velocities": np.zeros((len(dm), 3)), "Masses": dm_mass,
                 "ParticleIDs": np.arange(ng + 1, ng + len(dm) + 1, dtype=np.uint64)},
             5: {"Coordinates": CENTRES[1:2] + 0.001, "Velocities": np.zeros((1, 3)), "Masses": np.array([1e-5]),
                 "ParticleIDs": np.array([ng + len(dm) + 1], dtype=np.uint64), "BH_Mass": np.array([1e-5])}}
    write_hdf5_ics_independently(d / "ics.hdf5", parts, box=1.0)
    u = bhbox.UNITS
    return write_params(d / "p.yml", InitCondFile=str(d / "ics.hdf5"), OutputDir=str(d / "out"), TimeBegin=0.0,
                        TimeMax=0.002, TimeBetSnapshot=0.002, MaxSizeTimestep=0.0005, BoxSize=1.0, PERIODIC=True,
                        DesNumNgb=32, MaxNumNgbDeviation=1, BLACK_HOLES=True, MinFoFMassForNewSeed=0.01,
                        SeedBlackHoleMass=2e-6, TimeBetOnTheFlyFoF=0.0009, BlackHoleFeedbackFactor=0.0,
                        UnitLength_in_cm=u.length, UnitMass_in_g=u.mass, UnitVelocity_in_cm_per_s=u.velocity,
                        DebugCheckUniqueIDs=True, TimeLimitCPU=1e6)


def test_seeding_makes_one_black_hole_in_each_qualifying_group(tmp_path):
    """After the first on-the-fly FOF search exactly one seed appears, in group A: B has a black hole,
    C is too light. It is A's densest gas particle at that moment (the SPH density sim.hydro gives,
    recorded when the conversion is asked for), with BH_Mass = SeedBlackHoleMass (plus what it accretes afterwards) and its gas mass as
    dynamical mass. Later searches (A and B now hold black holes) seed nothing."""
    sim = bhbox.simulation(_ics(tmp_path))
    convert = sim.lifecycle.convert
    asked = []

    def wrapped(index, ptype):
        p = sim.particles
        gas_a = np.flatnonzero(np.all(np.abs(p.pos[p.slice(0)] - CENTRES[0]) < 0.05, axis=1))
        rho = sim.hydro.density(gas_a)
        asked.append((p.ids[np.asarray(index)].copy(), int(p.ids[p.offsets[0] + gas_a[np.argmax(rho)]]), ptype))
        convert(index, ptype)

    sim.lifecycle.convert = wrapped
    sim.run()
    module = next(m for m in sim.modules if m.id == "blackholes")
    assert sim.groups.searches >= 2
    assert len(asked) == 1 and module.stats["seeded"] == 1
    ids, densest, ptype = asked[0]
    assert ptype == 5 and len(ids) == 1 and int(ids[0]) == densest
    p = sim.particles
    assert int(p.npart[5]) == 2
    k = int(np.flatnonzero(p.ids[p.slice(5)] == densest)[0])
    d = bhbox.details(tmp_path / "out")
    mine = d["ID"] == densest
    assert mine.sum() >= 1  # it accretes from its first step as a black hole on: BH_Mass = seed + accreted
    assert np.isclose(p.bh_mass[k], 2e-6 + 0.9 * np.sum(d["Mdot"][mine] * d["dt"][mine]), rtol=1e-12, atol=0)
    assert p.mass[p.offsets[5] + k] >= 1e-4 * (1 - 1e-12)
    assert np.all(np.abs(p.pos[p.offsets[5] + k] - CENTRES[0]) < 0.05)


@pytest.mark.slow
@pytest.mark.mpi
def test_seeding_same_bits_on_two_ranks(tmp_path):
    """The same scene on 1 and 2 ranks (the distributed FOF, the group masses broadcast from rank 0,
    the candidates gathered from every rank): the same snapshots bit for bit and the same logs."""
    dirs = {}
    for name, ranks in (("one", 1), ("two", 2)):
        d = tmp_path / name
        d.mkdir()
        bhbox.run(["run", _ics(d), "--quiet"], ranks)
        dirs[name] = d / "out"
    bhbox.assert_same_bits(dirs["one"], dirs["two"], [0, 1])
    for log in ("blackhole_details.txt", "blackhole_mergers.txt"):
        assert (dirs["one"] / log).read_text() == (dirs["two"] / log).read_text(), log
    assert "seed at step" in (dirs["one"] / "blackhole_mergers.txt").read_text()
