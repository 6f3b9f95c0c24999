# Non-radiative LambdaCDM box with gas, the starting point for subgrid physics: 2 x 32^3 particles
# (dark matter on the lattice, gas on the lattice shifted by half a cell, masses split by
# Omega_b / Omega_0), 50 Mpc/h, 2LPT ICs at z = 49 (Eisenstein & Hu 1998 with baryon wiggles,
# sigma8 0.8, ns 0.96), TreePM gravity + comoving SPH (GADGET-2's form, README "Comoving SPH").
# The ICs hold InternalEnergy = 0 (cosmo-box --temperature 0, as N-GenIC's) and InitGasTemp sets
# it: 45 K = T_CMB (1 + z) at decoupling (z = 150), adiabatic (1 + z)^2 since.
# Checks: python scripts/cosmo_gas_check.py output_cosmo_gas (adiabatic T ~ a^-2 of the
#         unshocked gas, entropy never falling, the Layzer-Irvine energy equation)
# Measured (2 cores shared with 4 other sessions, load average 8.6 -> 13.4): 459 steps, 29 min wall,
# 8.5 min CPU (tree 566 s, SPH 134 s of the wall time); no particle's A falls (to the 1.5e-7 of
# single-precision snapshots), unshocked gas keeps A (T ~ a^-2), shocked (A > 1.1 A_0) fraction
# 0.6% at z = 7.8, 9% at z = 5.25, 61% at z = 2.1, max A / A_0 = 8.7e6; Layzer-Irvine drift
# 2.6e-3 of max |W|. (TimeBetStatistics 0 needs the potential every step, which the steps with few
# active particles recompute for everybody: raise it for a faster run without the check.)
InitCondFile: cosmo_gas_ics.hdf5
InitCondGenerator: "cosmo-box --n 32 --box 50000 --redshift 49 --seed 1 --omega0 0.3 --omega-lambda 0.7 --omega-baryon 0.045 --hubble-param 0.7 --sigma8 0.8 --ns 0.96 --lpt 2 --temperature 0"
OutputDir: output_cosmo_gas
SnapshotFileBase: snapshot
ICFormat: 3
SnapFormat: 3
ComovingIntegrationOn: 1
TimeBegin: 0.02                    # z = 49
TimeMax: 0.32                      # z = 2.125: TimeMax / TimeBegin = 16 = sqrt(2)^8, so that every
TimeOfFirstSnapshot: 0.02          # output lies on a power-of-two tick of the timeline (an output
TimeBetSnapshot: 1.4142135623730951  # elsewhere costs ~log2(steps) extra short steps to land on it)
MaxSizeTimestep: 0.025             # d ln a
TimeBetStatistics: 0.0             # energy.txt every step (the Layzer-Irvine check)
Omega0: 0.3
OmegaLambda: 0.7
OmegaBaryon: 0.045
HubbleParam: 0.7
BoxSize: 50000.0                   # kpc/h
PERIODIC: true
SELFGRAVITY: true
UnitLength_in_cm: 3.085678e21      # kpc/h
UnitMass_in_g: 1.989e43            # 1e10 Msun/h
UnitVelocity_in_cm_per_s: 1e5      # km/s
InitGasTemp: 45.0                  # K, where the ICs give InternalEnergy = 0
GAMMA: 1.6666666666666667
DesNumNgb: 64
MaxNumNgbDeviation: 2
ArtBulkViscConst: 1.0
CourantFac: 0.15
TypeOfOpeningCriterion: 1
ErrTolForceAcc: 0.005
ErrTolTheta: 0.5
SofteningClassOfPartType0: 0
SofteningClassOfPartType1: 1
SofteningComovingClass0: 40.0      # 1/40 of the mean spacing 1562 kpc/h
SofteningMaxPhysClass0: 20.0
SofteningComovingClass1: 40.0
SofteningMaxPhysClass1: 20.0
PMGRID: 64                         # TreePM mesh (GADGET-4 Config option)
