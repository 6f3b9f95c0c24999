"""The validation scenes: each a scene file of params/, the resolutions it is run at, the keys
that set the resolution, its error metric against the analytic or published reference, the
tolerance with where it comes from, and the plot of the solution against the reference.

A check is (quantity, reference, value, error, tolerance, why): it passes when
|error| <= tolerance (scripts/verdict.py's rule). Only bounds derived from an analytic or
published reference are checks; a figure for which no bound is derived yet is a scene's
``reported`` entry, shown against its stored figure, with no verdict. Where the only derivable
bound is the error of the trivial answer (the vortex gone, the square rounded to a circle, the
mode not growing, the gas at rest), that "null bound" is the check, and the scene's doc says so.
"""
import glob
import math
import os
from dataclasses import dataclass, field  # noqa: F401

import numpy as np

from gadgetpy.validate import metrics


@dataclass
class Scene:
    name: str
    yml: str  # params/<yml>
    quick: tuple  # resolutions of --quick (tiny)
    full: tuple  # resolutions of the full run
    unit: str  # what a resolution counts ("particles per side", "particles")
    overrides: object  # f(n, quick) -> {key: value}: the resolution and what follows from it
    evaluate: object  # f(outdir, n) -> (metrics {name: value}, checks [(quantity, ref, value, error, tol, why)])
    plot: object = None  # f(outdir, n, ax): solution against reference
    primary: str = ""  # the metric shown in the summary (and the convergence order)
    doc: str = ""
    lattice: bool = True  # resolutions are lattice sides: the report gives the convergence order
    extra: dict = field(default_factory=dict)
    # figures with no derived bound yet: (quantity, metric key, what it is compared with), shown
    # against the stored figure (docs/validation_references.json) only, no verdict
    reported: tuple = ()


def snapshots(outdir):
    return sorted(glob.glob(os.path.join(outdir, "snapshot_*.hdf5")))


# ---------------------------------------------------------------- Sod
SOD_GADGET4_N24 = {"L1_rho": 0.0221, "L1_v": 0.0405, "L1_P": 0.0272}  # docs/reference/PEERS.md


def _sod_overrides(n, quick):
    return {"InitCondGenerator": f"sod --n {n} --gamma 1.4"}


def _sod_evaluate(outdir, n):
    m = metrics.sph_metric("sod", snapshots(outdir)[-1])
    scale = max(1.0, 24.0 / n)
    why = ("GADGET-4's L1 on the same tube at n = 24 (docs/reference/PEERS.md), scaled by 24 / n below n = 24: "
           "a shock-capturing scheme converges at most at first order in the particle spacing on a "
           "discontinuous solution")
    checks = [(f"{k} (mean |x - exact|)", "exact Riemann solution", m[k], m[k], SOD_GADGET4_N24[k] * scale, why)
              for k in ("L1_rho", "L1_v", "L1_P")]
    return m, checks


def _sod_plot(outdir, n, ax):
    import h5py

    from gadgetpy.ic.sod import exact_solution

    with h5py.File(snapshots(outdir)[-1], "r") as f:
        x = f["PartType0/Coordinates"][:, 0]
        rho = f["PartType0/Density"][:]
        t = float(f["Header"].attrs["Time"])
    sel = (x > 0.5) & (x < 1.5)
    ax.plot(x[sel], rho[sel], ".", ms=1.5, alpha=0.5, label=f"n = {n}")
    if not ax.lines[:-1]:
        xs = np.linspace(0.5, 1.5, 801)
        ax.plot(xs, exact_solution((xs - 1.0) / t)[0], "k-", lw=1, label="exact")
    ax.set_xlabel("x")
    ax.set_ylabel("density")


# ---------------------------------------------------------------- Sedov
def _sedov_overrides(n, quick):
    return {"InitCondGenerator": f"sedov --n {n} --ninject 32"}


