"""Numba's compile: how long a run spends in it, and ``gadgetpy compile`` to fill the cache ahead.

A first run on a machine (or after the code changed) compiles every numba kernel the scene
uses before its first step; later runs load them from numba's cache (gadgetpy.kernel_cache: a directory named by the hash of
the package's source, in ``gadgetpy/__pycache__`` or under ``NUMBA_CACHE_DIR``). Two things here:

``CompileClock``: counts the seconds numba spends compiling (its ``numba:compile`` events,
which fire only on a cache miss) while it is installed, and shows them while it compiles:
``gadgetpy: compiling numba kernels (first run on this machine): 23 s`` (one line updated in
place on a terminal; a line at 10, 30, 60, 120 ... s in a log file), then
``gadgetpy: compiled 41 numba kernels in 31 s (cached for the next runs)`` when it is done.

``gadgetpy compile [PARAMFILE ...]``: compiles, ahead of a batch job, the kernels a run of each
parameter file uses, by running the scene in miniature: the same parameters, the file's ICs
subsampled to at most ``MINIATURE_PARTICLES`` particles of each type (masses scaled up so that
the densities stay), a few steps, into a temporary OutputDir that is removed afterwards. The
miniature goes through the very code of the run, so it compiles the same specialisations (a
kernel compiles once per combination of argument types, not per value or size). Kernels that a
run calls only later (star formation once gas is dense enough, FOF at a group-finding time)
may still compile in the run itself; the run reports them. Without a parameter file it runs
the built-in miniature scenes of ``BUILTIN_SCENES``, which switch on every module.
"""
import os
import shutil
import sys
import tempfile
import threading
import time

import numpy as np

from gadgetpy import kernel_cache
from gadgetpy.errors import UserError

#: particles of each type kept in a miniature (above the serial/parallel switch of the tree walk,
#: gravity.SERIAL_BELOW = 1024, so that the miniature takes the same branches as a real run)
MINIATURE_PARTICLES = 2048
#: steps a miniature runs (the first forces, then steps with the timestep hierarchy and limiter)
MINIATURE_STEPS = 3
#: the miniature's ICs are read in this many evenly spread pieces (a representative share,
#: without reading a whole large IC file)
MINIATURE_PIECES = 16


# ----------------------------------------------------------------------------- the clock
class CompileClock:
    """Seconds numba spends compiling while installed (a context manager).

    ``seconds``: compile time so far (wall clock, outermost compilations only, so nested ones
    are not counted twice); ``kernels``: compilations (every specialisation, nested ones
    included). With ``announce`` a thread shows the time while numba compiles (on ``stream``)
    and prints a summary line when a phase of compiling ends (no compile for ``quiet_after`` s).
    """

    def __init__(self, announce=False, stream=None, quiet_after=1.0, what="first run on this machine"):
        self.announce = announce
        self.stream = stream if stream is not None else sys.stderr
        self.quiet_after = quiet_after
        self.what = what
        self.seconds = 0.0
        self.kernels = 0
        self._depth = 0
        self._t0 = 0.0
        self._last_end = 0.0
        self._phase_seconds = 0.0
        self._phase_kernels = 0
        self._phase_open = False
        self._dirty = False
        self._next_log = 10.0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = None
        self._listener = None
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    # numba.core.event.Listener interface (installed by __enter__)
    def _on_start(self):
        with self._lock:
            if self._depth == 0:
                self._t0 = time.perf_counter()
                self._phase_open = True
            self._depth += 1

    def _on_end(self):
        with self._lock:
            self._depth -= 1
            self.kernels += 1
            self._phase_kernels += 1
            if self._depth == 0:
                now = time.perf_counter()
                self.seconds += now - self._t0
                self._phase_seconds += now - self._t0
                self._last_end = now

    def _phase_elapsed(self):
        running = time.perf_counter() - self._t0 if self._depth > 0 else 0.0
        return self._phase_seconds + running

    def _tick(self):
        while not self._stop.wait(1.0):
            self._show()

    def _show(self, final=False):
        with self._lock:
            if not self._phase_open:
                return
            elapsed = self._phase_elapsed()
            idle = self._depth == 0 and time.perf_counter() - self._last_end > self.quiet_after
            if idle or final:
                if self._depth == 0:
                    self._phase_open = False
                    line = (f"gadgetpy: compiled {self._phase_kernels} numba kernels in {elapsed:.0f} s "
                            f"(cached for the next runs)")
                    self._print(line, end=True)
                    self._phase_seconds = 0.0
                    self._phase_kernels = 0
                    self._next_log = 10.0
                return
            what = f" ({self.what})" if not self.what.startswith("for ") else f" {self.what}"
            line = f"gadgetpy: compiling numba kernels{what}: {elapsed:.0f} s"
            if self.tty:
                self._print(line, end=False)
            elif elapsed >= self._next_log:
                self._print(line, end=True)
                self._next_log *= 2 if self._next_log >= 30 else 3

    def _print(self, line, end):
        try:
            if self.tty:
                self.stream.write("\r" + line + ("\033[K\n" if end else "\033[K"))
                self._dirty = not end
            else:
                self.stream.write(line + "\n")
            self.stream.flush()
        except (OSError, ValueError):  # the stream went away (closed pipe): the run goes on
            pass

    def __enter__(self):
        from numba.core import event

        clock = self

        class _Listener(event.Listener):
            def on_start(self, ev):
                clock._on_start()

            def on_end(self, ev):
                clock._on_end()

        self._listener = _Listener()
        event.register("numba:compile", self._listener)
        if self.announce:
            self._thread = threading.Thread(target=self._tick, name="gadgetpy-compile-clock", daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc):
        from numba.core import event

        event.unregister("numba:compile", self._listener)
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._show(final=True)
        return False

    def summary(self):
        """One line for info.txt (None when nothing was compiled)."""
        if not self.kernels:
            return None
        return (f"numba: {self.kernels} kernels compiled in {self.seconds:.1f} s of this job (a first run on this "
                f"machine, or the code changed; cached for the next runs)")


