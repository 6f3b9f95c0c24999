"""Physics modules: how they are declared, found and switched on, and the interface they fill in.

A module is one folder (a Python package) with a ``declare.py`` of plain data: its parameters
(``gadgetpy.params.schema.declare``), its per-particle fields (``gadgetpy.fields.register``) and
one ``ModuleSpec`` (``register_module``) that says which parameter switches it on and where its
class is. ``discover()`` imports every such ``declare.py``: those of gadgetpy's own subpackages
and those of the packages in the folders named by the environment variable
``GADGETPY_MODULE_PATH`` (a ``os.pathsep``-separated list, like PYTHONPATH). A new module is
therefore a new folder: no core file is edited. The module's kernels are imported only when the
parameters switch it on; a module that is off costs nothing.

The step, as the core calls the hooks (GADGET's order; ``gadgetpy.simulation``):

    drift(interval)                       everybody, to the next sync point
    compute_forces(active)                the active set, each module adding to particles.acc
    kick(active, interval)                second half kick of the step that ended
    subgrid(active, interval)             sub-grid physics over the step that ended (cooling,
                                          star formation, feedback, black holes), in ``order``
    timestep_limit(active)                new steps; then the limiter; then the first half kick

``interval`` is a ``gadgetpy.integrator.Interval``: integer ticks, the physical time and the
kick and drift factors of the same interval, so no module turns a dt back into ticks.
``active`` is the core's ``ActiveSet``: the active particles' indices with per-type views
(``active.of_type(0)``: type-relative indices), rebuilt by the core after every change of the
particle set.

Modules see the run through the typed context ``Context`` below (the Simulation is one): its
attributes and services, never the Simulation's private methods. They never read files or parse
parameters themselves.
"""
import importlib
import importlib.util
import os
import sys
from dataclasses import dataclass
from typing import Protocol

MODULE_PATH_ENV = "GADGETPY_MODULE_PATH"


class Context(Protocol):
    """What a module may use of the run (``gadgetpy.simulation.Simulation`` provides it)."""

    params: "object"  # ParameterSet: params[name] (reading marks the key as used)
    source: str  # the parameter file (for error messages)
    units: "object"  # gadgetpy.units.Units: code units and constants
    particles: "object"  # gadgetpy.particles.Particles: every field of the table
    time: "object"  # .t (code time, the scale factor in comoving runs), .a, .ti
    ti: int  # the integer time of the timeline now
    seed: int  # RandomSeed, for gadgetpy.random
    comm: "object"  # gadgetpy.parallel.comm communicator (serial on one rank)
    integrator: "object"  # gadgetpy.integrator.Integrator: factors, the timeline
    domain: "object"  # gadgetpy.parallel.domain.Domain
    boxsize: "object"  # None (open boundaries) or the 3 box sides
    comoving: bool
    active: "object"  # gadgetpy.integrator.ActiveSet of the step
    lifecycle: "object"  # gadgetpy.lifecycle.Lifecycle: spawn, convert, remove
    neighbours: "object"  # gadgetpy.neighbours.NeighbourService: search, deliver
    groups: "object"  # gadgetpy.groups.GroupFinder: FOF groups, fof_group_nr
    hydro: "object"  # gadgetpy.sph.thermal.Thermal (None without SPH)

    def kick(self, active, ti0, ti1):
        """Kick particles (an ActiveSet) from ti0 to ti1 (the core's and every module's variables)."""


@dataclass(frozen=True)
class ModuleSpec:
    id: str  # stable id: restart files key each module's state by it (never the display name)
    target: str  # "package.module:ClassName", imported only when the module is on
    switch: str  # the parameter that switches it on (a bool or a number; on when true)
    order: int  # call order within a step (gravity 10, SPH 20, cooling 30, star formation 40, ...)
    condition: object = None  # optional extra condition f(params, npart_total) -> bool
    doc: str = ""
    condition_doc: str = ""  # the condition in words, for the run's module table ("the ICs hold gas")

    def is_on(self, params, npart):
        if not params[self.switch]:
            return False
        return True if self.condition is None else bool(self.condition(params, npart))


_SPECS = {}
_DISCOVERED = []


