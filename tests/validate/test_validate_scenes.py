"""The hydro scenes of ``gadgetpy validate`` (issue 16, item 1): Gresho, Noh and the square at
their quick resolutions in the default suite (~10 s together), their metrics' null bounds
against closed forms."""
import math
import shutil

import numpy as np

from gadgetpy.validate import references_path, repository_root, validate
from gadgetpy.validate import metrics

ROOT = repository_root()


def test_square_circle_fill_is_the_closed_form_area():
    """Corner regions 0.15 < |x|, |y| < 0.25 inside the circle of the square's area (R^2 = 1/(4 pi)):
    R^2 - 0.15^2 < 0.25^2, so the area is int_a^xm (sqrt(R^2 - x^2) - a) dx, xm = sqrt(R^2 - a^2);
    the midpoint rule on 400^2 points is within 1e-3 (O(1/n) at the circle's edge)."""
    a, r2 = 0.15, 0.25 / math.pi
    xm = math.sqrt(r2 - a * a)
    prim = lambda x: 0.5 * x * math.sqrt(r2 - x * x) + 0.5 * r2 * math.asin(x / math.sqrt(r2))  # noqa: E731
    exact = (prim(xm) - prim(a) - a * (xm - a)) / 0.01
    assert abs(metrics.square_circle_fill() - exact) < 1e-3
    assert 0.45 < exact < 0.46


def test_noh_null_bound_is_the_unevolved_gas():
    """At rest with rho = 1 the infall L1 is exactly the null figure, and the exact solution's is 0."""
    rng = np.random.default_rng(1)
    pos = rng.uniform(0, 2, (20000, 3))
    t = 0.6
    r = np.linalg.norm(pos - 1.0, axis=1)
    rho_exact = (1 + t / r) ** 2
    vel = -(pos - 1.0) / r[:, None]
    e = metrics.noh_errors(pos, np.zeros_like(pos), np.ones(len(pos)), np.ones(len(pos)), t, 2.0)
    assert e["L1_infall"] == e["L1_infall_null"] > 0.3
    e = metrics.noh_errors(pos, vel, rho_exact, np.ones(len(pos)), t, 2.0)
    assert e["L1_infall"] < 1e-14 and abs(e["vr_infall"] + 1) < 1e-14


def test_validate_gresho_noh_square_quick(tmp_path):
    """Each at its quick resolution: the derived checks (null bounds, positivity) hold, the
    report has the reported-figures table against the stored figures, and --regenerate (into a
    copy) stores every metric of each run."""
    import json

    refs = tmp_path / "refs.json"
    shutil.copy(references_path(ROOT), refs)
    out = tmp_path / "report"
    results = validate(["gresho", "noh", "square"], quick=True, out=str(out), regenerate=True, references=str(refs),
                       root=ROOT)
    assert [r.scene for r in results] == ["gresho", "noh", "square"]
    assert all(r.passed for r in results), [(r.scene, r.checks) for r in results if not r.passed]
    text = open(out / "validation.md").read()
    assert text.count("Reported, no derived bound yet") == 2  # noh and square
    stored = json.load(open(refs))
    for r in results:
        assert set(r.metrics) == set(stored[r.scene][str(r.n)])


def test_update_doc_replaces_only_the_named_sections(tmp_path):
    """--doc: a scene's section goes between its markers (replacing the old one), a scene without
    markers is appended with them, and the rest of the file, other scenes' sections included, is
    kept byte for byte."""
    from gadgetpy.validate import report

    doc = tmp_path / "v.md"
    head = "# title\n\ntext before\n\n"
    other = report.BEGIN.format("sod") + "\nold sod\n" + report.END.format("sod")
    mine = report.BEGIN.format("bh_bondi") + "\nold bondi\n" + report.END.format("bh_bondi")
    doc.write_text(head + other + "\n\n" + mine + "\n\ntext after\n")
    report.update_doc(str(doc), {"bh_bondi": ["#### bh_bondi", "", "new bondi"], "cooling_box": ["#### cooling_box"]})
    text = doc.read_text()
    assert text.startswith(head + other + "\n\n")
    assert "old bondi" not in text and "#### bh_bondi\n\nnew bondi\n" + report.END.format("bh_bondi") in text
    assert "\n\ntext after\n\n" + report.BEGIN.format("cooling_box") + "\n#### cooling_box\n" in text
    assert text.endswith(report.END.format("cooling_box") + "\n")


def test_validate_black_hole_boxes_quick(tmp_path):
    """The Bondi and Eddington boxes at their quick resolution (8^3; the Eddington box to t = 0.05):
    the Bondi rate of the first step within 1% of the formula of the medium, every step's rates to
    round-off, the swallowed mass and the e-folding against the Salpeter time within the
    discretisation's bias (gadgetpy.validate.metrics.bondi_checks / eddington_checks give each
    tolerance's derivation); --doc writes both sections with the plots linked relative to the file."""
    refs = tmp_path / "refs.json"
    shutil.copy(references_path(ROOT), refs)
    doc = tmp_path / "doc.md"
    doc.write_text("# doc\n")
    results = validate(["bh_bondi", "bh_eddington"], quick=True, out=str(tmp_path / "report"), references=str(refs),
                       root=ROOT, doc=str(doc))
    assert [(r.scene, r.n) for r in results] == [("bh_bondi", 8), ("bh_eddington", 8)]
    assert all(r.passed for r in results), [(r.scene, r.checks) for r in results if not r.passed]
    text = doc.read_text()
    for name in ("bh_bondi", "bh_eddington"):
        assert f"#### {name}" in text
        if results[0].png is not None:  # (matplotlib installed)
            assert f"](report/{name}.png)" in text