# ----------------------------------------------------------------------------- miniatures
def _subsample(path, expected_format, what, target=MINIATURE_PARTICLES, pieces=MINIATURE_PIECES):
    """SnapshotData with at most ``target`` particles of each type of the IC file ``path``: evenly
    spread pieces of each type's list, masses (dataset or MassTable) scaled by N / n so that
    the mean densities stay."""
    from gadgetpy.io import formats
    from gadgetpy.io.snapdata import SnapshotData

    fileset = formats.scan_file(path, expected_format=expected_format, what=what)
    totals = fileset.totals()
    ranges_list = []
    for j in range(pieces):
        ranges = {}
        for t, n in enumerate(totals):
            n = int(n)
            if n == 0:
                continue
            if n <= target:
                if j == 0:
                    ranges[t] = (0, n)
                continue
            per = target // pieces
            lo = (j * n) // pieces
            ranges[t] = (lo, min(lo + per, n))
        if ranges:
            ranges_list.append(ranges)
    parts = [fileset.read(r) for r in ranges_list]
    data = SnapshotData(header=dict(parts[0].header), parameters=dict(parts[0].parameters),
                        config=dict(parts[0].config))
    data.header["MassTable"] = parts[0].header["MassTable"].copy()
    for t, n in enumerate(totals):
        chunks = [p.particles[t] for p in parts if t in p.particles]
        if not chunks:
            continue
        data.particles[t] = {name: np.concatenate([c[name] for c in chunks]) for name in chunks[0]}
        kept = len(next(iter(data.particles[t].values())))
        scale = float(n) / kept
        if scale != 1.0:
            if "Masses" in data.particles[t]:
                data.particles[t]["Masses"] = data.particles[t]["Masses"] * scale
            data.header["MassTable"][t] *= scale
    return data


def miniature_parameters(paramfile, config, workdir):
    """The parameters of the miniature of ``paramfile`` (a ParameterSet): its ICs subsampled into
    ``workdir`` (made first, as a run would, when only InitCondGenerator is given), OutputDir
    in workdir."""
    from gadgetpy.io import formats
    from gadgetpy.params import loader

    params = loader.load(paramfile, config)
    path, generator = params["InitCondFile"], params["InitCondGenerator"]
    try:
        formats.detect_format(path)
        exists = True
    except UserError:
        exists = False
    fmt = params["ICFormat"]
    if not exists:
        if not generator:
            raise UserError(f"{paramfile}: InitCondFile: {path}: file not found (and no InitCondGenerator "
                            "to make it)")
        from gadgetpy.ic import make_from_command

        path = os.path.join(workdir, "full_ics.hdf5")
        make_from_command(generator, path, 3)
        fmt = 3
    data = _subsample(path, fmt, f"InitCondFile of {paramfile}")
    ics = os.path.join(workdir, "miniature_ics.hdf5")
    formats.write_file(data, ics, fmt=3)
    return params.with_overrides(InitCondFile=ics, ICFormat=3, InitCondGenerator="",
                                 OutputDir=os.path.join(workdir, "output"))


