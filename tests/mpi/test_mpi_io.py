"""Parallel I/O (gadgetpy.parallel.pio): IC shares and snapshots written by 2 ranks under
mpiexec, and the one-rank cases against the whole-file reader and writer, bit for bit."""
import glob
import os
import re

import h5py
import numpy as np
import pytest

from mpiutil import run_worker
from gadgetpy.io import formats
from gadgetpy.io.gadget_hdf5 import write_hdf5
from gadgetpy.io.snapdata import SnapshotData
from gadgetpy.parallel import pio
from gadgetpy.parallel.comm import SerialComm

pytestmark = pytest.mark.mpi


def sample(seed=11):
    """Gas with Masses, DM from the MassTable, a few stars, one black hole (one rank of two gets
    none of it), float32 and uint32 IDs as GADGET writes them."""
    rng = np.random.default_rng(seed)
    counts = {0: 1001, 1: 1500, 4: 7, 5: 1}
    ids = rng.permutation(np.arange(1, sum(counts.values()) + 1)).astype(np.uint32)
    particles, used = {}, 0
    for t, n in counts.items():
        sets = {"Coordinates": rng.uniform(0, 10, (n, 3)).astype(np.float32),
                "Velocities": rng.normal(0, 1, (n, 3)).astype(np.float32), "ParticleIDs": ids[used:used + n]}
        used += n
        if t in (0, 4):
            sets["Masses"] = rng.uniform(1, 2, n).astype(np.float32)
        if t == 0:
            sets["InternalEnergy"] = rng.uniform(1, 5, n).astype(np.float32)
        particles[t] = sets
    header = {"Time": 0.25, "Redshift": 3.0, "BoxSize": 10.0, "MassTable": [0, 2.5, 0, 0, 0, 7.0]}
    parameters = {"UnitLength_in_cm": 3.085678e21, "UnitMass_in_g": 1.989e43, "UnitVelocity_in_cm_per_s": 1e5,
                  "ComovingIntegrationOn": 1, "HubbleParam": 0.7, "Omega0": 0.3, "OmegaLambda": 0.7}
    return SnapshotData(header=header, particles=particles, parameters=parameters, config={"PERIODIC": 1})


def write_ics(tmp_path, fmt, nfiles):
    path = str(tmp_path / ("ics.hdf5" if fmt == 3 and nfiles == 1 else "ics"))
    formats.write_file(sample(), path, fmt=fmt, nfiles=nfiles)
    return path


def assert_bitwise(a, b):
    assert a.header.keys() == b.header.keys()
    for key, value in a.header.items():
        assert np.array_equal(value, b.header[key]) and type(value) is type(b.header[key]), key
    assert a.parameters == b.parameters and a.config == b.config
    assert list(a.particles) == list(b.particles)
    for t, sets in a.particles.items():
        assert list(sets) == list(b.particles[t]), t
        for name, array in sets.items():
            other = b.particles[t][name]
            assert (array.dtype, array.shape) == (other.dtype, other.shape), (t, name)
            assert array.tobytes() == other.tobytes(), (t, name)


@pytest.mark.parametrize("fmt", [1, 2, 3])
@pytest.mark.parametrize("nfiles", [1, 3])
def test_read_share_on_one_rank_is_read_file(tmp_path, fmt, nfiles):
    path = write_ics(tmp_path, fmt, nfiles)
    assert_bitwise(pio.read_share(SerialComm(), path), formats.read_file(path))


def test_read_share_errors_are_the_readers(tmp_path):
    from gadgetpy.errors import InputFileError, UserError

    with pytest.raises(InputFileError, match="nothing.hdf5: file not found"):
        pio.read_share(SerialComm(), str(tmp_path / "nothing.hdf5"))
    path = write_ics(tmp_path, 3, 1)
    with pytest.raises(UserError, match="ICFormat = 2 .* but the InitCondFile is GADGET HDF5"):
        pio.read_share(SerialComm(), path, expected_format=2)
    with h5py.File(path, "r+") as f:
        del f["PartType0/Coordinates"]
    with pytest.raises(InputFileError, match=r"ics.hdf5: dataset PartType0/Coordinates is missing"):
        pio.read_share(SerialComm(), path)


