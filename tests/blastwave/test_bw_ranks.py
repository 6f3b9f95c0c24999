"""1 and 2 ranks, and a run stopped and restarted, give the same bits with star formation,
blastwave feedback and cooling on. (Galactic winds are not in this run: in gadgetpy they need the
multiphase model, MULTIPHASE: true, which blastwave feedback refuses; tests/starformation/
test_winds.py checks the winds on 2 ranks and after a restart.)

The scene: tests/starformation/sfbox.py's jittered lattice (8^3, n_H = 4 cm^-3) with free-fall star
formation above 1 cm^-3, dESN 1e49 erg, 12 Myr in steps of <= 1 Myr: stars form from the first
step and explode from 4 Myr on, so stars near the rank boundary heat and shut off gas on the
other rank (the neighbour service's ghosts and scatters). Every dataset of every type, matched by
ID, of the snapshots at 6 and 12 Myr is compared (SNIIEnergyReleased and CoolingShutoffTime
included); the 2-rank run stops after 7 steps and resumes from its restart files.
"""
import pytest

import bwbox


@pytest.mark.mpi
def test_blastwave_same_bits_on_two_ranks_and_after_a_restart(tmp_path):
    dirs = {}
    for name, ranks, stop in (("one", 1, None), ("two_restarted", 2, 7)):
        d = tmp_path / name
        d.mkdir()
        params, _ = bwbox.box(d, t_end_myr=12.0, dt_myr=1.0, snap_myr=6.0, extra=dict(dESN=1e49))
        if stop:
            bwbox.run(["run", params, "--quiet", "--steps", str(stop)], ranks)
            bwbox.run(["run", params, "--quiet", "--restart"], ranks)
        else:
            bwbox.run(["run", params, "--quiet"], ranks)
        dirs[name] = d / "out"
    bwbox.assert_same_bits(dirs["one"], dirs["two_restarted"], [1, 2])
    last, header = bwbox.read(dirs["one"] / "snapshot_002.hdf5")
    assert header["Flag_Feedback"] == 1 and header["Flag_Sfr"] == 1
    released = last["PartType4/SNIIEnergyReleased"]
    shut = last["PartType0/CoolingShutoffTime"]
    print(f"{len(released)} stars, {int((released > 0).sum())} exploded; {int((shut > 0).sum())} gas switched off")
    assert (released > 0).sum() > 10 and (shut > 0).sum() > 10
