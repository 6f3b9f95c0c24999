"""Outputs of a run: snapshots (and their FOF group catalogues), used/unused parameter files,
the energy, info and timings logs, cpu.txt and the progress line (a part of ``Simulation``).
Every file is written under a temporary name and renamed when complete."""
import math
import os
import sys
import time as wallclock

import numpy as np

from gadgetpy import __version__
from gadgetpy.errors import ParameterError
from gadgetpy.integrator import hms
from gadgetpy.io import formats
from gadgetpy.io.atomic import AtomicFiles
from gadgetpy.io.ics import snapshot_data
from gadgetpy.params import loader
from gadgetpy.timeline import TIMEBASE


class Outputs:
    def _write_parameter_files(self):
        """used_parameters.yml (every value the run reads, defaults filled in) and
        unused_parameters.yml (keys of the file that nothing read), as SWIFT does."""
        used = self.used_parameters()
        unused = self.params.unused()
        if not self.comm.is_root:
            return
        header = f"written by gadgetpy {__version__} for {self.source}"
        for name, values in (("used_parameters.yml", used), ("unused_parameters.yml", unused)):
            path = os.path.join(self.output_dir, name)
            with AtomicFiles([path]) as (tmp,):
                with open(tmp, "w") as f:
                    f.write(loader.to_yaml_text(values, header))

    def used_parameters(self):
        # The core's own keys are read at start-up; output-related ones below are read here so
        # that they always appear in the used set and in every snapshot.
        for name in ("OutputDir", "SnapshotFileBase", "NumFilesPerSnapshot", "SnapFormat", "Omega0", "OmegaLambda",
                     "OmegaBaryon", "HubbleParam", "BoxSize", "OUTPUT_IN_DOUBLEPRECISION", "IDS_64BIT",
                     "TimeLimitCPU", "CpuTimeBetRestartFile", "TimeBetStatistics", "NTYPES", "DOUBLEPRECISION"):
            self.params[name]
        return self.params.used()

    def _open_logs(self, new):
        mode = "w" if new else "a"
        d = self.output_dir
        # logs from rank 0 only (the others write to nowhere, so the code reads the same); line
        # buffered: every line is on disk when written, also in a run that is killed
        names = ("energy.txt", "info.txt", "timings.txt")
        paths = [os.path.join(d, n) for n in names] if self.comm.is_root else [os.devnull] * 3
        self.energy_log, self.info_log, self.timings_log = (open(path, mode, buffering=1) for path in paths)
        self.energy_columns = None  # set at the first line, from the energies the modules report
        self.info_log.write(self.module_table)
        if new:
            self.timings_log.write("# seconds of each step (not cumulative): step time dt wall_step "
                                   + " ".join(k.replace(" ", "_") for k in self.timings) + "\n")
        self.timings_before = dict(self.timings)  # the parts' seconds at the end of the previous step
        self.cpu_before = None  # the parts' seconds at the previous block of cpu.txt
        self.cpu_append = not new  # a resumed run adds its blocks to the earlier jobs' ones
        self.last_statistics_ti = None

    def _log_timings(self, dt, wall_step):
        """A line of timings.txt: the seconds of this step, in total and in each part."""
        parts = " ".join(f"{v - self.timings_before.get(k, 0.0):.6g}" for k, v in self.timings.items())
        self.timings_log.write(f"{self.step} {self.time.t:.10g} {dt:.6g} {wall_step:.6g} {parts}\n")
        self.timings_before = dict(self.timings)

    def energies(self):
        p = self.particles
        v = p.vel_pred / self.time.a if self.comoving else p.vel_pred  # peculiar velocity
        kinetic = 0.5 * float(np.sum(p.mass * np.einsum("ij,ij->i", v, v)))
        thermal = float(np.sum(p.of_type(0, "mass") * p.u)) if p.npart[0] else 0.0
        parts = {"kinetic": kinetic, "thermal": thermal}
        for module in self.modules:
            parts.update(module.energies(self))
        names = sorted(parts)
        totals = self.comm.sum(np.array([parts[k] for k in names], dtype=np.float64))  # the logs' sums
        parts = dict(zip(names, (float(x) for x in totals)))
        parts["total"] = sum(parts.values())
        return parts

    def _log_energy(self):
        e = self.energies()
        if self.energy_columns is None:
            self.energy_columns = ["total", "kinetic", "thermal"] + sorted(set(e) - {"total", "kinetic", "thermal"})
            if self.step == 0:
                self.energy_log.write("# gadgetpy energy log; columns: time " + " ".join(self.energy_columns) + "\n")
        self.energy_log.write(f"{self.time.t:.17g} " + " ".join(f"{e.get(n, 0.0):.17g}" for n in self.energy_columns)
                              + "\n")

    def _statistics_due(self):
        """TimeBetStatistics: a difference of times, in comoving runs a factor in a (as TimeBetSnapshot)."""
        between = self.params["TimeBetStatistics"]
        if self.last_statistics_ti is None or between <= 0:
            return True
        last = self.timeline.time(self.last_statistics_ti)
        if self.comoving:
            return self.time.t >= last * between * (1 - 1e-12)
        return self.time.t - last >= between * (1 - 1e-12)

    def snapshot_path(self, number):
        path = self.snapshot_name(number)
        if self.params["NumFilesPerSnapshot"] > 1:
            os.makedirs(os.path.dirname(path), exist_ok=True)
        return path

    def snapshot_name(self, number):
        """The path of snapshot ``number`` (with several files: their base name in snapdir_NNN)."""
        base = self.params["SnapshotFileBase"]
        if self.params["NumFilesPerSnapshot"] > 1:
            return os.path.join(self.output_dir, f"snapdir_{number:03d}", f"{base}_{number:03d}")
        return os.path.join(self.output_dir, f"{base}_{number:03d}.hdf5")

    def check_ics_not_overwritten(self, ic_files):
        """GADGET numbers the snapshots of a run from 000: a run from one of its own snapshots into
        the same OutputDir would overwrite it. Stop before, and say how to number on."""
        nfiles = self.params["NumFilesPerSnapshot"]
        ics = {os.path.realpath(name) for name in ic_files}
        for number in range(self.snapshot_number, self.snapshot_number + len(self.outputs)):
            name = self.snapshot_name(number)
            suffix = ".hdf5" if self.params["SnapFormat"] == 3 else ""  # legacy binary: no suffix
            files = [name[:-len(".hdf5")] + suffix] if nfiles == 1 else [f"{name}.{k}{suffix}" for k in range(nfiles)]
            if ics & {os.path.realpath(f) for f in files}:
                raise ParameterError(f"{self.source}: InitCondFile: {self.params['InitCondFile']} would be "
                                     f"overwritten by snapshot {number:03d} of this run (same OutputDir and "
                                     f"SnapshotFileBase); set SnapshotNumberStart: {number + 1} to number the "
                                     "snapshots after it, or another OutputDir")

    def header(self, t):
        h = {"Time": t, "Redshift": 1.0 / t - 1.0 if self.comoving else 0.0, "BoxSize": self.params["BoxSize"] if self.boxsize is not None else 0.0,
             "GadgetpyVersion": __version__,
             "Schemes": "; ".join(m.name for m in self.modules) or "none (ballistic)",
             "Kernel": getattr(self, "kernel_name", "none"),
             # GADGET's convention, recorded so that readers need not guess: SmoothingLength is
             # the radius where the kernel reaches zero, not its standard deviation.
             "SmoothingLengthConvention": "kernel support radius (W(r, h) = 0 for r >= h), as GADGET"}
        for module in self.modules:
            h.update(module.header_flags)
        return h

    def snapshot_parameters(self):
        used = self.used_parameters()
        parameters = {k: v for k, v in used.items() if loader.registry()[k].kind == "parameter"}
        if not self.params["ComovingIntegrationOn"]:
            # yt takes a file as cosmological when OmegaLambda != 0 and would then apply h
            # factors; a non-comoving run records a non-cosmological universe.
            for key in ("Omega0", "OmegaLambda", "OmegaBaryon"):
                parameters[key] = 0.0
        config = {k: v for k, v in used.items() if loader.registry()[k].kind == "config" and v not in (False, 0)}
        return parameters, config

    def write_snapshot(self, t):
        t0 = wallclock.perf_counter()
        for module in self.modules:
            module.before_snapshot(self)
        import copy

        p = copy.copy(self.particles)  # shallow: only the velocity array is replaced
        p.vel = self.particles.vel_pred / self.time.a**1.5 if self.comoving else self.particles.vel_pred
        parameters, config = self.snapshot_parameters()
        data = snapshot_data(p, self.header(t), parameters, config, double=self.params["OUTPUT_IN_DOUBLEPRECISION"],
                             long_ids=self.params["IDS_64BIT"])
        path = self.snapshot_path(self.snapshot_number)
        if self.comm.size > 1:
            from gadgetpy.parallel import pio

            written = pio.write_snapshot(self.comm, data, path, self.params["NumFilesPerSnapshot"],
                                         self.params["MaxFilesWithConcurrentIO"])
        else:
            written = formats.write_snapshot(data, path, fmt=self.params["SnapFormat"],
                                             nfiles=self.params["NumFilesPerSnapshot"])
        if self.params["FOF"]:
            self._write_groups(p, parameters, config)
        names = list(written) if isinstance(written, (list, tuple)) and written else [path]
        shown = names[0] if len(names) == 1 else f"{names[0]} .. {os.path.basename(names[-1])}"
        self.info_log.write(f"snapshot {self.snapshot_number:03d} at time {t:.17g}: {shown}\n")
        self.snapshot_number += 1
        self.timings["snapshot"] += wallclock.perf_counter() - t0

    def _write_groups(self, p, parameters, config):
        """On-the-fly FOF (GADGET-4's FOF option): a fof_tab file beside each snapshot, from the
        group service (gadgetpy.groups)."""
        from gadgetpy.analysis.fof import write_fof_tab

        catalogue = self.groups.find(p, parameters, config)
        header = self.header(self.time.t)
        path = os.path.join(self.output_dir, f"fof_tab_{self.snapshot_number:03d}.hdf5")
        if self.comm.is_root:
            write_fof_tab(catalogue, path, header, parameters=parameters)
            spread = f" ({catalogue['GroupsAcrossRanks']} on several ranks, {catalogue['MergeRounds']} merge rounds)" \
                if "MergeRounds" in catalogue else ""
            self.info_log.write(f"fof_tab {self.snapshot_number:03d}: {len(catalogue['GroupLen'])} groups{spread}\n")
        self.comm.barrier()

    def _outputs_due(self):
        """Write the snapshots due at the current time, a sync point: the active particles are
        synchronised there, the others drifted and predicted (snapshots inside a step are written
        by Stepping._drift_to_outputs)."""
        while self.next_output < len(self.outputs) and self.outputs[self.next_output] <= self.ti:
            self.write_snapshot(self.time.t)
            self.next_output += 1

    def _write_cpu_summary(self):
        """A block of cpu.txt in GADGET-4's layout, at every restart write and at the end: per part
        the seconds since the previous block ("diff") and since the start of this job
        ("cumulative"), each with its share of the total; on several ranks the mean over the ranks,
        then the imbalance and the megabytes sent per rank."""
        comm = self.comm
        short = {m.name: m.id for m in self.modules}  # module ids: the display names are long
        labels = [short.get(k, k) for k in self.timings] + ["rest", "communication"]
        parts = list(self.timings.values())
        total = self.wall_used()
        # rest: set-up, ICs, the first forces, each step's bookkeeping and logs; communication overlaps
        # the parts (MPI calls in them)
        values = np.array([total] + parts + [total - sum(parts), comm.seconds, comm.bytes_sent])
        per_rank = np.array(comm.allgather(values))
        top_bin = comm.max(int(self.particles.ti_step[self.active.index].max(initial=1))).bit_length() - 1
        if not comm.is_root:
            return
        cumulative = per_rank.mean(axis=0)
        diff = cumulative - (self.cpu_before if self.cpu_before is not None else 0.0)
        self.cpu_before = cumulative
        lines = [f"Step {self.step}, Time: {self.time.t:g}, CPUs: {comm.size}, HighestActiveTimeBin: {top_bin}\n",
                 f"{'diff':>30s}{'cumulative':>27s}\n"]
        for k, label in enumerate(["total"] + labels):
            depth = 0 if k == 0 else 1
            lines.append(f"{'':{2 * depth}s}{label.replace(' ', '_'):{20 - 2 * depth}s}"
                         f"{diff[k]:10.2f}  {100 * diff[k] / max(diff[0], 1e-300):5.1f}% "
                         f"{cumulative[k]:10.2f}  {100 * cumulative[k] / max(cumulative[0], 1e-300):5.1f}%\n")
        if comm.size > 1:
            compute = per_rank[:, 0] - per_rank[:, -2]  # total minus time in MPI calls
            lines.append(f"imbalance_(largest/mean_of_total_minus_communication) "
                         f"{compute.max() / max(compute.mean(), 1e-300):.4g}\n")
            lines.append(f"megabytes_sent {cumulative[-1] / 1e6:.6g}\n")
        path = os.path.join(self.output_dir, "cpu.txt")
        old = ""
        if self.cpu_append and os.path.exists(path):
            with open(path) as f:
                old = f.read()
        self.cpu_append = True
        with AtomicFiles([path]) as (tmp,):  # the blocks so far and this one
            with open(tmp, "w") as f:
                f.write(old + "".join(lines) + "\n")

    def close(self):
        for log in (self.energy_log, self.info_log, self.timings_log):
            log.close()


