# Evrard (1988) adiabatic collapse, gravity + SPH: M = R = G = 1, rho ~ 1/r, u = 0.05, gamma 5/3,
# ~1e4 particles (glass sphere stretched), open boundaries, t = 3 (GADGET-4 examples/G2-gassphere:
# softening 0.04, 64 neighbours, ErrTolForceAcc 0.005, CourantFac 0.15).
# E0 = W0 + U0 = -2/3 + 0.05 = -0.617. Check: python scripts/evrard_check.py output_evrard
InitCondFile: evrard_ics.hdf5
InitCondGenerator: "evrard --n 10000"
OutputDir: output_evrard
TimeBegin: 0.0
TimeMax: 3.0
TimeBetSnapshot: 0.2
TimeBetStatistics: 0.02
MaxSizeTimestep: 0.02
PERIODIC: false
GAMMA: 1.6666666666666667
DesNumNgb: 64
MaxNumNgbDeviation: 2
ArtBulkViscConst: 1.0
CourantFac: 0.15
SELFGRAVITY: true
GravityConstantInternal: 1.0
TypeOfOpeningCriterion: 1
ErrTolForceAcc: 0.005
ErrTolTheta: 0.5
SofteningComovingClass1: 0.04
SofteningMaxPhysClass1: 0.04
SofteningClassOfPartType0: 1
UnitLength_in_cm: 1.0
UnitMass_in_g: 1.0
UnitVelocity_in_cm_per_s: 1.0
OUTPUT_IN_DOUBLEPRECISION: true
