"""Every bad input of issue 2: one line naming the file and the key or dataset, a non-zero exit,
no traceback, and no output file left behind under a real name."""
import glob
import os
import struct

import h5py
import numpy as np
import pytest

from testutils import run_cli, write_hdf5_ics_independently, write_params

BASE = dict(HydrodynamicsOn=0, SnapshotFileBase="snap", TimeBegin=0.0, TimeMax=1.0, TimeBetSnapshot=0.5, MaxSizeTimestep=0.25,
            BoxSize=1.0, PERIODIC=True, UnitLength_in_cm=1.0, UnitMass_in_g=1.0, UnitVelocity_in_cm_per_s=1.0)


def good_particles(n=50, seed=0):
    rng = np.random.default_rng(seed)
    return {"Coordinates": rng.uniform(0.1, 0.9, (n, 3)), "Velocities": rng.normal(0, 1, (n, 3)),
            "ParticleIDs": np.arange(1, n + 1, dtype=np.uint64), "Masses": np.full(n, 1.0 / n),
            "InternalEnergy": np.ones(n)}


def run_expect_error(tmp_path, ics, words, **extra):
    out_dir = tmp_path / "out"
    values = dict(BASE, InitCondFile=str(ics), OutputDir=str(out_dir))
    values.update(extra)
    params = write_params(tmp_path / "p.yml", **values)
    result = run_cli("run", params, "--quiet")
    assert result.returncode != 0
    lines = [line for line in result.stderr.splitlines() if line.startswith("gadgetpy: error:")]
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for word in words:
        assert word in lines[0], lines[0]
    assert not glob.glob(str(out_dir / "snap_*")), "a snapshot was written"
    return lines[0]


def write_gas_ics(path, **changes):
    sets = good_particles()
    sets.update(changes)
    write_hdf5_ics_independently(path, {0: sets}, box=1.0)


def test_misspelled_key(tmp_path):
    write_gas_ics(tmp_path / "ics.hdf5")
    run_expect_error(tmp_path, tmp_path / "ics.hdf5", ["p.yml", "TimeBetSnapshots", "did you mean TimeBetSnapshot"],
                     TimeBetSnapshots=0.1)


def test_missing_ic_file(tmp_path):
    run_expect_error(tmp_path, tmp_path / "nothere", ["nothere", "not found"])


def test_unreadable_ic_file(tmp_path):
    path = tmp_path / "ics.hdf5"
    write_gas_ics(path)
    os.chmod(path, 0)
    if os.access(path, os.R_OK):  # root reads anything: use a directory in its place instead
        os.chmod(path, 0o644)
        os.remove(path)
        os.mkdir(path)
    run_expect_error(tmp_path, path, ["ics.hdf5"])


