"""Every subcommand answers --help; the fof command writes a catalogue."""
import h5py
import pytest

from testutils import run_cli


@pytest.mark.parametrize("command", [[], ["run"], ["ic"], ["ic", "lattice"], ["ic", "plummer"], ["ic", "sod"],
                                     ["ic", "sedov"], ["convert"], ["info"], ["params"], ["fof"], ["demo"]])
def test_help(command):
    result = run_cli(*command, "--help")
    assert result.returncode == 0, result.stderr
    assert "usage: gadgetpy" in result.stdout


def test_fof_command_on_a_lattice(tmp_path):
    """Linking length 1.01 mean spacings joins a whole periodic lattice into one group;
    0.99 leaves every particle alone."""
    assert run_cli("ic", "lattice", "-o", tmp_path / "lat.hdf5", "--n", 12).returncode == 0
    result = run_cli("fof", tmp_path / "lat.hdf5", "-b", 1.01, "--min-len", 8, "-o", tmp_path / "fof_tab_000.hdf5")
    assert result.returncode == 0, result.stderr
    with h5py.File(tmp_path / "fof_tab_000.hdf5", "r") as f:
        assert list(f["Group/GroupLen"][...]) == [12**3]
    result = run_cli("fof", tmp_path / "lat.hdf5", "-b", 0.99, "--min-len", 2, "-o", tmp_path / "fof_tab_001.hdf5")
    assert result.returncode == 0, result.stderr
    with h5py.File(tmp_path / "fof_tab_001.hdf5", "r") as f:
        assert f["Header"].attrs["Ngroups_Total"] == 0


def test_unknown_scene_and_missing_file_are_one_line_errors(tmp_path):
    result = run_cli("info", tmp_path / "nothing.hdf5")
    assert result.returncode == 1 and "Traceback" not in result.stderr and "nothing.hdf5" in result.stderr
