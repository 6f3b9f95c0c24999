"""Cosmological ICs: the EH98 transfer function, the sigma8 normalisation, the Gaussian field, the
Zel'dovich and 2LPT displacements, the velocities and masses, determinism.

References: Eisenstein & Hu 1998 (ApJ 496, 605) as implemented independently in colossus 1.4.0
(Diemer 2018, ``colossus.cosmology.power_spectrum.modelEisenstein98`` and
``modelEisenstein98ZeroBaryon``; values computed once and written below); analytic plane-wave
solutions of the Zel'dovich and second-order Lagrangian equations; Gaussian statistics of the
binned power (relative scatter sqrt(2 / nmodes) per bin, chi^2 over bins).
"""
import argparse
import math

import numpy as np
import pytest
from scipy import integrate

from gadgetpy import units as u
from gadgetpy.analysis import linear
from gadgetpy.analysis.power import bin_modes, measure_power
from gadgetpy.cosmology import Cosmology
from gadgetpy.errors import UserError
from gadgetpy.ic import cosmo_box
from gadgetpy.io import formats

K_REF = np.array([1e-3, 0.02, 0.05, 0.1, 0.2, 0.5, 2.0, 10.0])  # h/Mpc
# colossus 1.4.0, T_cmb = 2.7255 K: (Omega0, Omega_b, h) -> (full fit, no-wiggle fit)
EH98_REF = {
    (0.3, 0.05, 0.7): (
        [0.9922532209225371, 0.5812438958387081, 0.26769765654202277, 0.1286076218822831, 0.0541042889532585,
         0.013817715456976536, 0.0014510968768849807, 8.77676957135551e-05],
        [0.9920736865527328, 0.5837940694418234, 0.27493507661448113, 0.1312002290453043, 0.05364020247397696,
         0.013801121393296062, 0.0014350240389416093, 8.670980493171401e-05]),
    (1.0, 0.1, 0.5): (
        [0.9984566705346812, 0.815409913368042, 0.5559526418833511, 0.3405418485025548, 0.17632555333801006,
         0.05615665790388847, 0.006948302637664455, 0.0004679357126937663],
        [0.9983779085845899, 0.8210365069472374, 0.5580567476798535, 0.34115659608192833, 0.17545193686283997,
         0.056171788313027535, 0.006905780856911556, 0.000462603013910608]),
}


def ic_args(*words):
    parser = argparse.ArgumentParser()
    cosmo_box.add_arguments(parser)
    return parser.parse_args(list(words))


# ------------------------------------------------------------------------ transfer function
@pytest.mark.parametrize("cosmology", list(EH98_REF))
def test_eh98_matches_independent_implementation(cosmology):
    omega0, omega_b, h = cosmology
    full, nowiggle = EH98_REF[cosmology]
    # the same closed-form fit evaluated by two codes: equal to round-off (1e-12 allows for a
    # different order of the floating-point operations)
    np.testing.assert_allclose(linear.eh98_full(K_REF, omega0, omega_b, h), full, rtol=1e-12)
    np.testing.assert_allclose(linear.eh98_nowiggle(K_REF, omega0, omega_b, h), nowiggle, rtol=1e-12)


def test_eh98_limits():
    # large scales: T -> 1 as k -> 0 (deviation ~ q^2 ln q, below 1e-6 at k = 1e-6 h/Mpc)
    for fit in (linear.eh98_full, linear.eh98_nowiggle):
        assert abs(fit(1e-6, 0.3, 0.05, 0.7) - 1.0) < 1e-6
    # small scales, zero baryons: T -> ln(2e + 1.8 q) / (14.2 q^2) (EH98 eq. 29 with C0 -> 14.2), the
    # k^-2 ln k asymptote, approached as T / asymptote - 1 = -731 / (62.5 * 14.2 q) + O(1/q^2, ln q / q^2)
    omega0, h = 0.3, 0.7
    k = np.array([1e4, 1e5, 1e6])
    q = k * (linear.T_CMB / 2.7) ** 2 / (omega0 * h)
    asymptote = np.log(2 * math.e + 1.8 * q) / (14.2 * q * q)
    for fit in (linear.eh98_full, linear.eh98_nowiggle):
        scaled = (fit(k, omega0, 0.0, h) / asymptote - 1.0) * q
        np.testing.assert_allclose(scaled, -731.0 / (62.5 * 14.2), rtol=1e-3)  # next order ~ 1/(62.5 q) < 1e-3


