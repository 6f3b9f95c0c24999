"""Blastwave neighbours do not cool until t_E and cool afterwards (Stinson et al. 2006, S06).

The scene: a periodic 8^3 lattice of primordial gas at n_H = 10 cm^-3 and 5000 K (no UV
background: below ~8000 K collisional excitation of H stops, so the ambient gas neither cools nor
heats and the SPH forces of the lattice cancel: it sits still), COOLING on, and one star particle
(from the ICs, SNIIEnergyReleased 0, formed at t = 0 and the run starting at 50 Myr: older than
the 8 Msun lifetime) at an
off-lattice point. At its first step the star gives all its SN II energy, E = m_* n_SN dESN, to its
32 nearest gas neighbours (star formation is on but CritPhysDensity is far above the box).

What is derived here, independently of the module, from the paper and the ICs:
- n_SN: SN II (8-40 Msun) per Msun of the Chabrier (2003) IMF, integrated here in ln m;
- the ambient density and pressure at the star, kernel sums over its 32 nearest gas particles (h:
  the distance of the 33rd), n0 = rho / m_p and P04 = P / k / 1e4 (GASOLINE/ChaNGa's definitions);
- R_E = 10^1.74 E51^0.32 n0^-0.16 P04^-0.20 pc and t_E = 10^5.92 E51^0.31 n0^0.27 P04^-0.64 yr
  (S06 eqs. 9-10, typed here).
Checked:
- the gas whose cooling was switched off is exactly the nearest neighbours within R_E (the scene
  has both kinds: some neighbours heated but outside R_E), and their CoolingShutoffTime in the
  snapshot is t_event + t_E to one tick of the timeline;
- until t_E their entropy A = P / rho^gamma never falls (to round-off, 1e-12): with cooling off an
  SPH particle's entropy can only grow (artificial viscosity is the only source, GADGET-2's
  entropy equation), so this is the statement that no cooling acted, whatever the gas does;
- the same particles in a run with bSNTurnOffCooling false lose entropy at once: by t_E / 2 below
  half of their entropy after the event (they are heated to > 2e4 K, where primordial gas cools in
  ~1e3-1e4 yr at this density, Katz et al. 1996), which shows the cooling was there to be switched off;
- at t_E the shut-off particles cool again: in the step that ends at t_E (longer than half their
  cooling time, computed with the cooling module's rates) each loses more than 1% of its entropy.
"""
import math

import numpy as np
from scipy.integrate import quad
from scipy.spatial import cKDTree

import bwbox
from gadgetpy.units import BOLTZMANN, HUBBLE, PROTONMASS, SEC_PER_MEGAYEAR, SEC_PER_YEAR, SOLAR_MASS
from testutils import write_hdf5_ics_independently

N = 8
BOX = 0.2  # kpc
NH = 10.0
T_AMB = 5000.0
NGB = 32
ESN = 1e51
DT_MYR = 0.04  # MaxSizeTimestep, t_E / 20
T_BEGIN = 50.0  # Myr: the star's age at the start


def chabrier_sn_per_msun(m1=8.0, m2=40.0):
    """Chabrier (2003) Table 1 disc IMF per unit log10 m (lognormal below 1 Msun, 4.43e-2 m^-1.3
    above), 0.1-100 Msun, integrated numerically in ln m: SN II per Msun of stars."""
    def xi(m):  # dN / dlog10 m
        if m <= 1.0:
            return 0.158 * math.exp(-(math.log10(m) - math.log10(0.079)) ** 2 / (2 * 0.69**2))
        return 4.43e-2 * m**-1.3

    def per_ln(f):  # int f(m) xi(m) dlog10 m = int f xi dln m / ln 10
        return lambda x: f(math.exp(x)) * xi(math.exp(x)) / math.log(10.0)

    mass = quad(per_ln(lambda m: m), math.log(0.1), math.log(100.0), points=[0.0], epsrel=1e-12, limit=200)[0]
    number = quad(per_ln(lambda m: 1.0), math.log(m1), math.log(m2), epsrel=1e-12)[0]
    return number / mass