def _sedov_evaluate(outdir, n):
    m = metrics.sph_metric("sedov", snapshots(outdir)[-1])
    if n >= 24:
        tol = max(0.03, 1.4 / n)
        why = ("from n = 24 on first order in the lattice spacing: 1.4 / n (tests/sph/test_runs.py: |error| x n at "
               "most 127% at n = 24, 32, 48; scripts/sedov_check.py's 1.25 / n is below the 24^3 smoothed radius' "
               "-5.28%), 3% (issue 5) from n = 47 on")
    else:
        # below n = 24 the 1/n rule was never measured (n = 16: -7.8%): the bound is
        # the resolution itself, the front smeared over one kernel support h = (3 N_ngb / 4 pi)^(1/3) dx
        tol = (3 * 64 / (4 * math.pi)) ** (1 / 3) / n / 0.4585
        why = ("below n = 24 one kernel support over the radius, h / R = (3 x 64 / 4 pi)^(1/3) / (n R), R = 0.4585: "
               "the SPH front is smeared over h (the 1.4 / n rule holds from n = 24 on)")
    checks = [("R, peak of binned density", "Sedov-Taylor R(t) = 1.1517 (E t^2/rho0)^(1/5)", m["R_peak_err"] + 1,
               m["R_peak_err"], tol, why),
              ("R, middle of the jump", "Sedov-Taylor R(t)", m["R_halfjump_err"] + 1, m["R_halfjump_err"], tol, why),
              ("R, peak of smoothed profile", "Sedov-Taylor R(t)", m["R_smooth_err"] + 1, m["R_smooth_err"], tol, why),
              ("min InternalEnergy > 0", "0", m["u_min"], 0.0 if m["u_min"] > 0 else 1.0, 0.0, "positivity")]
    return m, checks


def _sedov_plot(outdir, n, ax):
    import h5py

    from gadgetpy.ic.sedov import analytic_radius

    with h5py.File(snapshots(outdir)[-1], "r") as f:
        pos = f["PartType0/Coordinates"][:]
        rho = f["PartType0/Density"][:]
        t = float(f["Header"].attrs["Time"])
    r = np.linalg.norm(np.mod(pos - 0.5 + 0.5, 1.0) - 0.5, axis=1)
    ax.plot(r, rho, ".", ms=1, alpha=0.4, label=f"n = {n}")
    ax.axvline(analytic_radius(t), color="k", lw=1)
    ax.set_xlim(0, 0.7)
    ax.set_xlabel("r (line: analytic shock radius)")
    ax.set_ylabel("density")


# ---------------------------------------------------------------- Plummer
def _plummer_tend(quick):
    from gadgetpy.ic.plummer import HENON_A, crossing_time

    return (1.0 if quick else 2.0) * crossing_time(HENON_A)


def _plummer_overrides(n, quick):
    t_end = _plummer_tend(quick)
    return {"InitCondGenerator": f"plummer --n {n} --seed 42", "TimeMax": t_end, "TimeBetSnapshot": t_end,
            "MaxSizeTimestep": 0.06}


def _plummer_evaluate(outdir, n):
    from gadgetpy.ic.plummer import HENON_A, lagrangian_radius

    files = snapshots(outdir)
    t0, p0, v0, m0 = metrics.read_collisionless(files[0])
    t1, p1, v1, m1 = metrics.read_collisionless(files[-1])
    e0, e1 = metrics.total_energy(p0, v0, m0, 0.02, 1.0), metrics.total_energy(p1, v1, m1, 0.02, 1.0)
    r_half = lagrangian_radius(0.5, HENON_A)
    r1 = metrics.lagrangian_radii(p1, m1, (0.5,))[0]
    # sampling scatter of the half-mass radius: sqrt(f (1 - f) / N) / f of the mass, over
    # d ln M / d ln r = 3 a^2 / (r^2 + a^2) = 1.11 at r_half (tests/gravity/test_plummer_scene.py)
    sigma = math.sqrt(0.25 / n) / 0.5 / 1.11
    m = {"r_half_err": r1 / r_half - 1, "energy_err": e1 / e0 - 1}
    checks = [("r_half(t_end) / r_half(Plummer) - 1", "analytic equilibrium r_half = 1.305 a", r1,
               m["r_half_err"], 3.3 * sigma, f"3.3 sigma of the sampling scatter, sigma = 1.27% sqrt(5000 / N) = {sigma:.3g}"),
              ("E(t_end) / E(0) - 1", "energy conservation", e1, m["energy_err"], 0.005,
               "0.5% (scripts/plummer_check.py; leapfrog and tree errors per crossing time do not grow as N falls)")]
    return m, checks


