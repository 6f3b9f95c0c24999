"""GravityModule: tree gravity plugged into a gadgetpy run (see gadgetpy.modules.Module)."""
import hashlib

import numpy as np

from gadgetpy.errors import ParameterError
from gadgetpy.gravity import FIRST_PASS_THETA, tree_forces  # noqa: F401
from gadgetpy.gravity.softening import support_radius
from gadgetpy.modules import Module
from gadgetpy.parallel.comm import comm_of

# a particle's work (the domain decomposition's weight) is this fraction of its previous work plus
# the rest of its latest measured cost: damps the response to timing noise and the overshoot of
# a boundary that moves particles to a rank with another cost per interaction
WORK_MEMORY = 0.5

def _get(params, name, default=None):
    try:
        value = params[name]
    except KeyError:
        return default
    return default if value is None else value


def softening_per_type(params, a, comoving, npart):
    """Plummer-equivalent softening (code/comoving units) of each particle type, as GADGET-4's
    set_softenings: comoving runs use min(eps_c a, eps_max_phys) / a, others eps_c."""
    eps = np.zeros(6)
    for t in range(6):
        if npart[t] == 0:
            continue
        cls = int(_get(params, f"SofteningClassOfPartType{t}", 1))
        if not 0 <= cls <= 5:
            raise ParameterError(f"SofteningClassOfPartType{t} must be 0..5, got {cls}")
        ec = _get(params, f"SofteningComovingClass{cls}")
        if ec is None:
            raise ParameterError(
                f"SofteningComovingClass{cls} is not set but particle type {t} uses softening class "
                f"{cls} (SofteningClassOfPartType{t})")
        ec = float(ec)
        if ec < 0.0:
            raise ParameterError(f"SofteningComovingClass{cls} must be >= 0, got {ec}")
        if comoving:
            emax = _get(params, f"SofteningMaxPhysClass{cls}")
            if emax is not None and ec * a > float(emax):
                ec = float(emax) / a
        eps[t] = ec
    return eps


