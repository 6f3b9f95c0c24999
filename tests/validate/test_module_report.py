"""The run's module table (what it models and which key switched each module on) and its cost
table per module at the end (issue 16, item 4)."""
import os

from testutils import write_params
from gadgetpy import modules as modulereg
from gadgetpy.simulation import Simulation


def _run(tmp_path, generator, **extra):
    params = write_params(tmp_path / "p.yml", InitCondFile=str(tmp_path / "ics.hdf5"), InitCondGenerator=generator,
                          OutputDir=str(tmp_path / "out"), TimeBegin=0.0, TimeMax=0.02, TimeBetSnapshot=0.02,
                          MaxSizeTimestep=0.01, **extra)
    sim = Simulation.from_file(params, progress=False)
    sim.run()
    with open(tmp_path / "out" / "info.txt") as f:
        return sim, f.read()


def test_gas_with_gravity_lists_both_and_their_keys_and_costs(tmp_path):
    sim, info = _run(tmp_path, "lattice --n 6 --type 0 --box 1", BoxSize=1.0, PERIODIC=True, SELFGRAVITY=True,
                     DesNumNgb=32, MaxNumNgbDeviation=2, SofteningComovingClass1=0.02, SofteningMaxPhysClass1=0.02,
                     SofteningClassOfPartType0=1)
    table = sim.module_table
    rows = {line.split()[0]: line for line in table.splitlines()[1:] if line.startswith("  ")}
    assert "SELFGRAVITY: true" in rows["gravity"] and sim.modules[0].name in rows["gravity"]
    assert "HydrodynamicsOn: 1 and the ICs hold gas (type 0)" in rows["sph"]
    # every declared module that is off is named with the key that would switch it on
    off = rows["off:"]
    for spec in modulereg.specs():
        if spec.id not in ("gravity", "sph"):
            assert f"{spec.id} ({spec.switch}: " in off
    assert table in info  # info.txt holds the table too
    cost = sim.cost_table
    assert cost in info
    lines = {line.split()[0]: line.split() for line in cost.splitlines()[1:]}
    total = sim.wall_used()
    for mid in ("gravity", "sph"):
        seconds = float(lines[mid][1])
        assert 0 < seconds <= total and abs(seconds - sim.timings[mid]) < 1e-3
    # the rate: the job's particle-updates (the active counts of info.txt's Sync-Point lines)
    active = [int(line.rsplit(" ", 1)[1]) for line in info.splitlines() if line.startswith("Sync-Point")]
    assert len(active) == sim.step and sim.particle_updates == sum(active) <= 216 * sim.step
    assert f"{sim.particle_updates / sim.timings['sph']:.3g} particle-updates/s" in " ".join(lines["sph"])
    assert "rest" in cost


def test_a_switch_on_whose_condition_fails_says_so(tmp_path):
    """HydrodynamicsOn is on by default, but the SPH module also needs gas: without gas it is off,
    and the table says why."""
    sim, _ = _run(tmp_path, "lattice --n 4 --type 1 --box 1", BoxSize=1.0, PERIODIC=True, SELFGRAVITY=True,
                  SofteningComovingClass1=0.02, SofteningMaxPhysClass1=0.02)
    assert [m.id for m in sim.modules] == ["gravity"]
    assert "sph (HydrodynamicsOn: 1, but not the ICs hold gas (type 0))" in sim.module_table
    assert os.path.exists(tmp_path / "out" / "info.txt")


REQ = {"TimeBegin": 0.0, "TimeMax": 1.0, "MaxSizeTimestep": 0.1}


def test_accuracy_preset_sets_the_knobs_and_explicit_keys_win(tmp_path):
    from gadgetpy.params import loader, presets

    path = write_params(tmp_path / "p.yml", InitCondFile="x.hdf5", OutputDir=str(tmp_path), **REQ, AccuracyPreset="fast",
                        CourantFac=0.2)
    p = loader.load(path)
    assert p["CourantFac"] == 0.2 and "CourantFac" not in p.preset_keys  # the file's key wins
    for key, value in presets.PRESETS["fast"].items():
        if key != "CourantFac":
            assert p[key] == value and p.preset_keys[key] == value
    assert not set(p.preset_keys) & set(p.unused())  # unread preset keys are not the file's unused keys
    path = write_params(tmp_path / "q.yml", InitCondFile="x.hdf5", OutputDir=str(tmp_path), **REQ, AccuracyPreset="precise",
                        SPHKernel="quintic")
    q = loader.load(path)
    assert "DesNumNgb" not in q.preset_keys and q["ErrTolForceAcc"] == 0.0005  # other kernels keep their number
    assert loader.load(write_params(tmp_path / "r.yml", InitCondFile="x.hdf5", OutputDir=str(tmp_path), **REQ)).preset_keys == {}