def _plummer_plot(outdir, n, ax):
    from gadgetpy.ic.plummer import HENON_A

    _, p, _, mass = metrics.read_collisionless(snapshots(outdir)[-1])
    com = np.average(p, axis=0, weights=mass)
    r = np.sort(np.linalg.norm(p - com, axis=1))
    ax.loglog(r, np.arange(1, len(r) + 1) / len(r), "-", lw=1, label=f"N = {n}")
    if len(ax.lines) == 1:
        rs = np.logspace(-2, 1.3, 200)
        ax.loglog(rs, rs**3 / (rs**2 + HENON_A**2) ** 1.5, "k--", lw=1, label="Plummer")
    ax.set_xlabel("r")
    ax.set_ylabel("M(<r) / M at t_end")


# ---------------------------------------------------------------- Zel'dovich pancake
def _zeldovich_overrides(n, quick):
    box, z_i = 64000.0, 50.0
    a0 = 1 / (1 + z_i)
    return {"InitCondGenerator": f"zeldovich --n {n} --box {box:g} --redshift {z_i:g} --caustic-redshift 1 "
                                 "--temperature 100",
            "TimeBegin": a0, "TimeOfFirstSnapshot": a0, "TimeMax": 0.25, "TimeBetSnapshot": 0.25 / a0 * (1 + 1e-9),
            "MaxSizeTimestep": 0.05, "SofteningComovingClass0": box / n / 30, "SofteningMaxPhysClass0": box / n / 30,
            "TypeOfOpeningCriterion": 0, "MaxNumNgbDeviation": 1}


def _zeldovich_evaluate(outdir, n):
    files = snapshots(outdir)
    a, dx, dv = metrics.zeldovich_errors(files[0], files[-1])[:3]
    why = "issue 4's standard (scripts/zeldovich_check.py: 1e-3 of the wavelength, 2% of the peak velocity)"
    m = {"dx_max": dx, "dv_max": dv, "a": a}
    return m, [(f"max |x - x_ZA| / lambda at a = {a:.3g}", "Zel'dovich solution", dx, dx, 1e-3, why),
               (f"max |v - v_ZA| / v_peak at a = {a:.3g}", "Zel'dovich solution", dv, dv, 0.02, why)]


def _zeldovich_plot(outdir, n, ax):
    files = snapshots(outdir)
    a, _, _, q, x, v, x_ref, v_ref = metrics.zeldovich_errors(files[0], files[-1])
    order = np.argsort(x_ref)
    ax.plot(x, v, ".", ms=2, label=f"n = {n}")
    if len(ax.lines) == 1:
        ax.plot(x_ref[order], v_ref[order], "k-", lw=1, label=f"Zel'dovich, a = {a:.3g}")
    ax.set_xlabel("x / lambda")
    ax.set_ylabel("v / v_peak")


# ---------------------------------------------------------------- Gresho-Chan vortex
NULL_WHY = ("null bound: the error of the trivial answer ({}), computed on the same particles; a derived bound "
            "on SPH's own error does not exist yet (no published SPH figure on this set-up: "
            "docs/reference/TEST_PROBLEMS.md), so the run's figures are reported against the stored ones")


def _gresho_overrides(n, quick):
    return {"InitCondGenerator": f"gresho --n {n} --z-bits 3", "TimeMax": 1.0, "TimeBetSnapshot": 1.0}