def test_sigma8_normalisation_by_independent_quadrature():
    power = linear.LinearPower(0.3, 0.05, 0.7, sigma8=0.8, ns=0.96)

    def integrand(k):  # dsigma^2/dk, in k (not ln k), adaptive quadrature
        return k * k * float(power(k)) * float(linear.tophat_window(k * 8.0)) ** 2 / (2 * math.pi**2)

    pieces = np.concatenate([[1e-7], np.geomspace(1e-3, 1e3, 601)])
    total = sum(integrate.quad(integrand, a, b, epsabs=0, epsrel=1e-12, limit=400)[0]
                for a, b in zip(pieces[:-1], pieces[1:]))
    assert abs(math.sqrt(total) / 0.8 - 1.0) < 1e-6


# ------------------------------------------------------------------------------- the field
def _expected_and_realised(n, box_mpch, seed, window):
    """Sum over the grid modes of weight * |delta_k|^2 and of weight * P/V, and the expected
    relative standard deviation of the first (each independent mode pair ~ exponential)."""
    power = linear.LinearPower(0.3, 0.0, 0.7, sigma8=0.8, ns=0.96)
    delta_k = cosmo_box.gaussian_field(n, box_mpch, power, seed)
    kx, ky, kz = cosmo_box.wavenumbers(n, box_mpch)
    k = np.sqrt(kx * kx + ky * ky + kz * kz)
    keep = cosmo_box.nyquist_mask(n)
    from gadgetpy.analysis.power import mode_weights

    w = np.broadcast_to(mode_weights(n), k.shape) * window(k)
    expected_terms = np.where(keep, w * power(np.where(k > 0, k, 1.0)) / box_mpch**3, 0.0)
    realised = float(np.sum(w * np.abs(delta_k) ** 2))
    expected = float(np.sum(expected_terms))
    # a half-grid entry of weight 2 is one independent complex mode: var(|d|^2) = mean^2; entries
    # of weight 1 (kz = 0 and Nyquist planes) come in conjugate pairs, one independent mode per pair
    variance = float(np.sum(np.where(w > 0, expected_terms**2 * np.where(
        np.broadcast_to(mode_weights(n), k.shape) == 2, 1.0, 2.0), 0.0)))
    return realised, expected, math.sqrt(variance) / expected


def test_field_sigma8_within_cosmic_variance():
    # sigma8^2 of the realised field (z = 0 normalisation) against its expectation over the same
    # modes; the box (200 Mpc/h, 64^3) lacks modes beyond its fundamental and Nyquist frequencies,
    # so the expectation is the discrete sum, not 0.8^2.
    realised, expected, rel = _expected_and_realised(64, 200.0, 7, lambda k: linear.tophat_window(8.0 * k) ** 2)
    assert abs(realised / expected - 1) < 4 * rel
    assert 0.6 < math.sqrt(expected) < 0.8  # most of sigma8 is inside this box


