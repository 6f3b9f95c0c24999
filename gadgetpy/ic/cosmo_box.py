"""Cosmological initial conditions: a Gaussian random field on a lattice, displaced with the
Zel'dovich approximation or second-order Lagrangian perturbation theory (2LPT).

``gadgetpy ic cosmo-box -o ics.hdf5 --n 64 --box 50000 --redshift 49 --seed 1``

The field: real-space white noise from the seed (numpy's PCG64, so the field depends on the seed
and n only), Fourier transformed with rfftn (Hermitian symmetry then holds exactly), scaled to
delta_k = W_k sqrt(P(k) / V) with P the z = 0 linear spectrum (Eisenstein & Hu 1998, or a table)
times D(a_start)^2. The k = 0 mode and the Nyquist planes (|k_i| = n/2 on any axis) are zero.
--fixed-amplitude sets |delta_k| to its rms and --invert-phases flips the sign of the field: a
"paired and fixed" pair of runs (Angulo & Pontzen 2016) has the ensemble-mean P(k) of a box with
the variance of neither the amplitudes nor the leading mode coupling.

Displacements (comoving), with phi1 from laplacian(phi1) = delta(q, a_start):
    first order   psi1 = -grad phi1,            psi1_k = i k delta_k / k^2
    second order  psi2 = D2/D1^2 grad phi2,     laplacian(phi2) = sum_{i<j} (phi1_ii phi1_jj - phi1_ij^2)
                  D2 = -3/7 D1^2 Omega(a)^(-1/143)  (Bouchet et al. 1995)
    x = q + psi1 + psi2
Velocities: dx/dt = H(a) (f1 psi1 + f2 psi2), f1 = dlnD/dlna (gadgetpy.cosmology),
f2 = 2 Omega(a)^(6/11) (Bouchet et al. 1995). Written in GADGET's IC convention: the dataset holds
sqrt(a) dx/dt (the peculiar velocity divided by sqrt(a)).

Dark matter (type 1) sits on the lattice q = i * box / n. With --omega-baryon > 0, gas (type 0)
sits on the lattice shifted by half a cell in each axis; its displacements are the same field
evaluated there (exact Fourier shift of the band-limited field), and the masses are split by
Omega_b / Omega_0; its InternalEnergy is that of --temperature (physical, (km/s)^2 in the default
units; 0 leaves it to the run's InitGasTemp, as N-GenIC ICs do in GADGET). Code lengths are taken
to be in 1/h units (GADGET's convention: the default UnitLength_in_cm = 3.085678e21 is kpc/h), so
k [h/Mpc] = k_code * UnitLength_in_cm / CM_PER_MPC.
"""
import math

import numpy as np

from gadgetpy import units as u
from gadgetpy.cosmology import Cosmology
from gadgetpy.errors import UserError
from gadgetpy.io.snapdata import SnapshotData
from gadgetpy.ic.lattice import lattice_positions

GAMMA = 5.0 / 3.0
Z_DECOUPLE = 150.0  # gas temperature follows T_CMB above, adiabatic (1+z)^2 below: the default guess


def add_arguments(parser):
    parser.add_argument("--n", type=int, default=32, help="particles per side (default 32)")
    parser.add_argument("--box", type=float, default=50000.0,
                        help="comoving box side in code length (default 50000 = 50 Mpc/h in kpc/h)")
    parser.add_argument("--redshift", type=float, default=49.0, help="starting redshift (default 49)")
    parser.add_argument("--seed", type=int, default=1, help="random seed of the field (default 1)")
    parser.add_argument("--omega0", type=float, default=0.3, help="Omega_matter at z=0 (default 0.3)")
    parser.add_argument("--omega-lambda", type=float, default=0.7, help="Omega_Lambda (default 0.7)")
    parser.add_argument("--omega-baryon", type=float, default=0.0,
                        help="Omega_baryon; 0: dark matter only, > 0: dark matter + gas (default 0)")
    parser.add_argument("--transfer-omega-baryon", type=float, default=None,
                        help="Omega_baryon for the transfer function only (default: --omega-baryon); "
                             "lets a dark-matter-only box have the baryon features of P(k)")
    parser.add_argument("--hubble-param", type=float, default=0.7, help="h (default 0.7)")
    parser.add_argument("--sigma8", type=float, default=0.8,
                        help="sigma8 at z=0 (top-hat 8 Mpc/h); <= 0 keeps a table's own normalisation (default 0.8)")
    parser.add_argument("--ns", type=float, default=0.96, help="primordial spectral index (default 0.96)")
    parser.add_argument("--transfer", choices=("eh98", "eh98-nowiggle"), default="eh98",
                        help="Eisenstein & Hu 1998 fit: with baryon oscillations or without (default eh98)")
    parser.add_argument("--power-spectrum", default=None, metavar="FILE",
                        help="tabulated z=0 linear P(k): two columns k [h/Mpc], P [(Mpc/h)^3]; used instead "
                             "of the fit, renormalised to --sigma8")
    parser.add_argument("--fixed-amplitude", action="store_true",
                        help="|delta_k|^2 = P(k)/V exactly, random phases (Angulo & Pontzen 2016): no cosmic "
                             "variance in the mode amplitudes")
    parser.add_argument("--invert-phases", action="store_true",
                        help="delta_k -> -delta_k: the partner of the same seed in a paired set (Pontzen et al. "
                             "2016); the mean of the pair cancels the leading mode coupling")
    parser.add_argument("--lpt", type=int, choices=(1, 2), default=2, help="1: Zel'dovich, 2: 2LPT (default 2)")
    parser.add_argument("--temperature", type=float, default=None,
                        help="initial gas temperature in K (default: T_CMB (1+z), adiabatic below z=150); 0 writes "
                             "InternalEnergy = 0, which the run's InitGasTemp replaces (GADGET's N-GenIC workflow)")
    add_unit_arguments(parser)


