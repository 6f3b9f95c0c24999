"""The distributed FOF group finder on 2 ranks against the one-rank catalogue, bit for bit: the
finder on a constructed scene, and whole runs with on-the-fly FOF."""
import re

import h5py
import numpy as np

from mpiutil import run_mpi, run_worker
from test_mpi_run import gadgetpy


def checks(result):
    assert result.returncode == 0, result.stderr
    out = {}
    for line in result.stdout.splitlines():
        if line.startswith("check "):
            _, name, *values = line.split()
            out[name] = values
    return out


def test_distributed_fof_equals_one_rank_catalogue_bitwise():
    # ~5000 linking particles in a box of side 5 cut by the 2-rank decomposition at x = 2.5: clumps
    # on the cut and across the periodic faces, edge and corner, a filament once around the box, a
    # ring crossing the cut 20 times (its smallest ID far along it), 400 secondary particles and one
    # exactly halfway between two groups; IDs shuffled, random masses. With min_len 20 and 2.
    out = checks(run_worker("fof_worker", 3000, timeout=300))
    for min_len in (20, 2):
        ngroups, largest, secondaries = map(int, out[f"groups_{min_len}"])
        assert ngroups >= 12 and largest >= 700 and secondaries >= 290  # the scene is what it says
        across, rounds = map(int, out[f"across_ranks_{min_len}"])
        assert across >= 8, "too few groups with members on both ranks: the scene misses the cut"
        assert rounds >= 3, "the ring should take several merge rounds"
        assert int(out[f"across_box_edge_{min_len}"][0]) >= 5
        # every dataset, the member IDs, the linking length: the same bits as the one-rank
        # finder (analysis.fof.group_catalogue), on 2 ranks and on a one-rank communicator
        assert out[f"same_as_serial_{min_len}"][0] == "1", f"datasets differ: {out[f'same_as_serial_{min_len}']}"
        assert out[f"one_rank_same_{min_len}"][0] == "1", f"datasets differ: {out[f'one_rank_same_{min_len}']}"
        assert out[f"group_nr_{min_len}"] == ["1"], "a particle's group number differs from the one-rank one"
        # the tied secondary joins the group of the smaller ID (the two candidates are in different groups)
        assert out[f"tie_{min_len}"] == ["1", "1"]


def test_on_the_fly_fof_run_with_secondaries_on_two_ranks_equals_one_rank(tmp_path):
    # a ballistic run with FOF at 3 snapshots: clumps that drift, filaments around the box, a
    # uniform background, type-4 secondaries with the clumps, on a filament and in the
    # background, random masses: the fof_tab files of 2 ranks (distributed finder)
    # and of 1 rank (serial finder) are the same, dataset by dataset and attribute by attribute
    from testutils import write_hdf5_ics_independently

    rng = np.random.default_rng(8)
    # two drifting clumps (one across the periodic corner) and three diagonal filaments closed
    # around the periodic box: whatever the cut between the ranks, they cross it and the faces
    centres = np.array([[0.47, 0.3, 0.3], [0.98, 0.5, 0.02]])
    drift = np.array([[0.06, 0, 0], [0.04, 0.0, -0.04]])
    link = [np.mod(c + rng.normal(0, 0.006, (60, 3)), 1.0) for c in centres]
    link_vel = [v + rng.normal(0, 0.001, (60, 3)) for v in drift]
    for start, direction in (((0.0, 0.2, 0.6), (1, 1, 0)), ((0.1, 0.85, 0.0), (1, 0, 1)), ((0.3, 0.0, 0.4), (1, 1, 1))):
        m = int(np.ceil(np.linalg.norm(direction) * 120))  # spacing 1/120 or less, < the linking length 0.017
        line = np.asarray(start) + np.arange(m)[:, None] / m * np.asarray(direction, dtype=float)
        link.append(np.mod(line + rng.normal(0, 0.001, (m, 3)), 1.0))
        link_vel.append(rng.normal(0, 0.001, (m, 3)))
    link.append(rng.uniform(0, 1, (1500, 3)))
    link_vel.append(rng.normal(0, 0.01, (1500, 3)))
    stars = np.mod(np.concatenate([c + rng.normal(0, 0.004, (15, 3)) for c in centres] + [link[2][:30]]
                                  + [rng.uniform(0, 1, (40, 3))]), 1.0)
    stars_vel = np.concatenate([np.repeat(drift, 15, axis=0), np.zeros((70, 3))])
    pos = np.concatenate(link)
    n, ns = len(pos), len(stars)
    ids = rng.permutation(np.arange(1, n + ns + 1, dtype=np.uint64))
    write_hdf5_ics_independently(
        tmp_path / "ics.hdf5",
        {1: {"Coordinates": pos, "Velocities": np.concatenate(link_vel), "ParticleIDs": ids[:n],
             "Masses": rng.uniform(0.5, 1.5, n)},
         4: {"Coordinates": stars, "Velocities": stars_vel, "ParticleIDs": ids[n:],
             "Masses": rng.uniform(0.1, 0.2, ns)}},
        box=1.0)
    across = run_one_and_two_ranks(tmp_path, BoxSize=1.0, PERIODIC=True)
    assert len(across) == 3 and min(across) >= 3, across  # groups with members on both ranks, every time
    for number in range(3):
        with h5py.File(tmp_path / "one" / f"fof_tab_{number:03d}.hdf5", "r") as a, \
                h5py.File(tmp_path / "two" / f"fof_tab_{number:03d}.hdf5", "r") as b:
            assert a["Group/GroupLen"].shape[0] == 5
            assert a["Group/GroupLenType"][:, 4].sum() >= 55  # the stars joined their clumps and filament
            assert_same_fof_tab(a, b, number)


