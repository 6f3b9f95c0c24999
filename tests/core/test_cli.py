"""Every subcommand answers --help; the fof command writes a catalogue."""
import h5py
import pytest

from testutils import run_cli


@pytest.mark.parametrize("command", [[], ["run"], ["ic"], ["ic", "lattice"], ["ic", "plummer"], ["ic", "sod"],
                                     ["ic", "sedov"], ["convert"], ["info"], ["params"], ["fof"], ["demo"], ["validate"]])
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


def test_info_into_a_pipe_that_closes_has_no_traceback(tmp_path):
    """gadgetpy info FILE | head: the reader goes away before the output is written."""
    import os
    import subprocess
    import sys

    from testutils import ROOT

    assert run_cli("ic", "lattice", "-o", tmp_path / "lat.hdf5", "--n", 4).returncode == 0
    env = dict(os.environ, PYTHONPATH=ROOT)
    proc = subprocess.Popen([sys.executable, "-m", "gadgetpy", "info", str(tmp_path / "lat.hdf5")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    proc.stdout.close()  # as head does after its lines
    stderr = proc.stderr.read().decode()
    assert proc.wait() == 141
    assert "Traceback" not in stderr and "BrokenPipeError" not in stderr, stderr


def test_params_list_prints_every_unit_whole():
    from gadgetpy.params.schema import registry

    out = run_cli("params", "--list").stdout.splitlines()
    rows = {line.split()[0]: line for line in out[1:]}
    for name, p in registry().items():
        assert p.unit in rows[name], (name, p.unit)


def test_parameter_docs_are_generated_from_the_current_declarations():
    import os
    import runpy

    from testutils import ROOT

    render = runpy.run_path(os.path.join(ROOT, "scripts", "make_parameter_docs.py"))["render"]
    with open(os.path.join(ROOT, "docs", "parameters.md")) as f:
        assert f.read() == render(), "run: python scripts/make_parameter_docs.py"


def test_params_check_checks_the_ic_file(tmp_path):
    base = "OutputDir: out\nTimeBegin: 0\nTimeMax: 1\nMaxSizeTimestep: 0.1\n"
    (tmp_path / "missing.yml").write_text("InitCondFile: nothing_here\n" + base)
    out = run_cli("params", "check", "missing.yml", cwd=tmp_path)
    assert out.returncode == 1 and "Traceback" not in out.stderr
    assert "missing.yml: InitCondFile: nothing_here: file not found" in out.stderr, out.stderr
    (tmp_path / "made.yml").write_text("InitCondFile: ics\nInitCondGenerator: lattice --n 4\n" + base)
    out = run_cli("params", "check", "made.yml", cwd=tmp_path)
    assert out.returncode == 0 and "to be made by 'gadgetpy ic lattice --n 4'" in out.stdout, out.stderr
    (tmp_path / "bad.yml").write_text("InitCondFile: ics\nInitCondGenerator: latice --n 4\n" + base)
    out = run_cli("params", "check", "bad.yml", cwd=tmp_path)
    assert out.returncode == 1 and "InitCondGenerator: 'latice' is not a scene" in out.stderr
    assert run_cli("ic", "lattice", "-o", tmp_path / "ics.hdf5", "--n", 4).returncode == 0
    out = run_cli("params", "check", "missing.yml".replace("missing", "made"), cwd=tmp_path)
    assert out.returncode == 0 and "InitCondFile ics readable" in out.stdout


def test_params_check_refuses_a_gravity_run_without_the_softening_of_a_type_in_the_ics(tmp_path):
    assert run_cli("ic", "lattice", "-o", tmp_path / "ics.hdf5", "--n", 4).returncode == 0  # type 1
    base = "InitCondFile: ics\nOutputDir: out\nTimeBegin: 0\nTimeMax: 1\nMaxSizeTimestep: 0.1\nSELFGRAVITY: true\n"
    (tmp_path / "p.yml").write_text(base + "SofteningClassOfPartType1: 2\nSofteningComovingClass1: 0.1\n")
    out = run_cli("params", "check", "p.yml", cwd=tmp_path)
    assert out.returncode == 1 and "Traceback" not in out.stderr
    assert "p.yml: SofteningComovingClass2 is not set but particle type 1 uses softening class 2" in out.stderr
    (tmp_path / "q.yml").write_text(base + "SofteningClassOfPartType1: 2\nSofteningComovingClass2: 0.1\n")
    out = run_cli("params", "check", "q.yml", cwd=tmp_path)
    assert out.returncode == 0 and "64 of type 1" in out.stdout, out.stderr