def run_miniature(params, steps=MINIATURE_STEPS):
    """Run a miniature for ``steps`` steps (quietly); returns the run's status."""
    import contextlib
    import io
    import warnings

    from gadgetpy.simulation import Simulation

    # the miniature's own warnings (few particles) and its summary line are not the user's
    with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()):
        warnings.simplefilter("ignore")
        return Simulation(params, max_steps=steps, progress=False).run()


# The built-in miniatures of `gadgetpy compile` without a parameter file: together they switch
# on every module and boundary condition (open, periodic with Ewald, TreePM, comoving).
_UNITS = {"UnitLength_in_cm": 1.0, "UnitMass_in_g": 1.0, "UnitVelocity_in_cm_per_s": 1.0}
_COSMO = {"UnitLength_in_cm": 3.085678e21, "UnitMass_in_g": 1.989e43, "UnitVelocity_in_cm_per_s": 1e5,
          "ComovingIntegrationOn": 1, "TimeBegin": 0.02, "TimeMax": 0.04, "MaxSizeTimestep": 0.025,
          "Omega0": 0.3, "OmegaLambda": 0.7, "OmegaBaryon": 0.045, "HubbleParam": 0.7, "BoxSize": 50000.0,
          "PERIODIC": True, "SELFGRAVITY": True, "TypeOfOpeningCriterion": 1, "ErrTolForceAcc": 0.005,
          "SofteningClassOfPartType0": 0, "SofteningClassOfPartType1": 1, "SofteningComovingClass0": 40.0,
          "SofteningMaxPhysClass0": 20.0, "SofteningComovingClass1": 40.0, "SofteningMaxPhysClass1": 20.0}
_GRAVITY = {"SELFGRAVITY": True, "GravityConstantInternal": 1.0, "TypeOfOpeningCriterion": 1,
            "ErrTolForceAcc": 0.005, "SofteningComovingClass1": 0.02, "SofteningMaxPhysClass1": 0.02}
BUILTIN_SCENES = {
    "gravity": ("plummer --n 2048 --seed 1",
                dict(_UNITS, **_GRAVITY, TimeBegin=0.0, TimeMax=1.0, MaxSizeTimestep=0.01,
                     SofteningClassOfPartType1=1)),
    "sph": ("sod --n 8 --gamma 1.4",
            dict(_UNITS, TimeBegin=0.0, TimeMax=0.2, MaxSizeTimestep=0.01, BoxSize=2.0, PERIODIC=True,
                 LONG_Y_BITS=2, LONG_Z_BITS=2, GAMMA=1.4, TimestepLimiter=True)),
    "sph+gravity": ("evrard --n 2048 --glass-iterations 2",
                    dict(_UNITS, **_GRAVITY, TimeBegin=0.0, TimeMax=1.0, MaxSizeTimestep=0.02,
                         SofteningClassOfPartType0=1)),
    "comoving dark matter, Ewald": ("cosmo-box --n 12 --box 50000 --redshift 49 --seed 1", dict(_COSMO)),
    "comoving gas, TreePM": ("cosmo-box --n 12 --box 50000 --redshift 49 --seed 1 --omega-baryon 0.045 "
                             "--temperature 0", dict(_COSMO, PMGRID=16, InitGasTemp=45.0, GAMMA=5.0 / 3.0)),
    # dense gas (n_H ~ 1 cm^-3) at 1e6 K: cooling, and star formation above its threshold
    "cooling, star formation": (
        "lattice --n 12 --box 1 --type 0 --density 0.0032508818411608334 --u 21048.684934208854",
        dict(TimeBegin=0.0, TimeMax=0.004, MaxSizeTimestep=2.648e-05, BoxSize=1.0, PERIODIC=True, DesNumNgb=32,
             MaxNumNgbDeviation=1, COOLING=True, TreecoolFile="none", STARFORMATION=True,
             SofteningComovingClass1=0.01, SofteningMaxPhysClass1=0.01, SofteningClassOfPartType0=1,
             SofteningClassOfPartType4=1, UnitLength_in_cm=3.085678e21, UnitMass_in_g=1.989e43,
             UnitVelocity_in_cm_per_s=1e5)),
    # free-fall star formation with the Stinson et al. (2006) blastwave feedback (params/blastwave_box.yml)
    "blastwave feedback": (
        "lattice --n 12 --box 1 --type 0 --density 0.013003527364643334 --u 101.64401415770152 "
        "--velocity-dispersion 5",
        dict(TimeBegin=0.0, TimeMax=0.04092, MaxSizeTimestep=0.001023, BoxSize=1.0, PERIODIC=True, DesNumNgb=32,
             MaxNumNgbDeviation=1, COOLING=True, TreecoolFile="none", STARFORMATION=True, MULTIPHASE=False,
             CritPhysDensity=1.0, BLASTWAVE_FEEDBACK=True, UnitLength_in_cm=3.085678e21, UnitMass_in_g=1.989e43,
             UnitVelocity_in_cm_per_s=1e5)),
    # a black hole accreting from a uniform gas, with thermal feedback (params/bh_bondi.yml)
    "black holes": (
        "bh-bondi --n 12 --box 1 --density 0.0032508818411608334 --u 90 --bh-mass 1e-4",
        dict(TimeBegin=0.0, TimeMax=0.02, MaxSizeTimestep=0.0005, BoxSize=1.0, PERIODIC=True, DesNumNgb=64,
             MaxNumNgbDeviation=1, BLACK_HOLES=True, BlackHoleFeedbackFactor=0.05, BlackHoleNgbFactor=2.0,
             UnitLength_in_cm=3.085678e21, UnitMass_in_g=1.989e43, UnitVelocity_in_cm_per_s=1e5)),
}


