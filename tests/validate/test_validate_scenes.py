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
