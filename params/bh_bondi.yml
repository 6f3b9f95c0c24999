# Bondi accretion (issue 15): a black hole of BH_Mass 1e6 Msun (dynamical mass the same) at rest at
# the centre of a uniform, static periodic gas: n_H = 1 cm^-3 (rho = 3.2509e-3 in kpc, 1e10 Msun,
# km/s units), c_s = 10 km/s (u = 90 (km/s)^2, gamma 5/3), 16^3 particles in 1 kpc. No gravity (the
# gas stays uniform: SPH forces cancel on the lattice) and no feedback (eps_f = 0: the gas keeps
# its sound speed), alpha = 1, so the black hole accretes at the Bondi rate
#   Mdot_B = 4 pi G^2 M^2 rho / c_s^3 = 7.56e-4 (7.7e-3 Msun/yr), below Eddington (2.17e-3),
# and swallows about 17 gas particles by t = 0.02 (19.6 Myr).
# Check: python scripts/bh_bondi_check.py output_bh_bondi (each step's accretion rate against the
# formula with the medium's rho and c_s; the swallowed gas mass against the mass gained).
InitCondFile: bh_bondi_ics.hdf5
InitCondGenerator: "bh-bondi --n 16 --box 1 --density 0.0032508818411608334 --u 90 --bh-mass 1e-4"
OutputDir: output_bh_bondi
TimeBegin: 0.0
TimeMax: 0.02
TimeBetSnapshot: 0.01
TimeBetStatistics: 0.0
MaxSizeTimestep: 0.0005
BoxSize: 1.0
PERIODIC: true
DesNumNgb: 64
MaxNumNgbDeviation: 1
GAMMA: 1.6666666666666667
BLACK_HOLES: true
BlackHoleAccretionFactor: 1.0
BlackHoleEddingtonFactor: 1.0
BlackHoleRadiativeEfficiency: 0.1
BlackHoleFeedbackFactor: 0.0
BlackHoleNgbFactor: 2.0
UnitLength_in_cm: 3.085678e21
UnitMass_in_g: 1.989e43
UnitVelocity_in_cm_per_s: 1e5
OUTPUT_IN_DOUBLEPRECISION: true
RandomSeed: 42
DebugCheckUniqueIDs: true
