# Plummer sphere in equilibrium, gravity only (gadgetpy ic plummer: N = 20000, Henon units,
# G = M = 1, a = 3 pi / 16, crossing time 2 sqrt 2). 30 time units ~ 10.6 crossing times.
# Run: gadgetpy run params/plummer.yml; check: python scripts/plummer_check.py params/plummer.yml
InitCondFile: plummer_ics.hdf5     # relative to the current directory, as in GADGET
InitCondGenerator: "plummer --n 20000 --seed 42"   # makes InitCondFile when it does not exist
OutputDir: output_plummer
SnapshotFileBase: snapshot
ICFormat: 3
SnapFormat: 3
TimeBegin: 0.0
TimeMax: 30.0
TimeBetSnapshot: 1.0
TimeOfFirstSnapshot: 0.0
MaxSizeTimestep: 0.01
UnitLength_in_cm: 1.0
UnitMass_in_g: 1.0
UnitVelocity_in_cm_per_s: 1.0
GravityConstantInternal: 1.0
SELFGRAVITY: true
TypeOfOpeningCriterion: 1
ErrTolForceAcc: 0.005
ErrTolTheta: 0.5
SofteningComovingClass1: 0.02
SofteningMaxPhysClass1: 0.02
SofteningClassOfPartType1: 1
