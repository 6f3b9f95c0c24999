"""Parameters of the gravity module (GADGET-4 names and meanings)."""
from gadgetpy.params.schema import Param, declare

_M = "gravity"

declare(
    Param("SELFGRAVITY", bool, False, "", "switch on self-gravity (tree forces)", _M, kind="config"),
    Param("EVALPOTENTIAL", bool, False, "",
          "compute the gravitational potential (energy log, snapshots)", _M, kind="config"),
    Param("OUTPUT_POTENTIAL", bool, False, "", "write the potential to snapshots (implies its evaluation)",
          _M, kind="config"),
    Param("PMGRID", int, 0, "",
          "TreePM mesh cells per dimension (along the longest side of a stretched box) for periodic "
          "boxes; 0: no PM, tree + Ewald", _M, kind="config", minimum=0),
    Param("ASMTH", float, 1.25, "",
          "TreePM split scale r_s in mesh cells (long-range force ~ exp(-k^2 r_s^2))", _M,
          kind="config", minimum=0.0),
    Param("RCUT", float, 4.5, "",
          "TreePM short-range cut-off radius in units of r_s (the tree ignores nodes beyond it)", _M,
          kind="config", minimum=0.0),
    Param("TREEPM_NOTIMESPLIT", bool, False, "",
          "TreePM: compute the mesh force with the tree's at every step instead of on its own long-range "
          "step (GADGET-4's option; gadgetpy/gravity/pmstep.py)", _M, kind="config"),
    Param("MaxRMSDisplacementFac", float, 0.2, "",
          "comoving TreePM: the long-range step lets each particle type's rms velocity move a particle by at "
          "most this fraction of min(its mean spacing, the split scale r_s) (GADGET-2)", _M, minimum=0.0),
    Param("TypeOfOpeningCriterion", int, 1, "",
          "tree opening criterion: 0 geometric Barnes-Hut (ErrTolTheta), 1 relative (ErrTolForceAcc)",
          _M, choices=(0, 1)),
    Param("ErrTolTheta", float, 0.5, "",
          "opening angle of the geometric criterion (also used for the first step of the relative one)",
          _M, minimum=0.0),
    Param("ErrTolThetaMax", float, 1.0, "",
          "largest opening angle the relative criterion may accept", _M, minimum=0.0),
    Param("ErrTolForceAcc", float, 0.005, "",
          "relative criterion: open a node when G M l^2 / r^4 > ErrTolForceAcc |a_old|", _M, minimum=0.0),
)

for _k in range(6):
    declare(
        Param(f"SofteningComovingClass{_k}", float, None, "UnitLength",
              f"Plummer-equivalent (comoving) softening of softening class {_k}", _M, minimum=0.0),
        Param(f"SofteningMaxPhysClass{_k}", float, None, "UnitLength",
              f"largest physical softening of class {_k} (comoving runs: eps = min(eps_c a, eps_max) / a)",
              _M, minimum=0.0),
        Param(f"SofteningClassOfPartType{_k}", int, 1, "",
              f"softening class (0-5) of particle type {_k}", _M, minimum=0, maximum=5),
    )
