"""``gadgetpy validate`` (issue 16, items 1 and 5): a quick run of one scene in the default suite
(the Sod tube at its two quick resolutions, ~20 s), the whole --quick run marked slow.

What is asserted is the command's own contract: every check of the report against its reference
and tolerance, the cost columns filled, the plot written, and --regenerate rewriting the stored
figures (into a copy here, not the repository's file)."""
import json
import os
import shutil

import pytest

from gadgetpy import cli
from gadgetpy.validate import references_path, repository_root, validate
from gadgetpy.validate.scenes import QUICK, SCENES

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _check_report(out, results, names):
    text = open(out / "validation.md").read()
    for name in names:
        assert f"## {name}" in text
        rs = [r for r in results if r.scene == name]
        assert sorted(r.n for r in rs) == sorted(SCENES[name].quick)
        for r in rs:
            assert r.cost["wall_s"] > 0 and r.cost["cpu_s"] > 0 and r.cost["particle_steps"] > 0
            assert r.cost["peak_rss_mb"] >= r.cost["baseline_rss_mb"] > 0
            assert r.checks and all(len(c) == 6 for c in r.checks)
        if SCENES[name].plot is not None:
            try:
                import matplotlib  # noqa: F401 (plots need it)
            except ImportError:
                continue
            assert (out / f"{name}.png").stat().st_size > 1000
    return text


def test_validate_sod_quick_passes_and_regenerates(tmp_path):
    """Sod at n = 8 and 12: L1 of rho, v and P within GADGET-4's n = 24 figures (docs/reference/
    PEERS.md) scaled by 24 / n (a shock-capturing scheme converges at most at first order on a
    discontinuous solution, so the coarser tube's error is at most 24 / n times the n = 24 one);
    and the error falls from n = 8 to n = 12 (it converges)."""
    refs = tmp_path / "refs.json"
    shutil.copy(references_path(ROOT), refs)
    out = tmp_path / "report"
    results = validate(["sod"], quick=True, out=str(out), regenerate=True, references=str(refs), root=ROOT)
    assert all(r.passed for r in results), [(r.n, r.checks) for r in results if not r.passed]
    text = _check_report(out, results, ["sod"])
    assert "**2 of 2 runs pass.**" in text
    l1 = {r.n: r.metrics["L1_rho"] for r in results}
    assert l1[12] < l1[8]
    stored = json.load(open(refs))["sod"]
    for r in results:
        assert stored[str(r.n)]["L1_rho"] == pytest.approx(r.metrics["L1_rho"], rel=1e-5)
    assert "24" in stored  # the other entries of the file are kept


def test_validate_bad_scene_is_a_clear_error(tmp_path, capsys):
    assert cli.main(["validate", "nosuchscene", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "gadgetpy: error: validate: unknown scene nosuchscene" in err and "Traceback" not in err


def test_repository_root_and_references_file():
    assert os.path.isfile(os.path.join(repository_root(), "params", "sod.yml"))
    refs = json.load(open(references_path(ROOT)))
    for name in QUICK:  # the quick resolutions' figures are stored for every quick scene
        assert all(str(n) in refs[name] for n in SCENES[name].quick)


@pytest.mark.slow
def test_validate_quick_all(tmp_path):
    """The whole ``gadgetpy validate --quick`` (Sod, Sedov, Plummer, Zel'dovich; ~2 minutes on 2
    loaded cores): every check within its tolerance (each tolerance's derivation is in
    gadgetpy/validate/scenes.py and in the report)."""
    out = tmp_path / "report"
    results = validate([], quick=True, out=str(out), root=ROOT)
    _check_report(out, results, QUICK)
    assert all(r.passed for r in results), [(r.scene, r.n, r.checks) for r in results if not r.passed]