def _scene(tmp_path, turn_off, star_mass_msun, t_end_myr, dt_myr, comoving=None):
    """The ICs and parameters; returns them with the physical lattice (positions in kpc, mass and u
    in the units of sfbox). ``comoving`` = (a0, h): the same physical scene at scale factor a0 of
    an Einstein-de Sitter run whose code units carry h (kpc/h, 1e10 Msun/h), the star formed
    T_BEGIN Myr before a0 (t(a) = 2 a^1.5 / (3 H0))."""
    from gadgetpy.cooling import CoolingTables, equilibrium_abundances

    units = bwbox.UNITS
    tables = CoolingTables(treecool_file=None)
    rho = NH * PROTONMASS / tables.X / units.density
    u0 = equilibrium_abundances(T_AMB, NH, 0.0, tables, uvb=False)["u"][0] / units.specific_energy
    g = (np.arange(N) + 0.5) / N * BOX
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    ngas = len(pos)
    star = np.array([[0.5 + 0.31 / N, 0.5 + 0.17 / N, 0.5 + 0.23 / N]]) * BOX
    m_gas = rho * BOX**3 / ngas
    m_star = star_mass_msun * SOLAR_MASS / units.mass
    myr = bwbox.MYR
    times = dict(TimeBegin=T_BEGIN * myr, TimeMax=(T_BEGIN + t_end_myr) * myr, TimeBetSnapshot=t_end_myr * myr,
                 MaxSizeTimestep=dt_myr * myr)
    to_code = (1.0, 1.0)  # length and mass factors
    formed = 0.0
    if comoving:
        a0, h = comoving
        t0 = 2.0 / (3.0 * HUBBLE * h) * a0**1.5  # s
        a_end = ((t0 + t_end_myr * SEC_PER_MEGAYEAR) / t0) ** (2.0 / 3.0) * a0
        formed = ((t0 - T_BEGIN * SEC_PER_MEGAYEAR) / t0) ** (2.0 / 3.0) * a0
        times = dict(TimeBegin=a0, TimeMax=a_end, TimeBetSnapshot=a_end / a0 * 1.01, TimeOfFirstSnapshot=a_end,
                     MaxSizeTimestep=dt_myr * SEC_PER_MEGAYEAR / t0 / 1.5, ComovingIntegrationOn=1, Omega0=1.0,
                     OmegaLambda=0.0, OmegaBaryon=0.04, HubbleParam=h, CritOverDensity=0.0)
        to_code = (h / a0, h)
    values = dict(InitCondFile=str(tmp_path / "ics.hdf5"), OutputDir=str(tmp_path / "out"), **times,
                  BoxSize=BOX * to_code[0], PERIODIC=True, DesNumNgb=NGB, MaxNumNgbDeviation=1, CourantFac=0.3, COOLING=True,
                  TreecoolFile="none", METAL_COOLING=False, STARFORMATION=True, MULTIPHASE=False,
                  CritPhysDensity=1e8, BLASTWAVE_FEEDBACK=True, bSNTurnOffCooling=turn_off, dESN=ESN,
                  achIMF="Chabrier", TimeBetStatistics=0.0, OUTPUT_IN_DOUBLEPRECISION=True,
                  UnitLength_in_cm=units.length, UnitMass_in_g=units.mass, UnitVelocity_in_cm_per_s=units.velocity,
                  SofteningComovingClass1=0.001, SofteningMaxPhysClass1=0.001, SofteningClassOfPartType0=1,
                  SofteningClassOfPartType4=1, TimeLimitCPU=1e6)
    lc, mc = to_code
    write_hdf5_ics_independently(
        tmp_path / "ics.hdf5", time=times["TimeBegin"], box=BOX * lc, particles={
            0: {"Coordinates": pos * lc, "Velocities": np.zeros((ngas, 3)),
                "ParticleIDs": np.arange(1, ngas + 1, dtype=np.uint64), "InternalEnergy": np.full(ngas, u0),
                "Masses": np.full(ngas, m_gas * mc)},
            4: {"Coordinates": star * lc, "Velocities": np.zeros((1, 3)), "ParticleIDs": np.array([ngas + 1], dtype=np.uint64),
                "Masses": np.array([m_star * mc]), "StellarFormationTime": np.array([formed]),
                "Metallicity": np.array([0.02]), "SNIIEnergyReleased": np.zeros(1)}})
    return bwbox.sfbox.write_params(tmp_path / "p.yml", **values), pos, star[0], m_gas, u0


