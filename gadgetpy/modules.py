"""The interface every physics module fills in.

A run is a loop over modules. ``gadgetpy.simulation`` decides from the parameters (and the
particle types present, e.g. SPH needs gas) which modules are on (see ``MODULES`` there) and
imports only those; a module that is off costs nothing. The call order within a step:

    kick(dt/2) -> drift(dt) -> compute_forces -> kick(dt/2) -> timestep_limit

(the core kicks velocities with ``particles.acc`` and drifts positions itself; the hooks are for
the module's own variables).
Modules see the Simulation (``sim``) and use only:

- ``sim.params[name]``   the parameter values (reading one marks it as used);
- ``sim.units``          code units and constants (``gadgetpy.units.Units``);
- ``sim.particles``      the particle arrays (``gadgetpy.particles.Particles``);
- ``sim.time``           the current time (``sim.time.t``, ``sim.time.a`` for comoving runs);
- ``sim.comm``           the communicator.

They never read files or parse parameters themselves.
"""


class Module:
    #: short, human-readable scheme name; goes into the logs and the snapshot header
    name = "none"

    def __init__(self, sim):
        """Read the module's parameters (``sim.params[...]``) and check them."""

    def setup(self, sim):
        """Called once after the ICs are loaded (or a restart is read): allocate arrays."""

    def kick(self, sim, active, dt):
        """Advance the module's own evolved variables (e.g. entropy) of the active particles by
        a kick of length dt; the core kicks the velocities itself."""

    def drift(self, sim, dt):
        """Predict the module's variables of all particles over a drift of length dt (called
        after the core has drifted the positions)."""

    def compute_forces(self, sim, active):
        """Add this module's accelerations to ``sim.particles.acc`` for the particles whose
        indices are in ``active`` (an int64 array; all particles for now)."""

    def timestep_limit(self, sim, active):
        """Largest allowed timestep for each active particle (array), or None for no limit."""
        return None

    def energies(self, sim):
        """Energies for the energy log, e.g. {"potential": value} (code units)."""
        return {}

    def before_snapshot(self, sim):
        """Fill the fields this module writes to snapshots (e.g. the potential)."""

    def restart_state(self):
        """{name: array} of the module's own state that a restart must restore (beyond the
        particle fields of the field table, which the core saves)."""
        return {}

    def restore_state(self, state):
        """Take back what restart_state() returned."""

    def local_arrays(self):
        """{name: (array, "all" | "gas")}: the module's own per-particle arrays (aligned with all
        particles or with the gas), which must travel with the particles when the domain
        decomposition moves them between ranks (``set_local_arrays`` receives them back)."""
        return {}

    def set_local_arrays(self, sim, arrays):
        """Take the moved arrays of ``local_arrays`` (the particles are already ``sim.particles``)."""
        for name, array in arrays.items():
            setattr(self, name, array)

    def work(self):
        """Cost of each particle in the last force computation (array aligned with all particles,
        e.g. interactions), for balancing the domains; None: no estimate."""
        return None
