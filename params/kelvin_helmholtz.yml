# Kelvin-Helmholtz instability, McNally et al. (2012) smooth shear layer, thin 3D slab:
# 64 x 64 x 4 lattice (unit box in x, y; z side 1/16), density 1 / 2 by particle mass, P = 2.5,
# gamma 5/3, v_y seed 0.01 sin(4 pi x), t = 1.5, snapshots every 0.05 for the mode amplitude.
# Reference: linear growth rate of the k = 4 pi mode, 3.03 (gadgetpy.ic.kelvin_helmholtz).
# Check: python scripts/kh_check.py output_kelvin_helmholtz
InitCondFile: kelvin_helmholtz_ics.hdf5
InitCondGenerator: "kelvin_helmholtz --n 64 --z-bits 4"
OutputDir: output_kelvin_helmholtz
TimeBegin: 0.0
TimeMax: 1.5
TimeBetSnapshot: 0.05
MaxSizeTimestep: 0.01
BoxSize: 1.0
PERIODIC: true
LONG_Z_BITS: 4
GAMMA: 1.6666666666666667
DesNumNgb: 64
MaxNumNgbDeviation: 1
ArtBulkViscConst: 1.0
TIMEDEP_ART_VISC: true
ViscosityAlphaMin: 0.05
CourantFac: 0.15
PRESSURE_ENTROPY_SPH: true
UnitLength_in_cm: 1.0
UnitMass_in_g: 1.0
UnitVelocity_in_cm_per_s: 1.0
OUTPUT_IN_DOUBLEPRECISION: true