def _run_recording(params):
    """Run in process; after every blastwave call record (time, gas entropy by ID, no-cooling tick)."""
    from gadgetpy.params import loader
    from gadgetpy.simulation import Simulation

    sim = Simulation(loader.load(params), progress=False)
    module = next(m for m in sim.modules if m.id == "blastwave")
    history = []
    original = module.subgrid

    def recording(s, active, interval):
        original(s, active, interval)
        p = s.particles
        ng = int(p.npart[0])
        order = np.argsort(p.ids[:ng])
        history.append((float(s.time.t), p.entropy[:ng][order].copy(), p.sph_no_cooling_until[order].copy(),
                        p.u[:ng][order].copy(), s.hydro.density(np.arange(ng))[order]))

    module.subgrid = recording
    sim.run()
    return sim, module, history


def _expected(params, pos, star, m_gas, u0, e51, expansion=1.0):
    """R_E [kpc], t_E [s] and the lattice indices of the neighbours within R_E, from the paper's
    formulas and the ambient state at the star (kernel sums over its NGB nearest, h the distance
    of the next: the lattice does not move before the event), all physical. ``expansion`` = a0 /
    a_event in comoving runs: the lattice expanded adiabatically, rho ~ a^-3 and P ~ a^-5."""
    from gadgetpy.params import loader
    from gadgetpy.sph.kernels import kernel_values
    from gadgetpy.sph.module import choose_kernel

    units = bwbox.UNITS
    dist, idx = cKDTree(pos, boxsize=BOX).query(star, k=NGB + 1)
    h = dist[NGB]
    w = kernel_values(choose_kernel(loader.load(params)), dist[:NGB] / h)[0] / h**3
    rho_star = float(np.sum(m_gas * w)) * units.density * expansion**3  # g cm^-3
    pressure = (5.0 / 3.0 - 1.0) * float(np.sum(m_gas * u0 * w)) * units.density * units.specific_energy * expansion**5
    n0, p04 = rho_star / PROTONMASS, pressure / BOLTZMANN / 1e4
    r_e = 10**1.74 * e51**0.32 * n0**-0.16 * p04**-0.20 * 3.085678e18 / units.length  # kpc
    t_e = 10**5.92 * e51**0.31 * n0**0.27 * p04**-0.64 * SEC_PER_YEAR  # s
    inside = idx[:NGB][dist[:NGB] < r_e]
    print(f"E51 {e51:.3f}, n0 {n0:.3f} cm^-3, P04 {p04:.3f}: R_E {r_e * 1e3:.2f} pc (h {h * 1e3:.2f} pc, "
          f"{len(inside)} of {NGB} inside), t_E {t_e / SEC_PER_MEGAYEAR:.4f} Myr")
    assert 0 < len(inside) < NGB
    assert np.min(np.abs(dist[:NGB] / r_e - 1.0)) > 0.01  # no neighbour on the edge of R_E
    return r_e, t_e, inside