def test_truncated_hdf5_ic(tmp_path):
    path = tmp_path / "ics.hdf5"
    write_gas_ics(path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    run_expect_error(tmp_path, path, ["ics.hdf5", "truncated"])


def _binary_record(payload):
    return struct.pack("<i", len(payload)) + payload + struct.pack("<i", len(payload))


def _binary_ic(n=8, bad_marker=False, truncate=False):
    header = struct.pack("<6i", 0, n, 0, 0, 0, 0) + struct.pack("<6d", 0, 1.0, 0, 0, 0, 0) + \
        struct.pack("<dd", 0.0, 0.0) + struct.pack("<ii", 0, 0) + struct.pack("<6i", 0, n, 0, 0, 0, 0) + \
        struct.pack("<ii", 0, 1) + struct.pack("<4d", 1.0, 0, 0, 1.0)
    header += b"\0" * (256 - len(header))
    rng = np.random.default_rng(1)
    pos = rng.uniform(0, 1, (n, 3)).astype("<f4").tobytes()
    vel = np.zeros((n, 3), "<f4").tobytes()
    ids = np.arange(1, n + 1, dtype="<u4").tobytes()
    blob = _binary_record(header) + _binary_record(pos)
    if bad_marker:
        blob += struct.pack("<i", len(vel)) + vel + struct.pack("<i", len(vel) - 4)
    else:
        blob += _binary_record(vel)
    blob += _binary_record(ids)
    if truncate:
        blob = blob[: 256 + 8 + 4 + len(pos) // 2]
    return blob


def test_truncated_binary_ic(tmp_path):
    path = tmp_path / "ics.dat"
    path.write_bytes(_binary_ic(truncate=True))
    run_expect_error(tmp_path, path, ["ics.dat", "POS"], ICFormat=1)


def test_binary_record_markers_disagree(tmp_path):
    path = tmp_path / "ics.dat"
    path.write_bytes(_binary_ic(bad_marker=True))
    run_expect_error(tmp_path, path, ["ics.dat", "VEL", "marker"], ICFormat=1)


def test_header_counts_disagree_with_datasets(tmp_path):
    path = tmp_path / "ics.hdf5"
    write_gas_ics(path)
    with h5py.File(path, "r+") as f:
        f["Header"].attrs["NumPart_ThisFile"] = np.array([60, 0, 0, 0, 0, 0], dtype=np.uint64)
    run_expect_error(tmp_path, path, ["ics.hdf5", "PartType0/", "NumPart_ThisFile"])


@pytest.mark.parametrize("dataset, ncomp", [("Coordinates", 3), ("Velocities", 3), ("InternalEnergy", 1)])
@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_non_finite_values(tmp_path, dataset, ncomp, value):
    sets = good_particles()
    sets[dataset] = sets[dataset].copy()
    sets[dataset][7] = value
    write_hdf5_ics_independently(tmp_path / "ics.hdf5", {0: sets}, box=1.0)
    run_expect_error(tmp_path, tmp_path / "ics.hdf5", ["ics.hdf5", f"PartType0/{dataset}", "non-finite",
                                                       "particle ID 8"])


@pytest.mark.parametrize("dataset", ["Masses", "InternalEnergy"])
def test_negative_mass_or_energy(tmp_path, dataset):
    sets = good_particles()
    sets[dataset] = sets[dataset].copy()
    sets[dataset][3] = -1.0
    write_hdf5_ics_independently(tmp_path / "ics.hdf5", {0: sets}, box=1.0)
    run_expect_error(tmp_path, tmp_path / "ics.hdf5", ["ics.hdf5", f"PartType0/{dataset}", "negative",
                                                       "particle ID 4"])


def test_duplicate_ids(tmp_path):
    gas = good_particles(20)
    dm = good_particles(20, seed=1)
    dm.pop("InternalEnergy")
    dm["ParticleIDs"] = dm["ParticleIDs"] + 15  # 16..20 collide with the gas IDs
    write_hdf5_ics_independently(tmp_path / "ics.hdf5", {0: gas, 1: dm}, box=1.0)
    run_expect_error(tmp_path, tmp_path / "ics.hdf5", ["ics.hdf5", "ParticleIDs", "duplicate", "16"])


def test_positions_far_outside_periodic_box_are_refused(tmp_path):
    sets = good_particles()
    sets["Coordinates"] = sets["Coordinates"].copy()
    sets["Coordinates"][5] = [0.5, 3.5, 0.5]
    write_hdf5_ics_independently(tmp_path / "ics.hdf5", {0: sets}, box=1.0)
    run_expect_error(tmp_path, tmp_path / "ics.hdf5", ["ics.hdf5", "PartType0/Coordinates", "particle ID 6",
                                                       "outside"])


def test_positions_just_outside_periodic_box_are_wrapped_with_warning(tmp_path):
    sets = good_particles()
    sets["Coordinates"] = sets["Coordinates"].copy()
    sets["Coordinates"][5] = [1.0, -1e-9, 0.5]
    write_hdf5_ics_independently(tmp_path / "ics.hdf5", {0: sets}, box=1.0)
    params = write_params(tmp_path / "p.yml", InitCondFile=str(tmp_path / "ics.hdf5"),
                          OutputDir=str(tmp_path / "out"), OUTPUT_IN_DOUBLEPRECISION=True, **BASE)
    result = run_cli("run", params, "--quiet")
    assert result.returncode == 0, result.stderr
    assert "gadgetpy: warning:" in result.stderr and "wrapped" in result.stderr
    with h5py.File(tmp_path / "out" / "snap_000.hdf5", "r") as f:
        pos = f["PartType0/Coordinates"][...]
        assert pos.min() >= 0 and pos.max() < 1
        np.testing.assert_allclose(pos[5], [0.0, 1.0 - 1e-9, 0.5], atol=1e-15)


def test_output_dir_that_cannot_be_written(tmp_path):
    write_gas_ics(tmp_path / "ics.hdf5")
    blocker = tmp_path / "afile"
    blocker.write_text("not a directory")
    run_expect_error(tmp_path, tmp_path / "ics.hdf5", ["p.yml", "OutputDir", "cannot be written"],
                     OutputDir=str(blocker / "out"))


def test_time_max_before_time_begin(tmp_path):
    write_gas_ics(tmp_path / "ics.hdf5")
    run_expect_error(tmp_path, tmp_path / "ics.hdf5", ["p.yml", "TimeMax", "TimeBegin"], TimeBegin=2.0,
                     TimeMax=1.0)


def test_gas_without_energy_and_no_init_gas_temp(tmp_path):
    sets = good_particles()
    sets.pop("InternalEnergy")
    write_hdf5_ics_independently(tmp_path / "ics.hdf5", {0: sets}, box=1.0)
    run_expect_error(tmp_path, tmp_path / "ics.hdf5", ["ics.hdf5", "PartType0/InternalEnergy", "InitGasTemp"])


def test_info_check_lists_every_problem(tmp_path):
    sets = good_particles()
    sets["Masses"] = sets["Masses"].copy()
    sets["Masses"][0] = -1
    sets["Velocities"] = sets["Velocities"].copy()
    sets["Velocities"][1] = np.nan
    write_hdf5_ics_independently(tmp_path / "ics.hdf5", {0: sets}, box=1.0)
    result = run_cli("info", tmp_path / "ics.hdf5", "--check")
    assert result.returncode == 1
    assert "PartType0/Masses" in result.stdout and "PartType0/Velocities" in result.stdout
    assert "refuse" in result.stdout
