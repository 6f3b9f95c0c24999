"""Error metrics of the scenes against their references, shared by ``gadgetpy validate`` and the
scene checks in scripts/ (scripts/sph_metrics.py, plummer_check.py, zeldovich_check.py,
noh_check.py, gresho_check.py, square_check.py, kh_check.py and evrard_check.py import these
functions)."""
import math
import os

import h5py
import numpy as np


def snapshot_gamma(f, default=1.4):
    """GAMMA of a snapshot: a Config option (GADGET-4 writes those to /Config; gadgetpy does the same)."""
    for group in ("Config", "Parameters"):
        if group in f and "GAMMA" in f[group].attrs:
            return float(f[group].attrs["GAMMA"])
    return default


def sph_metric(scene, snapshot):
    """Error metric of an SPH scene's snapshot (sod, sedov, gresho) against its reference."""
    with h5py.File(snapshot, "r") as f:
        g = f["PartType0"]
        t = float(f["Header"].attrs["Time"])
        pos = g["Coordinates"][:]
        rho = g["Density"][:]
        vel = g["Velocities"][:]
        if scene == "sod":
            from gadgetpy.ic.sod import l1_errors

            l1 = l1_errors(pos[:, 0], rho, vel[:, 0], g["Pressure"][:], t, gamma=snapshot_gamma(f))
            return {"L1_rho": l1[0], "L1_v": l1[1], "L1_P": l1[2]}
        if scene == "sedov":
            from gadgetpy.ic.sedov import analytic_radius, shock_front, shock_radius, shock_radius_smoothed

            ra = analytic_radius(t)
            rp, peak = shock_radius(pos, rho)
            spacing = len(pos) ** (-1.0 / 3.0)  # unit box
            return {"R_peak_err": rp / ra - 1, "R_smooth_err": shock_radius_smoothed(pos, rho, spacing) / ra - 1,
                    "R_halfjump_err": shock_front(pos, rho) / ra - 1, "peak_rho": peak,
                    "u_min": float(g["InternalEnergy"][:].min())}
        if scene == "gresho":
            from gadgetpy.ic.gresho import l1_vphi

            return {"L1_vphi": l1_vphi(pos, vel)}
    raise ValueError(scene)


def read_collisionless(path, ptype=1):
    """(time, positions, velocities, masses) of one particle type of a snapshot, in float64."""
    with h5py.File(path, "r") as f:
        g = f[f"PartType{ptype}"]
        pos = g["Coordinates"][...].astype(np.float64)
        vel = g["Velocities"][...].astype(np.float64)
        if "Masses" in g:
            m = g["Masses"][...].astype(np.float64)
        else:
            m = np.full(len(pos), float(f["Header"].attrs["MassTable"][ptype]))
        t = float(f["Header"].attrs["Time"])
    return t, pos, vel, m


def lagrangian_radii(pos, m, fractions=(0.1, 0.5, 0.9)):
    """Radii about the centre of mass holding the given mass fractions."""
    com = np.average(pos, axis=0, weights=m)
    r = np.linalg.norm(pos - com, axis=1)
    order = np.argsort(r)
    cm = np.cumsum(m[order]) / m.sum()
    return np.array([r[order][np.searchsorted(cm, f)] for f in fractions])


def total_energy(pos, vel, m, eps, G):
    """K + W, W from the tree code at ErrTolForceAcc 0.001 (the run's softening)."""
    import gadgetpy.gravity as gravity

    _, pot = gravity.accelerations(pos, m, eps, G=G, errtol=0.001, potential=True)
    return 0.5 * np.dot(m, (vel * vel).sum(axis=1)) + 0.5 * np.dot(m, pot)


def zeldovich_lagrangian(x, growth, box):
    """q with x = q - growth sin(k q) / k (growth < 1: one solution), by Newton's method."""
    k = 2 * math.pi / box
    q = x.copy()
    for _ in range(50):
        f = q - growth * np.sin(k * q) / k - x
        f -= box * np.rint(f / box)
        q -= f / (1 - growth * np.cos(k * q))
    return q


