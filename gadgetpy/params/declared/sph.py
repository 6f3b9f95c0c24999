"""Parameters of the SPH module (GADGET-4 names and meanings where GADGET-4 has them)."""
from gadgetpy.params.schema import Param, declare

_M = "sph"

declare(
    Param("DesNumNgb", float, None, "", "desired kernel-weighted neighbour number (4 pi / 3) h^3 sum_j W_ij; "
          "unset: 64 cubic spline, 128 quintic, 100 / 200 / 300 Wendland C2 / C4 / C6", _M, minimum=1.0),
    Param("MaxNumNgbDeviation", float, 1.0, "", "allowed deviation of the weighted neighbour number from "
          "DesNumNgb", _M, minimum=1e-6),
    Param("ArtBulkViscConst", float, 1.0, "", "artificial viscosity alpha (Monaghan 1997 signal-velocity form); "
          "with TIMEDEP_ART_VISC the largest alpha", _M, minimum=0.0),
    Param("CourantFac", float, 0.15, "", "Courant factor: dt = 2 CourantFac h / v_sig,max (h: kernel support "
          "radius, as GADGET-2/4)", _M, minimum=0.0),
    Param("MinGasHsmlFractional", float, 0.0, "", "smallest smoothing length in units of the gas "
          "(type 0) gravitational softening", _M, minimum=0.0),
    Param("MinEgySpec", float, 0.0, "code units", "floor of the specific internal energy of gas", _M,
          minimum=0.0),
    Param("ViscosityAlphaMin", float, 0.1, "", "smallest viscosity alpha of the time-dependent viscosity "
          "(TIMEDEP_ART_VISC)", _M, minimum=0.0),
    Param("ViscosityDecayLength", float, 0.2, "", "gadgetpy: decay constant l of the time-dependent viscosity, "
          "tau = h / (2 l c) with h the support radius (Morris & Monaghan 1997 use 0.1-0.2 of their h = "
          "support / 2)", _M, minimum=1e-6),
    Param("ArtCondConst", float, 0.0, "", "gadgetpy: artificial conduction alpha_u of internal energy "
          "(Price 2008); 0 = off; alpha_u v_sig,u adds to the pair's Courant signal velocity", _M, minimum=0.0),
    Param("ArtCondSignalVelocity", str, "auto", "", "gadgetpy: conduction signal velocity: 'pressure' "
          "sqrt(|P_i - P_j| / rho_ij) (Price 2008), 'velocity' |v_ij . r_ij| / r_ij (Wadsley et al. 2008; "
          "zero in hydrostatic contacts under gravity), 'auto' = velocity when SELFGRAVITY is on", _M,
          choices=("auto", "pressure", "velocity")),
    Param("SPHKernel", str, "", "", "gadgetpy: the kernel by name (cubic, quintic, wendland_c2, wendland_c4, "
          "wendland_c6); overrides the *_KERNEL Config options", _M,
          choices=("", "cubic", "quintic", "wendland_c2", "wendland_c4", "wendland_c6")),
    # --- GADGET-4 Config.sh options, run-time keys here
    Param("CUBIC_SPLINE_KERNEL", bool, False, "", "cubic spline kernel (the default)", _M, kind="config"),
    Param("WENDLAND_C2_KERNEL", bool, False, "", "Wendland C2 kernel", _M, kind="config"),
    Param("WENDLAND_C4_KERNEL", bool, False, "", "Wendland C4 kernel", _M, kind="config"),
    Param("WENDLAND_C6_KERNEL", bool, False, "", "Wendland C6 kernel", _M, kind="config"),
    Param("WENDLAND_BIAS_CORRECTION", bool, True, "", "Dehnen & Aly (2012) self-contribution correction of "
          "the Wendland-kernel density (gadgetpy: on by default)", _M, kind="config"),
    Param("PRESSURE_ENTROPY_SPH", bool, False, "", "pressure-entropy SPH (Hopkins 2013) instead of "
          "density-entropy SPH (Springel & Hernquist 2002)", _M, kind="config"),
    Param("TIMEDEP_ART_VISC", bool, False, "", "time-dependent viscosity alpha per particle (Morris & "
          "Monaghan 1997), between ViscosityAlphaMin and ArtBulkViscConst", _M, kind="config"),
    Param("ISOTHERM_EQS", bool, False, "", "isothermal gas: P = u rho with u fixed (GADGET-2's convention)",
          _M, kind="config"),
    Param("NO_SHEAR_VISCOSITY_LIMITER", bool, False, "", "switch off the Balsara (1995) shear limiter of the "
          "viscosity", _M, kind="config"),
)
