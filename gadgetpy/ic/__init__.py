"""Built-in initial-condition makers: ``gadgetpy ic SCENE -o FILE [options]``.

Each scene is a small module with ``add_arguments(parser)`` and ``make(args) -> SnapshotData``.
"""
import argparse
import importlib
import shlex

from gadgetpy.errors import UserError

SCENES = {
    "lattice": ("gadgetpy.ic.lattice", "uniform cubic lattice in a periodic box (gas or dark matter)"),
    "plummer": ("gadgetpy.ic.plummer", "Plummer sphere in equilibrium (gravity only)"),
    "kepler": ("gadgetpy.ic.kepler", "Kepler orbit: central mass and a test mass at pericentre (e = 0.9)"),
    "sod": ("gadgetpy.ic.sod", "3D Sod shock tube from two lattices of equal-mass particles"),
    "sedov": ("gadgetpy.ic.sedov", "3D Sedov-Taylor blast: energy in the central particles of a lattice"),
    "noh": ("gadgetpy.ic.noh", "3D Noh implosion: cold gas streaming radially inwards at |v| = 1"),
    "gresho": ("gadgetpy.ic.gresho", "Gresho-Chan vortex as a thin 3D slab (steady rotation against pressure)"),
    "square": ("gadgetpy.ic.square", "hydrostatic square (Saitoh & Makino 2013): dense square in pressure "
               "equilibrium, thin 3D slab"),
    "kelvin_helmholtz": ("gadgetpy.ic.kelvin_helmholtz", "Kelvin-Helmholtz instability, McNally et al. (2012) "
                         "smooth shear layer, thin 3D slab"),
    "evrard": ("gadgetpy.ic.evrard", "Evrard (1988) adiabatic collapse of a cold gas sphere, rho ~ 1/r (gravity + "
               "SPH)"),
    "glass": ("gadgetpy.ic.glass", "glass: a random set relaxed by repulsive SPH-kernel forces to uniform density "
              "without a lattice's preferred directions"),
    "cosmo-box": ("gadgetpy.ic.cosmo_box", "cosmological box: Gaussian random field (Eisenstein & Hu 1998 P(k)), "
                  "Zel'dovich or 2LPT displacements (dark matter, optionally gas)"),
    "zeldovich": ("gadgetpy.ic.zeldovich", "Zel'dovich pancake: one plane sine wave in an Einstein-de Sitter box "
                  "(analytic solution until the caustic)"),
    "bh-bondi": ("gadgetpy.ic.bh_bondi", "a black hole (type 5, with BH_Mass) at rest at the centre of a uniform "
                 "periodic gas lattice (Bondi accretion, Eddington-limited growth)"),
    "disc-galaxy": ("gadgetpy.ic.disc_galaxy", "isolated disc galaxy in equilibrium (MakeDisk: Springel, Di Matteo & "
                    "Hernquist 2005): Hernquist halo, exponential stellar and gas discs, Hernquist bulge (kpc, 1e10 "
                    "Msun, km/s)"),
    "galaxy-collision": ("gadgetpy.ic.galaxy_collision", "two disc galaxies on a parabolic orbit, each with a seed "
                         "black hole (type 5) at its centre"),
}


def scene_module(name):
    if name not in SCENES:
        raise UserError(f"unknown IC scene {name!r}; known scenes: {', '.join(SCENES)}")
    return importlib.import_module(SCENES[name][0])


def make_from_command(command, path, fmt=3, nfiles=1):
    """Run 'SCENE [options]' (as given to gadgetpy ic) and write the result to path."""
    from gadgetpy.io import formats

    words = shlex.split(command)
    if not words:
        raise UserError("InitCondGenerator is empty")
    module = scene_module(words[0])
    parser = argparse.ArgumentParser(prog=f"gadgetpy ic {words[0]}", exit_on_error=False)
    module.add_arguments(parser)
    try:
        args = parser.parse_args(words[1:])
    except (argparse.ArgumentError, SystemExit) as err:
        raise UserError(f"InitCondGenerator {command!r}: {err}") from None
    data = module.make(args)
    return formats.write_file(data, path, fmt=fmt, nfiles=nfiles)
