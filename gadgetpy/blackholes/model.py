"""The black-hole accretion model of Springel, Di Matteo & Hernquist 2005 (SDH05) as array functions,
in any consistent unit system (code units in the module).

    Mdot_B   = 4 pi alpha G^2 M^2 rho / (c_s^2 + v^2)^(3/2)        Bondi-Hoyle-Lyttleton (SDH05 eq. 1)
    Mdot_Edd = 4 pi G M m_p / (eps_r sigma_T c)                    Eddington (SDH05 eq. 2)
    Mdot     = min(Mdot_B, f_Edd Mdot_Edd)
    L_r      = eps_r Mdot c^2,  feedback E_f = eps_f L_r dt         (SDH05 eqs. 3-4)
    dM_BH/dt = (1 - eps_r) Mdot                                     (the radiated energy's mass is lost)

At the Eddington cap the mass e-folds on the Salpeter time of this convention,
    t_S = eps_r sigma_T c / (4 pi G m_p f_Edd (1 - eps_r)),
since dM/dt = (1 - eps_r) f_Edd 4 pi G m_p M / (eps_r sigma_T c) = M / t_S.
"""
import numpy as np

from gadgetpy.units import CLIGHT, GRAVITY, PROTONMASS, THOMPSON


def bondi_rate(alpha, G, bh_mass, rho, c_s, v_rel):
    """Mdot_B (SDH05 eq. 1); zero where rho = 0; infinite where c_s = v = 0 and rho > 0."""
    rho = np.asarray(rho, dtype=np.float64)
    s2 = np.asarray(c_s, dtype=np.float64) ** 2 + np.asarray(v_rel, dtype=np.float64) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = 4.0 * np.pi * alpha * G**2 * np.asarray(bh_mass) ** 2 * rho / s2**1.5
    return np.where(rho > 0, rate, 0.0)


def eddington_rate_per_mass_cgs(eps_r):
    """Mdot_Edd / M_BH [1/s] (SDH05 eq. 2)."""
    return 4.0 * np.pi * GRAVITY * PROTONMASS / (eps_r * THOMPSON * CLIGHT)


def salpeter_time_cgs(eps_r, f_edd=1.0):
    """The e-folding time [s] of the mass at f_Edd times the Eddington rate, growth (1 - eps_r) Mdot."""
    return eps_r * THOMPSON * CLIGHT / (4.0 * np.pi * GRAVITY * PROTONMASS * f_edd * (1.0 - eps_r))