def read_pancake(path):
    """(a, box, x, v_x, (length, mass, velocity units)) of a pancake snapshot, ordered by ID."""
    with h5py.File(path, "r") as f:
        t = next(k for k in (0, 1) if f"PartType{k}" in f)
        g = f[f"PartType{t}"]
        order = np.argsort(g["ParticleIDs"][...])
        units = [float(f["Parameters"].attrs[k]) for k in ("UnitLength_in_cm", "UnitMass_in_g",
                                                           "UnitVelocity_in_cm_per_s")]
        return (float(f["Header"].attrs["Time"]), float(f["Header"].attrs["BoxSize"]),
                g["Coordinates"][...][order, 0].astype(float), g["Velocities"][...][order, 0].astype(float), units)


def zeldovich_errors(first, later, caustic_redshift=1.0):
    """Largest position error (in wavelengths) and velocity error (in peak velocities) of the
    pancake snapshot ``later`` against the Zel'dovich solution, the Lagrangian coordinates from
    the snapshot ``first`` (before shell crossing); returns (a, dx, dv, q, x, v, x_ref, v_ref)."""
    from gadgetpy.ic.zeldovich import analytic
    from gadgetpy.units import Units

    a_c = 1 / (1 + caustic_redshift)
    a0, box, x0, _, units = read_pancake(first)
    hubble = Units(*units).H0
    q = zeldovich_lagrangian(x0, a0 / a_c, box)
    v_peak = hubble / a_c / (2 * math.pi / box)
    a, _, x, v, _ = read_pancake(later)
    x_ref, v_ref, _ = analytic(q, a, box, caustic_redshift=caustic_redshift, hubble=hubble)
    dx = np.abs(np.mod(x - x_ref + box / 2, box) - box / 2).max() / box
    dv = np.abs(v - v_ref).max() / v_peak
    return a, dx, dv, q / box, x / box, v / v_peak, x_ref / box, v_ref / v_peak


def read_gas(path, *names):
    """(time, box, {name: PartType0/<name>}) of a snapshot."""
    with h5py.File(path, "r") as f:
        g = f["PartType0"]
        return (float(f["Header"].attrs["Time"]), float(f["Header"].attrs["BoxSize"]),
                {k: g[k][...].astype(np.float64) for k in names})


def gresho_null_l1(pos, vel):
    """L1 of v_phi of the vortex gone (v = 0) in the same radial bins as l1_vphi: the error of the
    trivial answer, an upper bound any run that keeps the vortex must stay below."""
    from gadgetpy.ic.gresho import l1_vphi

    return l1_vphi(pos, np.zeros_like(vel))


def noh_errors(pos, vel, rho, u, t, box):
    """Noh (1987) implosion against the analytic solution (gamma 5/3, |v| = 1 inwards, rho0 = 1,
    centre at box / 2): shock at r_s = t / 3, inside rho = 64, v = 0; outside rho = (1 + t / r)^2,
    v_r = -1. Returns the L1 of rho / rho_exact - 1 over the infall region 1.5 r_s + 0.1 < r < 0.8
    (away from the smeared shock) and the same L1 of the unevolved state rho = 1 (``L1_infall_null``),
    the median infall v_r, the peak of the binned median density (40 bins to 3 r_s) and its radius,
    the median v_r inside r_s / 2, and whether u and rho are finite and u > 0 everywhere.
    Shared by scripts/noh_check.py and the validate scene."""
    x = pos - 0.5 * box
    r = np.linalg.norm(x, axis=1)
    vr = (x * vel).sum(axis=1) / np.maximum(r, 1e-300)
    rs = t / 3.0
    infall = (r > 1.5 * rs + 0.1) & (r < 0.8)
    inner = r < 0.5 * rs
    edges = np.linspace(0.0, 3.0 * rs, 41)
    which = np.digitize(r, edges) - 1
    medians = np.array([np.median(rho[which == b]) if np.any(which == b) else 0.0 for b in range(40)])
    peak = int(np.argmax(medians))
    exact = (1.0 + t / r[infall]) ** 2
    return {"L1_infall": float(np.mean(np.abs(rho[infall] / exact - 1.0))),
            "L1_infall_null": float(np.mean(np.abs(1.0 / exact - 1.0))),
            "vr_infall": float(np.median(vr[infall])), "peak_rho": float(medians[peak]),
            "r_peak": float(0.5 * (edges[peak] + edges[peak + 1])), "vr_inner": float(np.median(vr[inner])),
            "finite_positive": bool(np.all(np.isfinite(u)) and np.all(u > 0) and np.all(np.isfinite(rho)))}


