"""GADGET legacy binary format 1 and 2: reading files written independently, round trips,
yt/pynbody compatibility, and bad input."""
import os
import struct
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from gadgetpy.errors import InputFileError, UserError
from gadgetpy.io import gadget_binary as gb
from gadgetpy.io.snapdata import SnapshotData

sys.path.insert(0, str(Path(__file__).parent))
import binary_writer_independent as ind  # noqa: E402

NPART = [100, 200, 0, 0, 30, 0]  # gas, DM (MassTable), stars (MASS block)
MASS = [0.0, 0.5, 0.0, 0.0, 0.0, 0.0]
DATASET = {"POS": "Coordinates", "VEL": "Velocities", "ID": "ParticleIDs", "MASS": "Masses",
           "U": "InternalEnergy", "RHO": "Density", "HSML": "SmoothingLength",
           "NE": "ElectronAbundance", "NH": "NeutralHydrogenAbundance",
           "SFR": "StarFormationRate"}


def expected(blocks, npart=NPART, mass=MASS):
    """{type: {dataset: array}} the blocks hold, split by type as the layout says."""
    out = {t: {} for t in range(6) if npart[t]}
    for label, values in blocks:
        types = [t for t in range(6) if npart[t] and (label != "MASS" or mass[t] == 0)]
        types = [0] if label not in ("POS", "VEL", "ID", "MASS") else types
        start = 0
        for t in types:
            out[t][DATASET[label]] = values[start:start + npart[t]]
            start += npart[t]
    return out


def assert_same(particles, want):
    assert sorted(particles) == sorted(want)
    for t in want:
        assert sorted(particles[t]) == sorted(want[t]), t
        for name, values in want[t].items():
            got = particles[t][name]
            assert got.dtype == values.dtype.newbyteorder("="), (t, name, got.dtype)
            assert got.dtype.isnative
            np.testing.assert_array_equal(got, values, err_msg=f"type {t} {name}")


def write(path, content):
    Path(path).write_bytes(content)
    return str(path)


# ----------------------------------------------------------------------------- independent files

@pytest.mark.parametrize("fmt", [1, 2])
@pytest.mark.parametrize("bo", ["<", ">"])
@pytest.mark.parametrize("ftype, idtype", [("f4", "u4"), ("f8", "u8"), ("f4", "u8"),
                                           ("f8", "u4")])
def test_read_independent_file(tmp_path, fmt, bo, ftype, idtype):
    blocks = ind.make_particles(NPART, MASS, ftype, idtype)
    head = ind.header(bo, NPART, MASS, double=int(ftype == "f8"), entropy=1)
    path = write(tmp_path / "ics.dat", ind.gadget_file(bo, fmt, head, blocks))
    assert gb.detect_binary(path) == (fmt, bo)
    data = gb.read_binary(path)
    assert_same(data.particles, expected(blocks))
    h = data.header
    assert (h["Time"], h["Redshift"], h["BoxSize"]) == (0.5, 1.0, 10.0)
    assert (h["Omega0"], h["OmegaLambda"], h["HubbleParam"]) == (0.3, 0.7, 0.7)
    assert (h["Flag_Sfr"], h["Flag_Feedback"], h["Flag_Cooling"]) == (1, 0, 1)
    assert h["Flag_Entropy_ICs"] == 1  # U kept as stored; the core converts
    assert h["Flag_DoublePrecision"] == int(ftype == "f8")
    assert h["NumFilesPerSnapshot"] == 1
    np.testing.assert_array_equal(h["MassTable"], MASS)
    assert data.npart().tolist() == NPART


def test_double_without_flag_is_detected_from_sizes(tmp_path):
    blocks = ind.make_particles(NPART, MASS, "f8", "u4")
    path = write(tmp_path / "ics", ind.gadget_file("<", 1, ind.header("<", NPART, MASS), blocks))
    assert_same(gb.read_binary(path).particles, expected(blocks))


