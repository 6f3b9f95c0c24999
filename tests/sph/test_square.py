"""Hydrostatic square (Saitoh & Makino 2013): pressure-entropy SPH keeps it, density-entropy
SPH does not (16 x 16 x 2 slab, t = 0.5, one sound crossing of the square; a few seconds)."""
import os
import sys

import h5py

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "scripts"))


def _run(tmp_path, pe):
    from square_check import run
    from gadgetpy.ic.square import square_metrics

    out, _, _ = run(pe, 16, 0.5, str(tmp_path))
    with h5py.File(os.path.join(out, "snapshot_000.hdf5")) as f0, h5py.File(os.path.join(out, "snapshot_001.hdf5")) as f1:
        g0, g1 = f0["PartType0"], f1["PartType0"]
        return square_metrics(g1["Coordinates"][:], g1["Masses"][:], g1["Pressure"][:], g0["Coordinates"][:],
                              g0["Masses"][:])


def test_pressure_entropy_keeps_the_square(tmp_path):
    """Exact solution: at rest, corner fill 1, P = 2.5. Measured: pressure-entropy corner fill
    1.000, std(P) / P0 = 1.6e-4; density-entropy 0.25 and 0.13 (the square comes apart; the
    circle of equal area would give 0.45). Bounds: 0.95 (the corners keep 95% of their
    particles) and 1% for pressure-entropy; below the circle's 0.45 for density-entropy, which
    shows the test can tell the two apart."""
    (tmp_path / "pe").mkdir()
    (tmp_path / "de").mkdir()
    fill, sp, _ = _run(tmp_path / "pe", True)
    assert fill > 0.95 and sp < 0.01
    fill_de, sp_de, _ = _run(tmp_path / "de", False)
    assert fill_de < 0.45 and sp_de > 10 * sp
