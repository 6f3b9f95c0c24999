# Isolated disc galaxy (issue 14, item 5) with the sub-grid physics of Springel & Hernquist (2003):
# cooling (primordial, with the shipped UV background), star formation in the multiphase model
# (threshold derived, SH03 eq. 23) and galactic winds (eta = 2, chi = 1: v_w = 484 km/s). The
# galaxy is that of params/disc-galaxy-adiabatic.yml (SDH05's Milky-Way-like model, gadgetpy ic
# disc-galaxy, 42000 particles; units kpc, 1e10 Msun, km/s, time unit 0.978 Gyr).
# Run: gadgetpy run params/disc-galaxy.yml  (resume with --restart; restart files every 10 min)
# Checks: python scripts/kennicutt_schmidt.py output_disc_galaxy/snapshot_NNN.hdf5,
#         python scripts/star_formation_history.py output_disc_galaxy,
#         python scripts/wind_mass_loading.py output_disc_galaxy  (docs/disc_galaxy.md)
InitCondFile: disc_galaxy_ics.hdf5
InitCondGenerator: "disc-galaxy --seed 1"
OutputDir: output_disc_galaxy
TimeBegin: 0.0
TimeMax: 0.64                        # 625 Myr; TimeBetSnapshot = TimeMax / 64: outputs on power-of-two ticks
TimeBetSnapshot: 0.01
TimeBetStatistics: 0.01
MaxSizeTimestep: 0.005
CpuTimeBetRestartFile: 600
PERIODIC: false
SELFGRAVITY: true
TypeOfOpeningCriterion: 1
ErrTolForceAcc: 0.005
ErrTolTheta: 0.5
ErrTolIntAccuracy: 0.025
# softening classes: 0 gas, stellar disc and bulge (0.1 kpc), 1 halo (0.3 kpc)
SofteningComovingClass0: 0.1
SofteningMaxPhysClass0: 0.1
SofteningComovingClass1: 0.3
SofteningMaxPhysClass1: 0.3
SofteningClassOfPartType0: 0
SofteningClassOfPartType1: 1
SofteningClassOfPartType2: 0
SofteningClassOfPartType3: 0
SofteningClassOfPartType4: 0
SofteningClassOfPartType5: 0
GAMMA: 1.6666666666666667
DesNumNgb: 32
MaxNumNgbDeviation: 1
ArtBulkViscConst: 1.0
CourantFac: 0.15
UnitLength_in_cm: 3.085678e21
UnitMass_in_g: 1.989e43
UnitVelocity_in_cm_per_s: 1e5
COOLING: true
METAL_COOLING: false
STARFORMATION: true
MULTIPHASE: true
CritPhysDensity: 0                  # derived by the multiphase model (SH03 eq. 23)
MaxSfrTimescale: 2.147              # t_0^* = 2.1 Gyr (SH03) in units of 0.978 Gyr (no h in these units)
FactorSN: 0.1
FactorEVP: 1000
TempSupernova: 1e8
TempClouds: 1000
GENERATIONS: 2
GALACTIC_WINDS: true
WindEfficiency: 2
WindEnergyFraction: 1
WindFreeTravelMaxTimeFactor: 0.025  # non-comoving: 0.025 / H0 = 0.25 (245 Myr) at most decoupled
WindFreeTravelDensFac: 0.1