class GravityModule(Module):
    def __init__(self, sim):
        p = sim.params
        self.criterion = int(_get(p, "TypeOfOpeningCriterion", 1))
        if self.criterion not in (0, 1):
            raise ParameterError(f"TypeOfOpeningCriterion must be 0 or 1, got {self.criterion}")
        self.theta = float(_get(p, "ErrTolTheta", 0.5))
        self.thetamax = float(_get(p, "ErrTolThetaMax", 1.0))
        self.errtol = float(_get(p, "ErrTolForceAcc", 0.005))
        for key, value in (("ErrTolTheta", self.theta), ("ErrTolThetaMax", self.thetamax),
                           ("ErrTolForceAcc", self.errtol)):
            if not value > 0.0:
                raise ParameterError(f"{key} must be > 0, got {value}")
        self.want_pot = bool(_get(p, "EVALPOTENTIAL", False)) or bool(_get(p, "OUTPUT_POTENTIAL", False))
        self.comoving = bool(_get(p, "ComovingIntegrationOn", False))
        self.name = ("tree gravity (Barnes-Hut octree, quadrupole, "
                     + ("relative opening criterion)" if self.criterion == 1 else "geometric opening criterion)"))
        self.pmgrid = int(_get(p, "PMGRID", 0))
        self.asmth = float(_get(p, "ASMTH", 1.25))
        self.rcut = float(_get(p, "RCUT", 4.5))
        self.treepm = False
        if self.pmgrid:
            L = self._boxsize(sim)
            if L is None:
                raise ParameterError("PMGRID > 0 needs a periodic box (PERIODIC and BoxSize): TreePM "
                                     "for vacuum boundaries (GADGET's PLACEHIGHRESREGION) is not implemented")
            from gadgetpy.gravity import pm

            self.rs = pm.check_split(L, self.pmgrid, self.asmth, self.rcut)
            self.treepm = True
            self.pm_own_step = not bool(_get(p, "TREEPM_NOTIMESPLIT", False))
            self.pm_factor = float(_get(p, "MaxRMSDisplacementFac", 0.2))
            self.name = self.name[:-1] + (f"; TreePM, PMGRID {self.pmgrid}, ASMTH {self.asmth:g}, RCUT {self.rcut:g}, "
                                          + ("mesh force on its own long-range step)" if self.pm_own_step
                                             else "mesh force every step)"))
        # TreePM with the mesh on its own step (gadgetpy.gravity.pmstep): the core's kicks call it
        self.long_range = None
        # fields grav_aold (|a| of the previous force computation, for the relative criterion) and
        # grav_work (interactions of the last force computations): valid once computed
        self._aold_valid = False
        self._work_valid = False
        # the potential of the last all-active force computation is kept in the field grav_pot,
        # valid while the positions it was computed at are unchanged: _pot_key is their digest
        self._pot_key = None
        self.domain = None
        self.comm = comm_of(sim)

    def setup(self, sim, resumed):
        self.domain = getattr(sim, "domain", None)
        self._sim = sim
        softening_per_type(sim.params, self._a(sim), self.comoving, sim.particles.npart)  # check now
        sim.particles.allocate("grav_aold")
        sim.particles.allocate("grav_work")
        sim.particles.allocate("grav_pot")
        if self.want_pot:
            sim.particles.allocate("pot")
        if self.treepm and self.pm_own_step:
            from gadgetpy.gravity.pmstep import LongRangeStep

            sim.particles.allocate("acc_pm")
            self.long_range = LongRangeStep(sim, self.rs, self.pm_factor)
            sim.long_range = self.long_range

    @property
    def _aold(self):
        return self._sim.particles.grav_aold if self._aold_valid else None

    def particles_changed(self, sim):
        self._pot_key = None  # the potential kept is of the old set

    @staticmethod
    def _positions_key(p):
        """A digest of the positions (BLAKE2b, 128 bits: equal digests mean equal positions but
        with a chance of 2^-128), instead of a copy of them."""
        return p.n, hashlib.blake2b(np.ascontiguousarray(p.pos).tobytes(), digest_size=16).digest()

    @staticmethod
    def _a(sim):
        return float(getattr(sim.time, "a", 1.0))

    def _hsoft(self, sim):
        p = sim.particles
        eps_t = softening_per_type(sim.params, self._a(sim), self.comoving, p.npart)
        return support_radius(eps_t[p.ptype.astype(np.int64)])

    def _boxsize(self, sim):
        L = getattr(sim, "boxsize", None)
        return None if L is None else np.asarray(L, dtype=np.float64).reshape(3)

    def _forces(self, sim, active_mask, full=False, potential=True):
        """(acc, pot, interactions) of the tree (TreePM: with the mesh part, unless the mesh is on its
        own step and not ``full``: then the short-range part only; with ``potential`` False the
        mesh potential is left out, and pot is not the potential)."""
        p = sim.particles
        aold = self._aold if (self.criterion == 1 and self._have_aold()) else None
        mode = 1 if aold is not None else 0
        if self.treepm and self.long_range is not None and not full:
            from gadgetpy.gravity import treepm_short_range

            return treepm_short_range(p.pos, p.mass, self._hsoft(sim), float(sim.units.G), mode, self.theta,
                                      self.errtol, self.thetamax, aold, self._boxsize(sim), self.pmgrid,
                                      self.asmth, self.rcut, active=active_mask, ids=p.ids,
                                      root=self.domain.root if self.domain is not None else None, comm=self.comm,
                                      domain=self.domain)
        if self.treepm:
            # the mesh force of all particles with the tree's (every step without PMOwnTimestep)
            from gadgetpy.gravity import treepm_forces

            return treepm_forces(p.pos, p.mass, self._hsoft(sim), float(sim.units.G), mode, self.theta,
                                 self.errtol, self.thetamax, aold, self._boxsize(sim), self.pmgrid,
                                 self.asmth, self.rcut, active=active_mask, potential=potential, ids=p.ids,
                                 root=self.domain.root if self.domain is not None else None, comm=self.comm,
                                 domain=self.domain)
        if self.comm.size > 1:
            from gadgetpy.gravity.let import distributed_tree_forces

            return distributed_tree_forces(self.comm, self.domain, p.pos, p.mass, self._hsoft(sim), p.ids,
                                           float(sim.units.G), mode, self.theta, self.errtol, self.thetamax, aold,
                                           self._boxsize(sim), active_mask)
        return tree_forces(p.pos, p.mass, self._hsoft(sim), float(sim.units.G), mode, self.theta,
                           self.errtol, self.thetamax, aold, self._boxsize(sim), active=active_mask, ids=p.ids,
                           root=self.domain.root if self.domain is not None else None)

    def _have_aold(self):
        """Every rank has |a_old| of all its particles (a collective decision)."""
        return bool(self.comm.min(int(self._aold_valid)))

    def compute_forces(self, sim, active):
        p = sim.particles
        active = active.index
        n = p.n
        self._n = n
        if self.comm.sum(n) == 0:
            return
        active = np.asarray(active, dtype=np.int64)
        mask = np.zeros(n, dtype=np.bool_)
        mask[active] = True
        all_active = bool(self.comm.min(int(len(active) == n)))
        lr = self.long_range
        pot_long = None
        # the mesh potential (one inverse transform and interpolation of four) only where it is used:
        # EVALPOTENTIAL, or the energy statistics due at this step (they take the potential kept
        # below; the same condition on every rank)
        due = getattr(sim, "_statistics_due", None)
        need_pot = self.want_pot or due is None or bool(due())
        if lr is not None and lr.due(sim.ti):  # the mesh force of everybody, at a long-range step's end
            from gadgetpy.gravity import treepm_long_range

            acc_long, pot_long = treepm_long_range(p.pos, p.mass, float(sim.units.G), self._boxsize(sim),
                                                   self.pmgrid, self.asmth, potential=need_pot, comm=self.comm)
            p.acc_pm[:] = acc_long
            lr.fresh = True
            lr.computations += 1
        if self.criterion == 1 and not self._have_aold():
            # first step of the relative criterion: a geometric pass provides |a_old| (GADGET)
            acc0, _, _ = self._forces(sim, None)
            if lr is not None:
                acc0 = acc0 + p.acc_pm
            p.grav_aold[:] = np.sqrt((acc0 ** 2).sum(axis=1))
            self._aold_valid = True
        acc, pot, nint = self._forces(sim, None if all_active else mask, potential=need_pot)
        if pot_long is not None:
            pot = pot + pot_long
        if self.want_pot and pot is not None and (lr is None or pot_long is not None):
            # the potential of the active particles at their force time (black holes reposition on
            # it; snapshots refill every particle); with the mesh on its own step, only where the
            # mesh potential is of now
            p.pot[active] = pot[active]
        cost = self._rank_cost(nint[active])
        work = p.grav_work
        if len(active) == n:  # every local particle (active is 0 .. n-1): whole arrays
            p.acc += acc
            total = acc if lr is None else acc + p.acc_pm  # |a_old| is of the total force (GADGET)
            p.grav_aold[:] = np.sqrt((total ** 2).sum(axis=1))  # the same formula as below: the same bits
            work[:] = nint * cost if not self._work_valid else WORK_MEMORY * work + (1.0 - WORK_MEMORY) * nint * cost
        else:
            p.acc[active] += acc[active]
            total = acc[active] if lr is None else acc[active] + p.acc_pm[active]
            p.grav_aold[active] = np.sqrt((total ** 2).sum(axis=1))
            if not self._work_valid:
                work[:] = 1.0
            work[active] = WORK_MEMORY * work[active] + (1.0 - WORK_MEMORY) * nint[active] * cost
        self._aold_valid = self._work_valid = True
        self.interactions = float(nint[active].mean()) if len(active) else 0.0
        if all_active and (need_pot or not self.treepm) and (lr is None or pot_long is not None):
            p.grav_pot[:] = pot
            self._pot_key = self._positions_key(p)
        else:
            self._pot_key = None

    def _rank_cost(self, nint_active):
        """The work of a particle is its interaction count times this rank's measured walk time
        per interaction relative to the mean over the ranks (1 on one rank). Interactions do not
        all cost the same (particle-particle against node, cache behaviour of dense regions):
        on 2 ranks of a Plummer sphere with equal counts the walks differed by 6.5%. The
        decomposition balances the measured times; the forces do not depend on it."""
        if self.comm.size == 1:
            return 1.0
        from gadgetpy.gravity.let import distributed_tree_forces

        seconds = float(getattr(distributed_tree_forces, "last_traffic", {}).get("seconds", {}).get("walk", 0.0))
        count = float(np.sum(nint_active))
        total_seconds, total_count = self.comm.exact_sum(np.array([seconds, count]))
        if seconds <= 0 or count <= 0 or total_seconds <= 0:
            return 1.0
        return (seconds / count) / (total_seconds / total_count)

    def _potential(self, sim):
        p = sim.particles
        self._n = p.n
        cached = self._pot_key is not None and self._pot_key == self._positions_key(p)
        if self.comm.min(int(cached)):
            return p.grav_pot
        if self.comm.sum(p.n) == 0:
            return np.zeros(0)
        _, pot, _ = self._forces(sim, None, True)  # full: the mesh part too
        p.grav_pot[:] = pot
        self._pot_key = self._positions_key(p)
        return p.grav_pot

    def energies(self, sim):
        p = sim.particles
        if self.comm.sum(p.n) == 0:
            return {"potential": 0.0}
        return {"potential": float(0.5 * np.dot(p.mass, self._potential(sim)))}

    def before_snapshot(self, sim):
        if self.want_pot:
            sim.particles.allocate("pot")[:] = self._potential(sim)

    def timestep_limit(self, sim, active):
        """GADGET's gravitational criterion dt = sqrt(2 ErrTolIntAccuracy eps / |a|) in physical
        units (GADGET-2 timestep.c; Springel 2005 eq. 34): eps the Plummer-equivalent softening
        of the particle's type (times a in comoving runs), |a| the total acceleration (gravity with
        the long-range mesh force, and hydrodynamics; the comoving one over a^2)."""
        p = sim.particles
        a = self._a(sim)
        eps_t = softening_per_type(sim.params, a, self.comoving, p.npart)
        active = active.index
        eps = eps_t[p.ptype[active].astype(np.int64)] * (a if self.comoving else 1.0)
        total = p.acc[active] if self.long_range is None else p.acc[active] + p.acc_pm[active]
        acc = np.sqrt(np.einsum("ij,ij->i", total, total))
        if self.comoving:
            acc = acc / a**2
        with np.errstate(divide="ignore"):
            return np.sqrt(2.0 * sim.params["ErrTolIntAccuracy"] * eps / acc)

    def restart_state(self):
        """Whether |a| of the previous step (the relative opening criterion) and the work are
        set (both are fields; the core saves the domain decomposition)."""
        state = {"aold_valid": np.int64(self._aold_valid), "work_valid": np.int64(self._work_valid)}
        if self.long_range is not None:
            state.update(self.long_range.state())
        return state

    def restore_state(self, state):
        self._aold_valid = bool(state["aold_valid"])
        self._work_valid = bool(state["work_valid"])
        if self.long_range is not None:
            if "pm_ti_begin" not in state:
                raise ParameterError("the restart file has no long-range (PM) step: it was written with the "
                                     "mesh force every step (TREEPM_NOTIMESPLIT)")
            self.long_range.restore(state)

    def work(self):
        return self._sim.particles.grav_work if self._work_valid else None