def _gresho_evaluate(outdir, n):
    _, _, g = metrics.read_gas(snapshots(outdir)[-1], "Coordinates", "Velocities")
    m = metrics.sph_metric("gresho", snapshots(outdir)[-1])
    m["L1_vphi_null"] = metrics.gresho_null_l1(g["Coordinates"], g["Velocities"])
    return m, [("L1 v_phi (40 bins to r = 0.5)", "stationary analytic v_phi(r)", m["L1_vphi"], m["L1_vphi"],
                m["L1_vphi_null"], NULL_WHY.format("the vortex gone, v = 0"))]


def _gresho_plot(outdir, n, ax):
    from gadgetpy.ic.gresho import v_phi

    _, _, g = metrics.read_gas(snapshots(outdir)[-1], "Coordinates", "Velocities")
    d = g["Coordinates"][:, :2] - 0.5
    r = np.hypot(d[:, 0], d[:, 1])
    vphi = (d[:, 0] * g["Velocities"][:, 1] - d[:, 1] * g["Velocities"][:, 0]) / np.maximum(r, 1e-300)
    ax.plot(r, vphi, ".", ms=1, alpha=0.4, label=f"n = {n}")
    if len(ax.lines) == 1:
        rs = np.linspace(0, 0.5, 501)
        ax.plot(rs, v_phi(rs), "k-", lw=1, label="analytic")
    ax.set_xlim(0, 0.5)
    ax.set_xlabel("r")
    ax.set_ylabel("v_phi at t = 1")


# ---------------------------------------------------------------- Noh implosion
def _noh_overrides(n, quick):
    return {"InitCondGenerator": f"noh --n {n}", "TimeMax": 0.6, "TimeBetSnapshot": 0.6}


def _noh_evaluate(outdir, n):
    t, box, g = metrics.read_gas(snapshots(outdir)[-1], "Coordinates", "Velocities", "Density", "InternalEnergy")
    e = metrics.noh_errors(g["Coordinates"], g["Velocities"], g["Density"], g["InternalEnergy"], t, box)
    rs = t / 3.0
    m = {"L1_infall": e["L1_infall"], "L1_infall_null": e["L1_infall_null"], "vr_infall_err": e["vr_infall"] + 1.0,
         "peak_rho_over_64": e["peak_rho"] / 64.0, "r_peak_over_rs": e["r_peak"] / rs, "vr_inner": e["vr_inner"]}
    ok = e["finite_positive"]
    return m, [("L1 infall density, 1.5 r_s + 0.1 < r < 0.8", "(1 + t / r)^2", e["L1_infall"], e["L1_infall"],
                e["L1_infall_null"], NULL_WHY.format("the gas unmoved, rho = 1")),
               ("u > 0 and u, rho finite", "everywhere", float(ok), 0.0 if ok else 1.0, 0.0, "positivity")]


def _noh_plot(outdir, n, ax):
    from gadgetpy.ic.noh import analytic_density

    t, box, g = metrics.read_gas(snapshots(outdir)[-1], "Coordinates", "Density")
    r = np.linalg.norm(g["Coordinates"] - 0.5 * box, axis=1)
    ax.semilogy(r, g["Density"], ".", ms=1, alpha=0.3, label=f"n = {n}")
    if len(ax.lines) == 1:
        rs = np.linspace(1e-3, 0.8, 800)
        ax.semilogy(rs, analytic_density(rs, t), "k-", lw=1, label=f"analytic, t = {t:g}")
    ax.set_xlim(0, 0.8)
    ax.set_xlabel("r")
    ax.set_ylabel("density")


# ---------------------------------------------------------------- hydrostatic square
def _square_overrides(n, quick):
    return {"InitCondGenerator": f"square --n {n} --z-bits 3", "TimeMax": 1.0, "TimeBetSnapshot": 1.0,
            "PRESSURE_ENTROPY_SPH": True}


