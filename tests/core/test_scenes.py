"""The scenes in params/ and their checks: every file a scene, a doc or the code cites is in the
repository; every scene names a check script that exists and answers --help; a check prints the
reference, the error, the tolerance and a verdict, and refuses to call the initial state OK."""
import glob
import os
import re
import subprocess
import sys

import pytest
import yaml

from testutils import ROOT, run_cli

SCENES = sorted(glob.glob(os.path.join(ROOT, "params", "*.yml")))


def _run_script(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=ROOT)
    return subprocess.run([sys.executable, *map(str, args)], capture_output=True, text=True, env=env, cwd=cwd,
                          timeout=600)


def test_every_cited_repository_file_exists():
    """Paths of the repository's own folders (scripts/, params/, docs/, tests/, gadgetpy/) and the
    reference notes (PEERS.md, TEST_PROBLEMS.md, ...) named in scenes, docs, code and tests."""
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True).stdout.split()
    sources = [f for f in tracked if f.endswith((".py", ".md", ".yml")) and not f.startswith("docs/reference/")]
    cited = re.compile(r"(?<![\w./-])((?:scripts|params|docs|tests|gadgetpy)/[\w./-]+\.(?:py|yml|md|json|png|param|sh))")
    missing = []
    for name in sources:
        text = open(os.path.join(ROOT, name)).read()
        for path in cited.findall(text):
            if not os.path.exists(os.path.join(ROOT, path)):
                missing.append(f"{name}: {path}")
        for note in re.findall(r"(?<![\w/])((?:shared/)?(?:reference/)?[A-Z_]+\.md)", text):
            if not note.startswith("README") and not os.path.exists(os.path.join(ROOT, "docs", "reference",
                                                                                  os.path.basename(note))):
                missing.append(f"{name}: {note}")
        if "shared/" in text and re.search(r"(?<![\w.])shared/\w", text):
            missing.append(f"{name}: cites shared/ (outside the repository)")
    assert not missing, "\n".join(missing)


def test_the_readme_scene_table_names_every_scene():
    """README's table of scenes (what each models, its check) is where a user looks first: a file
    in params/ that it does not name is a scene nobody finds."""
    readme = open(os.path.join(ROOT, "README.md")).read()
    start = readme.index("| `params/")
    table = readme[start:readme.index("\n\n", start)]
    missing = [os.path.basename(s) for s in SCENES if f"`{os.path.basename(s)}`" not in table
               and f"`params/{os.path.basename(s)}`" not in table]
    assert not missing, f"README's scene table does not name: {missing}"


@pytest.mark.parametrize("scene", [os.path.basename(s) for s in SCENES])
def test_every_scene_names_a_check_script_that_answers_help(scene):
    text = open(os.path.join(ROOT, "params", scene)).read()
    comments = "\n".join(line for line in text.splitlines() if line.lstrip().startswith("#"))
    scripts = set(re.findall(r"scripts/(\w+\.py)", comments))
    partner = re.search(r"partner of (params/\w+\.yml)", comments)
    if not scripts and partner:  # an inverted-phase partner is checked with its pair
        comments = open(os.path.join(ROOT, partner.group(1))).read()
        scripts = set(re.findall(r"scripts/(\w+\.py)", comments))
    assert scripts, f"{scene} names no check script"
    for script in scripts:
        result = _run_script(os.path.join(ROOT, "scripts", script), "--help")
        assert result.returncode == 0, (script, result.stderr)
        assert "usage:" in result.stdout


def test_cosmo_box_checks_use_the_transfer_function_of_the_ics():
    """The ICs' P(k) has baryon wiggles (--transfer-omega-baryon 0.045) but the snapshots of a
    dark-matter-only box record OmegaBaryon 0: every check line must give the ICs' value."""
    for scene in ("cosmo_dm_box.yml", "cosmo_dm_box_l200.yml"):
        text = open(os.path.join(ROOT, "params", scene)).read()
        generator = yaml.safe_load(text)["InitCondGenerator"]
        omega_b = re.search(r"--transfer-omega-baryon (\S+)", generator).group(1)
        checks = " ".join(line for line in text.splitlines() if line.startswith("#")).replace("\\", " ")
        for command in re.split(r"python scripts/", checks)[1:]:
            command = command.split("(")[0]
            assert f"--transfer-omega-baryon {omega_b}" in command, (scene, command)


