"""Declarations of the gravity module (plain data: no kernels are imported here).

Its parameters are in gadgetpy/params/declared/gravity.py."""
from gadgetpy.fields import ALL_TYPES, Field, register
from gadgetpy.modules import ModuleSpec, register_module

register_module(ModuleSpec("gravity", "gadgetpy.gravity.module:GravityModule", "SELFGRAVITY", order=10,
                           doc="tree (or TreePM) self-gravity"))

register(
    Field("pot", "Potential", "f8", 1, ALL_TYPES, velocity=2, a_scaling=-1, module="gravity",
          doc="gravitational potential (EVALPOTENTIAL / OUTPUT_POTENTIAL)"),
    Field("acc_pm", None, "f8", 3, ALL_TYPES, length=-1, velocity=2, module="gravity", snapshot=False,
          doc="long-range (mesh) acceleration of TreePM at the start of the long-range step"),
    Field("grav_aold", None, "f8", 1, ALL_TYPES, module="gravity", snapshot=False, has_units=False,
          doc="|a| of the particle's last force computation (the relative opening criterion)"),
    Field("grav_work", None, "f8", 1, ALL_TYPES, module="gravity", snapshot=False, has_units=False,
          doc="interactions of the last force computations times the rank's cost (domain balance)"),
    Field("grav_pot", None, "f8", 1, ALL_TYPES, velocity=2, module="gravity", snapshot=False, restart=False,
          doc="potential of the last force computation of all particles (kept for the energy log and "
              "snapshots while the positions are unchanged)"),
)
