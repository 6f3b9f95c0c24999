# The partner of params/cosmo_dm_box.yml in a paired-and-fixed set (Angulo & Pontzen 2016):
# the same seed and fixed amplitudes, every phase shifted by pi (--invert-phases). Everything
# else is the same; run both and compare their mean P(k) (see cosmo_dm_box.yml).
InitCondFile: cosmo_dm_ics_inverted.hdf5
InitCondGenerator: "cosmo-box --n 64 --box 50000 --redshift 49 --seed 1 --omega0 0.3 --omega-lambda 0.7 --transfer-omega-baryon 0.045 --hubble-param 0.7 --sigma8 0.8 --ns 0.96 --lpt 2 --fixed-amplitude --invert-phases"
OutputDir: output_cosmo_dm_inverted
SnapshotFileBase: snapshot
ICFormat: 3
SnapFormat: 3
ComovingIntegrationOn: 1
TimeBegin: 0.02                    # a_start = 1 / (1 + 49)
TimeMax: 1.0
TimeOfFirstSnapshot: 0.02
TimeBetSnapshot: 1.25              # a factor in comoving runs: a = 0.02 * 1.25^n
MaxSizeTimestep: 0.01              # d ln a
TimeBetStatistics: 1.25            # energy.txt at each output (a factor in a); 0 would recompute the
                                   # potential of every particle at every step, half the run's cost
Omega0: 0.3
OmegaLambda: 0.7
OmegaBaryon: 0.0
HubbleParam: 0.7
BoxSize: 50000.0                   # kpc/h
PERIODIC: true
SELFGRAVITY: true
UnitLength_in_cm: 3.085678e21      # kpc/h
UnitMass_in_g: 1.989e43            # 1e10 Msun/h
UnitVelocity_in_cm_per_s: 1e5      # km/s
TypeOfOpeningCriterion: 1
ErrTolForceAcc: 0.005
ErrTolTheta: 0.5
SofteningClassOfPartType1: 1
SofteningComovingClass1: 20.0      # 1/40 of the mean spacing 781 kpc/h
SofteningMaxPhysClass1: 10.0
PMGRID: 128                        # TreePM mesh, 2 N^(1/3) (GADGET-4 Config option; its DM-L50-N128
                                   # example uses 3 N^(1/3)): 3x cheaper short-range walk than PMGRID 64