def add_unit_arguments(parser):
    """GADGET's usual cosmological units (kpc/h, 1e10 Msun/h, km/s); shared by the comoving scenes."""
    parser.add_argument("--unit-length-in-cm", type=float, default=3.085678e21, help="UnitLength_in_cm (kpc/h)")
    parser.add_argument("--unit-mass-in-g", type=float, default=1.989e43, help="UnitMass_in_g (1e10 Msun/h)")
    parser.add_argument("--unit-velocity-in-cm-per-s", type=float, default=1e5, help="UnitVelocity_in_cm_per_s (km/s)")


def comoving_snapshot(particles, args, a, redshift, box, mass_table, omega0, omega_lambda, omega_b, h):
    """SnapshotData of comoving ICs, self-describing: cosmology and units in the Header and /Parameters."""
    header = {"Time": a, "Redshift": redshift, "BoxSize": box, "MassTable": mass_table,
              "Omega0": omega0, "OmegaLambda": omega_lambda, "HubbleParam": h}
    parameters = {"Omega0": omega0, "OmegaLambda": omega_lambda, "OmegaBaryon": omega_b, "HubbleParam": h,
                  "ComovingIntegrationOn": 1, "BoxSize": box, "TimeBegin": a,
                  "UnitLength_in_cm": args.unit_length_in_cm, "UnitMass_in_g": args.unit_mass_in_g,
                  "UnitVelocity_in_cm_per_s": args.unit_velocity_in_cm_per_s}
    return SnapshotData(header=header, particles=particles, parameters=parameters, config={"PERIODIC": 1})


# ------------------------------------------------------------------------------- the field
def wavenumbers(n, box):
    """kx, ky, kz (broadcastable to the rfftn grid (n, n, n//2+1)) in 1/[box units]."""
    kf = 2.0 * math.pi / box
    k_full = np.fft.fftfreq(n, d=1.0 / n) * kf
    k_half = np.fft.rfftfreq(n, d=1.0 / n) * kf
    return k_full[:, None, None], k_full[None, :, None], k_half[None, None, :]


def nyquist_mask(n):
    """True for the modes kept: not k = 0 and not on a Nyquist plane (|k_i| = n/2)."""
    i_full = np.fft.fftfreq(n, d=1.0 / n)
    i_half = np.fft.rfftfreq(n, d=1.0 / n)
    keep_full = np.abs(i_full) < n / 2
    keep_half = np.abs(i_half) < n / 2
    mask = keep_full[:, None, None] & keep_full[None, :, None] & keep_half[None, None, :]
    mask[0, 0, 0] = False
    return mask


