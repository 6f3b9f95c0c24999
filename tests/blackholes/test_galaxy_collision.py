"""The galaxy-collision scene (params/galaxy-collision.yml) runs with every sub-grid module on."""
import os
import subprocess
import sys

import pytest
import yaml

import bhbox


@pytest.mark.slow
def test_galaxy_collision_scene_runs_a_few_steps(tmp_path):
    """The scene at a tenth of its particles for 5 steps: cooling, multiphase star formation, winds and
    both black holes (accreting) in one run; the details log holds both black holes, on
    the same steps, and the check refuses a run that has not reached the coalescence."""
    scene = yaml.safe_load(open(os.path.join(bhbox.ROOT, "params", "galaxy-collision.yml")))
    scene.update(InitCondFile=str(tmp_path / "ics.hdf5"), OutputDir=str(tmp_path / "out"),
                 InitCondGenerator="galaxy-collision --n-halo 600 --n-disc 300 --n-gas 300 --n-bulge 60 --seed 1")
    (tmp_path / "p.yml").write_text(yaml.safe_dump(scene))
    bhbox.run(["run", str(tmp_path / "p.yml"), "--quiet", "--steps", "5"])
    d = bhbox.details(tmp_path / "out")
    assert sorted(set(d["ID"].tolist())) == [2521, 2522]  # the two seeds (the last two IDs)
    assert (d["ID"] == 2521).sum() == (d["ID"] == 2522).sum() >= 3
    assert (d["Mdot"] > 0).all() and (d["ngb"] > 0).all()
    check = subprocess.run([sys.executable, os.path.join(bhbox.ROOT, "scripts", "galaxy_collision_check.py"),
                            str(tmp_path / "out")], capture_output=True, text=True,
                           env=dict(os.environ, PYTHONPATH=bhbox.ROOT))
    assert check.returncode == 1 and "coalescence is not reached" in check.stdout, check.stdout + check.stderr