def test_plummer_check_refuses_a_run_with_only_the_initial_snapshot(tmp_path):
    params = tmp_path / "plummer.yml"
    text = open(os.path.join(ROOT, "params", "plummer.yml")).read()
    text = text.replace('"plummer --n 20000 --seed 42"', '"plummer --n 300 --seed 1"')
    text = text.replace("OutputDir: output_plummer", f"OutputDir: {tmp_path / 'out'}")
    text = text.replace("InitCondFile: plummer_ics.hdf5", f"InitCondFile: {tmp_path / 'ics.hdf5'}")
    params.write_text(text)
    assert run_cli("run", params, "--steps", 1, "--quiet").returncode == 0
    assert sorted(os.listdir(tmp_path / "out" ))[-1] != "snapshot_001.hdf5"
    result = _run_script(os.path.join(ROOT, "scripts", "plummer_check.py"), params)
    assert result.returncode == 1 and "verdict: FAILED" in result.stdout and "nothing to compare" in result.stdout
    assert "Traceback" not in result.stderr


def test_noh_check_prints_reference_error_tolerance_and_verdict(tmp_path):
    """A 16^3 Noh run to t = 0.3 (the scene's 32^3 to t = 0.6 takes minutes): the check runs on
    it, names each reference and ends with a verdict on its two derived bounds (positivity and
    the infall density's null bound; the post-shock figures are reported, with no bound); the
    initial snapshot is refused."""
    scene = yaml.safe_load(open(os.path.join(ROOT, "params", "noh.yml")))
    scene.update(InitCondFile=str(tmp_path / "ics.hdf5"), OutputDir=str(tmp_path / "out"),
                 InitCondGenerator="noh --n 16", TimeMax=0.3, TimeBetSnapshot=0.3)
    (tmp_path / "noh.yml").write_text(yaml.safe_dump(scene))
    assert run_cli("run", tmp_path / "noh.yml", "--quiet").returncode == 0
    result = _run_script(os.path.join(ROOT, "scripts", "noh_check.py"), tmp_path / "out" / "snapshot_001.hdf5")
    assert result.returncode in (0, 1) and "Traceback" not in result.stderr, result.stderr
    lines = result.stdout.splitlines()
    assert "compared against" in lines[1] and "tolerance" in lines[1]
    assert re.match(r"verdict: (OK|FAILED) \(\d+ of 2 within tolerance\)", lines[-1]), lines[-1]
    for reference in ("(1 + t / r)^2", "64 (post-shock)", "r_s = t / 3 = 0.1"):
        assert reference in result.stdout
    infall = next(line for line in lines if line.strip().startswith("L1 infall density"))
    assert infall.rstrip().endswith("OK")  # below the L1 of the unevolved gas, rho = 1
    assert "no bound" in next(line for line in lines if line.strip().startswith("peak density / 64"))
    initial = _run_script(os.path.join(ROOT, "scripts", "noh_check.py"), tmp_path / "out" / "snapshot_000.hdf5")
    assert initial.returncode == 1 and "verdict: FAILED" in initial.stdout


@pytest.mark.parametrize("script", ["sod_check.py", "sedov_check.py", "gresho_check.py"])
def test_sph_checks_refuse_the_initial_state(tmp_path, script):
    scene = script.split("_")[0]
    made = run_cli("ic", scene, "-o", tmp_path / "ics.hdf5", "--n", 8)
    assert made.returncode == 0, made.stderr
    from gadgetpy.io import formats

    data = formats.read_file(str(tmp_path / "ics.hdf5"))
    data.particles[0]["Density"] = data.particles[0]["InternalEnergy"] * 0 + 1.0
    data.particles[0]["Pressure"] = data.particles[0]["InternalEnergy"] * 0 + 1.0
    formats.write_file(data, str(tmp_path / "snap.hdf5"))
    result = _run_script(os.path.join(ROOT, "scripts", script), tmp_path / "snap.hdf5")
    assert result.returncode == 1 and "verdict: FAILED" in result.stdout and "initial state" in result.stdout
