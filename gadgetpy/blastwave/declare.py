"""Declarations of the blastwave feedback module (issue 14, item 4: Stinson et al. 2006, MNRAS 373,
1074): its switch (BLASTWAVE_FEEDBACK), parameters (GASOLINE/ChaNGa's names: dESN, achIMF,
bSNTurnOffCooling, nSmoothFeedback; ChaNGa's SN class members dMSNIImin, dMSNIImax) and fields.
Plain data: no kernels.

Keys other modules declare are used, not redeclared: STARFORMATION and MULTIPHASE (star formation:
blastwave feedback needs the stars it forms and is the alternative to the multiphase model),
DesNumNgb (SPH), COOLING.
"""
from gadgetpy.fields import Field, register
from gadgetpy.modules import ModuleSpec, register_module
from gadgetpy.params.schema import Param, declare

_M = "blastwave"

declare(
    Param("BLASTWAVE_FEEDBACK", bool, False, "", "gadgetpy: the blastwave supernova feedback of Stinson et al. "
          "(2006): young star particles (type 4) put their SN II energy into the thermal energy of their gas "
          "neighbours and switch off their cooling within the blast radius R_E for t_E (McKee & Ostriker "
          "1977); needs STARFORMATION with MULTIPHASE: false", _M, kind="config"),
    Param("dESN", float, 1e51, "erg", "energy of one supernova (GASOLINE/ChaNGa's dESN, whose default there is "
          "0.1e51; Stinson et al. 2006 used 4e50)", _M, minimum=0.0),
    Param("achIMF", str, "Chabrier", "", "initial mass function that gives the number of SN II per unit stellar "
          "mass: Chabrier (2003, 0.1-100 Msun), Kroupa01 (Kroupa 2001, 0.08-100) or Kroupa93 (Kroupa, Tout & "
          "Gilmore 1993, 0.08-100; ChaNGa's default). With dMSNIImin 8 and dMSNIImax 40: 0.01077, 0.00995 and "
          "0.00486 SN II per Msun", _M, choices=("Chabrier", "Kroupa01", "Kroupa93")),
    Param("dMSNIImin", float, 8.0, "Msun", "smallest star that ends as a SN II (ChaNGa's SN::dMSNIImin); sets "
          "the end of the energy release, its lifetime (Raiteri et al. 1996: 38 Myr at Z = 0.02)", _M,
          minimum=1.0),
    Param("dMSNIImax", float, 40.0, "Msun", "largest star that ends as a SN II (ChaNGa's SN::dMSNIImax); sets "
          "the start of the energy release, its lifetime (4.6 Myr at Z = 0.02)", _M, minimum=1.0, maximum=100.0),
    Param("bSNTurnOffCooling", bool, True, "", "switch off the radiative cooling of the gas within R_E of an "
          "exploding star until t_E after the event (Stinson et al. 2006 eqs. 9-10); false: thermal feedback "
          "only", _M),
    Param("nSmoothFeedback", int, 0, "", "gas neighbours a star particle gives its energy to (kernel-weighted "
          "over the nSmoothFeedback nearest); 0: DesNumNgb (ChaNGa's default: nSmooth)", _M, minimum=0),
)

register_module(ModuleSpec("blastwave", "gadgetpy.blastwave.module:BlastwaveModule", "BLASTWAVE_FEEDBACK",
                           order=45, doc="blastwave supernova feedback (Stinson et al. 2006)"))

register(
    Field("bw_energy_released", "SNIIEnergyReleased", "f8", 1, (4,), mass=1, velocity=2, h_scaling=-1,
          module=_M, from_ics=True, default=-1.0,
          doc="SN II energy the star particle has given to its gas so far (stars of initial conditions without "
              "this dataset count as old: all released)"),
    Field("bw_radius", None, "f8", 1, (4,), module=_M, snapshot=False, has_units=False,
          doc="the star's feedback radius at its last event (the search's first guess)"),
    Field("bw_cooling_shutoff_time", "CoolingShutoffTime", "f8", 1, (0,), module=_M, restart=False,
          has_units=False, default=-1.0,
          doc="cooling of the gas particle is (was) off until this time (the scale factor in comoving runs); "
              "-1: never switched off"),
)