def register_module(spec):
    if spec.id in _SPECS and _SPECS[spec.id] != spec:
        raise RuntimeError(f"module id {spec.id!r} registered twice")
    _SPECS[spec.id] = spec


def specs():
    """Every declared module, in call order."""
    discover()
    return sorted(_SPECS.values(), key=lambda s: (s.order, s.id))


def _extension_dirs():
    return [d for d in os.environ.get(MODULE_PATH_ENV, "").split(os.pathsep) if d]


def discover():
    """Import every declaration file once: the core's parameters, each gadgetpy subpackage's
    declare.py, and each package with a declare.py in the GADGETPY_MODULE_PATH folders."""
    key = tuple(_extension_dirs())
    if key in _DISCOVERED:
        return
    _DISCOVERED.append(key)
    import gadgetpy
    from gadgetpy.params import declared  # noqa: F401  (the core's parameters)

    root = os.path.dirname(gadgetpy.__file__)
    for name in sorted(os.listdir(root)):
        if os.path.isfile(os.path.join(root, name, "declare.py")):
            importlib.import_module(f"gadgetpy.{name}.declare")
    for folder in key:
        folder = os.path.abspath(folder)
        if not os.path.isdir(folder):
            from gadgetpy.errors import UserError

            raise UserError(f"{MODULE_PATH_ENV}: {folder} is not a directory")
        if folder not in sys.path:
            sys.path.append(folder)
        for name in sorted(os.listdir(folder)):
            if os.path.isfile(os.path.join(folder, name, "declare.py")):
                importlib.import_module(f"{name}.declare")


def make_modules(sim, npart_total):
    """The modules the parameters switch on, in call order, with the key that switched each."""
    out = []
    for spec in specs():
        if spec.is_on(sim.params, npart_total):
            path, cls = spec.target.split(":")
            module = getattr(importlib.import_module(path), cls)(sim)
            module.id = spec.id
            module.switched_by = spec.switch
            out.append(module)
    return out


class Module:
    #: short, human-readable scheme name; goes into the logs and the snapshot header
    name = "none"
    #: stable id (set from the ModuleSpec)
    id = "none"
    #: header flags this module sets in snapshots (e.g. {"Flag_Cooling": 1})
    header_flags = {}

    def __init__(self, sim):
        """Read the module's parameters (``sim.params[...]``) and check them."""

    def setup(self, sim, resumed):
        """Called once after the ICs are loaded or a restart is read (``resumed``): allocate the
        module's fields (``sim.particles.allocate``) and set their initial values."""

    def particles_changed(self, sim):
        """The particle set changed (domain exchange, particles born, removed or converted): every
        field of the table has moved with its particle; refresh what the module derived from
        counts or slices."""

    def kick(self, sim, active, interval):
        """Advance the module's own evolved variables of the active particles over ``interval``
        (an Interval aligned with ``active.index``); the core kicks the velocities itself."""

    def drift(self, sim, interval):
        """Predict the module's variables of all particles over the drift ``interval``."""

    def compute_forces(self, sim, active):
        """Add this module's accelerations to ``sim.particles.acc`` for the active particles."""

    def subgrid(self, sim, active, interval):
        """Sub-grid physics of the active particles over the step that just ended (``interval``:
        from each one's step begin to now), after the second half kick and before new timesteps
        (where GADGET calls cooling and star formation). May change the particle set through
        ``sim.lifecycle``."""

    def timestep_limit(self, sim, active):
        """Largest allowed timestep for each active particle (array), or None for no limit."""
        return None

    def energies(self, sim):
        """Energies for the energy log, e.g. {"potential": value} (code units)."""
        return {}

    def before_snapshot(self, sim):
        """Fill the fields this module writes to snapshots (e.g. the potential)."""

    def restart_state(self):
        """{name: scalar or small array} of the module's own state beyond its fields (which the
        core saves with the particles). A module that is on and finds none on restart is an error
        unless this returns {}."""
        return {}

    def restore_state(self, state):
        """Take back what restart_state() returned."""

    def work(self):
        """Cost of each particle in the last force computation (array aligned with all particles,
        e.g. interactions), for balancing the domains; None: no estimate."""
        return None
