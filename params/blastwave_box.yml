# Blastwave box (issue 14, item 4): dense star-forming gas with the supernova feedback of Stinson
# et al. (2006). A periodic 1 kpc lattice of 16^3 primordial gas particles at n_H = 4 cm^-3 and 1e4 K
# (kpc, 1e10 Msun, km/s units; rho = 0.0130035, u = 101.644 (km/s)^2 in ionisation equilibrium),
# 5 km/s random velocities, no UV background, no gravity. Gas above n_H = 1 cm^-3 forms stars at
# 10% per free-fall time (MULTIPHASE: false; t_ff = 22 Myr here), each star particle gives its
# SN II energy (Chabrier IMF, 8-40 Msun: 0.0108 SN II of 1e51 erg per Msun) to its 32 nearest gas
# particles from 4 to 38 Myr of age (Raiteri et al. 1996 lifetimes) and switches off their cooling
# within R_E for t_E (S06 eqs. 9-10). The run shows gas heated and kept hot by the feedback while
# the rest cools and forms stars; docs/blastwave.md describes it.
# Run: gadgetpy run params/blastwave_box.yml; check: python scripts/blastwave_box_check.py
# params/blastwave_box.yml (the SN energy the gas received against the stars' IMF-based energy).
InitCondFile: blastwave_box_ics.hdf5
InitCondGenerator: "lattice --n 16 --box 1 --type 0 --density 0.013003527364643334 --u 101.64401415770152 --velocity-dispersion 5"
OutputDir: output_blastwave_box
TimeBegin: 0.0
TimeMax: 0.04092                    # 40 Myr (4 TimeBetSnapshot: outputs on powers of two of the timeline)
TimeBetSnapshot: 0.01023            # 10 Myr
TimeBetStatistics: 0.001023         # energy.txt every Myr
MaxSizeTimestep: 0.001023           # 1 Myr
BoxSize: 1.0
PERIODIC: true
DesNumNgb: 32
MaxNumNgbDeviation: 1
COOLING: true
TreecoolFile: none                  # no UV background
METAL_COOLING: false
STARFORMATION: true
MULTIPHASE: false                   # free-fall star formation: the blastwave model replaces SH03
CritPhysDensity: 1.0                # n_H threshold [cm^-3]
SfrEfficiency: 0.1
GENERATIONS: 2
BLASTWAVE_FEEDBACK: true
dESN: 1.0e51
achIMF: Chabrier
bSNTurnOffCooling: true
UnitLength_in_cm: 3.085678e21
UnitMass_in_g: 1.989e43
UnitVelocity_in_cm_per_s: 1e5
OUTPUT_IN_DOUBLEPRECISION: true