@pytest.mark.parametrize("nfiles", [1, 3])
def test_write_snapshot_on_one_rank_writes_the_same_bytes(tmp_path, nfiles):
    data = sample()
    one = write_hdf5(data, str(tmp_path / ("a.hdf5" if nfiles == 1 else "a")), nfiles=nfiles)
    other = pio.write_snapshot(SerialComm(), data, str(tmp_path / ("b.hdf5" if nfiles == 1 else "b")), nfiles)
    assert len(one) == len(other) == nfiles
    for x, y in zip(one, other):
        with open(x, "rb") as fx, open(y, "rb") as fy:
            assert fx.read() == fy.read()


@pytest.mark.parametrize("ranks, nfiles", [(1, 1), (1, 4), (2, 1), (2, 2), (3, 2), (5, 3), (2, 5), (3, 7)])
def test_file_groups_hold_every_row_once(ranks, nfiles):
    counts = np.random.default_rng(ranks * 10 + nfiles).integers(0, 20, (ranks, 6))
    groups = pio.file_groups(counts, nfiles)
    assert len(groups) == nfiles and all(groups)
    held = np.zeros_like(counts)
    previous = (-1, None)
    for i, group in enumerate(groups):
        for r, lo, hi in group:
            assert (r, i) > previous  # ranks contiguous over files, files in rank order
            assert np.all(lo == held[r])  # each rank's rows in order, no gap, no overlap
            held[r] = hi
            previous = (r, i)
    assert np.array_equal(held, counts)


# ------------------------------------------------------------------------------- 2 ranks
@pytest.mark.parametrize("fmt, nfiles, ranks", [(3, 1, 2), (3, 2, 2), (3, 3, 2), (2, 1, 2), (2, 2, 2), (2, 3, 2),
                                                (1, 3, 2), (3, 2, 3), (2, 2, 3)])
