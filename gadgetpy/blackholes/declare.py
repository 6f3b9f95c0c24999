"""Declarations of the black-hole module (issue 15): its switch BLACK_HOLES (GADGET-3's compile-time
option), parameters (GADGET-3's names) and type-5 fields (GADGET-4's snapshot dataset names). Plain
data: no kernels.

Keys the core or other modules declare are used, not redeclared: DesNumNgb (SPH), GAMMA,
TimeBetOnTheFlyFoF and the FOF keys (the group service), RandomSeed, HubbleParam.
"""
from gadgetpy.fields import Field, register
from gadgetpy.modules import ModuleSpec, register_module
from gadgetpy.params.schema import Param, declare

_M = "blackholes"

declare(
    Param("BLACK_HOLES", bool, False, "", "black holes (type 5) with Bondi-Hoyle accretion, the Eddington limit, "
          "thermal AGN feedback, stochastic swallowing and mergers (Springel, Di Matteo & Hernquist 2005; "
          "GADGET-3's Config option)", _M, kind="config"),
    Param("BlackHoleAccretionFactor", float, 100.0, "", "alpha of the Bondi-Hoyle rate Mdot_B = 4 pi alpha G^2 "
          "M^2 rho / (c_s^2 + v^2)^(3/2) (SDH05 eq. 1; 100 in their runs)", _M, minimum=0.0),
    Param("BlackHoleEddingtonFactor", float, 1.0, "", "the accretion rate is capped at this factor times the "
          "Eddington rate Mdot_Edd = 4 pi G M_BH m_p / (eps_r sigma_T c) (SDH05 eq. 2)", _M, minimum=0.0),
    Param("BlackHoleRadiativeEfficiency", float, 0.1, "", "eps_r: L_r = eps_r Mdot c^2 (SDH05 eq. 3); the black "
          "hole grows by (1 - eps_r) Mdot dt", _M, minimum=0.0, maximum=0.999),
    Param("BlackHoleFeedbackFactor", float, 0.05, "", "eps_f: the fraction of L_r added to the neighbours' "
          "thermal energy, kernel-weighted (SDH05 eq. 4)", _M, minimum=0.0),
    Param("BlackHoleNgbFactor", float, 2.0, "", "the black hole's kernel-weighted neighbour number is this "
          "factor times DesNumNgb (GADGET-3)", _M, minimum=1e-3),
    Param("BlackHoleMaxAccretionRadius", float, 1e30, "code length (comoving)", "the black hole's smoothing "
          "length is at most this (GADGET-3)", _M, minimum=0.0),
    Param("SeedBlackHoleMass", float, 1e-5, "code mass", "BH_Mass of a seed: the densest gas particle of a FOF "
          "group of mass above MinFoFMassForNewSeed without a black hole turns into one (GADGET-3)", _M,
          minimum=0.0),
    Param("MinFoFMassForNewSeed", float, 0.0, "code mass", "groups of the on-the-fly FOF search (every "
          "TimeBetOnTheFlyFoF) at least this massive and without a black hole get a seed; 0: no seeding "
          "(GADGET-3)", _M, minimum=0.0),
    Param("BlackHoleAccretionTimestepFactor", float, 0.25, "", "gadgetpy: a black hole's timestep is at most "
          "this factor times BH_Mass / Mdot (GADGET-3's accretion criterion, whose factor is 0.25)", _M,
          minimum=0.0),
    Param("BH_REPOSITION_ON_POTMIN", bool, False, "", "move each active black hole to the position of its gas "
          "neighbour of the lowest potential where that is below its own (GADGET-3's REPOSITION_ON_POTMIN; needs "
          "SELFGRAVITY and EVALPOTENTIAL)", _M, kind="config"),
)

register_module(ModuleSpec("blackholes", "gadgetpy.blackholes.module:BlackHoleModule", "BLACK_HOLES",
                           order=50, doc="black holes: accretion, AGN feedback, swallowing, mergers, seeding "
                                         "(Springel, Di Matteo & Hernquist 2005)"))

_T = (5,)
register(
    Field("bh_mass", "BH_Mass", "f8", 1, _T, mass=1, h_scaling=-1, module=_M, from_ics=True, default=-1.0,
          doc="sub-grid black-hole mass (from the ICs' BH_Mass where present, else the particle mass; seeds: "
              "SeedBlackHoleMass)"),
    Field("bh_mdot", "BH_Mdot", "f8", 1, _T, mass=1, length=-1, velocity=1, module=_M,
          doc="accretion rate of the last step (Bondi-Hoyle, capped at the Eddington rate)"),
    Field("bh_density", "BH_Density", "f8", 1, _T, mass=1, length=-3, a_scaling=-3, h_scaling=2, module=_M,
          doc="kernel-weighted gas density at the black hole"),
    Field("bh_soundspeed", "BH_SoundSpeed", "f8", 1, _T, velocity=1, module=_M,
          doc="kernel-weighted sound speed of the gas at the black hole (physical)"),
    Field("bh_hsml", "BH_Hsml", "f8", 1, _T, length=1, a_scaling=1, h_scaling=-1, module=_M,
          doc="the black hole's smoothing length (kernel support over the gas)"),
    Field("bh_ngb_step", None, "i8", 1, _T, module=_M, has_units=False, snapshot=False,
          doc="the shortest timestep (ticks) of the gas neighbours at the last step (0: none): the black "
              "hole's step is at most that"),
    Field("bh_progs", "BH_Progs", "i8", 1, _T, module=_M, has_units=False, default=1,
          doc="number of black holes merged into this one, itself included"),
)