def _square_evaluate(outdir, n):
    files = snapshots(outdir)
    fill, sp, mp = metrics.square_errors(files[0], files[-1])
    circle = metrics.square_circle_fill()
    m = {"corner_fill": fill, "std_P_over_P0": sp, "max_abs_P_over_P0_minus_1": mp, "circle_fill": circle}
    return m, [("corner fill (1 = the square at rest)", "1 (hydrostatic: no motion)", fill, 1.0 - fill, 1.0 - circle,
                NULL_WHY.format(f"the square rounded to the circle of its area, corner fill {circle:.3f}"))]


def _square_plot(outdir, n, ax):
    from matplotlib.patches import Rectangle

    _, _, g = metrics.read_gas(snapshots(outdir)[-1], "Coordinates", "Masses")
    heavy = g["Masses"] > 1.5 * g["Masses"].min()
    p = g["Coordinates"][heavy]
    off = 0.0 if not ax.lines else 1.05  # resolutions side by side
    ax.plot(p[:, 0] + off, p[:, 1], ".", ms=1, label=f"n = {n}")
    ax.add_patch(Rectangle((0.25 + off, 0.25), 0.5, 0.5, fill=False, color="k", lw=0.8))
    ax.set_aspect("equal")
    ax.set_xlabel("x (heavy particles at t = 1; line: the initial square)")
    ax.set_ylabel("y")


# ---------------------------------------------------------------- Kelvin-Helmholtz
KH_FIT = (0.3, 0.9)


def _kh_overrides(n, quick):
    # the scene file's TimeMax 1.5 even though the fit ends at 0.9: the integer timeline spans
    # TimeBegin..TimeMax, so another TimeMax gives other step sizes, and at n = 64 the seeded mode is
    # swamped by particle noise from t ~ 0.4 on (docs/benchmarks.md), which makes M(t) there depend
    # on them (measured at n = 64: growth ratio -0.35 with TimeMax 0.9, -0.26 with the scene's 1.5;
    # docs/benchmarks.md's +0.58 is an earlier code's run)
    return {"InitCondGenerator": f"kelvin_helmholtz --n {n} --z-bits 4", "TimeBetSnapshot": 0.05}


def _kh_evaluate(outdir, n):
    m, _ = metrics.kh_errors(snapshots(outdir), KH_FIT)
    return m, [(f"growth rate fitted over {KH_FIT[0]}-{KH_FIT[1]} / linear IVP's", "linear initial-value problem, "
                "same seed, fitted the same way", m["growth_ratio"], m["growth_ratio"] - 1.0, 1.0,
                NULL_WHY.format("the mode not growing, ratio 0").replace(
                    "no published SPH figure on this set-up", "McNally et al. 2012 give SPH's shortfall only "
                    "qualitatively; their 4096^2 Pencil curve is not stored here"))]


def _kh_plot(outdir, n, ax):
    _, (ts, ms, lin) = metrics.kh_errors(snapshots(outdir), KH_FIT)
    ax.semilogy(ts, ms, "o-", ms=2, lw=1, label=f"n = {n}")
    if len(ax.lines) == 1:
        ax.semilogy(ts, lin, "k-", lw=1, label="linear IVP")
    ax.axvspan(*KH_FIT, color="0.9", zorder=0)
    ax.set_xlabel("t (shaded: fit window)")
    ax.set_ylabel("mode amplitude M")


# ---------------------------------------------------------------- Evrard collapse
def _evrard_overrides(n, quick):
    return {"InitCondGenerator": f"evrard --n {n}", "TimeMax": 0.8, "TimeBetSnapshot": 0.8}


def _evrard_evaluate(outdir, n):
    _, err, _ = metrics.evrard_errors(snapshots(outdir)[-1])
    m = dict(err)
    m["r_shock_err"] = err["r_shock"] - err["r_shock_ref"]
    return m, [("L1 v_r, 12 log bins 0.05 < r < 0.8", "1D spherical reference (4000 shells)", err["L1_v"],
                err["L1_v"], err["L1_v_null"], NULL_WHY.format("the gas at rest, v = 0").replace(
                    "no published SPH figure on this set-up", "the published PPM profiles are not stored here"))]