@pytest.mark.parametrize("fmt", [1, 2])
def test_read_independent_multifile(tmp_path, fmt):
    """Two files, each type split between them; read by base name or by base.0."""
    blocks = ind.make_particles(NPART, MASS)
    split = [[60, 120, 0, 0, 0, 0], [40, 80, 0, 0, 30, 0]]  # file 0 has no stars
    starts = np.zeros(6, int)
    for i, npart in enumerate(split):
        part = []
        for label, values in blocks:
            types = [0] if label not in ("POS", "VEL", "ID", "MASS") else range(6)
            types = [t for t in types if label != "MASS" or MASS[t] == 0]
            offsets = np.cumsum([0] + [NPART[t] for t in types])
            pieces = [values[o + starts[t]:o + starts[t] + npart[t]]
                      for o, t in zip(offsets, types)]
            part.append((label, np.concatenate(pieces)))
        part = [(label, v) for label, v in part if len(v)]
        head = ind.header("<", npart, MASS, npart_total=NPART, num_files=2)
        write(tmp_path / f"snap.{i}", ind.gadget_file("<", fmt, head, part))
        starts += npart
    for name in ("snap", "snap.0", "snap.1"):
        assert gb.binary_file_names(tmp_path / name) == [str(tmp_path / "snap.0"),
                                                         str(tmp_path / "snap.1")]
        data = gb.read_binary(tmp_path / name)
        assert_same(data.particles, expected(blocks))
        assert data.header["NumFilesPerSnapshot"] == 2


def test_format1_cooling_blocks_and_dm_only_ics(tmp_path):
    cooling = ind.make_particles(NPART, MASS, gas_extra=("RHO", "NE", "NH", "HSML"))
    path = write(tmp_path / "cool", ind.gadget_file("<", 1, ind.header("<", NPART, MASS), cooling))
    assert_same(gb.read_binary(path).particles, expected(cooling))
    # DM-only ICs: no MASS block (MassTable), no U
    npart, mass = [0, 7, 0, 0, 0, 0], [0, 1.0, 0, 0, 0, 0]
    blocks = ind.make_particles(npart, mass, gas_extra=())
    path = write(tmp_path / "dm", ind.gadget_file("<", 1, ind.header("<", npart, mass), blocks))
    data = gb.read_binary(path)
    assert list(data.particles) == [1] and sorted(data.particles[1]) == [
        "Coordinates", "ParticleIDs", "Velocities"]
    # several DM types, all in the MASS block
    dm = [0, 3, 4, 5, 0, 0]
    blocks = ind.make_particles(dm, [0] * 6, gas_extra=())
    path = write(tmp_path / "dm2", ind.gadget_file("<", 2, ind.header("<", dm, [0] * 6), blocks))
    assert_same(gb.read_binary(path).particles, expected(blocks, dm, [0] * 6))


def test_format1_unrecognised_trailing_blocks_warn(tmp_path):
    blocks = ind.make_particles(NPART, MASS) + [("POT", np.ones(sum(NPART), "f4"))]
    path = write(tmp_path / "snap", ind.gadget_file("<", 1, ind.header("<", NPART, MASS), blocks))
    with pytest.warns(UserWarning, match="1 format-1 block"):
        data = gb.read_binary(path)
    assert_same(data.particles, expected(blocks[:-1]))


def test_format2_lookup_by_label_skips_unknown(tmp_path):
    blocks = ind.make_particles(NPART, MASS)
    shuffled = [blocks[0], ("XYZW", np.arange(7, dtype="f4"))] + blocks[:0:-1]
    shuffled.append(("POT", np.arange(sum(NPART), dtype="f4")))
    path = write(tmp_path / "snap", ind.gadget_file(">", 2, ind.header(">", NPART, MASS), shuffled))
    data = gb.read_binary(path)
    want = expected(blocks)
    start = 0
    for t in (0, 1, 4):
        want[t]["Potential"] = np.arange(sum(NPART), dtype="f4")[start:start + NPART[t]]
        start += NPART[t]
    assert_same(data.particles, want)


# ----------------------------------------------------------------------------- round trips