def test_read_share_covers_every_particle_once(tmp_path, fmt, nfiles, ranks):
    path = write_ics(tmp_path, fmt, nfiles)
    result = run_worker("pio_worker", "read", path, tmp_path, n=ranks, timeout=120)
    assert result.returncode == 0, result.stderr
    whole = formats.read_file(path)
    shares = [np.load(tmp_path / f"share.{r}.npz") for r in range(ranks)]
    for t, sets in whole.particles.items():
        n = len(sets["ParticleIDs"])
        sizes = [len(s[f"{t}/ParticleIDs"]) for s in shares]
        assert sizes == [n * (r + 1) // ranks - n * r // ranks for r in range(ranks)]  # contiguous parts
        for name, array in sets.items():
            joined = np.concatenate([s[f"{t}/{name}"] for s in shares])
            assert joined.dtype == array.dtype and joined.tobytes() == array.tobytes(), (t, name)


def by_id(sets):
    order = np.argsort(sets["ParticleIDs"], kind="stable")
    return {name: array[order] for name, array in sets.items()}


def structure(name):
    """Groups, datasets (dtype, trailing shape) and attributes of a snapshot file, without the
    per-file counts."""
    out = {}
    with h5py.File(name, "r") as f:
        def visit(key, obj):
            attrs = {k: (np.asarray(v).dtype.str, np.asarray(v).shape) for k, v in obj.attrs.items()
                     if k != "NumPart_ThisFile"}
            out[key] = (obj.dtype.str, obj.shape[1:]) if isinstance(obj, h5py.Dataset) else None, attrs
        f.visititems(visit)
    return out


@pytest.mark.parametrize("mixed", [False, True])
@pytest.mark.parametrize("nfiles", [1, 2])
def test_snapshot_written_by_two_ranks_reads_back_on_one(tmp_path, nfiles, mixed):
    ics = write_ics(tmp_path, 3, 3)
    base = str(tmp_path / ("snap_000.hdf5" if nfiles == 1 else "snap_000"))
    result = run_worker("pio_worker", "write", ics, base, nfiles, 1, *(["mixed"] if mixed else []), timeout=120)
    assert result.returncode == 0, result.stderr
    names = result.stdout.split()
    assert names == ([base] if nfiles == 1 else [f"{base}.{i}.hdf5" for i in range(nfiles)])
    assert not glob.glob(str(tmp_path / "*.tmp-*"))
    ref = sample()
    back = formats.read_file(base)
    assert back.header["NumFilesPerSnapshot"] == nfiles
    np.testing.assert_array_equal(back.header["MassTable"], ref.header["MassTable"])
    assert back.parameters == ref.parameters
    for t, sets in ref.particles.items():
        mine, theirs = by_id(sets), by_id(back.particles[t])
        assert sorted(mine) == sorted(theirs)
        for name, array in mine.items():
            expect = array.astype(np.uint64) if mixed and name == "ParticleIDs" else array
            got = theirs[name]
            if mixed and t == 4 and name == "Masses":  # rank 0 had made its star masses constant
                assert got.dtype == expect.dtype and np.all(got > 0)
                continue
            assert got.dtype == expect.dtype and got.tobytes() == expect.tobytes(), (t, name)
    # h5py alone: header counts, and the datasets row by row against the ICs, by ID
    this_file = np.zeros(6, dtype=np.uint64)
    rows = {t: {} for t in ref.particles}
    for name in names:
        with h5py.File(name, "r") as f:
            h = f["Header"].attrs
            assert int(h["NumFilesPerSnapshot"]) == nfiles
            np.testing.assert_array_equal(h["NumPart_Total"], [1001, 1500, 0, 0, 7, 1])
            this_file += h["NumPart_ThisFile"]
            for t in ref.particles:
                if h["NumPart_ThisFile"][t]:
                    for dname, dset in f[f"PartType{t}"].items():
                        assert dset.shape[0] == h["NumPart_ThisFile"][t]
                        rows[t].setdefault(dname, []).append(dset[...])
                        if dname != "ParticleIDs":
                            assert "to_cgs" in dset.attrs and "a_scaling" in dset.attrs
    np.testing.assert_array_equal(this_file, [1001, 1500, 0, 0, 7, 1])
    for t, sets in rows.items():
        got = by_id({d: np.concatenate(parts) for d, parts in sets.items()})
        np.testing.assert_array_equal(got["ParticleIDs"], np.sort(ref.particles[t]["ParticleIDs"]))
        np.testing.assert_array_equal(got["Coordinates"], by_id(ref.particles[t])["Coordinates"])
    # the same layout as the one-rank writer's files of the same particles (over the set: which
    # file holds the one black hole differs)
    single = write_hdf5(ref, str(tmp_path / ("one.hdf5" if nfiles == 1 else "one")), nfiles=nfiles)
    a, b = {}, {}
    for name, other in zip(names, single):
        a.update(structure(name))
        b.update(structure(other))
    if mixed:
        b = {k: (("<u8", ()) if k.endswith("ParticleIDs") else v[0], v[1]) for k, v in b.items()}
    assert a == b


def test_snapshot_with_more_files_than_ranks(tmp_path):
    ics = write_ics(tmp_path, 2, 1)
    base = str(tmp_path / "snap_001")
    result = run_worker("pio_worker", "write", ics, base, 5, 2, timeout=120)
    assert result.returncode == 0, result.stderr
    back = formats.read_file(base)
    assert back.header["NumFilesPerSnapshot"] == 5
    for t, sets in sample().particles.items():
        np.testing.assert_array_equal(by_id(back.particles[t])["Velocities"], by_id(sets)["Velocities"])


def test_failed_file_write_on_one_rank_leaves_no_snapshot(tmp_path):
    ics = write_ics(tmp_path, 3, 1)
    base = str(tmp_path / "snap_002")
    result = run_worker("pio_worker", "write", ics, base, 2, 0, "fail", timeout=120)
    assert result.returncode == 0, result.stderr
    assert "rank 1 raised OSError: [Errno 28] No space left on device" in result.stdout, result.stdout
    assert re.search(r"rank 0 raised UserError: .*snap_002\.0\.hdf5: snapshot not written: rank 1 failed "
                     r"\(OSError: \[Errno 28\] No space left on device\)", result.stdout), result.stdout
    assert os.listdir(tmp_path) == [os.path.basename(ics)]  # no file, no temporary left


def test_yt_and_pynbody_read_a_snapshot_written_by_two_ranks(tmp_path):
    yt = pytest.importorskip("yt")
    pynbody = pytest.importorskip("pynbody")
    ics = write_ics(tmp_path, 3, 1)
    base = str(tmp_path / "snap_003")
    result = run_worker("pio_worker", "write", ics, base, 2, 0, timeout=120)
    assert result.returncode == 0, result.stderr
    ref = sample()
    ids = np.concatenate([ref.particles[t]["ParticleIDs"] for t in sorted(ref.particles)]).astype(np.int64)
    pos = np.concatenate([ref.particles[t]["Coordinates"] for t in sorted(ref.particles)]).astype(np.float64)
    order = np.argsort(ids)
    snap = pynbody.load(base)
    assert len(snap) == len(ids)
    mine = np.argsort(np.asarray(snap["iord"]))
    np.testing.assert_array_equal(np.asarray(snap["iord"])[mine], ids[order])
    np.testing.assert_allclose(np.asarray(snap["pos"].in_original_units())[mine], pos[order], rtol=1e-6)
    ds = yt.load(f"{base}.0.hdf5")
    region = ds.all_data()
    got_ids = np.asarray(region["all", "ParticleIDs"]).astype(np.int64)
    assert len(got_ids) == len(ids)
    got_pos = np.asarray(region["all", "Coordinates"].to("code_length"))
    mine = np.argsort(got_ids)
    np.testing.assert_array_equal(got_ids[mine], ids[order])
    np.testing.assert_allclose(got_pos[mine], pos[order], rtol=1e-6)


def test_duplicate_ids_across_the_shares_of_two_ranks(tmp_path):
    from gadgetpy.errors import InputFileError
    from gadgetpy.io.ics import check_snapshot

    ics = write_ics(tmp_path, 3, 1)
    result = run_worker("pio_worker", "ids", ics, timeout=60)
    assert sorted(result.stdout.split("\n"))[1:] == ["rank 0: unique", "rank 1: unique"], result.stdout
    data = sample()
    data.particles[1]["ParticleIDs"][-1] = data.particles[0]["ParticleIDs"][0]  # rank 1's DM, rank 0's gas
    data.particles[5]["ParticleIDs"][0] = data.particles[0]["ParticleIDs"][1]
    formats.write_file(data, ics)
    expected = check_snapshot(formats.read_file(ics), ics)[0][0]  # the one-rank message
    assert "2 duplicate IDs" in expected
    result = run_worker("pio_worker", "ids", ics, timeout=60)
    for rank in range(2):
        assert f"rank {rank} raised InputFileError: {expected}" in result.stdout, result.stdout
    with pytest.raises(InputFileError) as err:
        pio.check_unique_ids(SerialComm(), formats.read_file(ics), ics)
    assert str(err.value) == expected


@pytest.mark.parametrize("concurrent", [1, 0])
def test_max_files_with_concurrent_io(tmp_path, concurrent):
    """MaxFilesWithConcurrentIO 1: the two ranks' files are written one after the other."""
    import json

    ics = write_ics(tmp_path, 3, 1)
    result = run_worker("pio_worker", "write", ics, tmp_path / "snap_004", 2, concurrent, "times", timeout=120)
    assert result.returncode == 0, result.stderr
    spans = sorted(json.loads(result.stdout.strip().splitlines()[-1]), key=lambda s: s[1])
    assert sorted(os.path.basename(s[0]).split(".tmp-")[0] for s in spans) == ["snap_004.0.hdf5", "snap_004.1.hdf5"]
    overlap = spans[0][2] - spans[1][1]
    if concurrent == 1:
        assert overlap < 0, spans
    else:
        assert overlap > 0, spans  # both files at once (each write is held open 0.2 s)


def test_three_ranks_onto_two_files(tmp_path):
    """Ranks 0 and 1 share file 0 (rank 0 gathers), rank 2 writes file 1."""
    ics = write_ics(tmp_path, 3, 1)
    base = str(tmp_path / "snap_005")
    result = run_worker("pio_worker", "write", ics, base, 2, 0, n=3, timeout=120)
    assert result.returncode == 0, result.stderr
    ref = sample()
    back = formats.read_file(base)
    for t, sets in ref.particles.items():
        for name, array in by_id(sets).items():
            assert by_id(back.particles[t])[name].tobytes() == array.tobytes(), (t, name)
    with h5py.File(f"{base}.1.hdf5", "r") as f:
        third = [n - n * 2 // 3 for n in (1001, 1500, 0, 0, 7, 1)]
        np.testing.assert_array_equal(f["Header"].attrs["NumPart_ThisFile"], third)
