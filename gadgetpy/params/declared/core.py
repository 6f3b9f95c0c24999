"""Parameters of the core: files, times, units, box, outputs, run control.

Names, meanings and units are GADGET-4's wherever GADGET-4 has the parameter. Keys of kind
"config" are GADGET-4's compile-time Config.sh options, run-time keys here.
"""
from gadgetpy.params.schema import Param, declare

CORE = "core"

declare(
    # --- files
    Param("InitCondFile", str, None, "", "initial conditions file (with or without the .hdf5 suffix; "
          "a base name for multi-file sets)", CORE, required=True),
    Param("OutputDir", str, None, "", "directory for snapshots, logs and restart files", CORE, required=True),
    Param("SnapshotFileBase", str, "snapshot", "", "base name of snapshot files (no dots)", CORE),
    Param("ICFormat", int, 3, "", "IC file format: 1, 2 (legacy binary) or 3 (HDF5)", CORE, choices=(1, 2, 3)),
    Param("SnapFormat", int, 3, "", "snapshot format: 3 HDF5 (GADGET-4 layout), 1 or 2 legacy binary "
          "(snapshot_NNN without suffix; datasets the format has no block for are left out, with a warning); "
          "group catalogues are HDF5", CORE, choices=(1, 2, 3)),
    Param("NumFilesPerSnapshot", int, 1, "", "files per snapshot (several: snapdir_NNN/)", CORE, minimum=1),
    Param("MaxFilesWithConcurrentIO", int, 0, "", "snapshot files written at the same time under MPI (0: all "
          "NumFilesPerSnapshot at once)", CORE, minimum=0),
    Param("RandomSeed", int, 42, "", "seed of every stochastic decision (star formation, winds, black holes); the "
          "numbers are a function of (seed, integer time, stream, particle ID[, second ID]), the same on any "
          "number of MPI ranks and after a restart "
          "(gadgetpy.random)", CORE, minimum=0),
    Param("InitCondGenerator", str, "", "", "gadgetpy extension: 'SCENE [options]' of 'gadgetpy ic' that "
          "makes InitCondFile when that file does not exist yet", CORE),
    # --- times
    Param("TimeBegin", float, None, "code time (scale factor if comoving)", "start of the run", CORE,
          required=True),
    Param("TimeMax", float, None, "code time (scale factor if comoving)", "end of the run", CORE, required=True),
    Param("ComovingIntegrationOn", int, 0, "", "1: comoving integration with the scale factor as time "
          "variable", CORE, choices=(0, 1)),
    # --- outputs
    Param("OutputListOn", int, 0, "", "1: output times from OutputListFilename", CORE, choices=(0, 1)),
    Param("OutputListFilename", str, "", "", "file with one output time per line", CORE),
    Param("TimeOfFirstSnapshot", float, 0.0, "code time (scale factor if comoving)", "time of the first "
          "snapshot", CORE),
    Param("TimeBetSnapshot", float, 0.0, "code time (factor in a if comoving)", "interval between "
          "snapshots (a ratio in comoving runs); 0: no regular snapshots", CORE, minimum=0.0),
    Param("SnapshotNumberStart", int, 0, "", "gadgetpy: number of the first snapshot of a run (not of a "
          "--restart); a run from snapshot N of the same OutputDir sets N + 1", CORE, minimum=0),
    Param("TimeBetStatistics", float, 0.0, "code time (factor in a if comoving)", "interval between "
          "lines of energy.txt; 0: every step", CORE, minimum=0.0),
    # --- run control
    Param("TimeLimitCPU", float, 1.0e30, "s", "wall-clock limit of this job (a --restart job counts its own "
          "time, as in GADGET): the run writes restart files and stops when it has used 85% of it", CORE,
          minimum=0.0),
    Param("CpuTimeBetRestartFile", float, 3600.0, "s", "wall-clock time between restart files", CORE,
          minimum=0.0),
    # --- timesteps
    Param("MaxSizeTimestep", float, None, "code time (d ln a if comoving)", "largest timestep of any "
          "particle (the top of the power-of-two timestep bins)", CORE, required=True, minimum=0.0),
    Param("AccuracyPreset", str, "default", "", "gadgetpy: fast | default | precise sets ErrTolForceAcc, "
          "ErrTolTheta, ErrTolIntAccuracy, CourantFac, DesNumNgb (cubic spline) and MaxNumNgbDeviation "
          "together; keys the file sets win (gadgetpy/params/presets.py; measured error and cost: "
          "docs/validation.md)", "timestep", choices=("fast", "default", "precise")),
    Param("ErrTolIntAccuracy", float, 0.025, "", "accuracy of the gravitational timestep criterion "
          "dt = sqrt(2 ErrTolIntAccuracy eps / |a|)", "timestep", minimum=0.0),
    Param("TimestepLimiter", bool, True, "", "gadgetpy: neighbour timestep limiter with wake-up for SPH "
          "(Saitoh & Makino 2009; Durier & Dalla Vecchia 2012)", "timestep"),
    Param("TimestepLimiterFactor", int, 4, "", "gadgetpy: largest ratio of a gas particle's step to its "
          "neighbours' shortest step (a power of two)", "timestep", choices=(2, 4, 8, 16)),
    Param("MinSizeTimestep", float, 0.0, "code time (d ln a if comoving)", "smallest allowed timestep", CORE,
          minimum=0.0),
    # --- units
    Param("UnitLength_in_cm", float, 3.085678e21, "cm", "code length unit", CORE, minimum=0.0),
    Param("UnitMass_in_g", float, 1.989e43, "g", "code mass unit", CORE, minimum=0.0),
    Param("UnitVelocity_in_cm_per_s", float, 1.0e5, "cm/s", "code velocity unit", CORE, minimum=0.0),
    Param("GravityConstantInternal", float, 0.0, "code units", "G in code units; 0: computed from the "
          "unit system", CORE, minimum=0.0),
    # --- cosmology
    Param("Omega0", float, 0.0, "", "matter density parameter at z=0", CORE, minimum=0.0),
    Param("OmegaLambda", float, 0.0, "", "cosmological-constant density parameter at z=0", CORE),
    Param("OmegaBaryon", float, 0.0, "", "baryon density parameter at z=0", CORE, minimum=0.0),
    Param("HubbleParam", float, 1.0, "", "h = H0 / (100 km/s/Mpc), for the h-scaling of units", CORE,
          minimum=0.0),
    Param("Hubble", float, 0.0, "code units", "H0 = 100 km/s/Mpc in code units; 0: from the unit system",
          CORE, minimum=0.0),
    # --- box
    Param("BoxSize", float, 0.0, "code length (comoving)", "side of the periodic box", CORE, minimum=0.0),
    Param("HydrodynamicsOn", int, 1, "", "gadgetpy: 1 evolves gas (type 0) with SPH, as GADGET always does; "
          "0 moves gas particles as collisionless tracers with constant InternalEnergy", CORE, choices=(0, 1)),
    Param("DebugCheckUniqueIDs", bool, False, "", "gadgetpy: check after every birth, death or conversion of "
          "particles that every ID is held by one particle over all ranks (gathers the IDs: for debugging)", CORE),
    # --- gas, needed by the I/O of any run with gas
    Param("InitGasTemp", float, 0.0, "K", "initial gas temperature when the ICs have no InternalEnergy", CORE,
          minimum=0.0),
    Param("MinGasTemp", float, 0.0, "K", "floor of the gas temperature", CORE, minimum=0.0),
    # --- compile-time options of GADGET-4, run-time here
    Param("PERIODIC", bool, False, "", "periodic box of side BoxSize", CORE, kind="config"),
    Param("LONG_X_BITS", int, 0, "", "stretched box: the x side is BoxSize / 2^LONG_X_BITS", CORE,
          kind="config", minimum=0, maximum=20),
    Param("LONG_Y_BITS", int, 0, "", "stretched box: the y side is BoxSize / 2^LONG_Y_BITS", CORE,
          kind="config", minimum=0, maximum=20),
    Param("LONG_Z_BITS", int, 0, "", "stretched box: the z side is BoxSize / 2^LONG_Z_BITS", CORE,
          kind="config", minimum=0, maximum=20),
    Param("GAMMA", float, 5.0 / 3.0, "", "adiabatic index of the gas", CORE, kind="config", minimum=1.0),
    Param("NTYPES", int, 6, "", "number of particle types (gadgetpy: always 6)", CORE, kind="config",
          choices=(6,)),
    Param("DOUBLEPRECISION", int, 1, "", "gadgetpy always computes in double precision; accepted for "
          "GADGET-4 Config files", CORE, kind="config", choices=(0, 1, 2)),
    Param("OUTPUT_IN_DOUBLEPRECISION", bool, False, "", "snapshot floats in double precision (default: "
          "single, as GADGET-4)", CORE, kind="config"),
    Param("IDS_64BIT", bool, False, "", "64-bit particle IDs in snapshots (gadgetpy always holds 64-bit "
          "IDs; 32-bit IDs are written only when they fit)", CORE, kind="config"),
)