def builtin_parameters(name, workdir):
    from gadgetpy.ic import make_from_command
    from gadgetpy.params.loader import ParameterSet

    generator, values = BUILTIN_SCENES[name]
    ics = os.path.join(workdir, "ics.hdf5")
    make_from_command(generator, ics, 3)
    values = dict(values, InitCondFile=ics, OutputDir=os.path.join(workdir, "output"), TimeBetSnapshot=1e30)
    return ParameterSet.from_dict(values, f"<gadgetpy compile: {name}>")


# ----------------------------------------------------------------------------- the command
def add_arguments(parser):
    parser.add_argument("paramfiles", nargs="*", metavar="PARAMFILE",
                        help="parameter files whose runs to compile for (none: every module, on the built-in "
                             "miniature scenes)")
    parser.add_argument("--config", help="a GADGET-4 Config.sh that applies to every PARAMFILE")
    parser.add_argument("--quiet", action="store_true", help="only the summary line")


def _workdir(near):
    """A temporary folder beside ``near`` (shared between MPI ranks, unlike a node's /tmp)."""
    base = os.path.dirname(os.path.abspath(near)) if near else os.getcwd()
    try:
        return tempfile.mkdtemp(prefix=".gadgetpy-compile-", dir=base)
    except OSError:
        return tempfile.mkdtemp(prefix="gadgetpy-compile-")


def main(args):
    """``gadgetpy compile``: run the miniature of each parameter file (or every built-in one)."""
    from gadgetpy.parallel.comm import world

    comm = world()
    announce = not args.quiet and comm.is_root
    jobs = [(f, None) for f in args.paramfiles] or [(None, name) for name in BUILTIN_SCENES]
    for f, _ in jobs:
        if f is not None and not os.path.isfile(f):
            raise UserError(f"{f}: parameter file not found")
    total = CompileClock()
    start = time.perf_counter()
    with total:
        for paramfile, name in jobs:
            label = paramfile or f"built-in scene '{name}'"
            workdir = comm.bcast(_workdir(paramfile) if comm.is_root else None)
            try:
                with CompileClock(announce=announce, what=f"for {label}") as clock:
                    params = None
                    if comm.is_root:
                        params = (miniature_parameters(paramfile, args.config, workdir) if paramfile
                                  else builtin_parameters(name, workdir))
                    params = comm.bcast(params)
                    if announce:
                        print(f"gadgetpy: compile: running {label} in miniature ({MINIATURE_STEPS} steps)",
                              file=sys.stderr, flush=True)
                    run_miniature(params)
            except UserError as err:
                raise UserError(f"compile: {label}: {err}") from None
            finally:
                comm.barrier()
                if comm.is_root:
                    shutil.rmtree(workdir, ignore_errors=True)
            if comm.is_root:
                done = (f"{clock.kernels} kernels compiled in {clock.seconds:.1f} s" if clock.kernels
                        else "nothing to compile (the cache holds every kernel it uses)")
                print(f"gadgetpy: compile: {label}: {done}", file=sys.stderr if announce else sys.stdout, flush=True)
    if comm.is_root:
        where = kernel_cache.directory() or "__pycache__ beside the sources"
        print(f"gadgetpy: compile: {total.kernels} kernels compiled in {total.seconds:.1f} s "
              f"({time.perf_counter() - start:.1f} s in all); numba cache: {where}")
    return 0
