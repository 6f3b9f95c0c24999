"""gadgetpy compile: it fills numba's cache so that the run that follows compiles nothing.

Every test runs in subprocesses with its own, empty NUMBA_CACHE_DIR (a first run on a new
machine). Whether a process compiled is read from numba itself: gadgetpy.compile.CompileClock
counts numba's "numba:compile" events, which numba fires only on a cache miss; `gadgetpy
compile` prints their count and a run writes it into info.txt ("numba: N kernels compiled ...",
no such line when it compiled nothing)."""
import os
import re

import numpy as np
import pytest

from testutils import run_cli, write_hdf5_ics_independently, write_params


def _env(cache):
    return {"NUMBA_CACHE_DIR": str(cache), "NUMBA_NUM_THREADS": "1"}


def _run(args, cache, cwd):
    old = {k: os.environ.get(k) for k in ("NUMBA_CACHE_DIR", "NUMBA_NUM_THREADS")}
    os.environ.update(_env(cache))
    try:
        return run_cli(*args, cwd=cwd, timeout=1800)
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _compiled_count(stdout):
    m = re.search(r"gadgetpy: compile: (\d+) kernels compiled", stdout)
    assert m, stdout
    return int(m.group(1))


def _ballistic_scene(tmp_path, n=3000):
    """Dark matter in a periodic box, no physics module: the core's kernels only (domain keys),
    the cheapest scene that compiles something. n > MINIATURE_PARTICLES, so the miniature is a
    subsample, not the ICs themselves."""
    rng = np.random.default_rng(5)
    write_hdf5_ics_independently(tmp_path / "ics.hdf5", {1: {"Coordinates": rng.uniform(0, 1, (n, 3)),
                                                             "Velocities": rng.normal(0, 0.3, (n, 3)),
                                                             "ParticleIDs": np.arange(1, n + 1, dtype=np.uint64)}},
                                 mass_table=[0, 1.0 / n, 0, 0, 0, 0], box=1.0)
    return write_params(tmp_path / "p.yml", InitCondFile="ics.hdf5", OutputDir="out", TimeBegin=0.0, TimeMax=0.05,
                        TimeBetSnapshot=0.025, MaxSizeTimestep=0.01, BoxSize=1.0, PERIODIC=True,
                        UnitLength_in_cm=1.0, UnitMass_in_g=1.0, UnitVelocity_in_cm_per_s=1.0)


def _check_compile_then_run(tmp_path, params):
    cache = tmp_path / "numba_cache"
    comp = _run(["compile", params], cache, tmp_path)
    assert comp.returncode == 0, comp.stderr
    assert _compiled_count(comp.stdout) > 0  # the cache was empty: the miniature compiled the kernels
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".gadgetpy-compile-")]  # its folder is gone
    run = _run(["run", params, "--quiet"], cache, tmp_path)
    assert run.returncode == 0, run.stderr
    info = open(tmp_path / "out" / "info.txt").read()
    assert "numba:" not in info, info  # the run compiled nothing
    again = _run(["compile", params], cache, tmp_path)
    assert again.returncode == 0 and _compiled_count(again.stdout) == 0, again.stdout + again.stderr
    assert "nothing to compile" in again.stderr


def test_compile_fills_the_cache_so_that_the_run_compiles_nothing(tmp_path):
    _check_compile_then_run(tmp_path, _ballistic_scene(tmp_path))


def test_a_run_on_an_empty_cache_reports_its_compile_time(tmp_path):
    """The control of the test above: the same run without `gadgetpy compile` does compile, and
    says so in info.txt and on stderr."""
    params = _ballistic_scene(tmp_path)
    run = _run(["run", params], tmp_path / "numba_cache", tmp_path)
    assert run.returncode == 0, run.stderr
    m = re.search(r"numba: (\d+) kernels compiled in ([0-9.]+) s", open(tmp_path / "out" / "info.txt").read())
    assert m and int(m.group(1)) > 0
    assert re.search(r"gadgetpy: compiled \d+ numba kernels in \d+ s \(cached for the next runs\)", run.stderr)


