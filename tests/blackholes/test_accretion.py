"""Accretion, the Eddington cap, feedback energy and conservation in swallowing and mergers, on the
uniform gas lattice of bhbox (n_H = 1 cm^-3, c_s = 10 km/s, no gravity), in process on one rank."""
import math

import numpy as np

import bhbox
from gadgetpy.units import CLIGHT, GRAVITY, PROTONMASS, THOMPSON

G = GRAVITY * bhbox.UNITS.mass * bhbox.UNITS.time**2 / bhbox.UNITS.length**3


def bondi(m, rho, c_s, v=0.0, alpha=1.0):
    """Bondi-Hoyle rate (SDH05 eq. 1), written out here independently of the module."""
    return 4.0 * math.pi * alpha * G**2 * m**2 * rho / (c_s**2 + v**2) ** 1.5


def eddington(m, eps_r=0.1):
    """Eddington rate (SDH05 eq. 2) in code mass per code time."""
    return 4.0 * math.pi * GRAVITY * PROTONMASS / (eps_r * THOMPSON * CLIGHT) * m * bhbox.UNITS.time


def test_bondi_rate_in_a_uniform_medium_and_the_eddington_cap(tmp_path):
    """Two black holes far apart (0.87 kpc; their smoothing lengths are ~0.26 kpc): a light one (BH_Mass
    1e6 Msun: Bondi rate 7.6e-4, Eddington 2.2e-3 in code units) and a heavy one (1e8 Msun: Bondi 7.6,
    Eddington 0.22).
    - the light one's first-step rate is 4 pi G^2 M^2 rho / c_s^3 with the medium's rho and c_s to 1%
      (the issue's bound; the kernel estimate of a uniform lattice's density with 128 neighbours is
      what differs from the mean density);
    - every logged Bondi rate is the formula with the logged rho, c_s, v and the BH_Mass at the step's
      start to round-off, and the rate is min(Bondi, Eddington): the heavy one sits at the Eddington
      rate (the cap binds), the light one below it at its Bondi rate (the cap does not bind);
    - BH_Mass grows by (1 - eps_r) Mdot dt per step (to round-off)."""
    params = bhbox.box(str(tmp_path), n=12, bh_pos=((0.25, 0.25, 0.25), (0.75, 0.75, 0.75)), bh_mass=(1e-4, 1e-2),
                       t_end=0.0015)
    sim = bhbox.simulation(params)
    sim.run()
    d = bhbox.details(tmp_path / "out")
    light, heavy = d["ID"] == 12**3 + 1, d["ID"] == 12**3 + 2
    assert light.sum() == heavy.sum() >= 3
    m_before = d["BH_Mass"] - 0.9 * d["Mdot"] * d["dt"]
    first = np.flatnonzero(light)[0]
    expected = bondi(1e-4, bhbox.RHO, bhbox.C_S)
    print(f"first-step rate {d['Mdot'][first]:.6g}, formula {expected:.6g}: {d['Mdot'][first] / expected - 1:+.4%}")
    assert abs(d["Mdot"][first] / expected - 1) < 0.01
    formula = np.array([bondi(m, r, c, v) for m, r, c, v in zip(m_before, d["rho"], d["c_s"], d["v_rel"])])
    assert np.allclose(d["Mdot_Bondi"], formula, rtol=1e-12, atol=0)
    assert np.allclose(d["Mdot_Eddington"], eddington(m_before), rtol=1e-12, atol=0)
    assert np.all(d["Mdot_Bondi"][heavy] > 10 * d["Mdot_Eddington"][heavy])
    assert np.array_equal(d["Mdot"][heavy], d["Mdot_Eddington"][heavy])
    assert np.all(d["Mdot_Bondi"][light] < d["Mdot_Eddington"][light])
    assert np.array_equal(d["Mdot"][light], d["Mdot_Bondi"][light])
    for who in (light, heavy):  # BH_Mass(step k) = BH_Mass(k - 1) + (1 - eps_r) Mdot_k dt_k
        m = d["BH_Mass"][who]
        assert np.allclose(m[1:] - m[:-1], 0.9 * d["Mdot"][who][1:] * d["dt"][who][1:], rtol=1e-9, atol=0)


def _totals(p):
    mom = p.mass[:, None] * p.vel_pred
    return (math.fsum(p.mass), np.array([math.fsum(mom[:, k]) for k in range(3)]),
            math.fsum(p.mass * np.sqrt(np.einsum("ij,ij->i", p.vel_pred, p.vel_pred))))


