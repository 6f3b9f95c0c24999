"""Same bits on 1 and 2 ranks and after a restart, swallowing, feedback and a merger included: two
black holes 0.03 kpc apart at 1 km/s (they merge at the first step), a deficit of BH_Mass over the
dynamical mass (swallowing), feedback (eps_f 1e-3), moving, jittered gas."""
import numpy as np
import pytest

import bhbox


def _flow(pos):
    v = np.zeros_like(pos)
    v[:, 0] = 5.0 + 2.0 * np.sin(2 * np.pi * pos[:, 1])
    return v


def _params(d):
    return bhbox.box(str(d), n=12, bh_pos=((0.5, 0.5, 0.5), (0.53, 0.5, 0.5), (0.1, 0.1, 0.1)),
                     bh_mass=(2e-4, 1e-4, 1e-4), bh_dyn=(1e-4, 1e-4, 5e-5), bh_vel=((1.0, 2.0, 0.0), (1.0, 1.0, 0.0),
                                                                                  (0.0, 0.0, 3.0)),
                     gas_vel=_flow, jitter=0.3, t_end=0.002, snap=0.001,
                     extra=dict(BlackHoleFeedbackFactor=1e-3))


@pytest.mark.mpi
def test_black_holes_same_bits_on_two_ranks_and_after_a_restart(tmp_path):
    dirs = {}
    for name, ranks, stop in (("one", 1, None), ("two", 2, None), ("restart", 1, 2)):
        d = tmp_path / name
        d.mkdir()
        params = _params(d)
        if stop:
            bhbox.run(["run", params, "--quiet", "--steps", str(stop)])
            bhbox.run(["run", params, "--quiet", "--restart"])
        else:
            bhbox.run(["run", params, "--quiet"], ranks)
        dirs[name] = d / "out"
    for name in ("two", "restart"):
        bhbox.assert_same_bits(dirs["one"], dirs[name], [1, 2])
        for log in ("blackhole_details.txt", "blackhole_mergers.txt"):
            assert (dirs["one"] / log).read_text() == (dirs[name] / log).read_text(), f"{name}: {log} differs"
    last, _ = bhbox.read(dirs["one"] / "snapshot_002.hdf5")
    assert len(last["PartType5/ParticleIDs"]) == 2  # the merger happened
    assert len(last["PartType0/ParticleIDs"]) < 12**3  # gas was swallowed
    assert "absorbed" in (dirs["one"] / "blackhole_mergers.txt").read_text()