def test_ic_power_spectrum_matches_linear_theory():
    """Measured P(k) of a 64^3 IC at z = 49 against P_lin(k) D(a)^2, averaged over the same modes."""
    args = ic_args("--n", "64", "--seed", "1")
    data = cosmo_box.make(args)
    box, n, length = args.box, args.n, 1e-3  # code length kpc/h: 1e-3 Mpc/h
    pos = data.particles[1]["Coordinates"]
    # TSC on a mesh twice the particle lattice, interlaced; a displaced lattice has (almost) no
    # shot noise below its Nyquist frequency, so none is subtracted
    k, pk, nmodes = measure_power(pos, box, 2 * n, scheme="tsc", subtract_shot_noise=False)
    a = 1.0 / (1.0 + args.redshift)
    growth = Cosmology(args.omega0, args.omega_lambda, 0.1).growth_factor(a)
    power = cosmo_box.linear_power(args)
    kx, ky, kz = cosmo_box.wavenumbers(2 * n, box)
    kmag = np.sqrt(kx * kx + ky * ky + kz * kz)
    theory = power(np.where(kmag > 0, kmag, 1.0) / length) * growth**2 / length**3  # (kpc/h)^3
    k_t, p_theory, nmodes_t = bin_modes(theory, box, 2 * n)
    np.testing.assert_array_equal(nmodes, nmodes_t)
    # Nyquist cut: half the particle Nyquist frequency. Above it the discreteness of the lattice
    # (the displaced lattice is not the continuous field; Joyce & Marcos 2007) and the nonlinear
    # Lagrangian-to-Eulerian mapping change P(k) by one to a few per cent, a few sigma of the
    # bins there.
    use = k < 0.5 * math.pi * n / box
    assert use.sum() == 15
    sigma = np.sqrt(2.0 / nmodes[use])
    dev = (pk[use] / p_theory[use] - 1.0) / sigma
    assert np.all(np.abs(dev) < 4.0), dev
    dof = int(use.sum())
    chi2 = float(np.sum(dev**2))
    assert chi2 < dof + 4 * math.sqrt(2 * dof), chi2  # chi^2 mean dof, std sqrt(2 dof)


# --------------------------------------------------------------------- displacements (LPT)
def _plane_wave_k(n, box, waves):
    """delta_k of sum_j A_j cos(k_j . x) on the grid x = i box / n; waves: [(A, (mx, my, mz))]."""
    x = np.arange(n) * box / n
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    delta = np.zeros((n, n, n))
    for amp, m in waves:
        kvec = 2 * math.pi * np.asarray(m) / box
        delta += amp * np.cos(kvec[0] * X + kvec[1] * Y + kvec[2] * Z)
    return np.fft.rfftn(delta) / n**3, (X, Y, Z)


def test_zeldovich_displacement_of_a_plane_wave():
    n, box = 16, 3.0
    for amp, m in ((0.1, (1, 0, 0)), (0.05, (2, -3, 1))):
        delta_k, (X, Y, Z) = _plane_wave_k(n, box, [(amp, m)])
        psi = cosmo_box.sample(cosmo_box.zeldovich_displacement_k(delta_k, box), box)
        kvec = 2 * math.pi * np.asarray(m) / box
        phase = kvec[0] * X + kvec[1] * Y + kvec[2] * Z
        # delta = -div psi  =>  psi = -A k sin(k.q) / k^2
        analytic = -amp * np.sin(phase.ravel())[:, None] * kvec[None, :] / kvec.dot(kvec)
        np.testing.assert_allclose(psi, analytic, rtol=0, atol=1e-14 * amp * box)
        # and at the half-cell shifted lattice (gas), by the Fourier shift
        psi_s = cosmo_box.sample(cosmo_box.zeldovich_displacement_k(delta_k, box), box, shift=box / n / 2)
        phase_s = phase + kvec.sum() * box / n / 2
        analytic_s = -amp * np.sin(phase_s.ravel())[:, None] * kvec[None, :] / kvec.dot(kvec)
        np.testing.assert_allclose(psi_s, analytic_s, rtol=0, atol=1e-14 * amp * box)


def test_second_order_term_vanishes_for_one_plane_wave():
    n, box = 16, 3.0
    for m in ((1, 0, 0), (2, 3, 0), (1, -2, 3)):
        delta_k, _ = _plane_wave_k(n, box, [(0.1, m)])
        psi1 = cosmo_box.sample(cosmo_box.zeldovich_displacement_k(delta_k, box), box)
        psi2 = cosmo_box.sample(cosmo_box.second_order_displacement_k(delta_k, box, 0.5), box)
        # phi_ii phi_jj - phi_ij^2 = (k_i^2 k_j^2 - (k_i k_j)^2) cos^2 = 0: zero up to round-off
        assert np.abs(psi2).max() < 1e-14 * np.abs(psi1).max()