def snapshot(ftype="f4", idtype="u4", extra=True):
    """A SnapshotData with gas (all format-2 gas blocks), DM (MassTable) and stars."""
    rng = np.random.default_rng(7)
    particles, first_id = {}, 1
    for t in (0, 1, 4):
        n = NPART[t]
        d = {"Coordinates": rng.uniform(0, 10, (n, 3)).astype(ftype),
             "Velocities": rng.normal(0, 1, (n, 3)).astype(ftype),
             "ParticleIDs": np.arange(first_id, first_id + n, dtype=idtype)}
        first_id += n
        if MASS[t] == 0:
            d["Masses"] = rng.uniform(1, 2, n).astype(ftype)
        if extra:
            d["Potential"] = rng.normal(size=n).astype(ftype)
            d["Acceleration"] = rng.normal(size=(n, 3)).astype(ftype)
        particles[t] = d
    gas = ["InternalEnergy", "Density", "SmoothingLength", "ElectronAbundance",
           "NeutralHydrogenAbundance"]
    gas += ["StarFormationRate", "RateOfChangeOfEntropy", "TimeStep"] if extra else []
    particles[0].update({name: rng.uniform(size=NPART[0]).astype(ftype) for name in gas})
    if extra:
        particles[4]["StellarFormationTime"] = rng.uniform(size=NPART[4]).astype(ftype)
        particles[4]["TimeStep"] = rng.uniform(size=NPART[4]).astype(ftype)
        particles[1]["TimeStep"] = rng.uniform(size=NPART[1]).astype(ftype)
        for t in (0, 4):
            particles[t]["Metallicity"] = rng.uniform(size=(NPART[t], 2)).astype(ftype)
    header = {"Time": 0.25, "Redshift": 3.0, "BoxSize": 10.0, "Omega0": 0.3,
              "OmegaLambda": 0.7, "HubbleParam": 0.68, "MassTable": MASS, "Flag_Sfr": 1,
              "Flag_Cooling": 1, "Flag_Entropy_ICs": 1}
    return SnapshotData(header=header, particles=particles)


@pytest.mark.parametrize("fmt", [1, 2])
@pytest.mark.parametrize("nfiles", [1, 3])
@pytest.mark.parametrize("ftype, idtype", [("f4", "u4"), ("f8", "u8")])
def test_round_trip(tmp_path, fmt, nfiles, ftype, idtype):
    data = snapshot(ftype, idtype, extra=(fmt == 2))
    names = gb.write_binary(data, tmp_path / "snap", fmt=fmt, nfiles=nfiles)
    assert sorted(os.listdir(tmp_path)) == sorted(os.path.basename(n) for n in names)
    assert gb.detect_binary(names[0]) == (fmt, "<")
    back = gb.read_binary(tmp_path / "snap")
    assert_same(back.particles, data.particles)
    for key in ("Time", "Redshift", "BoxSize", "Omega0", "OmegaLambda", "HubbleParam",
                "Flag_Sfr", "Flag_Cooling", "Flag_Entropy_ICs"):
        assert back.header[key] == data.header[key], key
    assert back.header["NumFilesPerSnapshot"] == nfiles
    assert back.header["Flag_DoublePrecision"] == int(ftype == "f8")


def test_one_to_three_files_and_back(tmp_path):
    data = snapshot()
    gb.write_binary(data, tmp_path / "one", fmt=2)
    three = gb.read_binary(tmp_path / "one")
    gb.write_binary(three, tmp_path / "three", fmt=2, nfiles=3)
    counts = [struct.unpack("<6i", (tmp_path / f"three.{i}").read_bytes()[20:44])
              for i in range(3)]
    assert [c[0] for c in counts] == [34, 33, 33] and [c[4] for c in counts] == [10, 10, 10]
    gb.write_binary(gb.read_binary(tmp_path / "three.1"), tmp_path / "again", fmt=2)
    assert (tmp_path / "again").read_bytes() == (tmp_path / "one").read_bytes()


def test_write_precision_and_id_choices(tmp_path):
    data = snapshot("f8", "u8", extra=False)
    gb.write_binary(data, tmp_path / "f4", double=False, longids=False)
    back = gb.read_binary(tmp_path / "f4")
    assert back.particles[0]["Coordinates"].dtype == np.float32
    assert back.particles[0]["ParticleIDs"].dtype == np.uint32
    np.testing.assert_array_equal(back.particles[0]["Coordinates"],
                                  data.particles[0]["Coordinates"].astype("f4"))
    data.particles[1]["ParticleIDs"] = data.particles[1]["ParticleIDs"] + 2**32
    with pytest.raises(UserError, match="longids"):
        gb.write_binary(data, tmp_path / "bad", longids=False)
    data.particles[0]["ParticleIDs"] = data.particles[0]["ParticleIDs"].astype("u4")
    gb.write_binary(data, tmp_path / "auto", double=None)  # IDs >= 2**32 -> 64-bit
    assert gb.read_binary(tmp_path / "auto").particles[1]["ParticleIDs"].dtype == np.uint64


def test_format1_write_drops_what_it_cannot_label(tmp_path):
    data = snapshot()
    with pytest.warns(UserWarning, match="Potential"):
        gb.write_binary(data, tmp_path / "snap", fmt=1)
    back = gb.read_binary(tmp_path / "snap")
    assert sorted(back.particles[0]) == sorted(
        ["Coordinates", "Velocities", "ParticleIDs", "Masses", "InternalEnergy", "Density",
         "ElectronAbundance", "NeutralHydrogenAbundance", "SmoothingLength",
         "StarFormationRate"])


