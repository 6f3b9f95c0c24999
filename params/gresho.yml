# Gresho-Chan vortex, 3D slab (32 x 32 x 4 lattice, unit box in x, y; z side 1/8), gamma = 5/3,
# t = 1. Reference: the initial state. Check: python scripts/gresho_check.py output_gresho
InitCondFile: gresho_ics.hdf5
InitCondGenerator: "gresho --n 32 --z-bits 3"
OutputDir: output_gresho
TimeBegin: 0.0
TimeMax: 1.0
TimeBetSnapshot: 0.5
MaxSizeTimestep: 0.01
BoxSize: 1.0
PERIODIC: true
LONG_Z_BITS: 3
GAMMA: 1.6666666666666667
DesNumNgb: 64
MaxNumNgbDeviation: 1
ArtBulkViscConst: 1.0
CourantFac: 0.15
UnitLength_in_cm: 1.0
UnitMass_in_g: 1.0
UnitVelocity_in_cm_per_s: 1.0
OUTPUT_IN_DOUBLEPRECISION: true