def square_circle_fill(n=400):
    """Corner fill (gadgetpy.ic.square.corner_fill's regions 0.15 < |x|, |y| < 0.25 from the
    centre) of the square rounded to the circle of the same area (radius 0.5 / sqrt(pi)) at the
    same density: the area of the corner regions inside the circle over theirs (midpoint rule
    on n x n points, error O(1/n))."""
    s = 0.15 + (np.arange(n) + 0.5) * (0.1 / n)
    x, y = np.meshgrid(s, s)
    return float(np.mean(x * x + y * y < 0.25 / math.pi))


def square_errors(first, last):
    """(corner fill relative to the initial snapshot, std(P) / P0, max |P / P0 - 1|) of the
    hydrostatic square (gadgetpy.ic.square.square_metrics)."""
    from gadgetpy.ic.square import square_metrics

    _, _, g0 = read_gas(first, "Coordinates", "Masses")
    _, _, g1 = read_gas(last, "Coordinates", "Masses", "Pressure")
    return square_metrics(g1["Coordinates"], g1["Masses"], g1["Pressure"], g0["Coordinates"], g0["Masses"])


def kh_amplitudes(files):
    """(times, McNally et al.'s mode amplitudes M) of Kelvin-Helmholtz snapshots
    (gadgetpy.ic.kelvin_helmholtz.mode_amplitude)."""
    from gadgetpy.ic.kelvin_helmholtz import mode_amplitude

    ts, ms = [], []
    for s in files:
        t, _, g = read_gas(s, "Coordinates", "Velocities", "Masses", "Density")
        ts.append(t)
        ms.append(mode_amplitude(g["Coordinates"], g["Velocities"], g["Masses"], g["Density"]))
    return ts, ms


def kh_errors(files, fit=(0.3, 0.9)):
    """The run's growth rate fitted over ``fit`` over the linear initial-value problem's M(t) of
    the same seed fitted the same way (``growth_ratio``), the largest |ln(M / M_IVP)| in the fit
    window, and (times, M, M_IVP)."""
    from gadgetpy.ic.kelvin_helmholtz import growth_rate_fit, linear_mode_amplitude

    ts, ms = kh_amplitudes(files)
    window = [j for j, t in enumerate(ts) if fit[0] <= t <= fit[1]]
    if len(window) < 2:
        raise ValueError(f"{len(window)} snapshot(s) in the fit window {fit}: nothing to fit")
    lin = linear_mode_amplitude(ts)
    sigma, sigma_lin = growth_rate_fit(ts, ms, *fit), growth_rate_fit(ts, lin, *fit)
    worst = max(abs(math.log(ms[j] / lin[j])) for j in window)
    return {"growth_ratio": sigma / sigma_lin, "sigma": sigma, "sigma_ivp": sigma_lin,
            "max_abs_ln_M_over_ivp": worst}, (ts, ms, lin)


def evrard_errors(snapshot, nshell=4000):
    """Radial profiles of an Evrard snapshot against the 1D reference at the snapshot's time
    (gadgetpy.ic.evrard.profile_errors: L1 of ln rho, v_r and ln A over 12 log bins 0.05-0.8, the
    shock radii), and L1_v of the gas at rest (``L1_v_null``: mean |v_ref| over the same bins)."""
    from gadgetpy.ic.evrard import profile_errors, reference_profiles

    t, _, g = read_gas(snapshot, "Coordinates", "Velocities", "Density", "Pressure")
    err, tab = profile_errors(g["Coordinates"], g["Velocities"], g["Density"], g["Pressure"], t,
                              reference_profiles(t, nshell=nshell))
    err["L1_v_null"] = float(np.mean(np.abs(tab[:, 6])))
    return t, err, tab


# ---------------------------------------------------------------- black-hole boxes (issue 15)
def bh_details(out):
    """The black-hole details log of a run (OutputDir/blackhole_details.txt) as {column: array}, None
    when there is none or it is empty."""
    path = os.path.join(out, "blackhole_details.txt")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        names = f.readline()[2:].split()
        rows = [line.split() for line in f if not line.startswith("#")]
    if not rows:
        return None
    cols = list(zip(*rows))
    return {n: (np.array(c, dtype=np.uint64) if n in ("ID", "step", "ngb") else np.array(c, dtype=float))
            for n, c in zip(names, cols)}


