# Noh implosion, 3D: 32^3 lattice in a periodic box of side 2, |v| = 1 inwards, P = 1e-6,
# gamma = 5/3, t = 0.6 (shock at r = 0.2, post-shock rho = 64). Check: python scripts/noh_check.py
InitCondFile: noh_ics.hdf5
InitCondGenerator: "noh --n 32"
OutputDir: output_noh
TimeBegin: 0.0
TimeMax: 0.6
TimeBetSnapshot: 0.3
MaxSizeTimestep: 0.01
BoxSize: 2.0
PERIODIC: true
GAMMA: 1.6666666666666667
DesNumNgb: 64
MaxNumNgbDeviation: 2
ArtBulkViscConst: 1.0
CourantFac: 0.15
UnitLength_in_cm: 1.0
UnitMass_in_g: 1.0
UnitVelocity_in_cm_per_s: 1.0
OUTPUT_IN_DOUBLEPRECISION: true
