"""Friends-of-friends: exact groups on constructed clumps (also across the periodic boundary),
nothing from a sparse uniform background, agreement with an independent pair search
(brute force O(N^2) distances, and scipy's periodic cKDTree) plus graph components, the
catalogue's properties, and the fof_tab file (GADGET-4's names, round trip, CLI)."""
import argparse
import os

import h5py
import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from gadgetpy.analysis import fof
from gadgetpy.io import formats
from gadgetpy.io.snapdata import SnapshotData

BOX = 100.0


def clump(centre, side, spacing):
    """A side^3 cubic lattice of points with the given spacing centred on centre, wrapped."""
    axis = (np.arange(side) - (side - 1) / 2.0) * spacing
    x, y, z = np.meshgrid(axis, axis, axis, indexing="ij")
    return np.mod(np.column_stack([x.ravel(), y.ravel(), z.ravel()]) + np.asarray(centre), BOX)


# five clumps: lattice spacing 0.8 < linking length 1 links each into one group; one clump sits on
# a face, one on an edge and one on a corner of the box; the 3^3 = 27 clump is below min_len 32
CLUMPS = [((50.0, 50.0, 50.0), 6), ((0.2, 30.0, 70.0), 5), ((99.9, 0.1, 20.0), 4),
          ((0.0, 0.0, 0.0), 4), ((20.0, 80.0, 30.0), 3)]
LL = 1.0


def clumps_and_background(n_background=6000, seed=2):
    pieces = [clump(c, side, 0.8) for c, side in CLUMPS]
    rng = np.random.default_rng(seed)
    bg = rng.uniform(0, BOX, size=(3 * n_background, 3))
    # keep the background more than a linking length from every clump point (periodic)
    clumped = np.concatenate(pieces)
    d, _ = cKDTree(clumped, boxsize=BOX).query(bg)
    bg = bg[d > LL + 1e-9][:n_background]
    return pieces, bg


def test_clumps_found_exactly_and_background_links_nothing():
    pieces, bg = clumps_and_background()
    # background density 6000 / 100^3: mean number of neighbours within LL is 4 pi/3 * 0.006 = 0.025,
    # far below percolation (~ 2.7 for b = 0.2-like FOF); a 32-member chain has probability ~ 0.025^31
    pos = np.concatenate(pieces + [bg])
    gid = fof.find_groups(pos, BOX, LL, min_members=32)
    sizes = [side**3 for _, side in CLUMPS]
    starts = np.cumsum([0] + sizes)
    expected_order = sorted(range(4), key=lambda i: -sizes[i])  # 216, 125, 64, 64 (ties by first index)
    for number, i in enumerate(expected_order):
        members = np.flatnonzero(gid == number)
        np.testing.assert_array_equal(members, np.arange(starts[i], starts[i + 1]))
    assert np.all(gid[starts[4]:] == -1)  # the 27-point clump and the whole background
    assert gid.max() == 3
    # ties of length are broken by the smallest ID: reversing the IDs swaps the two 64-point groups
    ids = np.arange(len(pos))[::-1].copy()
    gid_rev = fof.find_groups(pos, BOX, LL, min_members=32, ids=ids)
    np.testing.assert_array_equal(np.flatnonzero(gid_rev == 2), np.arange(starts[3], starts[4]))
    # min_members = 1 keeps everything: the background singletons and small sets too
    assert np.all(fof.find_groups(pos, BOX, LL, min_members=1) >= 0)


def _reference_partition(pos, box, ll, pairs):
    n = len(pos)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    return labels


def _same_partition(gid, labels, min_members):
    counts = np.bincount(labels)
    big = counts[labels] >= min_members
    assert np.array_equal(gid >= 0, big)
    # every found group is exactly one reference component
    for g in range(gid.max() + 1):
        comp = np.unique(labels[gid == g])
        assert len(comp) == 1 and counts[comp[0]] == np.sum(gid == g)
    lengths = np.bincount(gid[gid >= 0])
    assert np.all(np.diff(lengths) <= 0)  # longest first


