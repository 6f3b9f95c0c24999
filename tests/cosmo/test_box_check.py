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


def test_mass_function_counts_every_group_down_to_min_len(tmp_path):
    """Groups of exactly min_len members sum to min_len m_p only up to rounding; the first bin's
    lower edge must not fall above them (it did: 19 of 206 groups of a 48^3 box were lost)."""
    data = cosmo_box.make(_args("--n", "16", "--box", "50000", "--redshift", "0.001", "--seed", "3", "--lpt", "1",
                                "--sigma8", "0.01"))
    ptype = data.types()[0]
    # the particle mass of the 48^3, 200 Mpc/h box where groups of 20 were lost (1e10 Msun/h)
    data.header["MassTable"][ptype] = 602.1595402502594
    pos = data.particles[ptype]["Coordinates"]
    rng = np.random.default_rng(5)
    spacing = 50000.0 / 16
    start = 0
    sizes = [20] * 12 + [21, 23, 30, 45, 80]
    for j, size in enumerate(sizes):  # clumps of 0.01 spacing around well separated centres
        centre = (np.array([j % 4, (j // 4) % 4, j // 16]) + 0.37) * 4 * spacing
        pos[start:start + size] = centre + rng.normal(scale=0.01 * spacing, size=(size, 3))
        start += size
    path = tmp_path / "clumps.hdf5"
    formats.write_file(data, path)
    mfr = cosmo_box_check.mass_function(str(path), omega_b=0.045, sigma8=0.01, min_len=20)
    assert mfr["ngroups"] == len(sizes)
    assert mfr["counts"].sum() == len(sizes)