def test_second_order_term_of_two_crossed_waves():
    n, box, omega = 16, 3.0, 0.4
    a_amp, b_amp, m1, m2 = 0.1, 0.07, 1, 2
    delta_k, (X, Y, Z) = _plane_wave_k(n, box, [(a_amp, (m1, 0, 0)), (b_amp, (0, m2, 0))])
    psi2 = cosmo_box.sample(cosmo_box.second_order_displacement_k(delta_k, box, omega), box)
    k1, k2 = 2 * math.pi * m1 / box, 2 * math.pi * m2 / box
    # phi1 = -A cos(k1 x)/k1^2 - B cos(k2 y)/k2^2; S = phi1_xx phi1_yy = A B cos(k1 x) cos(k2 y)
    # phi2 = -A B cos(k1 x) cos(k2 y) / (k1^2 + k2^2); psi2 = -3/7 Omega^(-1/143) grad phi2
    d2 = -3.0 / 7.0 * omega ** (-1.0 / 143.0)
    c = a_amp * b_amp / (k1 * k1 + k2 * k2)
    grad_phi2 = np.column_stack([(c * k1 * np.sin(k1 * X) * np.cos(k2 * Y)).ravel(),
                                 (c * k2 * np.cos(k1 * X) * np.sin(k2 * Y)).ravel(), np.zeros(n**3)])
    np.testing.assert_allclose(psi2, d2 * grad_phi2, rtol=0, atol=1e-14 * box)
    assert np.abs(psi2).max() > 1e-3 * box * a_amp * b_amp  # not trivially zero


# ----------------------------------------------------------------- the IC file as a whole
def test_zeldovich_velocities_masses_and_header():
    args = ic_args("--n", "16", "--box", "20000", "--lpt", "1", "--omega-baryon", "0.04", "--redshift", "31")
    data = cosmo_box.make(args)
    a = 1.0 / 32.0
    units = u.Units(3.085678e21, 1.989e43, 1e5)
    cosmo = Cosmology(0.3, 0.7, units.H0)
    assert data.header["Time"] == pytest.approx(a, rel=1e-15)
    assert data.header["Redshift"] == 31.0 and data.header["BoxSize"] == 20000.0
    assert data.parameters["ComovingIntegrationOn"] == 1 and data.parameters["OmegaBaryon"] == 0.04
    # masses: Omega0 rho_crit V in total, split by Omega_b / Omega0
    rho_crit = 3 * units.H0**2 / (8 * math.pi * units.G)
    mt = data.header["MassTable"]
    np.testing.assert_allclose((mt[0] + mt[1]) * 16**3, 0.3 * rho_crit * 20000.0**3, rtol=1e-14)
    assert mt[0] / (mt[0] + mt[1]) == pytest.approx(0.04 / 0.3, rel=1e-14)
    assert np.all(data.particles[0]["InternalEnergy"] > 0)
    ids = np.concatenate([data.particles[t]["ParticleIDs"] for t in (0, 1)])
    np.testing.assert_array_equal(np.sort(ids), np.arange(1, 2 * 16**3 + 1))
    cell = 20000.0 / 16
    for ptype, offset in ((1, 0.0), (0, 0.5)):
        pos, vel = data.particles[ptype]["Coordinates"], data.particles[ptype]["Velocities"]
        assert pos.min() >= 0 and pos.max() < 20000.0
        q = cosmo_box.lattice_positions(16, 20000.0, offset=offset)
        disp = (pos - q + 10000.0) % 20000.0 - 10000.0
        assert 0 < np.abs(disp).max() < 0.5 * cell
        # Zel'dovich: sqrt(a) dx/dt = sqrt(a) H(a) f(a) psi exactly
        np.testing.assert_allclose(vel, math.sqrt(a) * cosmo.H(a) * cosmo.growth_rate(a) * disp,
                                   rtol=0, atol=1e-9 * np.abs(vel).max())


def test_same_seed_same_bytes_other_seed_other_field(tmp_path):
    files = []
    for i, seed in enumerate((5, 5, 6)):
        path = tmp_path / f"ics{i}.hdf5"
        formats.write_file(cosmo_box.make(ic_args("--n", "16", "--seed", str(seed))), path)
        files.append(path.read_bytes())
    assert files[0] == files[1]
    assert files[0] != files[2]
    # white spectrum: the real parts of delta_k are ~2000 independent zero-mean Gaussians per seed,
    # so the correlation of two seeds' fields has standard deviation ~ 1/sqrt(2000) = 0.022
    a = cosmo_box.gaussian_field(16, 50.0, np.ones_like, 5).real.ravel()
    b = cosmo_box.gaussian_field(16, 50.0, np.ones_like, 6).real.ravel()
    assert abs(np.corrcoef(a, b)[0, 1]) < 0.1


