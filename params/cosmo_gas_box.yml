# DRAFT (does not run correctly yet: comoving integration and TreePM are in, but SPH has no comoving
# form yet (hydro kick factors, a-scalings). Originally: needs comoving integration in the core, comoving SPH and fast periodic
# gravity). Non-radiative LambdaCDM box: 2 x 32^3 particles (dark matter + gas offset by half a
# cell, masses split by Omega_b / Omega_0), 25 Mpc/h, 2LPT ICs at z = 49, run to z = 0.
InitCondFile: cosmo_gas_ics.hdf5
InitCondGenerator: "cosmo-box --n 32 --box 25000 --redshift 49 --seed 1 --omega0 0.3 --omega-lambda 0.7 --omega-baryon 0.045 --hubble-param 0.7 --sigma8 0.8 --ns 0.96 --lpt 2"
OutputDir: output_cosmo_gas
SnapshotFileBase: snapshot
ICFormat: 3
SnapFormat: 3
ComovingIntegrationOn: 1
TimeBegin: 0.02
TimeMax: 1.0
TimeOfFirstSnapshot: 0.02
TimeBetSnapshot: 1.25
MaxSizeTimestep: 0.01
Omega0: 0.3
OmegaLambda: 0.7
OmegaBaryon: 0.045
HubbleParam: 0.7
BoxSize: 25000.0
PERIODIC: true
SELFGRAVITY: true
UnitLength_in_cm: 3.085678e21
UnitMass_in_g: 1.989e43
UnitVelocity_in_cm_per_s: 1e5
GAMMA: 1.6666666666666667
DesNumNgb: 64
MaxNumNgbDeviation: 2
ArtBulkViscConst: 1.0
CourantFac: 0.15
MinGasTemp: 20.0
TypeOfOpeningCriterion: 1
ErrTolForceAcc: 0.005
ErrTolTheta: 0.5
SofteningClassOfPartType0: 0
SofteningClassOfPartType1: 1
SofteningComovingClass0: 20.0      # 1/40 of the mean spacing 781 kpc/h
SofteningMaxPhysClass0: 10.0
SofteningComovingClass1: 20.0
SofteningMaxPhysClass1: 10.0
