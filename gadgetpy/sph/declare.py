"""Declarations of the SPH module (plain data: no kernels are imported here).

Its parameters are in gadgetpy/params/declared/sph.py."""
from gadgetpy.fields import Field, register
from gadgetpy.modules import ModuleSpec, register_module

register_module(ModuleSpec("sph", "gadgetpy.sph.module:SPHModule", "HydrodynamicsOn", order=20,
                           condition=lambda params, npart: npart[0] > 0, condition_doc="the ICs hold gas (type 0)",
                           doc="smoothed particle hydrodynamics of the gas (type 0)"))


def _internal(name, doc, ncomp=1, dtype="f8", default=0.0):
    return Field(name, None, dtype, ncomp, (0,), module="sph", snapshot=False, has_units=False, doc=doc,
                 default=default)


register(
    Field("rho", "Density", "f8", 1, (0,), length=-3, mass=1, a_scaling=-3, h_scaling=2, module="sph",
          doc="SPH density"),
    Field("hsml", "SmoothingLength", "f8", 1, (0,), length=1, a_scaling=1, h_scaling=-1, module="sph",
          doc="SPH smoothing length (kernel support radius, GADGET's convention)"),
    Field("pressure", "Pressure", "f8", 1, (0,), length=-3, mass=1, velocity=2, a_scaling=-3, h_scaling=2,
          module="sph", restart=False, doc="gas pressure"),
    Field("entropy", None, "f8", 1, (0,), module="sph", snapshot=False, has_units=False,
          doc="entropic function A = P / rho^gamma (the evolved variable)"),
    Field("dAdt", None, "f8", 1, (0,), module="sph", snapshot=False, has_units=False,
          doc="rate of change of the entropic function"),
    Field("alpha", "ArtificialViscosity", "f8", 1, (0,), module="sph", has_units=False,
          doc="time-dependent viscosity coefficient (TIMEDEP_ART_VISC)"),
    # state of the density and force loops kept between steps
    _internal("sph_f", "grad-h factor f_i (Springel & Hernquist 2002 eq. 8)"),
    _internal("sph_divv", "velocity divergence"),
    _internal("sph_curl", "|curl v|"),
    _internal("sph_vsig", "largest signal velocity of the last force loop"),
    _internal("sph_csnd", "sound speed"),
    _internal("sph_nngb", "kernel-weighted neighbour number"),
    _internal("sph_y", "pressure-entropy SPH: y = sum_j m_j A_j^(1/gamma) W_ij"),
    _internal("sph_dydh", "pressure-entropy SPH: dy/dh"),
    _internal("sph_dndh", "pressure-entropy SPH: dn/dh"),
    _internal("sph_lag", "time since the entropy was last kicked (its prediction: A + dA/dt lag)"),
    _internal("sph_pairs", "neighbour pairs of the last force loop (domain balance)"),
    # comoving runs (see sph/module.py): the comoving SPH acceleration h, its scale s and the tick
    # of the velocity's last kick
    _internal("sph_hacc", "comoving SPH acceleration h", ncomp=3),
    _internal("sph_hscale", "s = a^-(3 gamma - 4) at the force time"),
    _internal("sph_ti_vel", "tick of the velocity's last kick", dtype="i8"),
    # the thermal interface of sub-grid modules (gadgetpy.sph.thermal)
    _internal("sph_decoupled_until", "hydrodynamically decoupled (a wind particle) until this tick; "
              "-1: coupled", dtype="i8", default=-1),
    _internal("sph_pressure_override", "physical pressure set by a sub-grid equation of state (the Springel & "
              "Hernquist effective pressure); -1: none", default=-1.0),
    _internal("sph_no_cooling_until", "radiative cooling off until this tick (blastwave feedback); -1: on",
              dtype="i8", default=-1),
)