def test_swallowing_and_mergers_conserve_mass_and_momentum(tmp_path):
    """A black hole of BH_Mass 2e-4 with half that as dynamical mass (it swallows about 125 gas particles
    to make up the deficit, p_j = W_j (BH_Mass - m) / rho) and a second one 0.03 kpc away, well within its
    smoothing length, at 1 km/s relative velocity (below c_s = 10 km/s): they merge at the first step.
    The gas moves (5 km/s bulk flow plus a shear) and so do the black holes. Over every black-hole
    sub-grid call (the module's changes and the lifecycle's removals) the total mass and momentum are
    conserved to round-off: |change| <= 1e-13 of the mass and of sum m |v| (the sums are math.fsum's;
    what remains is the rounding of the few products m v and quotients of the module)."""
    def flow(pos):
        v = np.zeros_like(pos)
        v[:, 0] = 5.0 + 2.0 * np.sin(2 * np.pi * pos[:, 1])
        return v
    params = bhbox.box(str(tmp_path), n=12, bh_pos=((0.5, 0.5, 0.5), (0.53, 0.5, 0.5)), bh_mass=(2e-4, 1e-4),
                       bh_dyn=(1e-4, 1e-4), bh_vel=((1.0, 2.0, 0.0), (1.0, 1.0, 0.0)), gas_vel=flow, t_end=0.002)
    sim = bhbox.simulation(params)
    module = next(m for m in sim.modules if m.id == "blackholes")
    subgrid, apply = module.subgrid, sim.lifecycle.apply
    record = []

    def wrapped_subgrid(s, active, interval):
        before = _totals(s.particles)
        subgrid(s, active, interval)
        record.append([before, _totals(s.particles)])

    def wrapped_apply():
        out = apply()
        record[-1][1] = _totals(sim.particles)
        return out

    module.subgrid, sim.lifecycle.apply = wrapped_subgrid, wrapped_apply
    sim.run()
    assert module.stats["mergers"] == 1 and module.stats["swallowed"] > 50, module.stats
    assert int(sim.particles.npart[5]) == 1
    for (m0, p0, s0), (m1, p1, s1) in record:
        assert abs(m1 - m0) <= 1e-13 * m0
        assert np.all(np.abs(p1 - p0) <= 1e-13 * s0), (p1 - p0, s0)
    # the survivor holds both BH masses and the accreted mass (BH_Mass) and all progenitors
    p = sim.particles
    d = bhbox.details(tmp_path / "out")
    accreted = 0.9 * float(np.sum(d["Mdot"] * d["dt"]))
    assert math.isclose(float(p.bh_mass[0]), 3e-4 + accreted, rel_tol=1e-12)
    assert int(p.bh_progs[0]) == 2


def test_feedback_energy_is_eps_f_eps_r_mdot_c2_dt(tmp_path):
    """With eps_f = 1e-3 the thermal energy the module hands to the gas through sim.hydro.set_u (sum
    over its calls of m (u_new - u_old), recorded around the calls) equals eps_f eps_r Mdot c^2 dt summed
    over the black hole's steps, computed here from the details log's Mdot and dt, to round-off
    (1e-12: a few hundred terms), and SPH takes the energies it was given. The heated neighbours go
    onto shorter steps than the rest of the gas, and the black hole's step is at most their shortest."""
    params = bhbox.box(str(tmp_path), n=12, t_end=0.002, extra=dict(BlackHoleFeedbackFactor=1e-3))
    sim = bhbox.simulation(params)
    hydro = sim.hydro
    set_u = hydro.set_u
    added = []

    def wrapped(idx, u):
        gas_mass = sim.particles.mass[sim.particles.offsets[0] + np.asarray(idx)]
        added.append(math.fsum(gas_mass * (np.asarray(u) - hydro.u(idx))))
        set_u(idx, u)
        assert np.allclose(hydro.u(idx), u, rtol=1e-12)

    hydro.set_u = wrapped
    sim.run()
    d = bhbox.details(tmp_path / "out")
    c = CLIGHT / bhbox.UNITS.velocity
    expected = math.fsum(1e-3 * 0.1 * d["Mdot"] * c**2 * d["dt"])
    print(f"feedback: {len(added)} calls, {math.fsum(added):.12g} added, {expected:.12g} expected")
    assert len(added) == len(d["Mdot"]) and expected > 0
    assert math.isclose(math.fsum(added), expected, rel_tol=1e-12)
    # the heated gas goes onto shorter steps and the black hole follows its shortest neighbour's step
    p = sim.particles
    print(f"black-hole steps {sorted(set(d['dt'].tolist()))}; gas neighbours' shortest {int(p.bh_ngb_step[0])} ticks, "
          f"the black hole's {int(p.ti_step[p.offsets[5]])}")
    assert 0 < p.ti_step[p.offsets[5]] <= p.bh_ngb_step[0] < p.ti_step[:p.offsets[1]].max()