def run_one_and_two_ranks(tmp_path, **extra):
    """Run tmp_path/ics.hdf5 ballistically to t = 1 with FOF at 3 snapshots (min_len 20) on one rank
    into tmp_path/one and on two into tmp_path/two; returns the 2-rank run's counts of groups on
    several ranks (info.txt)."""
    from testutils import write_params

    for name in ("one", "two"):
        params = write_params(tmp_path / f"{name}.yml", InitCondFile=str(tmp_path / "ics.hdf5"),
                              OutputDir=str(tmp_path / name), TimeBegin=0.0, TimeMax=1.0, TimeBetSnapshot=0.5,
                              MaxSizeTimestep=0.125, FOF=True, FOF_GROUP_MIN_LEN=20, **extra)
        if name == "one":
            gadgetpy("run", params, "--quiet")
        else:
            r = run_mpi(["-m", "gadgetpy", "run", params, "--quiet"], timeout=600)
            assert r.returncode == 0, r.stderr
    info = (tmp_path / "two" / "info.txt").read_text()
    return [int(k) for k in re.findall(r"groups \((\d+) on several ranks", info)]


def assert_same_fof_tab(a, b, number):
    """Two open fof_tab files: the same header attributes, datasets, dtypes and bits."""
    for key, value in a["Header"].attrs.items():
        assert np.array_equal(value, b["Header"].attrs[key]), f"Header {key}"
    for group in ("Group", "IDs"):
        assert sorted(a[group]) == sorted(b[group])
        for ds in a[group]:
            assert a[group][ds].dtype == b[group][ds].dtype
            assert np.array_equal(a[group][ds][...], b[group][ds][...]), f"snapshot {number}: {group}/{ds}"


def _plummer(rng, n, a, centre, rmax):
    """n points of a Plummer sphere of scale radius a (Plummer 1911: M(<r) / M = r^3 / (r^2 + a^2)^(3/2),
    inverted for r at uniform mass fractions), truncated at rmax, isotropic directions."""
    r = np.full(n, np.inf)
    while np.any(r > rmax):
        bad = r > rmax
        u = rng.uniform(0, 1, int(bad.sum()))
        r[bad] = a / np.sqrt(u ** (-2.0 / 3.0) - 1.0)
    v = rng.normal(size=(n, 3))
    return np.asarray(centre) + r[:, None] * v / np.linalg.norm(v, axis=1)[:, None]


def test_on_the_fly_fof_with_open_boundaries_on_two_ranks_equals_one_rank(tmp_path):
    # open boundaries (no PERIODIC, BoxSize 0): two Plummer spheres that drift towards each
    # other (a large one, which the 2-rank cut goes through, and a small one), type-4 secondaries
    # in them and around, a sparse background; on-the-fly FOF every 0.25 (TimeBetOnTheFlyFoF) and
    # at the 3 snapshots. The fof_tab files of 2 ranks (distributed finder, open boundaries) and of
    # 1 rank (the serial finder, as `gadgetpy fof` runs on a snapshot with BoxSize 0) are the
    # same, dataset by dataset and attribute by attribute
    from testutils import write_hdf5_ics_independently

    rng = np.random.default_rng(12)
    big = _plummer(rng, 1500, 0.05, (0.0, 0.0, 0.0), 0.6)
    small = _plummer(rng, 400, 0.03, (0.9, 0.2, -0.1), 0.4)
    background = rng.uniform(-1.0, 1.5, (300, 3))
    pos = np.concatenate((big, small, background))
    vel = np.concatenate((np.tile([0.1, 0.0, 0.0], (1500, 1)), np.tile([-0.2, 0.0, 0.05], (400, 1)),
                          rng.normal(0, 0.05, (300, 3)))) + rng.normal(0, 0.01, (len(pos), 3))
    stars = np.concatenate((_plummer(rng, 60, 0.03, (0.0, 0.0, 0.0), 0.3), _plummer(rng, 20, 0.02, (0.9, 0.2, -0.1), 0.2),
                            rng.uniform(-1.0, 1.5, (20, 3))))
    stars_vel = np.concatenate((np.tile([0.1, 0.0, 0.0], (60, 1)), np.tile([-0.2, 0.0, 0.05], (20, 1)),
                                np.zeros((20, 3))))
    n, ns = len(pos), len(stars)
    ids = rng.permutation(np.arange(1, n + ns + 1, dtype=np.uint64))
    write_hdf5_ics_independently(
        tmp_path / "ics.hdf5",
        {1: {"Coordinates": pos, "Velocities": vel, "ParticleIDs": ids[:n], "Masses": rng.uniform(0.5, 1.5, n)},
         4: {"Coordinates": stars, "Velocities": stars_vel, "ParticleIDs": ids[n:],
             "Masses": rng.uniform(0.1, 0.2, ns)}})
    across = run_one_and_two_ranks(tmp_path, BoxSize=0.0, PERIODIC=False, TimeBetOnTheFlyFoF=0.25)
    assert len(across) >= 3 and min(across) >= 1, across  # the large sphere's group spans both ranks
    for number in range(3):
        with h5py.File(tmp_path / "one" / f"fof_tab_{number:03d}.hdf5", "r") as a, \
                h5py.File(tmp_path / "two" / f"fof_tab_{number:03d}.hdf5", "r") as b:
            assert a["Header"].attrs["BoxSize"] == 0.0
            length = a["Group/GroupLen"][...]
            assert len(length) >= 2 and length[0] > 500 and length[1] > 100, length  # both spheres' cores
            assert a["Group/GroupLenType"][:2, 4].min() >= 5  # stars joined their spheres
            assert_same_fof_tab(a, b, number)