class Progress:
    """Progress line on stderr: step, time, dt, the fraction of the whole timeline done (also
    after --restart), steps per second and ETA of this job, at most once a second; with
    ``lines=False`` (--quiet) only the final summary line."""

    def __init__(self, sim, lines=True):
        self.sim = sim
        self.lines = lines
        self.start = wallclock.time()
        self.ti0, self.step0 = sim.ti, sim.step
        self.last = 0.0
        self.printed_step = None
        self.tty = sys.stderr.isatty()

    def update(self, dt, force=False):
        now = wallclock.time()
        sim = self.sim
        if not self.lines or sim.step == self.printed_step or (not force and now - self.last < 1.0):
            return
        self.last, self.printed_step = now, sim.step
        elapsed = now - self.start
        done = sim.ti / TIMEBASE
        eta = elapsed * (TIMEBASE - sim.ti) / (sim.ti - self.ti0) if sim.ti > self.ti0 else math.inf
        rate = (sim.step - self.step0) / elapsed if elapsed > 0 else 0.0
        line = (f"step {sim.step:7d}  t = {sim.time.t:.6g}  dt = {dt:.3g}  {100 * done:5.1f}%  "
                f"{rate:.3g} steps/s  ETA {hms(eta)}")
        print(("\r" + line) if self.tty else line, end="" if self.tty else "\n", file=sys.stderr, flush=True)

    def done(self, status):
        self.update(getattr(self.sim, "last_dt", 0.0), force=True)  # unless the step is printed already
        if self.tty and self.printed_step is not None:
            print(file=sys.stderr)
        if status != "interrupted":  # that one prints its own line
            print(f"gadgetpy: {status} at step {self.sim.step}, t = {self.sim.time.t:.6g}, "
                  f"{self.sim.snapshot_number} snapshots in {self.sim.output_dir}", file=sys.stderr)