def _clustered(n, box, seed):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(0, box, size=(n // 40, 3))
    pts = centres[rng.integers(0, len(centres), n)] + rng.normal(0, 0.02 * box, size=(n, 3))
    return np.mod(pts, box)


def test_against_brute_force_pairs():
    pos = _clustered(400, 1.0, 5)
    ll = 0.03
    d = pos[:, None, :] - pos[None, :, :]
    d -= np.rint(d)
    r2 = np.sum(d * d, axis=-1)
    i, j = np.nonzero(np.triu(r2 <= ll * ll, 1))
    labels = _reference_partition(pos, 1.0, ll, np.column_stack([i, j]))
    gid = fof.find_groups(pos, 1.0, ll, min_members=3)
    assert gid.max() >= 5
    _same_partition(gid, labels, 3)


@pytest.mark.parametrize("n, box", [(20000, 1.0), (3000, 37.0)])
def test_against_periodic_kdtree(n, box):
    pos = _clustered(n, box, 11)
    ll = 0.2 * box / n ** (1 / 3)
    pairs = cKDTree(pos, boxsize=box).query_pairs(ll, output_type="ndarray")
    labels = _reference_partition(pos, box, ll, pairs)
    gid = fof.find_groups(pos, box, ll, min_members=5)
    assert gid.max() >= 10
    _same_partition(gid, labels, 5)


def _snapshot(pieces, bg, with_gas=True):
    dm = np.concatenate(pieces + [bg])
    n = len(dm)
    rng = np.random.default_rng(4)
    parts = {1: {"Coordinates": dm, "Velocities": rng.normal(0, 1, (n, 3)),
                 "ParticleIDs": np.arange(1, n + 1, dtype=np.uint64)}}
    mass_table = np.zeros(6)
    mass_table[1] = 2.0
    if with_gas:  # one gas particle 0.05 from each clump particle, and 100 far from everything
        near = np.mod(np.concatenate(pieces) + 0.05, BOX)
        far = bg[:100] + 0.0
        gas = np.concatenate([near, far])
        ng = len(gas)
        parts[0] = {"Coordinates": gas, "Velocities": np.zeros((ng, 3)),
                    "ParticleIDs": np.arange(n + 1, n + ng + 1, dtype=np.uint64),
                    "InternalEnergy": np.ones(ng), "Masses": np.full(ng, 0.5)}
    # background gas at a background DM particle: its nearest DM particle is in no group
    header = {"BoxSize": BOX, "MassTable": mass_table, "Time": 0.25, "Redshift": 3.0}
    return SnapshotData(header=header, particles=parts, parameters={"ComovingIntegrationOn": 1})


def test_catalogue_properties_and_secondary_types():
    pieces, bg = clumps_and_background()
    data = _snapshot(pieces, bg)
    n_dm = len(data.particles[1]["Coordinates"])
    b = LL * n_dm ** (1 / 3) / BOX  # the same linking length as above
    # the 27-point clump with its 27 gas twins has 54 members: a group at min_len 32, since
    # min_len counts the members of all types (as GADGET-4's FOF_GROUP_MIN_LEN)
    cat = fof.group_catalogue(data, b=b, min_len=32)
    assert len(cat["GroupLen"]) == 5 and cat["GroupLen"][4] == 54
    cat = fof.group_catalogue(data, b=b, min_len=55)
    assert cat["LinkingLength"] == pytest.approx(LL, rel=1e-12)
    sizes = [216, 125, 64, 64]
    np.testing.assert_array_equal(cat["GroupLenType"][:, 1], sizes)
    np.testing.assert_array_equal(cat["GroupLenType"][:, 0], sizes)  # each gas twin joins its clump
    np.testing.assert_array_equal(cat["GroupLen"], 2 * np.array(sizes))
    np.testing.assert_allclose(cat["GroupMassType"][:, 1], 2.0 * np.array(sizes), rtol=1e-14)
    np.testing.assert_allclose(cat["GroupMass"], 2.5 * np.array(sizes), rtol=1e-14)
    assert len(cat["GroupLen"]) == 4
    # centre of mass: the clump centre (gas shifted by 0.05 in each axis, 1/5 of the mass),
    # across the periodic boundary too
    order = [0, 1, 2, 3]
    for g, i in enumerate(order):
        centre = np.mod(np.asarray(CLUMPS[i][0]) + 0.05 * 0.5 / 2.5, BOX)
        diff = (cat["GroupPos"][g] - centre + BOX / 2) % BOX - BOX / 2
        assert np.abs(diff).max() < 1e-10
        assert np.all((cat["GroupPos"][g] >= 0) & (cat["GroupPos"][g] < BOX))
    # velocity: mass-weighted mean of a^1.5 * snapshot velocity (GADGET-4's internal velocity)
    members = data.particles[1]["Velocities"][:216]
    np.testing.assert_allclose(cat["GroupVel"][0], 0.25**1.5 * 2.0 * members.sum(axis=0) / (2.5 * 216), rtol=1e-12)
    # IDs: per type, group by group, increasing; GroupOffsetType indexes them
    type_start = np.r_[0, np.cumsum(cat["GroupLenType"].sum(axis=0))]
    for g in range(4):
        for t in (0, 1):
            lo = type_start[t] + cat["GroupOffsetType"][g, t]
            got = cat["IDs"][lo:lo + cat["GroupLenType"][g, t]]
            ptype_ids = data.particles[t]["ParticleIDs"]
            expect = np.sort(ptype_ids[cat["ParticleGroupNr"][t] == g])
            np.testing.assert_array_equal(got, expect)
    assert cat["Nids"] == len(cat["IDs"]) == 2 * sum(sizes)


def test_fof_tab_round_trip_and_gadget4_names(tmp_path):
    pieces, bg = clumps_and_background()
    data = _snapshot(pieces, bg)
    b = LL * len(data.particles[1]["Coordinates"]) ** (1 / 3) / BOX
    cat = fof.group_catalogue(data, b=b, min_len=55)
    path = fof.write_fof_tab(cat, tmp_path / "fof_tab_003.hdf5", data.header,
                             parameters={"Omega0": 0.3, "UnitLength_in_cm": 3.085678e21})
    with h5py.File(path, "r") as f:
        assert set(f) >= {"Header", "Group", "Subhalo", "IDs", "Parameters"}
        h = f["Header"].attrs
        for key in ("Ngroups_ThisFile", "Ngroups_Total", "Nids_ThisFile", "Nids_Total", "Nsubhalos_ThisFile",
                    "Nsubhalos_Total", "NumFiles", "Time", "Redshift", "BoxSize"):
            assert key in h, key
        assert h["Ngroups_ThisFile"] == h["Ngroups_Total"] == 4 and h["Nids_Total"] == cat["Nids"]
        assert h["NumFiles"] == 1 and h["Time"] == 0.25 and h["BoxSize"] == BOX
        assert set(f["Group"]) == set(fof.GROUP_DATASETS)
        assert f["Group/GroupLen"].dtype == np.int32 and f["Group/GroupOffsetType"].dtype == np.int64
        assert f["Group/GroupPos"].shape == (4, 3) and f["Group/GroupLenType"].shape == (4, 6)
    header, back = fof.read_fof_tab(path)
    for name in fof.GROUP_DATASETS:
        np.testing.assert_array_equal(back[name], np.asarray(cat[name]).astype(fof.GROUP_DATASETS[name]))
    np.testing.assert_array_equal(back["IDs"], cat["IDs"])
    # an empty catalogue still writes a valid file
    empty = fof.group_catalogue(data, b=b, min_len=10**6)
    path = fof.write_fof_tab(empty, tmp_path / "fof_tab_004.hdf5", data.header)
    header, back = fof.read_fof_tab(path)
    assert header["Ngroups_Total"] == 0 and back == {}
    assert not any(p.name.startswith("fof_tab_004.hdf5.tmp") for p in tmp_path.iterdir())


def test_command(tmp_path):
    pieces, bg = clumps_and_background()
    data = _snapshot(pieces, bg, with_gas=False)
    snap = tmp_path / "snapshot_007.hdf5"
    formats.write_file(data, snap)
    parser = argparse.ArgumentParser()
    fof.add_arguments(parser)
    b = LL * len(data.particles[1]["Coordinates"]) ** (1 / 3) / BOX
    assert fof.main(parser.parse_args([str(snap), "-b", repr(b)])) == 0
    header, back = fof.read_fof_tab(tmp_path / "fof_tab_007.hdf5")
    np.testing.assert_array_equal(back["GroupLen"], [216, 125, 64, 64])
    # an output directory that does not exist: a clear error before any work (was a traceback)
    with pytest.raises(fof.UserError, match="directory .*missing.* does not exist"):
        fof.main(parser.parse_args([str(snap), "-o", str(tmp_path / "missing" / "fof.hdf5")]))


@pytest.mark.parametrize("reverse", [False, True])
def test_a_secondary_halfway_between_two_groups_joins_the_smaller_id(reverse):
    # two 27-point lattices 1.5 apart (linking length 1.0) and a gas particle exactly halfway
    # between their facing corners (dyadic coordinates: equal distances to the bit): it joins the
    # group whose corner particle has the smaller ID, in either storage order (the distributed
    # finder sees the candidates in another order and must choose the same)
    axis = np.arange(3) * 0.5
    cube = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    left = np.array([40.0, 40.0, 40.0]) - cube  # corner (40, 40, 40) first
    right = np.array([41.5, 40.0, 40.0]) + cube  # corner (41.5, 40, 40) first
    dm = np.concatenate([left, right] if not reverse else [right, left])
    ids = np.arange(10, 64, dtype=np.uint64)
    corner_left, corner_right = (0, 27) if not reverse else (27, 0)
    ids[[corner_left, corner_right]] = (2, 1)  # the right corner has the smaller ID
    data = SnapshotData(header={"BoxSize": BOX, "MassTable": np.array([0, 1.0, 0, 0, 0, 0]), "Time": 1.0},
                        particles={1: {"Coordinates": dm, "Velocities": np.zeros((54, 3)), "ParticleIDs": ids},
                                   0: {"Coordinates": np.array([[40.75, 40.0, 40.0]]), "Velocities": np.zeros((1, 3)),
                                       "ParticleIDs": np.array([100], dtype=np.uint64), "Masses": np.ones(1)}})
    b = 1.0 * 54 ** (1 / 3) / BOX
    cat = fof.group_catalogue(data, b=b, min_len=2)
    nr = cat["ParticleGroupNr"]
    assert nr[1][corner_left] != nr[1][corner_right]
    assert nr[0][0] == nr[1][corner_right]


def test_open_boundaries_find_the_clumps_in_vacuum(tmp_path):
    """BoxSize 0: nothing wraps. Interior clumps (shifted to negative coordinates) are found
    whole, with their centres; a pair across what would be a box face is not linked."""
    interior = [((50.0, 50.0, 50.0), 6), ((20.0, 80.0, 30.0), 5), ((70.0, 25.0, 60.0), 4)]
    pieces = [clump(c, side, 0.8) - 50.0 for c, side in interior]
    edge = np.array([[-49.9, 0.0, 0.0], [49.9, 0.0, 0.0]] * 20) + np.repeat(np.arange(20) * 0.5, 2)[:, None] * [0, 1, 0]
    pos = np.concatenate(pieces + [edge])  # edge: two rows 99.8 apart, 0.5 between neighbours in a row
    n = len(pos)
    data = SnapshotData(header={"BoxSize": 0.0, "MassTable": [0, 1.0, 0, 0, 0, 0], "Time": 1.0},
                        particles={1: {"Coordinates": pos, "Velocities": np.zeros((n, 3)),
                                       "ParticleIDs": np.arange(1, n + 1, dtype=np.uint64)}})
    cat = fof.group_catalogue(data, min_len=21, linking_length=LL)
    np.testing.assert_array_equal(cat["GroupLen"], [216, 125, 64])  # the edge rows: 20 each, not 40
    cat = fof.group_catalogue(data, min_len=10, linking_length=LL)
    np.testing.assert_array_equal(cat["GroupLen"], [216, 125, 64, 20, 20])
    for g, (centre, _) in enumerate(interior):
        np.testing.assert_allclose(cat["GroupPos"][g], np.asarray(centre) - 50.0, atol=1e-10)
    extent = pos.max(axis=0) - pos.min(axis=0)
    cat = fof.group_catalogue(data, b=0.2, min_len=10)
    assert cat["LinkingLength"] == pytest.approx(0.2 * (np.prod(extent) / n) ** (1 / 3), rel=1e-12)
    snap = tmp_path / "snapshot_002.hdf5"  # and the command, which refused BoxSize 0
    formats.write_file(data, snap)
    parser = argparse.ArgumentParser()
    fof.add_arguments(parser)
    assert fof.main(parser.parse_args([str(snap), "--linking-length-abs", "1.0", "--min-len", "21"])) == 0
    header, back = fof.read_fof_tab(tmp_path / "fof_tab_002.hdf5")
    np.testing.assert_array_equal(back["GroupLen"], [216, 125, 64])


def _written_catalogue(tmp_path):
    pieces, bg = clumps_and_background()
    data = _snapshot(pieces, bg, with_gas=False)
    b = LL * len(data.particles[1]["Coordinates"]) ** (1 / 3) / BOX
    cat = fof.group_catalogue(data, b=b, min_len=55)
    units = {"UnitLength_in_cm": 3.085678e21, "UnitMass_in_g": 1.989e43, "UnitVelocity_in_cm_per_s": 1e5}
    path = fof.write_fof_tab(cat, tmp_path / "fof_tab_003.hdf5", data.header,
                             parameters=dict(units, Omega0=0.3, OmegaLambda=0.7, HubbleParam=0.7))
    return cat, path, units


def test_info_describes_a_fof_tab_file(tmp_path):
    from testutils import run_cli

    cat, path, _ = _written_catalogue(tmp_path)
    out = run_cli("info", path)
    assert out.returncode == 0 and "Traceback" not in out.stderr, out.stderr
    assert "group catalogue" in out.stdout and "groups 4" in out.stdout and f"(IDs) {cat['Nids']}" in out.stdout
    assert "Group/GroupLen" in out.stdout and " 216 " in out.stdout


def test_yt_opens_the_group_catalogue(tmp_path):
    """yt's GadgetFOF frontend (written for GADGET-3's fof_subhalo_tab_NNN.K.hdf5) reads Header's
    Ngroups/Nsubgroups/Nids_ThisFile, NumFiles, Redshift, Omega0, OmegaLambda, HubbleParam, and
    opens files by the name with the file number: fof_tab_003.0.hdf5 (README)."""
    yt = pytest.importorskip("yt")
    cat, path, units = _written_catalogue(tmp_path)
    os.symlink(os.path.basename(path), tmp_path / "fof_tab_003.0.hdf5")
    ds = yt.load(str(tmp_path / "fof_tab_003.0.hdf5"), unit_base=dict(units))
    ad = ds.all_data()
    np.testing.assert_array_equal(ad["Group", "GroupLen"].d, cat["GroupLen"])
    pos = ad["Group", "particle_position"]
    np.testing.assert_allclose(pos.to("code_length").d, cat["GroupPos"], rtol=1e-6)
    # code length 1 kpc/h comoving at a = 0.25: unit_base as the README says gives the cgs values
    np.testing.assert_allclose(pos.to("cm").d, cat["GroupPos"] * 3.085678e21 * 0.25 / 0.7, rtol=1e-6)


@pytest.mark.parametrize("corner", [(0.0, 0.0, 0.0), (0.5, 0.97, 0.0)])
def test_a_grid_over_part_of_the_box_links_as_the_whole_box(corner):
    """The distributed finder puts one rank's points on a grid that covers only the part of the
    box they occupy (CellGrid(window_of=...), sph.neighbours.Grid(window=...)): here a clustered
    slab of a third of the box, once across the periodic faces; the links (scipy's periodic
    cKDTree pairs, an independent search) and the nearest linking point of each secondary query
    must be those of the whole-box grid."""
    rng = np.random.default_rng(5)
    box = 1.0
    pos = np.mod(_clustered(6000, box, 3) * np.array([1.0, 0.3, 1.0]) + np.asarray(corner), box)
    ll = 0.2 / 6000 ** (1 / 3)
    queries = np.mod(pos[rng.choice(len(pos), 500)] + rng.normal(0, ll, (500, 3)), box)
    ids = rng.permutation(len(pos))
    windowed = fof.CellGrid(pos, box, ll, ids=ids, window_of=np.concatenate((pos, queries)))
    assert windowed.grid.shift is not None and windowed.grid.box[1] < 0.5 * box  # the y axis is windowed
    whole = fof.CellGrid(pos, box, ll, ids=ids)
    assert whole.grid.shift is None
    labels = _reference_partition(pos, box, ll, cKDTree(pos, boxsize=box).query_pairs(ll, output_type="ndarray"))
    for grid in (windowed, whole):
        roots = np.empty(len(pos), dtype=np.int64)
        roots[grid.order] = grid.order[grid.roots()]
        _same_partition(fof._number_groups(roots, 5, ids), labels, 5)
    near = windowed.nearest(queries)
    assert np.array_equal(near, whole.nearest(queries)) and 200 < (near >= 0).sum() < 500
    # the nearest within ll, ties by ID: against brute force
    d = queries[:, None, :] - pos[None, :, :]
    d -= box * np.rint(d / box)
    r2 = np.sum(d * d, axis=-1)
    for q in range(0, 500, 7):
        cand = np.flatnonzero(r2[q] <= ll * ll)
        best = cand[r2[q, cand] == r2[q, cand].min()] if len(cand) else []
        assert near[q] == (min(best, key=lambda j: ids[j]) if len(best) else -1)