def test_missing_masses_is_an_error(tmp_path):
    data = snapshot(extra=False)
    del data.particles[4]["Masses"]
    with pytest.raises(UserError, match=r"snap: particle type\(s\) \[4\] have no Masses"):
        gb.write_binary(data, tmp_path / "snap")
    assert os.listdir(tmp_path) == []


def test_crash_leaves_no_file_under_a_real_name(tmp_path, monkeypatch):
    pack = gb._pack_header
    calls = []

    def failing(*args):
        calls.append(1)
        if len(calls) == 3:
            raise RuntimeError("disk full")
        return pack(*args)

    monkeypatch.setattr(gb, "_pack_header", failing)
    with pytest.raises(RuntimeError):
        gb.write_binary(snapshot(), tmp_path / "snap", fmt=2, nfiles=3)
    assert os.listdir(tmp_path) == []


# ----------------------------------------------------------------------------- yt and pynbody

def gas_dm_snapshot(tmp_path, fmt, idtype="u4", ftype="f4"):
    """Gas (with RHO and HSML, which yt needs) and DM, written by write_binary.

    pynbody guesses which types a block holds from its length, trying float32 first: with 200
    DM particles, a float64 MASS block of 100 gas particles would pass for float32 DM masses."""
    npart = [100, 250, 0, 0, 0, 0]
    blocks = ind.make_particles(npart, MASS, ftype, idtype)
    head = ind.header("<", npart, MASS, omega_lambda=0.0)
    data = gb.read_binary(write(tmp_path / "src", ind.gadget_file("<", 1, head, blocks)))
    path = str(tmp_path / f"snap_fmt{fmt}")
    gb.write_binary(data, path, fmt=fmt)
    return data, path


# yt 4.4.3 cannot read float64 binary files: its block offsets assume 4-byte floats
# (GadgetBinaryFile._calculate_field_offsets), so only float32 is tested.
@pytest.mark.parametrize("fmt, idtype", [(1, "u4"), (2, "u4"), (1, "u8"), (2, "u8")])
def test_yt_opens_written_file(tmp_path, fmt, idtype):
    yt = pytest.importorskip("yt")
    data, path = gas_dm_snapshot(tmp_path, fmt, idtype)
    ds = yt.load(path, long_ids=(idtype == "u8"))
    assert ds.particle_type_counts["Gas"] == 100 and ds.particle_type_counts["Halo"] == 250
    ad = ds.all_data()
    np.testing.assert_array_equal(ad["Gas", "Coordinates"].d, data.particles[0]["Coordinates"])
    np.testing.assert_array_equal(ad["Halo", "Coordinates"].d, data.particles[1]["Coordinates"])
    np.testing.assert_array_equal(ad["Gas", "Mass"].d, data.particles[0]["Masses"])
    np.testing.assert_array_equal(ad["Halo", "Mass"].d, 0.5)
    np.testing.assert_array_equal(ad["Gas", "SmoothingLength"].d,
                                  data.particles[0]["SmoothingLength"])
    np.testing.assert_array_equal(ad["Halo", "ParticleIDs"].d, data.particles[1]["ParticleIDs"])


@pytest.mark.parametrize("fmt", [1, 2])
@pytest.mark.parametrize("ftype, idtype", [("f4", "u4"), ("f8", "u8")])
def test_pynbody_opens_written_file(tmp_path, fmt, ftype, idtype):
    pynbody = pytest.importorskip("pynbody")
    data, path = gas_dm_snapshot(tmp_path, fmt, idtype, ftype)
    snap = pynbody.load(path)
    assert (len(snap.gas), len(snap.dm)) == (100, 250)
    np.testing.assert_array_equal(np.asarray(snap.gas["pos"]), data.particles[0]["Coordinates"])
    np.testing.assert_array_equal(np.asarray(snap.dm["pos"]), data.particles[1]["Coordinates"])
    np.testing.assert_array_equal(np.asarray(snap.gas["mass"]), data.particles[0]["Masses"])
    np.testing.assert_array_equal(np.asarray(snap.dm["mass"]), 0.5)
    np.testing.assert_array_equal(np.asarray(snap.dm["iord"]), data.particles[1]["ParticleIDs"])


# ----------------------------------------------------------------------------- bad input