def test_tabulated_power_spectrum(tmp_path):
    fit = linear.LinearPower(0.3, 0.045, 0.7, sigma8=0.8, ns=0.96)
    k = np.geomspace(1e-5, 1e3, 2000)
    table = tmp_path / "pk.txt"
    np.savetxt(table, np.column_stack([k, 3.7 * fit(k)]), header="k [h/Mpc]  P [(Mpc/h)^3]")
    args = ic_args("--power-spectrum", str(table), "--omega-baryon", "0.045")
    tab = cosmo_box.linear_power(args)
    # renormalised to sigma8; log-log interpolation between nodes dlnk = 0.0092 apart: the error
    # is ~ (dlnk)^2 / 8 * |d^2 lnP / dlnk^2| < 1e-4 for the EH98 shape
    assert tab.sigma8 == pytest.approx(0.8, rel=1e-9)
    kk = np.geomspace(1e-3, 10, 50)
    np.testing.assert_allclose(tab(kk), fit(kk), rtol=1e-4)
    bad = tmp_path / "bad.txt"
    bad.write_text("0.1 1\n0.05 2\n")
    with pytest.raises(UserError):
        cosmo_box.linear_power(ic_args("--power-spectrum", str(bad)))
    with pytest.raises(UserError):
        cosmo_box.make(ic_args("--n", "15"))


def test_fixed_amplitude_and_inverted_phases():
    """--fixed-amplitude: every kept mode has |delta_k|^2 = P(k)/V (to round-off) and the phases of
    the unfixed field of the same seed; --invert-phases: delta_k -> -delta_k, so the Zel'dovich
    displacements of a pair are exact negatives and the 2LPT term (even in delta) is shared."""
    n, box_mpch, seed = 16, 50.0, 3
    power = linear.LinearPower(0.3, 0.0, 0.7, sigma8=0.8, ns=0.96)
    plain = cosmo_box.gaussian_field(n, box_mpch, power, seed)
    fixed = cosmo_box.gaussian_field(n, box_mpch, power, seed, fixed_amplitude=True)
    kx, ky, kz = cosmo_box.wavenumbers(n, box_mpch)
    k = np.sqrt(kx * kx + ky * ky + kz * kz)
    keep = cosmo_box.nyquist_mask(n)
    expected = power(np.where(k > 0, k, 1.0)) / box_mpch**3
    np.testing.assert_allclose(np.abs(fixed[keep]) ** 2, np.broadcast_to(expected, k.shape)[keep], rtol=1e-12)
    assert np.all(fixed[~keep] == 0)
    np.testing.assert_allclose(fixed[keep] / np.abs(fixed[keep]), plain[keep] / np.abs(plain[keep]), rtol=0, atol=1e-12)
    inverted = cosmo_box.gaussian_field(n, box_mpch, power, seed, fixed_amplitude=True, invert_phases=True)
    assert np.array_equal(inverted, -fixed)

    cell = 50000.0 / n
    q = cosmo_box.lattice_positions(n, 50000.0, offset=0.0)
    disp = {}
    for lpt in ("1", "2"):
        for flip in ((), ("--invert-phases",)):
            data = cosmo_box.make(ic_args("--n", str(n), "--seed", str(seed), "--lpt", lpt, "--fixed-amplitude", *flip))
            d = data.particles[1]["Coordinates"] - q
            disp[lpt, bool(flip)] = (d + 25000.0) % 50000.0 - 25000.0
    np.testing.assert_allclose(disp["1", True], -disp["1", False], rtol=0, atol=1e-9 * cell)
    # 2LPT: x - q = +-psi1 + psi2, so half the sum of the pair is psi2 and half the difference psi1
    half_sum = 0.5 * (disp["2", False] + disp["2", True])
    np.testing.assert_allclose(0.5 * (disp["2", False] - disp["2", True]), disp["1", False], rtol=0, atol=1e-9 * cell)
    assert 0 < np.abs(half_sum).max() < 0.1 * np.abs(disp["1", False]).max()