def test_subsample_keeps_each_types_mass_and_spreads_over_the_list(tmp_path):
    """The miniature's ICs: at most MINIATURE_PARTICLES of a type, taken in evenly spread pieces of
    its list, masses scaled by N / n so that the type's total mass is the file's; a type with
    fewer particles is kept whole."""
    from gadgetpy.compile import MINIATURE_PARTICLES, MINIATURE_PIECES, _subsample

    n1, n0 = 10000, 100
    rng = np.random.default_rng(2)
    parts = {0: {"Coordinates": rng.uniform(0, 1, (n0, 3)), "Velocities": np.zeros((n0, 3)),
                 "ParticleIDs": np.arange(1, n0 + 1, dtype=np.uint64), "Masses": rng.uniform(1, 2, n0)},
             1: {"Coordinates": rng.uniform(0, 1, (n1, 3)), "Velocities": np.zeros((n1, 3)),
                 "ParticleIDs": np.arange(n0 + 1, n0 + n1 + 1, dtype=np.uint64)}}
    write_hdf5_ics_independently(tmp_path / "ics.hdf5", parts, mass_table=[0, 3.0 / n1, 0, 0, 0, 0], box=1.0)
    data = _subsample(str(tmp_path / "ics.hdf5"), 3, "InitCondFile")
    ids1 = data.particles[1]["ParticleIDs"]
    assert len(ids1) == MINIATURE_PARTICLES
    assert len(data.particles[0]["ParticleIDs"]) == n0
    np.testing.assert_array_equal(data.particles[0]["Masses"], parts[0]["Masses"])
    assert data.header["MassTable"][1] * len(ids1) == pytest.approx(3.0, rel=1e-14)
    # the pieces start at j N / pieces: the sample spans the whole list
    starts = ids1[:: MINIATURE_PARTICLES // MINIATURE_PIECES] - n0 - 1
    np.testing.assert_array_equal(starts, (np.arange(MINIATURE_PIECES) * n1) // MINIATURE_PIECES)


def test_compile_names_a_missing_parameter_file(tmp_path):
    out = run_cli("compile", str(tmp_path / "nope.yml"))
    assert out.returncode == 1
    assert out.stderr.strip() == f"gadgetpy: error: {tmp_path / 'nope.yml'}: parameter file not found"


@pytest.mark.slow
def test_compile_fills_the_cache_for_a_gravity_and_sph_scene(tmp_path):
    """The Evrard collapse (self-gravity + SPH, open boundaries), 4000 particles: miniature of 2048."""
    gen = run_cli("ic", "evrard", "--n", "4000", "--glass-iterations", "2", "-o", str(tmp_path / "ics.hdf5"))
    assert gen.returncode == 0, gen.stderr
    params = write_params(tmp_path / "p.yml", InitCondFile="ics.hdf5", OutputDir="out", TimeBegin=0.0,
                          TimeMax=0.05, TimeBetSnapshot=0.025, MaxSizeTimestep=0.02, GAMMA=5.0 / 3.0,
                          SELFGRAVITY=True, GravityConstantInternal=1.0, TypeOfOpeningCriterion=1,
                          ErrTolForceAcc=0.005, SofteningComovingClass1=0.04, SofteningMaxPhysClass1=0.04,
                          SofteningClassOfPartType0=1, UnitLength_in_cm=1.0, UnitMass_in_g=1.0,
                          UnitVelocity_in_cm_per_s=1.0)
    _check_compile_then_run(tmp_path, params)


def test_the_builtin_scenes_are_valid_and_switch_on_every_module():
    """`gadgetpy compile` without a file runs BUILTIN_SCENES: their parameters pass the checks a
    run makes, their generators' options parse, and together they switch on every declared module
    (a new module without a miniature fails here). Running them compiles everything (minutes):
    not done here."""
    import argparse
    import shlex

    from gadgetpy import modules
    from gadgetpy.compile import BUILTIN_SCENES
    from gadgetpy.ic import scene_module
    from gadgetpy.params.loader import ParameterSet

    on = set()
    for name, (generator, values) in BUILTIN_SCENES.items():
        params = ParameterSet.from_dict(dict(values, InitCondFile="ics.hdf5", OutputDir="out"), name)
        words = shlex.split(generator)
        parser = argparse.ArgumentParser(exit_on_error=False)
        scene_module(words[0]).add_arguments(parser)
        args = parser.parse_args(words[1:])
        gas = words[0] in ("sod", "evrard", "lattice", "bh-bondi") or (words[0] == "cosmo-box" and args.omega_baryon > 0)
        dark_matter = words[0] in ("plummer", "cosmo-box")
        npart = np.array([1000 * gas, 1000 * dark_matter, 0, 0, 0, 0])
        on |= {s.id for s in modules.specs() if s.is_on(params, npart)}
    assert on == {s.id for s in modules.specs()}