def test_blastwave_neighbours_do_not_cool_until_t_e_then_cool(tmp_path):
    star_msun = 300.0  # ~3 SN II of 1e51 erg
    units = bwbox.UNITS
    e51 = star_msun * chabrier_sn_per_msun() * ESN / 1e51
    (tmp_path / "on").mkdir()
    (tmp_path / "off").mkdir()
    params, pos, star, m_gas, u0 = _scene(tmp_path / "on", True, star_msun, 1.2, DT_MYR)
    _, t_e, inside = _expected(params, pos, star, m_gas, u0, e51)
    t_e /= units.time

    sim, module, hist = _run_recording(params)
    assert module.stats["events"] == 1
    t_event = hist[0][0]
    shut = np.flatnonzero(hist[0][2] >= 0)
    assert np.array_equal(np.sort(shut), np.sort(inside))  # IDs - 1 = lattice index
    tick = sim.integrator.timeline.interval
    snap, _ = bwbox.read(tmp_path / "on" / "out" / "snapshot_001.hdf5")
    cst = snap["PartType0/CoolingShutoffTime"]
    assert np.all(cst[np.setdiff1d(np.arange(len(cst)), inside)] == -1.0)
    assert np.allclose(cst[inside], t_event + t_e, rtol=0, atol=tick * (1 + 1e-6))
    a_event = hist[0][1][inside]
    before = [hh for hh in hist if hh[0] < t_event + t_e - 1e-12]
    after = [hh for hh in hist if hh[0] >= t_event + t_e]
    assert len(before) > 10 and len(after) > 3
    for t, a, *_ in before:
        assert np.all(a[inside] >= a_event * (1 - 1e-12)), t
    # at t_E cooling is back: the step that ends there cools them. Their cooling times (u / |du/dt|,
    # from the cooling module's rates: tests/cooling checks them) just before are below 2 steps, so
    # the step's implicit update takes of order dt / (t_c + dt) > 1/3 of u; asking for 1% of the
    # entropy only asks that cooling acted
    from gadgetpy.cooling import CoolingTables, cooling_time

    _, a_last, _, u_last, rho_last = before[-1]
    tc = cooling_time(u_last[inside], rho_last[inside], 0.0, None, CoolingTables(treecool_file=None), units, uvb=False)
    print(f"just before t_E: u / u0 {np.round(u_last[inside] / u0, 2)}, cooling times {tc / bwbox.MYR} Myr")
    assert np.all(tc < 2 * DT_MYR * bwbox.MYR)
    assert np.all(after[0][1][inside] < 0.99 * a_last[inside])

    # the control run: no shut-off, the same particles lose their entropy right after the event
    params_off, *_ = _scene(tmp_path / "off", False, star_msun, t_e / bwbox.MYR / 2, DT_MYR)
    _, module_off, hist_off = _run_recording(params_off)
    assert module_off.stats["shutoffs"] == 0 and np.all(hist_off[-1][2] < 0)
    assert hist_off[-1][0] < t_event + t_e
    assert np.all(hist_off[-1][1][inside] < 0.5 * hist_off[0][1][inside])


def test_comoving_run_converts_lengths_times_and_energies(tmp_path):
    """The same event at a = 0.5 of an Einstein-de Sitter run with h = 0.7 (comoving kpc/h, 1e10
    Msun/h): the neighbours switched off are those within the physical R_E, and CoolingShutoffTime
    is the scale factor t_E after the event, a_end = (a_ev^1.5 + 1.5 H0 t_E)^(2/3) (EdS), to one
    tick of the timeline in ln a; the ambient state is the ICs' expanded adiabatically to a_ev
    (rho ~ a^-3, P ~ a^-5: the lattice gas at 5000 K neither cools nor moves); the star's
    SNIIEnergyReleased, in 1e10 Msun/h (km/s)^2, is E h."""
    a0, h = 0.5, 0.7
    e51 = 300.0 * chabrier_sn_per_msun() * ESN / 1e51
    params, pos, star, m_gas, u0 = _scene(tmp_path, True, 300.0, 0.2, DT_MYR, comoving=(a0, h))
    sim, module, hist = _run_recording(params)
    assert module.stats["events"] == 1
    a_ev = hist[0][0]
    _, t_e, inside = _expected(params, pos, star, m_gas, u0, e51, expansion=a0 / a_ev)
    assert np.array_equal(np.sort(np.flatnonzero(hist[0][2] >= 0)), np.sort(inside))
    snap, header = bwbox.read(sorted((tmp_path / "out").glob("snapshot_*.hdf5"))[-1])
    assert header["Time"] > a_ev
    cst = snap["PartType0/CoolingShutoffTime"]
    a_end = (a_ev**1.5 + 1.5 * HUBBLE * h * t_e) ** (2.0 / 3.0)
    assert np.all(np.abs(np.log(cst[inside] / a_end)) <= sim.integrator.timeline.interval * (1 + 1e-6))
    assert np.all(cst[np.setdiff1d(np.arange(len(cst)), inside)] == -1.0)
    released = snap["PartType4/SNIIEnergyReleased"]  # 1e10 Msun/h (km/s)^2: E h
    units = bwbox.UNITS
    assert np.isclose(released[0] / h * units.mass * units.specific_energy, e51 * 1e51, rtol=1e-9)