def run_parameters(out):
    """The parameters a run used (OutputDir/used_parameters.yml)."""
    import yaml

    with open(os.path.join(out, "used_parameters.yml")) as f:
        return yaml.safe_load(f)


def bh_masses(path):
    """(gas masses, gas internal energies, black-hole masses, BH_Mass) of one snapshot."""
    with h5py.File(path, "r") as f:
        table = f["Header"].attrs["MassTable"]

        def m(t):
            g = f[f"PartType{t}"] if f"PartType{t}" in f else None
            if g is None:
                return np.zeros(0)
            return g["Masses"][...] if "Masses" in g else np.full(len(g["ParticleIDs"]), table[t])
        return m(0), f["PartType0/InternalEnergy"][...], m(5), f["PartType5/BH_Mass"][...]


def _code_gravity(par):
    from gadgetpy.units import GRAVITY

    lu, mu, vu = par["UnitLength_in_cm"], par["UnitMass_in_g"], par["UnitVelocity_in_cm_per_s"]
    return GRAVITY * mu * (lu / vu) ** 2 / lu**3


def bondi_checks(out):
    """The Bondi box (params/bh_bondi.yml: a black hole at rest in a uniform, static gas), written out
    independently of the module (Springel, Di Matteo & Hernquist 2005, eq. 1). Returns (metrics,
    checks [(quantity, reference, value, error, tolerance, why)]):
    - the first step's rate against 4 pi alpha G^2 M^2 rho / c_s^3 with the medium's rho and c_s (the
      initial snapshot's mean density and u): 1% (issue 15; the black hole's kernel estimate of a
      lattice's density is what differs);
    - every step's Bondi rate against the formula on the logged rho, c_s, v and the BH_Mass at the
      step's start: 1e-10 (round-off);
    - the dynamical mass gained against the gas mass swallowed: 1e-12 of the gas mass (round-off);
    - BH_Mass - dynamical mass at the end: 3 gas-particle masses (swallowing draws whole particles
      with an expected mass equal to the deficit at every step: a fluctuation of about one)."""
    import glob

    d = bh_details(out)
    snaps = sorted(glob.glob(os.path.join(out, "snapshot_*.hdf5")))
    if d is None or len(snaps) < 2:
        raise ValueError(f"no black-hole details or fewer than two snapshots in {out}")
    par = run_parameters(out)
    G = _code_gravity(par)
    alpha, eps_r, gamma = par["BlackHoleAccretionFactor"], par["BlackHoleRadiativeEfficiency"], par["GAMMA"]
    box = par["BoxSize"]
    m_gas0, u0, m_bh0, bhm0 = bh_masses(snaps[0])
    m_gas1, _, m_bh1, bhm1 = bh_masses(snaps[-1])
    rho = math.fsum(m_gas0) / box**3
    c_s = math.sqrt(gamma * (gamma - 1.0) * float(np.mean(u0)))
    m_before = d["BH_Mass"] - (1.0 - eps_r) * d["Mdot"] * d["dt"]

    def bondi(m, r, c, v):
        return 4.0 * math.pi * alpha * G**2 * m**2 * r / (c**2 + v**2) ** 1.5

    first = bondi(m_before[0], rho, c_s, 0.0)
    logged = np.array([bondi(*x) for x in zip(m_before, d["rho"], d["c_s"], d["v_rel"])])
    formula_err = float(np.max(np.abs(d["Mdot_Bondi"] / logged - 1.0)))
    swallowed = math.fsum(m_gas0) - math.fsum(m_gas1)
    gained = math.fsum(m_bh1) - math.fsum(m_bh0)
    excess = float(bhm1.sum() - m_bh1.sum()) / float(np.mean(m_gas0))
    m = {"Mdot_first_err": float(d["Mdot"][0] / first - 1), "Mdot_Bondi_formula_err": formula_err,
         "mass_gained_err": (gained - swallowed) / math.fsum(m_gas0), "BH_Mass_excess_particles": excess,
         "rho_bh_over_medium": float(np.mean(d["rho"]) / rho), "swallowed_particles": float(len(m_gas0) - len(m_gas1))}
    checks = [
        ("first-step Mdot", "4 pi alpha G^2 M^2 rho / c_s^3 (medium)", float(d["Mdot"][0]), m["Mdot_first_err"], 0.01,
         "1% (issue 15: the black hole's kernel estimate of the lattice's density is what differs)"),
        ("every step's Mdot_Bondi", "formula with the logged rho, c_s, v", float(len(logged)), formula_err, 1e-10,
         "round-off"),
        ("dynamical mass gained", "gas mass swallowed", gained, m["mass_gained_err"], 1e-12, "round-off"),
        ("BH_Mass - dynamical mass (end)", "0, in gas-particle masses", float(bhm1.sum() - m_bh1.sum()), excess, 3.0,
         "3 particle masses: swallowing draws whole particles with the expected mass of the deficit"),
    ]
    return m, checks