def gaussian_field(n, box_mpch, power, seed, fixed_amplitude=False, invert_phases=False):
    """delta_k on the rfftn grid for a box of side box_mpch [Mpc/h], with <|delta_k|^2> = P(k) / V
    (P(k) a callable of k in h/Mpc, in (Mpc/h)^3). delta(x) = irfftn(delta_k) * n^3.

    fixed_amplitude: |delta_k|^2 = P(k) / V exactly, the phases still random (a "fixed" field,
    Angulo & Pontzen 2016, MNRAS 462, L1): no cosmic variance in the amplitudes.
    invert_phases: delta_k -> -delta_k, every phase shifted by pi (the second of a "paired" set):
    in the mean of the pair the terms of odd order in delta cancel, among them the leading mode
    coupling 2 Re(delta_1* delta_2) of the power spectrum (Pontzen et al. 2016, PRD 93, 103519)."""
    rng = np.random.default_rng(seed)
    white = rng.standard_normal((n, n, n))
    w_k = np.fft.rfftn(white)  # <|w_k|^2> = n^3
    if fixed_amplitude:  # |w_k| is Hermitian-symmetric, so the field stays real
        modulus = np.abs(w_k)
        w_k = np.where(modulus > 0, w_k / np.where(modulus > 0, modulus, 1.0), 0.0) * math.sqrt(n**3)
    if invert_phases:
        w_k = -w_k
    kx, ky, kz = wavenumbers(n, box_mpch)
    k = np.sqrt(kx * kx + ky * ky + kz * kz)
    amplitude = np.sqrt(power(np.where(k > 0, k, 1.0)) / box_mpch**3 / n**3)
    return np.where(nyquist_mask(n), w_k * amplitude, 0.0)


def _to_real(field_k, n):
    return np.fft.irfftn(field_k, s=(n, n, n), axes=(0, 1, 2)) * n**3


def _inverse_laplacian(field_k, k2):
    """field_k / k^2 with the k = 0 mode zero."""
    return np.where(k2 > 0, field_k / np.where(k2 > 0, k2, 1.0), 0.0)


def zeldovich_displacement_k(delta_k, box):
    """psi1_k = i k delta_k / k^2 (3 rfftn arrays, displacement in box units)."""
    kx, ky, kz = wavenumbers(delta_k.shape[0], box)
    pot = _inverse_laplacian(delta_k, kx * kx + ky * ky + kz * kz)  # -phi1_k
    return [1j * kk * pot for kk in (kx, ky, kz)]


def second_order_source_k(delta_k, box):
    """S_k of S = sum_{i<j} (phi1_ii phi1_jj - phi1_ij^2), laplacian(phi1) = delta (Nyquist planes zero)."""
    n = delta_k.shape[0]
    ks = wavenumbers(n, box)
    kx, ky, kz = ks
    pot = _inverse_laplacian(delta_k, kx * kx + ky * ky + kz * kz)  # phi1_ij,k = k_i k_j delta_k / k^2
    diag = [_to_real(ks[i] * ks[i] * pot, n) for i in range(3)]
    source = diag[0] * diag[1] + diag[0] * diag[2] + diag[1] * diag[2]
    del diag
    for i, j in ((0, 1), (0, 2), (1, 2)):
        off = _to_real(ks[i] * ks[j] * pot, n)
        source -= off * off
    return np.where(nyquist_mask(n), np.fft.rfftn(source) / n**3, 0.0)


def second_order_displacement_k(delta_k, box, omega_a):
    """psi2_k = D2/D1^2 (i k phi2_k), phi2_k = -S_k / k^2, D2/D1^2 = -3/7 Omega(a)^(-1/143)."""
    kx, ky, kz = wavenumbers(delta_k.shape[0], box)
    d2 = -3.0 / 7.0 * omega_a ** (-1.0 / 143.0)
    minus_phi2 = _inverse_laplacian(second_order_source_k(delta_k, box), kx * kx + ky * ky + kz * kz)
    return [-d2 * 1j * kk * minus_phi2 for kk in (kx, ky, kz)]


def sample(fields_k, box, shift=0.0):
    """(n^3, 3) real-space values of three rfftn fields at the lattice points i * box / n + shift
    (shift along each axis; the band-limited field is shifted exactly by a phase factor)."""
    n = fields_k[0].shape[0]
    phase = 1.0
    if shift:
        kx, ky, kz = wavenumbers(n, box)
        phase = np.exp(1j * (kx + ky + kz) * shift)
    return np.column_stack([_to_real(f * phase, n).ravel() for f in fields_k])


# ------------------------------------------------------------------------------ the scene
def default_temperature(redshift):
    """Gas coupled to the CMB above z = 150, adiabatic (T ~ (1+z)^2) below: a guess, as GADGET's
    InitGasTemp is one."""
    from gadgetpy.analysis.linear import T_CMB

    if redshift >= Z_DECOUPLE:
        return T_CMB * (1.0 + redshift)
    return T_CMB * (1.0 + Z_DECOUPLE) * ((1.0 + redshift) / (1.0 + Z_DECOUPLE)) ** 2