def _evrard_plot(outdir, n, ax):
    _, _, tab = metrics.evrard_errors(snapshots(outdir)[-1])
    mid = np.sqrt(tab[:, 0] * tab[:, 1])
    ax.loglog(mid, tab[:, 3], "o-", ms=3, lw=1, label=f"N = {n}")
    if len(ax.lines) == 1:
        ax.loglog(mid, tab[:, 4], "k-", lw=1, label="1D reference")
    ax.set_xlabel("r")
    ax.set_ylabel("median density at t = 0.8")


# ---------------------------------------------------------------- sub-grid boxes: black holes, cooling
def _generator_with_n(yml, n):
    """The scene file's InitCondGenerator with --n n (the uniform boxes: the same medium, n^3 particles)."""
    import re

    import yaml

    with open(os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                           "params", yml)) as f:
        command = yaml.safe_load(f)["InitCondGenerator"]
    return re.sub(r"--n \d+", f"--n {n}", command)


def _bondi_overrides(n, quick):
    return {"InitCondGenerator": _generator_with_n("bh_bondi.yml", n)}


def _bondi_evaluate(outdir, n):
    return metrics.bondi_checks(outdir)


def _bh_plot(outdir, n, ax, key, reference):
    d = metrics.bh_details(outdir)
    ax.plot(d["time"], d[key], ".-", ms=2, lw=0.8, label=f"n = {n}")
    if len(ax.lines) == 1:
        t, ref = reference(d)
        ax.plot(t, ref, "k--", lw=1, label="analytic")
    ax.set_xlabel("t (code units)")


def _bondi_plot(outdir, n, ax):
    par = metrics.run_parameters(outdir)
    G, alpha, gamma = metrics._code_gravity(par), par["BlackHoleAccretionFactor"], par["GAMMA"]
    m_gas0, u0, _, _ = metrics.bh_masses(snapshots(outdir)[0])
    rho, c_s = m_gas0.sum() / par["BoxSize"] ** 3, math.sqrt(gamma * (gamma - 1) * float(np.mean(u0)))

    def reference(d):
        m = d["BH_Mass"] - (1.0 - par["BlackHoleRadiativeEfficiency"]) * d["Mdot"] * d["dt"]
        return d["time"], 4 * math.pi * alpha * G**2 * m**2 * rho / c_s**3

    _bh_plot(outdir, n, ax, "Mdot", reference)
    ax.set_ylabel("Mdot (dashed: Bondi, medium rho)")


def _eddington_overrides(n, quick):
    # quick: to t = 0.05 (one e-fold, 100 steps) instead of the scene file's 0.15; the checks are the same
    keys = {"InitCondGenerator": _generator_with_n("bh_eddington.yml", n)}
    return dict(keys, TimeMax=0.05, TimeBetSnapshot=0.05) if quick else keys


def _eddington_evaluate(outdir, n):
    return metrics.eddington_checks(outdir)


def _eddington_plot(outdir, n, ax):
    t_s, _ = metrics.salpeter_time(metrics.run_parameters(outdir))

    def reference(d):
        m0 = d["BH_Mass"][0] - (1.0 - metrics.run_parameters(outdir)["BlackHoleRadiativeEfficiency"]) * \
            d["Mdot"][0] * d["dt"][0]
        t0 = d["time"][0] - d["dt"][0]
        return d["time"], m0 * np.exp((d["time"] - t0) / t_s)

    _bh_plot(outdir, n, ax, "BH_Mass", reference)
    ax.set_yscale("log")
    ax.set_ylabel("BH_Mass (line: e-folding on the Salpeter time)")


def _cooling_overrides(n, quick):
    return {"InitCondGenerator": _generator_with_n("cooling_box.yml", n)}


