"""The energy the blastwave module puts into the gas is the SN II energy of the stars.

A jittered lattice box (tests/starformation/sfbox.py) with free-fall star formation, cooling and
blastwave feedback, run in process for 20 Myr; dMSNIImin = 20 Msun so that the stars formed in the
first Myr have released all their SN II energy by the end (the lifetime of a 20 Msun star is
< 11 Myr for every metallicity of the Raiteri et al. 1996 fit, computed below).

- At every call of the module the gas's thermal energy rises by what the stars' released energy
  (their SNIIEnergyReleased field) rose by, to round-off: 1e-12 of the heated gas's thermal energy
  (each value passes a few roundings of 2^-53, the weights, the division by the mass and the round
  trip u -> entropy -> u of the thermal interface); summed over the run to the same bound.
- A star older than the lifetime of a dMSNIImin star has released exactly m_* n_SN dESN, n_SN the
  SN II (20-40 Msun) per Msun of the Chabrier IMF, integrated here (test_bw_cooling_shutoff's
  integral), to 1e-12 (the module's fraction is exactly 1 there).
- Stars born in the run start at 0 and release nothing before the lifetime of a dMSNIImax star.
"""
import math

import numpy as np

import bwbox
from gadgetpy.units import SEC_PER_YEAR, SOLAR_MASS
from test_bw_cooling_shutoff import chabrier_sn_per_msun

ESN = 1e48  # a thousandth of a SN per SN: the gas stays near 1e4 K and the steps long
M_MIN, M_MAX = 20.0, 40.0


def raiteri_lifetime_yr(m, z):
    """Raiteri, Villata & Navarro 1996 eq. 3 (their fit to the Padova tracks)."""
    lz = math.log10(min(max(z, 7e-5), 0.03))
    a0 = 10.13 + 0.07547 * lz - 0.008084 * lz**2
    a1 = -4.424 - 0.7939 * lz - 0.1187 * lz**2
    a2 = 1.262 + 0.3385 * lz + 0.05417 * lz**2
    lm = math.log10(m)
    return 10 ** (a0 + a1 * lm + a2 * lm * lm)


def test_energy_given_to_the_gas_is_the_stars_sn_energy(tmp_path):
    from gadgetpy.params import loader
    from gadgetpy.simulation import Simulation

    params, _ = bwbox.box(tmp_path, t_end_myr=20.0, dt_myr=1.0,
                          extra=dict(dESN=ESN, dMSNIImin=M_MIN, dMSNIImax=M_MAX, achIMF="Chabrier"))
    sim = Simulation(loader.load(params), progress=False)
    module = next(m for m in sim.modules if m.id == "blastwave")
    calls = []
    original = module.subgrid

    def measuring(s, active, interval):
        p, hydro = s.particles, s.hydro
        ng = int(p.npart[0])
        e_before = p.mass[:ng] * hydro.u(np.arange(ng))
        released_before = math.fsum(p.bw_energy_released)
        original(s, active, interval)
        e_after = p.mass[:ng] * hydro.u(np.arange(ng))
        gain = math.fsum(e_after - e_before)
        heated = e_after != e_before
        calls.append((gain, math.fsum(p.bw_energy_released) - released_before, math.fsum(e_after[heated])))

    module.subgrid = measuring
    sim.run()
    gains = np.array(calls)
    events = gains[:, 1] > 0
    print(f"{int(events.sum())} of {len(calls)} calls released energy; stats {module.stats}")
    assert events.sum() > 5
    assert np.all(np.abs(gains[:, 0] - gains[:, 1]) <= 1e-12 * gains[:, 2])
    assert abs(gains[:, 0].sum() - gains[:, 1].sum()) <= 1e-12 * gains[:, 2].sum()
    assert math.isclose(gains[:, 1].sum(), module.stats["energy"], rel_tol=1e-12)

    p, units = sim.particles, sim.units
    e_sn = ESN * chabrier_sn_per_msun(M_MIN, M_MAX) / SOLAR_MASS / units.specific_energy  # per code mass
    ms, age = p.of_type(4, "mass"), (sim.time.t - p.sf_formation_time) * units.time / SEC_PER_YEAR
    z = p.metallicity[p.offsets[4]:]
    done = np.array([a > raiteri_lifetime_yr(M_MIN, zz) for a, zz in zip(age, z)])
    young = np.array([a < raiteri_lifetime_yr(M_MAX, zz) for a, zz in zip(age, z)])
    print(f"{len(ms)} stars: {int(done.sum())} past {M_MIN} Msun's lifetime, {int(young.sum())} before {M_MAX}'s")
    assert done.sum() > 0 and young.sum() > 0
    assert np.allclose(p.bw_energy_released[done], ms[done] * e_sn, rtol=1e-12, atol=0)
    assert np.all(p.bw_energy_released[young] == 0.0)
    assert np.all((p.bw_energy_released >= 0) & (p.bw_energy_released <= ms * e_sn * (1 + 1e-12)))