def linear_power(args):
    """The z = 0 linear P(k) the options describe."""
    from gadgetpy.analysis.linear import LinearPower, read_power_table

    omega_b = args.omega_baryon if args.transfer_omega_baryon is None else args.transfer_omega_baryon
    table = read_power_table(args.power_spectrum) if args.power_spectrum else None
    return LinearPower(args.omega0, omega_b, args.hubble_param, sigma8=args.sigma8, ns=args.ns,
                       fit=args.transfer, table=table)


def _check(args):
    if args.n < 2 or args.n % 2:
        raise UserError(f"cosmo-box: --n must be even and >= 2, got {args.n}")
    if not args.box > 0:
        raise UserError(f"cosmo-box: --box must be > 0, got {args.box}")
    if not args.redshift > 0:
        raise UserError(f"cosmo-box: --redshift must be > 0, got {args.redshift}")
    if not args.omega0 > 0 or not 0 <= args.omega_baryon < args.omega0:
        raise UserError(f"cosmo-box: need --omega0 > 0 and 0 <= --omega-baryon < --omega0, got "
                        f"{args.omega0} and {args.omega_baryon}")
    if not args.hubble_param > 0:
        raise UserError(f"cosmo-box: --hubble-param must be > 0, got {args.hubble_param}")
    if args.temperature is not None and not args.temperature >= 0:
        raise UserError(f"cosmo-box: --temperature must be >= 0 K, got {args.temperature}")


def make(args):
    _check(args)
    n, box = args.n, float(args.box)
    units = u.Units(args.unit_length_in_cm, args.unit_mass_in_g, args.unit_velocity_in_cm_per_s)
    mpch_per_length = args.unit_length_in_cm / u.CM_PER_MPC
    a = 1.0 / (1.0 + args.redshift)
    cosmo = Cosmology(args.omega0, args.omega_lambda, units.H0)
    growth = cosmo.growth_factor(a)
    omega_a = args.omega0 / (a**3 * float(cosmo.E(a)) ** 2)
    power = linear_power(args)

    delta_k = gaussian_field(n, box * mpch_per_length, lambda k: power(k) * growth**2, args.seed,
                             fixed_amplitude=args.fixed_amplitude, invert_phases=args.invert_phases)
    psi1_k = zeldovich_displacement_k(delta_k, box)
    psi2_k = second_order_displacement_k(delta_k, box, omega_a) if args.lpt == 2 else None
    f1 = cosmo.growth_rate(a)
    f2 = 2.0 * omega_a ** (6.0 / 11.0)
    vel_factor = math.sqrt(a) * cosmo.H(a)  # sqrt(a) dx/dt = sqrt(a) H (f1 psi1 + f2 psi2)

    def particles(shift):
        q = lattice_positions(n, box, offset=shift / (box / n))
        psi1 = sample(psi1_k, box, shift)
        disp, vel = psi1.copy(), f1 * psi1
        if psi2_k is not None:
            psi2 = sample(psi2_k, box, shift)
            disp += psi2
            vel += f2 * psi2
        pos = np.mod(q + disp, box)
        pos[pos >= box] -= box  # np.mod of a tiny negative number can round to box
        return pos, vel * vel_factor

    rho_crit = 3.0 * units.H0**2 / (8.0 * math.pi * units.G)
    n3 = n**3
    mass_table = np.zeros(6)
    mass_table[1] = (args.omega0 - args.omega_baryon) * rho_crit * box**3 / n3
    parts = {}
    first_id = 1
    if args.omega_baryon > 0:
        mass_table[0] = args.omega_baryon * rho_crit * box**3 / n3
        pos, vel = particles(0.5 * box / n)
        temperature = default_temperature(args.redshift) if args.temperature is None else args.temperature
        parts[0] = {"Coordinates": pos, "Velocities": vel,
                    "ParticleIDs": np.arange(1, n3 + 1, dtype=np.uint64),
                    "InternalEnergy": np.full(n3, units.u_from_temperature(temperature, GAMMA))}
        first_id += n3
    pos, vel = particles(0.0)
    parts[1] = {"Coordinates": pos, "Velocities": vel,
                "ParticleIDs": np.arange(first_id, first_id + n3, dtype=np.uint64)}
    return comoving_snapshot(parts, args, a, args.redshift, box, mass_table, args.omega0, args.omega_lambda,
                             args.omega_baryon, args.hubble_param)
