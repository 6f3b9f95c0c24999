# Hydrostatic square (Saitoh & Makino 2013) as a thin 3D slab: 32 x 32 x 4 lattice, square of
# density 4 (4x heavier particles) in density 1, P = 2.5 everywhere, gamma 5/3, t = 1 (two sound
# crossings of the square). Exact solution: at rest. Density-entropy SPH rounds the square off;
# run with PRESSURE_ENTROPY_SPH: true to compare. Check: python scripts/square_check.py
InitCondFile: square_ics.hdf5
InitCondGenerator: "square --n 32 --z-bits 3"
OutputDir: output_square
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
PRESSURE_ENTROPY_SPH: false
UnitLength_in_cm: 1.0
UnitMass_in_g: 1.0
UnitVelocity_in_cm_per_s: 1.0
OUTPUT_IN_DOUBLEPRECISION: true
