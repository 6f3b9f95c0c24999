"""The run: modules chosen by the parameters, a kick-drift-kick loop, outputs, logs, restarts.

    sim = Simulation.from_file("params.yml")      # or Simulation(ParameterSet)
    sim.run()

Step skeleton (GADGET's kick-drift-kick with hierarchical power-of-two timestep bins, see
gadgetpy.integrator):

    start: forces for all, timesteps, first half kick; snapshots due at TimeBegin hold the ICs
    repeat: next sync point = the earliest end of a step (or an output time)
            drift everybody there (positions; predicted velocities and module variables)
            domain update (particles to the ranks that own their cubes)
            active = particles whose step ends now: forces from every module, second half
            kick, the sub-grid slot (cooling, star formation, feedback, black holes; births,
            deaths and conversions of particles are applied after each module), new
            timesteps (each module's criterion) and the limiter, first half kick
            snapshots due now, logs, restart files

This file orchestrates; the step's parts are in gadgetpy/stepping.py, the files a run writes in
gadgetpy/outputs.py, the particle lifecycle in gadgetpy/lifecycle.py and the neighbour service in
gadgetpy/neighbours.py.

A module that the parameters do not switch on is never imported (``gadgetpy.modules``: each
module declares itself in its folder's declare.py and the parameter that switches it on).
"""
import glob
import hashlib
import os
import signal
import sys
import threading
import time as wallclock
import warnings

import numpy as np

from gadgetpy.errors import Interrupted, ParameterError, UserError
from gadgetpy import kernel_cache, module_report, modules as modulereg
from gadgetpy.integrator import ActiveSet, Integrator
from gadgetpy.io import formats, restart
from gadgetpy.io.ics import load_particles
from gadgetpy.groups import GroupFinder
from gadgetpy.lifecycle import Lifecycle
from gadgetpy.outputs import Outputs, Progress
from gadgetpy.neighbours import NeighbourService
from gadgetpy.parallel.comm import launched_ranks, world
from gadgetpy.parallel.domain import Domain
from gadgetpy.stepping import Stepping
from gadgetpy.params import loader
from gadgetpy.timeline import TIMEBASE, Timeline, output_ticks
from gadgetpy.units import Units

def now():
    """The run's wall clock (a function of its own, so that a test can replace it)."""
    return wallclock.time()


class Interrupts:
    """While a run goes, SIGINT, SIGTERM and SIGUSR1 (what batch systems send before the
    wall-clock limit) only note the signal: the run ends the current step, writes restart files
    and stops. A second signal stops at once (KeyboardInterrupt)."""

    NAMES = ("SIGINT", "SIGTERM", "SIGUSR1")

    def __init__(self):
        self.received = 0
        self.previous = {}

    def _note(self, signum, frame):
        if self.received:
            raise KeyboardInterrupt
        self.received = signum

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():  # signals go to the main thread only
            for name in self.NAMES:
                signum = getattr(signal, name, None)
                if signum is not None:
                    self.previous[signum] = signal.signal(signum, self._note)
        return self

    def __exit__(self, *exc):
        for signum, handler in self.previous.items():
            signal.signal(signum, handler)
        return False


class TimeState:
    """Current time as modules see it."""

    def __init__(self, timeline, ti):
        self.timeline = timeline
        self.ti = ti

    @property
    def t(self):
        return self.timeline.time(self.ti)

    @property
    def a(self):
        return self.t if self.timeline.comoving else 1.0