def _cooling_evaluate(outdir, n):
    m, _, _ = metrics.cooling_box_errors(outdir)
    return m, [("time to cool 1e6 K -> 3e4 K", "one-zone solve_ivp (Radau, rtol 1e-10) of the same rates (KWH96)",
                m["t_cool_myr"], m["t_cool_err"], 0.03,
                "issue 13's 3%: the implicit update with steps of t_cool(1e6 K) / 100 is first order, 1.8% short "
                "in the one-zone test (tests/cooling/test_cooling_box.py), the reference converged to ~1e-9")]


def _cooling_plot(outdir, n, ax):
    m, (t, u), u_end = metrics.cooling_box_errors(outdir)
    ax.semilogy(t, u, "-", lw=1, label=f"n = {n}")
    if len(ax.lines) == 1:
        ax.axhline(u_end, color="0.6", lw=0.8)
        ax.axvline(m["t_ref"], color="k", lw=1, label="reference time to 3e4 K")
    ax.set_xlabel("t (code units; vertical line: the reference's time to 3e4 K)")
    ax.set_ylabel("u per unit mass (horizontal: u at 3e4 K)")


SCENES = {s.name: s for s in [
    Scene("sod", "sod.yml", (8, 12), (12, 24), "n (left lattice 2n x n x n)", _sod_overrides, _sod_evaluate, _sod_plot,
          "L1_rho", "Sod shock tube, gamma 1.4, t = 0.2: L1 of rho, v, P in 0.5 < x < 1.5"),
    Scene("sedov", "sedov.yml", (16, 24), (16, 24, 32), "particles per side", _sedov_overrides, _sedov_evaluate,
          _sedov_plot, "R_smooth_err", "Sedov-Taylor blast, E = 1 in 32 particles, t = 0.1: shock radius"),
    Scene("plummer", "plummer.yml", (500, 1000), (2000, 5000, 20000), "particles", _plummer_overrides,
          _plummer_evaluate, _plummer_plot, "energy_err",
          "Plummer sphere in equilibrium (Henon units), 1 (quick) or 2 crossing times: r_half, energy", lattice=False),
    # 8^3 and 12^3 miss issue 4's standard (measured dx 2.2e-3 / 2.0e-3, dv 6.3% / 4.8%): the force of a
    # coarse lattice on its fundamental mode is too strong (8^3: +1.56%, tests/core/test_linear_growth.py)
    Scene("zeldovich", "zeldovich_pancake.yml", (16,), (16, 32), "particles per side", _zeldovich_overrides,
          _zeldovich_evaluate, _zeldovich_plot, "dx_max",
          "Zel'dovich pancake in gas (EdS, z_i = 50, caustic at z = 1), to a_c / 2: positions and velocities"),
    Scene("gresho", "gresho.yml", (16,), (16, 32), "particles across x and y (slab n x n x n/8)", _gresho_overrides,
          _gresho_evaluate, _gresho_plot, "L1_vphi",
          "Gresho-Chan vortex, gamma 5/3, t = 1: L1 of v_phi in 40 radial bins against the stationary profile. "
          "No derived bound on SPH's error: the check is the null bound (the vortex gone); the L1 is reported "
          "against the stored figure"),
    Scene("noh", "noh.yml", (16,), (16, 24, 32), "particles per side (box 2)", _noh_overrides, _noh_evaluate, _noh_plot,
          "L1_infall",
          "Noh implosion, gamma 5/3, t = 0.6 (r_s = 0.2): infall density, post-shock density and shock radius "
          "against the analytic solution. Derived checks: positivity and the null bound on the infall density "
          "(the gas unmoved); no bound is derived yet for the post-shock figures (SPH's wall heating and shock "
          "width), which are reported against the stored ones",
          reported=(("median infall v_r + 1", "vr_infall_err", "v_r = -1"),
                    ("peak binned density / 64", "peak_rho_over_64", "64 (post-shock)"),
                    ("radius of the density peak / r_s", "r_peak_over_rs", "r_s = t / 3"),
                    ("median v_r inside r_s / 2", "vr_inner", "0 (at rest)"))),
    Scene("square", "square.yml", (16,), (16, 32), "particles across x and y (slab n x n x n/8)", _square_overrides,
          _square_evaluate, _square_plot, "corner_fill",
          "hydrostatic square (Saitoh & Makino 2013), pressure-entropy SPH (the scene file's density-entropy "
          "rounds it: docs/benchmarks.md), t = 1: corner fill and pressure scatter against the state at rest. "
          "Derived check: the null bound (the circle of the same area); the pressure scatter is reported against "
          "the stored figures", lattice=False,
          reported=(("std(P) / P0", "std_P_over_P0", "0 (uniform P = 2.5)"),
                    ("max |P / P0 - 1|", "max_abs_P_over_P0_minus_1", "0"))),
    Scene("kelvin_helmholtz", "kelvin_helmholtz.yml", (32,), (32, 64), "particles across x and y (slab n x n x n/16)",
          _kh_overrides, _kh_evaluate, _kh_plot, "growth_ratio",
          "Kelvin-Helmholtz (McNally et al. 2012), pressure-entropy, to t = 1.5: the seeded mode's amplitude against "
          "the linear initial-value problem of the same seed. Derived check: the null bound (the mode not growing); "
          "the amplitude's departure from the IVP is reported against the stored figure", lattice=False,
          reported=(("max |ln(M / M_IVP)| over 0.3-0.9", "max_abs_ln_M_over_ivp", "0 (the linear IVP)"),)),
    Scene("evrard", "evrard.yml", (3000,), (3000, 10000), "particles", _evrard_overrides, _evrard_evaluate,
          _evrard_plot, "L1_lnrho",
          "Evrard collapse (gravity + SPH), t = 0.8: radial profiles in 12 log bins 0.05 < r < 0.8 against the 1D "
          "spherical reference (gadgetpy.ic.evrard.reference_profiles, 4000 shells). Derived check: the null bound "
          "on v_r (the gas at rest); the profile errors and the shock radius are reported against the stored "
          "figures",
          lattice=False,
          reported=(("L1 ln rho", "L1_lnrho", "1D reference"), ("L1 ln A", "L1_lnA", "1D reference"),
                    ("shock radius - reference's", "r_shock_err", "1D reference, r = 0.137"))),
]}

