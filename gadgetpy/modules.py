"""The interface every physics module fills in.

A run is a loop over modules. ``gadgetpy.simulation`` decides from the parameters which modules
are on (see ``MODULES`` there) and imports only those; a module that is off costs nothing.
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