class Simulation(Stepping, Outputs):
    def __init__(self, params, restart_run=False, max_steps=None, progress=True):
        self.params = params
        self.source = params.source
        self.progress = progress
        self.max_steps = max_steps
        self.wall_start = now()
        self.comm = world()
        self._check_run_parameters()
        self.units = Units.from_params(params)
        self.boxsize = self._box()
        self.gamma = params["GAMMA"]
        self.output_dir = params["OutputDir"]
        if not restart_run:
            self._check_ics_exist()  # before OutputDir is made
        self._prepare_output_dir()
        self.comoving = bool(params["ComovingIntegrationOn"])
        self.timeline = Timeline(params["TimeBegin"], params["TimeMax"], comoving=self.comoving)
        self.integrator = Integrator.from_params(self.timeline, params, self.units)
        self.outputs = output_ticks(self.timeline, params, self.source)
        self.neighbours = NeighbourService(self)
        self.groups = GroupFinder(self)
        self.seed = int(params["RandomSeed"])
        self.timings = {"drift": 0.0, "kick": 0.0, "timesteps": 0.0, "domain": 0.0, "snapshot": 0.0, "restart": 0.0}
        self.long_range = None  # TreePM's long-range step (gadgetpy.gravity.pmstep), set by the gravity module
        if restart_run:
            self._resume()
        else:
            self._start()

    @classmethod
    def from_file(cls, path, config=None, **kwargs):
        return cls(loader.load(path, config), **kwargs)

    # ------------------------------------------------------------------------ set-up
    def _check_run_parameters(self):
        p = self.params
        if launched_ranks() > 1 and self.comm.size == 1:
            raise UserError(f"{self.source}: the MPI launcher announces {launched_ranks()} ranks but mpi4py sees one: "
                            "mpiexec and mpi4py come from different MPI libraries (use the mpiexec of the mpich "
                            "wheel installed with gadgetpy)")
        if p["TimeMax"] <= p["TimeBegin"]:
            raise ParameterError(f"{self.source}: TimeMax = {p['TimeMax']} must be after TimeBegin = {p['TimeBegin']}")
        if p["ComovingIntegrationOn"] and not 0 < p["TimeBegin"] < p["TimeMax"] <= 1e3:
            raise ParameterError(f"{self.source}: ComovingIntegrationOn = 1 needs scale factors 0 < TimeBegin = "
                                 f"{p['TimeBegin']} < TimeMax = {p['TimeMax']}")
        if "." in p["SnapshotFileBase"] or "/" in p["SnapshotFileBase"]:
            raise ParameterError(f"{self.source}: SnapshotFileBase = {p['SnapshotFileBase']!r} must not contain '.' or "
                                 "'/' (yt and pynbody cut file names at the first dot)")
        if p["MinSizeTimestep"] > p["MaxSizeTimestep"]:
            raise ParameterError(f"{self.source}: MinSizeTimestep = {p['MinSizeTimestep']} is larger than "
                                 f"MaxSizeTimestep = {p['MaxSizeTimestep']}")

    def _box(self):
        p = self.params
        if not p["PERIODIC"]:
            return None
        if p["BoxSize"] <= 0:
            raise ParameterError(f"{self.source}: PERIODIC is on but BoxSize = {p['BoxSize']}; give the box side")
        bits = np.array([p["LONG_X_BITS"], p["LONG_Y_BITS"], p["LONG_Z_BITS"]], dtype=np.float64)
        return p["BoxSize"] / 2.0**bits

    def _make_modules(self):
        npart = self.comm.sum(self.particles.npart.astype(np.int64))  # every rank runs the same modules
        return modulereg.make_modules(self, npart)

    def _prepare_output_dir(self):
        d = self.output_dir
        try:
            os.makedirs(d, exist_ok=True)
            probe = os.path.join(d, f".gadgetpy-write-test-{os.getpid()}")
            with open(probe, "w") as f:
                f.write("ok")
            os.remove(probe)
        except OSError as err:
            raise UserError(f"{self.source}: OutputDir {d!r} cannot be written ({err.strerror})") from None

    def _check_ics_exist(self):
        p = self.params
        if not p["InitCondGenerator"]:  # on every rank, so that none makes OutputDir
            try:
                formats.detect_format(p["InitCondFile"])
            except UserError as err:
                raise UserError(f"{self.source}: InitCondFile: {err}") from None

    def _read_ics(self):
        p = self.params
        path = p["InitCondFile"]
        generator = p["InitCondGenerator"]
        comm = self.comm
        if generator and comm.is_root and not _ic_exists(path):
            from gadgetpy.ic import make_from_command

            print(f"gadgetpy: making {path} with 'gadgetpy ic {generator}'", file=sys.stderr)
            make_from_command(generator, path, p["ICFormat"])
        comm.barrier()
        if comm.size > 1:
            from gadgetpy.parallel import pio

            data = pio.read_share(comm, path, expected_format=p["ICFormat"], what="InitCondFile")
        else:
            data = formats.read_file(path, expected_format=p["ICFormat"], what="InitCondFile")
        self.check_ics_not_overwritten(formats.detect_format(path)[1])
        source = path
        if comm.size > 1:
            pio.check_unique_ids(comm, data, source)
        particles = load_particles(data, source, box=self.boxsize, units=self.units, gamma=self.gamma,
                                   init_gas_temp=p["InitGasTemp"], min_gas_temp=p["MinGasTemp"])
        if comm.size > 1:  # every rank carries the same fields (some may hold no particle that has one)
            from gadgetpy.io.ics import extra_fields_in, load_extra_fields

            names = sorted(set().union(*comm.allgather(set(extra_fields_in(data)))))
            load_extra_fields(particles, data, names)
        if self.comoving:
            # snapshots hold sqrt(a) dx/dt; the code evolves the canonical momentum a^2 dx/dt
            particles.vel *= self.timeline.time_begin**1.5
        for name in ("vel_pred", "ti_begin", "ti_step", "spawn_count"):
            particles.allocate(name)
        return particles, data

    def _set_up_modules(self, resumed):
        self.time = TimeState(self.timeline, self.ti)
        self.active = ActiveSet(self.particles, np.arange(self.particles.n, dtype=np.int64))
        self.hydro = None  # the SPH module's thermal interface (gadgetpy.sph.thermal), when it is on
        self.modules = self._make_modules()
        for module in self.modules:
            self.timings[module.id] = 0.0
        self.groups.setup()
        for module in self.modules:
            module.setup(self, resumed)
        if self.comm.sum(int(self.particles.npart[0])) > 0 and not any(getattr(m, "evolves_gas", False)
                                                                        for m in self.modules):
            warnings.warn(f"{self.source}: the ICs hold {int(self.particles.npart[0])} gas particles but no "
                          "hydrodynamics module is on: they move as collisionless particles with constant "
                          "InternalEnergy", stacklevel=2)
        self.module_table = self._module_table() + self.units.summary()  # on stderr and in info.txt
        if self.progress and self.comm.is_root:
            print(self.module_table, end="", file=sys.stderr)

    def _module_table(self):
        """What the run models: each module that is on and the key that switched it on."""
        return module_report.modules_table(self)

    def _kernels_cached(self):
        """Whether numba's cache (gadgetpy.kernel_cache: the directory of this source) holds kernels
        of every module that is on. numba files a kernel of folder F under F's base name and the
        SHA-1 of its absolute path (numba.core.caching's get_suitable_cache_subpath)."""
        cache = kernel_cache.directory()
        if not cache:
            return True  # not configured: no guess

        def subpath(folder):
            folder = os.path.abspath(folder)
            return os.path.basename(folder) + "_" + hashlib.sha1(folder.encode()).hexdigest()

        folders = {os.path.dirname(sys.modules[type(m).__module__].__file__) for m in self.modules}
        return all(glob.glob(os.path.join(glob.escape(os.path.join(cache, subpath(f))), "*.nbi")) for f in folders)

    def _start(self):
        self.snapshot_number = self.params["SnapshotNumberStart"]
        self.particles, _ = self._read_ics()
        self.domain = Domain(self.comm, self.boxsize)
        self.lifecycle = Lifecycle(self, Lifecycle.id_bits_of(self.comm, self.particles.ids))
        self.particles = self.domain.decompose(self.particles)
        self.ti = 0
        self.step = 0
        self.next_output = 0
        self.wall_used_before = 0.0
        self._set_up_modules(resumed=False)
        self._write_parameter_files()
        self._open_logs(new=True)
        p = self.particles
        p.vel_pred[:] = p.vel
        if self.progress and self.comm.is_root and self.modules:
            cold = "" if self._kernels_cached() else "compiling the kernels on first use (up to two minutes; " \
                                                     "cached afterwards) and "
            print(f"gadgetpy: {cold}computing the first forces", file=sys.stderr, flush=True)
        self._compute_forces()
        if self.long_range is not None:  # TreePM: the first long-range step begins
            self.long_range.close_and_open(self)
        self._assign_timesteps()
        self._limit_timesteps()
        self._half_kick_forward()

    def _resume(self):
        state = restart.read_restart(self)
        self.particles = state["particles"]
        self.domain = Domain(self.comm, self.boxsize)
        self.ti = state["ti"]
        self.step = state["step"]
        self.next_output = state["next_output"]
        self.snapshot_number = state["snapshot_number"]
        self.wall_used_before = state["wall_used"]
        self.domain.restore(state["domain"])
        self.lifecycle = Lifecycle(self, state["id_bits"])
        self.groups.last_time = state["groups_last_time"]
        self._set_up_modules(resumed=True)
        self.active = ActiveSet(self.particles, state["active"])
        restart.restore_module_states(self, state["modules"])
        if self.domain.root is None:  # a restart file without a decomposition (one rank): make one
            self._update_domain(full=True)
        self._write_parameter_files()
        self._open_logs(new=False)
        if self.progress and self.comm.is_root:
            print(f"gadgetpy: resuming at step {self.step}, t = {self.time.t:.6g}; the first step loads the "
                  "kernels (compiles them on a first run)", file=sys.stderr, flush=True)
        last = state["last_statistics_ti"]
        self.last_statistics_ti = None if last < 0 else last

    # ------------------------------------------------------------------------ loop
    def wall_used(self):
        """Wall-clock seconds of this job (TimeLimitCPU is per job, as in GADGET)."""
        return now() - self.wall_start

    def wall_used_total(self):
        """Wall-clock seconds of this job and of every earlier job of the run (kept in the restart file)."""
        return self.wall_used_before + self.wall_used()

    def run(self):
        """Run to TimeMax (or to a stop: --steps, TimeLimitCPU, the stop file). Returns 'finished'
        or 'stopped'; after a signal (class Interrupts) raises errors.Interrupted."""
        with Interrupts() as interrupts:
            return self._run(interrupts)

    def _run(self, interrupts):
        self._outputs_due()  # snapshots due at the start
        if self.last_statistics_ti is None and self.step == 0:
            self._log_energy()
            self.last_statistics_ti = self.ti
        last_restart = now()
        steps_this_run = 0
        self.particle_updates = 0  # active particle-steps of this job (the cost table's rate)
        reporter = Progress(self, lines=self.progress) if self.comm.is_root else None
        comm = self.comm
        status = "finished"
        p = self.particles
        self.timings_before = dict(self.timings)  # timings.txt: the steps' own seconds
        while self.ti < TIMEBASE:
            step_start = wallclock.perf_counter()
            ti_next = self._next_sync_point()
            ti_prev = self.ti
            self._drift_to_outputs(ti_next)
            self._drift(self.ti, ti_next)
            self.ti = ti_next
            self.time.ti = ti_next
            self._update_domain()
            p = self.particles
            self.active = ActiveSet(p, np.flatnonzero(p.ti_begin + p.ti_step == self.ti))
            nactive = int(comm.sum(len(self.active)))
            if nactive and self.groups.due():  # FOF with its own cadence, before the forces
                catalogue = self.groups.find()
                if self.comm.is_root:
                    self.info_log.write(f"fof at step {self.step} (time {self.time.t:.10g}): "
                                        f"{len(catalogue['GroupLen'])} groups\n")
            if nactive:
                self._compute_forces()
                self._half_kick_to_now()
                self._subgrid()
                self._assign_timesteps()
                self._limit_timesteps()
                self._half_kick_forward()
                self.step += 1
                steps_this_run += 1
                self.particle_updates += nactive
            self._outputs_due()
            if self._statistics_due():
                self._log_energy()
                self.last_statistics_ti = self.ti
            dt = self.timeline.time(self.ti) - self.timeline.time(ti_prev)
            self.last_dt = dt
            if nactive:
                wall_step = wallclock.perf_counter() - step_start
                self.info_log.write(f"Sync-Point {self.step}, Time: {self.time.t:.17g}, Systemstep: {dt:.17g}, "
                                    f"active: {nactive}\n")
                self._log_timings(dt, wall_step)
                if reporter:
                    reporter.update(dt)
            if self.ti >= TIMEBASE:
                break
            if self.max_steps is not None and steps_this_run >= self.max_steps:
                status = "stopped"
                break
            # one allreduce a step: this job's wall time, the time since the last restart files,
            # a signal received and GADGET's stop file, so that every rank stops at the same step
            stop_file = os.path.join(self.output_dir, "stop")
            used, since_restart, signum, stop = comm.max(np.array(
                [self.wall_used(), now() - last_restart, interrupts.received,
                 comm.is_root and os.path.exists(stop_file)], dtype=np.float64))
            if signum:
                status = "interrupted"
                break
            if stop:
                if comm.is_root:
                    os.remove(stop_file)  # as GADGET does: the next job runs on
                    print(f"gadgetpy: stop file {stop_file} found; writing restart files and stopping at step "
                          f"{self.step}", file=sys.stderr)
                status = "stopped"
                break
            if used > 0.85 * self.params["TimeLimitCPU"]:
                if comm.is_root:
                    print(f"gadgetpy: 85% of TimeLimitCPU = {self.params['TimeLimitCPU']} s used; writing restart files "
                          f"and stopping at step {self.step}", file=sys.stderr)
                status = "stopped"
                break
            if since_restart > self.params["CpuTimeBetRestartFile"]:
                self.write_restart()
                last_restart = now()
        if status == "finished":
            self._write_run_files()
        else:
            self.write_restart()
        self._report_cost(reporter)  # before the summary line, which stays the last line of stderr
        if reporter:
            reporter.done(status)
        self.close()
        if status == "interrupted":
            comm.barrier()  # every rank's restart file is complete
            name = signal.Signals(int(signum)).name
            raise Interrupted(int(signum), f"{name}: restart files written at step {self.step} in "
                                           f"{os.path.join(self.output_dir, 'restartfiles')}; resume with --restart")
        return status

    def write_restart(self):
        t0 = wallclock.perf_counter()
        restart.write_restart(self)
        self.timings["restart"] += wallclock.perf_counter() - t0
        self._write_run_files()

    def _report_cost(self, reporter):
        """The cost per module at the end of the job (stderr unless --quiet, and info.txt)."""
        text = module_report.cost_table(self, self.particle_updates)
        self.cost_table = text
        if self.comm.is_root:
            self.info_log.write(text)
            if self.progress:
                after_progress = reporter is not None and reporter.tty and reporter.printed_step is not None
                print(("\n" if after_progress else "") + text, end="", file=sys.stderr)

    def _write_run_files(self):
        """cpu.txt and the parameter files, at every restart write and at the end: keys first read
        after the start (the timestep criteria's) then count as used."""
        self._write_cpu_summary()
        self._write_parameter_files()
        self.info_log.write(f"wall-clock seconds at step {self.step}: {self.wall_used():.1f} in this job, "
                            f"{self.wall_used_total():.1f} in all jobs of the run\n")
        compiled = getattr(self, "compile_clock", None)  # set by run(): numba's compile time in this job
        if compiled is not None and compiled.summary():
            self.info_log.write(compiled.summary() + "\n")




def _ic_exists(path):
    try:
        formats.detect_format(path)
        return True
    except UserError:
        return False


def run(paramfile, config=None, restart_run=False, max_steps=None, progress=True):
    from gadgetpy.compile import CompileClock
    from gadgetpy.heap import reuse_freed_memory

    reuse_freed_memory()  # the step's large temporaries reused, not page-faulted in every step

    # numba's compile time (a first run on a machine) shown while it compiles, and in info.txt
    with CompileClock(announce=progress and world().is_root) as clock:
        with warnings.catch_warnings():
            sim = Simulation(loader.load(paramfile, config), restart_run=restart_run, max_steps=max_steps,
                             progress=progress)
        sim.compile_clock = clock
        return sim.run()