SCENES.update({s.name: s for s in [
    Scene("bh_bondi", "bh_bondi.yml", (8,), (8, 16), "gas particles per side (1 kpc box)", _bondi_overrides,
          _bondi_evaluate, _bondi_plot, "Mdot_first_err",
          "Bondi accretion: a black hole of 1e6 Msun at rest in uniform static gas (n_H = 1 cm^-3, c_s = 10 km/s, "
          "no gravity, no feedback), t = 0.02: the accretion rate against 4 pi G^2 M^2 rho / c_s^3 of the medium, "
          "and the mass bookkeeping of swallowing", lattice=False),
    Scene("bh_eddington", "bh_eddington.yml", (8,), (8, 12), "gas particles per side (1 kpc box)",
          _eddington_overrides, _eddington_evaluate, _eddington_plot, "efold_err",
          "Eddington-limited growth: a black hole of 1e7 Msun in cold dense gas (n_H = 100 cm^-3), t = 0.15: the "
          "capped rate and the e-folding of BH_Mass against the Salpeter time t_S = eps_r sigma_T c / "
          "(4 pi G m_p (1 - eps_r)) = 0.0512", lattice=False),
    Scene("cooling_box", "cooling_box.yml", (6,), (6, 16), "particles per side (1 kpc box)", _cooling_overrides,
          _cooling_evaluate, _cooling_plot, "t_cool_err",
          "Cooling box: primordial gas at n_H = 1 cm^-3 from 1e6 K (no UV background, no gravity), steps of "
          "t_cool / 100: the time to cool to 3e4 K from the energy log against an independent one-zone "
          "integration of the same rates", lattice=False),
]})

QUICK = ("sod", "sedov", "plummer", "zeldovich")