def salpeter_time(par):
    """The e-folding time of Eddington-limited growth in code time, t_S = eps_r sigma_T c / (4 pi G m_p
    f_Edd (1 - eps_r)) (GADGET-3's convention: Mdot = f_Edd 4 pi G M m_p / (eps_r sigma_T c), BH_Mass
    grows by (1 - eps_r) Mdot dt), and the Eddington rate per unit mass (code time)."""
    from gadgetpy.units import CLIGHT, GRAVITY, PROTONMASS, THOMPSON

    t_unit = par["UnitLength_in_cm"] / par["UnitVelocity_in_cm_per_s"]
    eps_r, f_edd = par["BlackHoleRadiativeEfficiency"], par["BlackHoleEddingtonFactor"]
    edd_per_mass = 4 * math.pi * GRAVITY * PROTONMASS / (eps_r * THOMPSON * CLIGHT) * t_unit
    return 1.0 / ((1.0 - eps_r) * f_edd * edd_per_mass), f_edd * edd_per_mass


def eddington_checks(out):
    """The Eddington box (params/bh_eddington.yml). Returns (metrics, checks):
    - every step's rate against f_Edd Mdot_Edd of the BH_Mass at the step's start: 1e-10 (round-off),
      and the cap binding (the Bondi rate above it on every step);
    - the final BH_Mass against the product of the per-step factors 1 + dt_k / t_S: 1e-10;
    - the measured e-folding time ln(M_end / M_0) / (t_end - t_0) against t_S: t_S / t_measured - 1 is
      the steps' mean of ln(1 + x) / x - 1 (x = dt / t_S), in [-x / 2, 0]: tolerance x / 2 at the
      largest step, plus 1e-9."""
    d = bh_details(out)
    if d is None or len(d["Mdot"]) < 2:
        raise ValueError(f"no black-hole details in {out}")
    par = run_parameters(out)
    eps_r = par["BlackHoleRadiativeEfficiency"]
    t_s, cap_per_mass = salpeter_time(par)
    m_before = d["BH_Mass"] - (1.0 - eps_r) * d["Mdot"] * d["dt"]
    rate_err = float(np.max(np.abs(d["Mdot"] / (cap_per_mass * m_before) - 1.0)))
    m0, m1 = m_before[0], d["BH_Mass"][-1]
    product = m0 * math.prod(1.0 + d["dt"] / t_s)
    t0, t1 = d["time"][0] - d["dt"][0], d["time"][-1]
    efold = (t1 - t0) / math.log(m1 / m0)
    x = float(np.max(d["dt"])) / t_s
    ratio = float(np.min(d["Mdot_Bondi"] / d["Mdot_Eddington"]))
    m = {"rate_err": rate_err, "bondi_over_eddington_min": ratio, "product_err": float(m1 / product - 1.0),
         "efold_err": float(t_s / efold - 1.0), "efolds": float(math.log(m1 / m0)), "t_salpeter": t_s,
         "dt_max_over_tS": x}
    checks = [
        ("Mdot / (f_Edd Mdot_Edd)", "1 on every step (the cap binds)", float(len(d["Mdot"])), rate_err, 1e-10,
         "round-off"),
        ("Bondi / Eddington (smallest)", "> 1: the cap must bind", ratio, 0.0 if ratio > 1 else 1.0, 0.0,
         "the scene's premise (cold dense gas)"),
        ("BH_Mass at the end", "M_0 prod_k (1 + dt_k / t_S)", float(m1), m["product_err"], 1e-10, "round-off"),
        ("e-folding time", "t_S = eps_r sigma_T c / (4 pi G m_p (1 - eps_r))", efold, m["efold_err"], 0.5 * x + 1e-9,
         "the discrete growth's bias: mean of ln(1 + x) / x - 1 over the steps lies in [-x / 2, 0], x = dt / t_S"),
    ]
    return m, checks


