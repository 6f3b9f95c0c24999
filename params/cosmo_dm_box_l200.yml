# Dark-matter-only LambdaCDM box for the large-scale growth check: 48^3 particles in 200 Mpc/h,
# 2LPT ICs at z = 49, run to z = 0; the same cosmology, P(k), seed and fixed amplitudes as
# params/cosmo_dm_box.yml, in a box whose fundamental modes (k_f = 0.031 h/Mpc) are linear at
# z = 0 (one-loop SPT over the box's modes: -1.6% and -1.8% in the first two shells). Its partner
# with inverted phases is params/cosmo_dm_box_l200_inverted.yml. Cost: 1567 steps, ~28 min of
# one core (docs/cosmology.md, session 4).
# Check: the pair's mean P(k) within 5% of linear theory in the first 3 shells (measured -1.0%,
# -2.9%, -0.3%), the FOF mass function against Jenkins et al. 2001:
#   python scripts/cosmo_box_check.py output_cosmo_dm_l200/snapshot_000.hdf5 output_cosmo_dm_l200/snapshot_018.hdf5 \
#          --pair output_cosmo_dm_l200_inverted/snapshot_000.hdf5 output_cosmo_dm_l200_inverted/snapshot_018.hdf5 \
#          --transfer-omega-baryon 0.045 --bins 3
InitCondFile: cosmo_dm_l200_ics.hdf5
InitCondGenerator: "cosmo-box --n 48 --box 200000 --redshift 49 --seed 1 --omega0 0.3 --omega-lambda 0.7 --transfer-omega-baryon 0.045 --hubble-param 0.7 --sigma8 0.8 --ns 0.96 --lpt 2 --fixed-amplitude"
OutputDir: output_cosmo_dm_l200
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
BoxSize: 200000.0                  # kpc/h
PERIODIC: true
SELFGRAVITY: true
UnitLength_in_cm: 3.085678e21      # kpc/h
UnitMass_in_g: 1.989e43            # 1e10 Msun/h
UnitVelocity_in_cm_per_s: 1e5      # km/s
TypeOfOpeningCriterion: 1
ErrTolForceAcc: 0.005
ErrTolTheta: 0.5
SofteningClassOfPartType1: 1
SofteningComovingClass1: 104.0     # 1/40 of the mean spacing 4167 kpc/h
SofteningMaxPhysClass1: 52.0
PMGRID: 96                         # 2 N^(1/3), as in cosmo_dm_box.yml
