"""sfr.txt, the star formation module's per-step log (time, the gas's summed StarFormationRate,
stellar and wind mass of the step and since the start): in the wind box of test_winds.py (no
gravity, winds keep their kick while decoupled) the logged totals are what the last snapshot
holds, and a run stopped and restarted logs the same totals as one that was not."""
import numpy as np

import sfbox
from test_winds import _params, v_wind


def _log(d):
    return np.loadtxt(d / "out" / "sfr.txt", ndmin=2)


def test_sfr_log_totals_are_the_stars_and_winds_of_the_snapshot_and_survive_a_restart(tmp_path):
    """Stars: the summed type-4 mass (every star formed stays a star). Winds: the summed mass of the
    gas moving faster than v_w / 2 (the kicked particles; the other gas stays below a few km/s, and
    a wind particle forms no stars while decoupled, so its mass is its launch mass), to round-off
    (1e-12 relative: sums of ~100 doubles in another order). The per-step columns sum to the totals;
    the logged rate is the snapshot's summed StarFormationRate at the last step."""
    params, _ = _params(tmp_path / "one")
    sfbox.run(["run", params, "--quiet"])
    log = _log(tmp_path / "one")
    snap, _ = sfbox.read(tmp_path / "one" / "out" / "snapshot_002.hdf5")
    stars = snap["PartType4/Masses"].sum()
    fast = np.linalg.norm(snap["PartType0/Velocities"], axis=1) > 0.5 * v_wind()
    wind = snap["PartType0/Masses"][fast].sum()
    assert fast.sum() > 10 and stars > 0
    assert abs(log[-1, 4] / stars - 1) < 1e-9, (log[-1, 4], stars)  # the log prints 10 digits
    assert abs(log[-1, 5] / wind - 1) < 1e-9, (log[-1, 5], wind)
    assert abs(log[:, 2].sum() / log[-1, 4] - 1) < 1e-8 and abs(log[:, 3].sum() / log[-1, 5] - 1) < 1e-8
    assert abs(log[-1, 1] / snap["PartType0/StarFormationRate"].sum() - 1) < 1e-6
    steps = len(log)
    params, _ = _params(tmp_path / "restart")
    sfbox.run(["run", params, "--quiet", "--steps", str(steps // 2)])
    sfbox.run(["run", params, "--quiet", "--restart"])
    again = _log(tmp_path / "restart")
    assert len(again) == steps
    assert np.array_equal(again, log)