# ---------------------------------------------------------------- cooling box (issue 13)
def cooling_reference_time(nH, T0, T_end, z, Z, uvb, exact_tables):
    """Time [s] for a one-zone gas at n_H to cool from T0 to T_end: solve_ivp (Radau, rtol 1e-10) on
    du/dt = Lambda_net(u) / rho in cgs with the exact KWH96 formulas (``CoolingTables(exact_rates=
    True)``), stopped by an event at u(T_end) (the equilibrium specific energy at T_end)."""
    from scipy.integrate import solve_ivp

    from gadgetpy.cooling import cooling_time, equilibrium_abundances, gas_state
    from gadgetpy.units import PROTONMASS, Units

    rho = nH * PROTONMASS / exact_tables.X
    u0 = equilibrium_abundances(T0, nH, z, exact_tables, metallicity=Z, uvb=uvb)["u"][0]
    u_end = equilibrium_abundances(T_end, nH, z, exact_tables, metallicity=Z, uvb=uvb)["u"][0]
    unit_cgs = Units(1.0, 1.0, 1.0)
    ne = [1.0]

    def rhs(t, y):
        s = gas_state(np.array([y[0]]), rho, z, Z, exact_tables, unit_cgs, ne_guess=ne[0], uvb=uvb)
        ne[0] = s["ne"][0]
        return [s["du_dt"][0]]

    def hit(t, y):
        return y[0] - u_end

    hit.terminal = True
    hit.direction = -1
    tc = cooling_time(np.array([u0]), rho, z, Z, exact_tables, unit_cgs, uvb=uvb)[0]
    sol = solve_ivp(rhs, (0.0, 1e4 * tc), [u0], method="Radau", rtol=1e-10, atol=1e-12 * u_end, events=hit,
                    first_step=1e-6 * tc)
    return sol.t_events[0][0] if len(sol.t_events[0]) else np.nan


COOLING_BOX_NH, COOLING_BOX_T0, COOLING_BOX_TEND = 1.0, 1e6, 3e4  # params/cooling_box.yml


def cooling_box_errors(out):
    """The cooling box's time to cool from 1e6 K to 3e4 K, read off the run's energy log (the
    thermal energy per unit mass at every step, linear in log u between steps), against
    cooling_reference_time. Returns (metrics, (t [code], u [code]), u_end [code])."""
    from gadgetpy.cooling import CoolingTables, equilibrium_abundances
    from gadgetpy.units import PROTONMASS, Units

    par = run_parameters(out)
    units = Units(par["UnitLength_in_cm"], par["UnitMass_in_g"], par["UnitVelocity_in_cm_per_s"])
    tables = CoolingTables(treecool_file=None)
    t_ref = cooling_reference_time(COOLING_BOX_NH, COOLING_BOX_T0, COOLING_BOX_TEND, 0.0, 0.0, False,
                                   CoolingTables(treecool_file=None, exact_rates=True)) / units.time
    rho = COOLING_BOX_NH * PROTONMASS / tables.X / units.density
    with open(os.path.join(out, "energy.txt")) as f:
        columns = f.readline().split("columns:")[1].split()
    log = np.loadtxt(os.path.join(out, "energy.txt"), ndmin=2)
    t, u = log[:, 0], log[:, columns.index("thermal")] / (rho * float(par["BoxSize"]) ** 3)
    u_end = equilibrium_abundances(COOLING_BOX_TEND, COOLING_BOX_NH, 0.0, tables, uvb=False)["u"][0] / \
        units.specific_energy
    k = int(np.argmax(u < u_end))
    t_cross = np.nan if k == 0 else t[k - 1] + (t[k] - t[k - 1]) * np.log(u[k - 1] / u_end) / np.log(u[k - 1] / u[k])
    m = {"t_cool_err": float(t_cross / t_ref - 1), "t_cool_myr": float(t_cross * units.time / 3.15576e13),
         "t_ref_myr": float(t_ref * units.time / 3.15576e13), "t_ref": float(t_ref)}
    return m, (t, u), u_end
