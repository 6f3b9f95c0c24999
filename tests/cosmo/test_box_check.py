"""scripts/cosmo_box_check.py: the growth ratio G = (P(a) / P_ic) / (D(a) / D(a_ic))^2 per shell.

Two Zel'dovich (1LPT) realisations of the same seed at z = 49 and z = 0.001 differ only by the
displacement amplitude, which scales exactly with D(a): every mode's linear density grows by
D(a) / D(a_ic) = 39 (a grows by 50: a wrong growth factor shows as G = 1.6), so G = 1 up to
what makes the particle density differ from the linear one. That is second order in the
displacements: for a given realisation the leading term is 2 Re(delta_1* delta_2) / |delta_1|^2,
with |delta_2| <~ delta_rms |delta_1| (delta_2 is a convolution of two linear fields):
|G - 1| <~ 2 delta_rms(a), delta_rms the linear rms density on the scale of the particle
spacing. (The ensemble-averaged one-loop term, k^2 sigma_psi^2, is smaller still.) At sigma8 0.8
a 50 Mpc/h box is non-linear at z = 0; sigma8 = 0.01 keeps delta_rms ~ 0.02. Bound: 4 delta_rms
(a factor 2 for the estimate). The ratio R = P / P_lin D^2 of each shell scatters by its cosmic
variance (33-14% in the first four shells) and G must cancel it.
"""
import argparse
import sys
from pathlib import Path

import numpy as np

from gadgetpy.analysis.linear import LinearPower
from gadgetpy.ic import cosmo_box
from gadgetpy.io import formats

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
import cosmo_box_check  # noqa: E402


def _args(*words):
    parser = argparse.ArgumentParser()
    cosmo_box.add_arguments(parser)
    return parser.parse_args(list(words))


def test_growth_ratio_is_one_for_linearly_scaled_displacements(tmp_path):
    from gadgetpy.analysis.linear import sigma_of_r

    paths = []
    for z in (49, 0.001):
        path = tmp_path / f"z{len(paths)}.hdf5"
        formats.write_file(cosmo_box.make(_args("--n", "16", "--box", "50000", "--redshift", str(z), "--seed", "3",
                                                "--lpt", "1", "--sigma8", "0.01",
                                                "--transfer-omega-baryon", "0.045")), path)
        paths.append(path)
    pg = cosmo_box_check.power_growth(str(paths[0]), str(paths[1]), omega_b=0.045, sigma8=0.01)
    assert abs(pg["a_end"] - 1 / 1.001) < 1e-9 and abs(pg["a_ic"] - 0.02) < 1e-9
    power = LinearPower(0.3, 0.045, 0.7, sigma8=0.01, ns=0.96)
    delta_rms = float(sigma_of_r(power, np.array([50.0 / 16]))[0])  # z = 0, top-hat of the spacing
    first = slice(0, 4)
    print("G", pg["g"][first], "R_end", pg["r_end"][first], "bound", 4 * delta_rms)
    assert np.all(np.abs(pg["g"][first] - 1.0) < 4 * delta_rms)
    assert np.any(np.abs(pg["r_end"][first] - 1.0) > 0.1)  # the cosmic variance G removes
