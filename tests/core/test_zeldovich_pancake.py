"""The Zel'dovich pancake (Zel'dovich 1970) in dark matter: before shell crossing a plane wave
evolves exactly as x = q - (a / a_c) sin(k q) / k in an Einstein-de Sitter box (issue 4: positions
to 1e-3 of the wavelength, velocities to 2% of the peak velocity).

16^3 lattice, lambda = box = 64 Mpc/h, z_i = 50, caustic at z_c = 1 (a_c = 0.5), compared at
a = 0.1, 0.175 and 0.25 (a_c / 2, where the density at the centre of the pancake is twice the mean).

Why not closer to the caustic: the particles model continuous sheets only while the sheets are
farther apart than the particles within a sheet. At a = 0.3 the central sheets are 0.4 of the
lattice spacing apart, and the force of the discrete set differs from the continuum sheet field
4 pi G rho psi by 7.7% of its peak -- the same 7.7% with the geometric criterion at theta 0.5 and
0.3 and with the relative criterion at 1e-3 (measured with gadgetpy.gravity.accelerations), so it
is the particle model, not the force solver. The errors measured here: a = 0.1: positions 6.9e-5
of the wavelength, velocities 0.44% of the peak velocity; 0.175: 2.0e-4 and 0.84%; 0.25: 4.4e-4 and 1.8%
(0.3: 8.1e-4 and 2.9%; 0.35: 1.4e-3 and 5.7%).
"""
from testutils import pancake_errors, write_params
from gadgetpy.simulation import Simulation


def test_pancake_follows_zeldovich_until_near_the_caustic(tmp_path):
    n, box, z_i = 16, 64000.0, 50.0
    a_i = 1 / (1 + z_i)
    times = [0.1, 0.175, 0.25]
    (tmp_path / "outputs.txt").write_text("\n".join(map(str, times)) + "\n")
    params = write_params(
        tmp_path / "p.yml", InitCondFile=str(tmp_path / "ics.hdf5"),
        InitCondGenerator=f"zeldovich --n {n} --box {box} --redshift {z_i} --caustic-redshift 1 --dark-matter",
        OutputDir=str(tmp_path / "out"), ComovingIntegrationOn=1, TimeBegin=a_i, TimeMax=0.25, OutputListOn=1,
        OutputListFilename=str(tmp_path / "outputs.txt"), MaxSizeTimestep=0.05, Omega0=1.0, OmegaLambda=0.0,
        HubbleParam=1.0, BoxSize=box, PERIODIC=True, SELFGRAVITY=True, TypeOfOpeningCriterion=0, ErrTolTheta=0.5,
        SofteningClassOfPartType1=1, SofteningComovingClass1=box / n / 30, SofteningMaxPhysClass1=box / n / 30,
        OUTPUT_IN_DOUBLEPRECISION=True, UnitLength_in_cm=3.085678e21, UnitMass_in_g=1.989e43,
        UnitVelocity_in_cm_per_s=1e5)
    sim = Simulation.from_file(params, progress=False)
    sim.run()
    errors = pancake_errors(tmp_path / "out", times, n, box, sim.units.H0)
    for a, position_error, velocity_error in errors:
        assert position_error < 1e-3
        assert velocity_error < 0.02
