# Eddington-limited growth (issue 15): a black hole of BH_Mass 1e7 Msun at rest at the centre of a
# uniform periodic gas of n_H = 100 cm^-3 (rho = 0.32509 in kpc, 1e10 Msun, km/s units), c_s = 10 km/s,
# 12^3 particles in 1 kpc, no gravity, no feedback (eps_f = 0: the gas stays cold, so the Bondi rate
# stays far above the cap: 3.5e2 times Eddington at the start). The rate is the Eddington rate,
# Mdot_Edd = 4 pi G M m_p / (eps_r sigma_T c), and BH_Mass grows by (1 - eps_r) Mdot dt, so it
# e-folds on the Salpeter time of that convention,
#   t_S = eps_r sigma_T c / (4 pi G m_p (1 - eps_r)) = 50.1 Myr = 0.0512 code time (eps_r = 0.1),
# about 2.9 e-folds by t = 0.15 (the gas swallowed, 1.9e-2, is 6% of the box's).
# Check: python scripts/bh_eddington_check.py output_bh_eddington
InitCondFile: bh_eddington_ics.hdf5
InitCondGenerator: "bh-bondi --n 12 --box 1 --density 0.32508818411608334 --u 90 --bh-mass 1e-3"
OutputDir: output_bh_eddington
TimeBegin: 0.0
TimeMax: 0.15
TimeBetSnapshot: 0.05
TimeBetStatistics: 0.01
MaxSizeTimestep: 0.0005              # t_S / 100: the growth per step 1 + dt / t_S (bias -0.3% in the e-folding rate)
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
