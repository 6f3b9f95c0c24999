"""Friends-of-friends groups as a service of the run.

    sim.groups.find()        the catalogue of the particles now (collective), and every local
                             particle's group number in the field ``fof_group_nr`` (-1: none)

It runs at every snapshot when FOF is on (a fof_tab file beside it, as GADGET-4's FOF option)
and, with its own cadence, every TimeBetOnTheFlyFoF (GADGET-3's key: a time interval, a factor
in the scale factor in comoving runs) at the start of a step, before the forces, so that
sub-grid modules (black-hole seeding in the most massive groups) find the group numbers current
on every rank, and the catalogue (``sim.groups.catalogue``) on rank 0 (None on the others under
MPI: the distributed finder gathers the group rows there only). On several ranks the distributed finder
(gadgetpy.parallel.fof) gives the one-rank catalogue's bits, in a cubic periodic box or with open
boundaries (the linking length then from the bounding box of the linking particles, as `gadgetpy
fof` on a snapshot with BoxSize 0).
"""
import numpy as np

from gadgetpy.errors import ParameterError
from gadgetpy.io.ics import snapshot_data


class GroupFinder:
    def __init__(self, sim):
        self.sim = sim
        p = sim.params
        self.at_snapshots = bool(p["FOF"])
        self.between = float(p["TimeBetOnTheFlyFoF"])
        self.on = self.at_snapshots or self.between > 0
        self.catalogue = None
        self.last_time = None  # time of the last search (None: never)
        self.searches = 0
        if self.on:
            box = sim.boxsize
            if box is not None and not np.all(box == box[0]):
                raise ParameterError(f"{sim.source}: FOF needs a cubic periodic box (no LONG_*_BITS) or open "
                                     "boundaries")
            mask = p["FOF_PRIMARY_LINK_TYPES"]
            self.types = tuple(t for t in range(6) if mask >> t & 1)
            self.b, self.min_len = p["FOF_LINKLENGTH"], p["FOF_GROUP_MIN_LEN"]

    def setup(self):
        if self.on:
            self.sim.particles.allocate("fof_group_nr")

    def due(self):
        """The cadence of TimeBetOnTheFlyFoF (the first search at the first step)."""
        if self.between <= 0:
            return False
        if self.last_time is None:
            return True
        t = self.sim.time.t
        if self.sim.comoving:
            return t >= self.last_time * self.between * (1 - 1e-12)
        return t - self.last_time >= self.between * (1 - 1e-12)

    def find(self, p=None, parameters=None, config=None):
        """Groups of the particles ``p`` (default: the run's, with the snapshots' velocity
        convention); returns the catalogue and sets fof_group_nr."""
        sim = self.sim
        if p is None:
            import copy

            p = copy.copy(sim.particles)
            p.vel = sim.particles.vel_pred / sim.time.a**1.5 if sim.comoving else sim.particles.vel_pred
        if parameters is None:
            parameters, config = sim.snapshot_parameters()
        if sim.comm.size > 1:
            from gadgetpy.parallel.fof import distributed_groups

            box = None if sim.boxsize is None else float(sim.boxsize[0])
            catalogue, group_nr = distributed_groups(sim.comm, sim.domain, p.pos, p.vel, p.mass, p.ids, p.ptype,
                                                     box, b=self.b, min_len=self.min_len,
                                                     types=self.types, time=sim.time.t, comoving=sim.comoving)
        else:
            from gadgetpy.analysis.fof import group_catalogue

            data = snapshot_data(p, sim.header(sim.time.t), parameters, config, double=True, long_ids=True)
            catalogue = group_catalogue(data, b=self.b, min_len=self.min_len, types=self.types)
            group_nr = np.concatenate([catalogue["ParticleGroupNr"].get(t, np.zeros(0, dtype=np.int64))
                                       for t in range(6)])
        sim.particles.fof_group_nr[:] = group_nr
        self.catalogue = catalogue
        self.last_time = sim.time.t
        self.searches += 1
        return catalogue