def good_file(fmt=1):
    return ind.gadget_file("<", fmt, ind.header("<", NPART, MASS), ind.make_particles(NPART, MASS))


@pytest.mark.parametrize("fmt", [1, 2])
def test_truncated_in_pos(tmp_path, fmt):
    content = good_file(fmt)
    cut = 264 + 16 * (fmt - 1) + 4 + 12 * sum(NPART) // 2
    path = write(tmp_path / "ics.dat", content[:cut])
    with pytest.raises(InputFileError, match=r"ics\.dat: truncated in block POS"):
        gb.read_binary(path)


@pytest.mark.parametrize("fmt", [1, 2])
def test_record_markers_disagree(tmp_path, fmt):
    blocks = ind.make_particles(NPART, MASS)
    n = 12 * sum(NPART)
    content = (ind.record("<", fmt, "HEAD", ind.header("<", NPART, MASS))
               + ind.record("<", fmt, "POS", blocks[0][1].tobytes())
               + ind.record("<", fmt, "VEL", blocks[1][1].tobytes(), trail=n - 4)
               + b"".join(ind.record("<", fmt, label, v.tobytes()) for label, v in blocks[2:]))
    path = write(tmp_path / "ics.dat", content)
    with pytest.raises(InputFileError,
                       match=rf"ics\.dat: record markers of block VEL disagree \({n} vs {n - 4}\)"):
        gb.read_binary(path)


@pytest.mark.parametrize("fmt", [1, 2])
def test_header_counts_disagree_with_block_size(tmp_path, fmt):
    blocks = ind.make_particles(NPART, MASS)
    wrong = [101, 200, 0, 0, 30, 0]
    path = write(tmp_path / "ics.dat", ind.gadget_file("<", fmt, ind.header("<", wrong, MASS),
                                                       blocks))
    with pytest.raises(InputFileError, match=r"ics\.dat: block POS has 3960 bytes"):
        gb.read_binary(path)
    # POS fits, but with MassTable all 0 the MASS block should hold all 330 particles
    mass_wrong = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    path = write(tmp_path / "ics2.dat",
                 ind.gadget_file("<", fmt, ind.header("<", NPART, mass_wrong), blocks))
    with pytest.raises(InputFileError, match=r"ics2\.dat: block MASS has 520 bytes"):
        gb.read_binary(path)


def test_totals_disagree(tmp_path):
    blocks = ind.make_particles(NPART, MASS)
    head = ind.header("<", NPART, MASS, npart_total=[100, 201, 0, 0, 30, 0])
    path = write(tmp_path / "ics.dat", ind.gadget_file("<", 1, head, blocks))
    with pytest.raises(InputFileError, match=r"ics\.dat: header npartTotal"):
        gb.read_binary(path)


def test_not_a_gadget_file(tmp_path):
    h5py = pytest.importorskip("h5py")
    with h5py.File(tmp_path / "snap.hdf5", "w") as f:
        f.create_group("Header")
    text = write(tmp_path / "params.txt", b"BoxSize 10.0\nTimeMax 1.0\n" * 20)
    fake = write(tmp_path / "fake", struct.pack("<i", 256) + bytes(300))  # bad closing marker
    for path in (str(tmp_path / "snap.hdf5"), text, fake):
        assert gb.detect_binary(path) is None
        assert gb.binary_file_names(path) == []  # the dispatcher may try other formats
        with pytest.raises(InputFileError, match=rf"{os.path.basename(path)}: "):
            gb.read_binary(path)
    with pytest.raises(InputFileError, match=r"params\.txt: not a GADGET binary file"):
        gb.read_binary(text)
    with pytest.raises(InputFileError, match=r"fake: record markers of block HEAD disagree"):
        gb.read_binary(fake)
    for path in (tmp_path / "nothing", tmp_path):
        assert gb.detect_binary(path) is None and gb.binary_file_names(path) == []
        with pytest.raises(InputFileError, match="no such file"):
            gb.read_binary(path)


def test_multifile_set_with_missing_file(tmp_path):
    data = snapshot(extra=False)
    gb.write_binary(data, tmp_path / "snap", fmt=2, nfiles=3)
    os.remove(tmp_path / "snap.2")
    for name in ("snap", "snap.0"):
        with pytest.raises(InputFileError, match=r"snap\.2: missing"):
            gb.read_binary(tmp_path / name)
    with pytest.raises(InputFileError, match=r"nope: no such file"):
        gb.read_binary(tmp_path / "nope")
