"""Whole runs of the hydro scenes against their references (docs/reference/TEST_PROBLEMS.md and
PEERS.md)."""
import os

import h5py
import numpy as np
import pytest
import yaml

from gadgetpy.simulation import Simulation

# the 48^3 Sedov run below (issue 5's must-show 3%) takes minutes: it is marked slow, which the
# default suite leaves out (README, "Tests"); test_sedov_shock_radius_24 checks the same at 24^3

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run_scene(tmp_path, scene_yml, **overrides):
    """Run params/<scene_yml> in tmp_path with overrides; return the last snapshot (h5py File)."""
    with open(os.path.join(ROOT, "params", scene_yml)) as f:
        params = yaml.safe_load(f)
    params.update({"InitCondFile": str(tmp_path / "ics.hdf5"), "OutputDir": str(tmp_path / "out"),
                   "OUTPUT_IN_DOUBLEPRECISION": True})
    params.update(overrides)
    path = tmp_path / "params.yml"
    with open(path, "w") as f:
        yaml.safe_dump(params, f)
    sim = Simulation.from_file(str(path), progress=False)
    sim.run()
    snaps = sorted(p for p in os.listdir(tmp_path / "out") if p.startswith("snapshot_"))
    return h5py.File(tmp_path / "out" / snaps[-1], "r"), sim


def energy_log(tmp_path):
    return np.loadtxt(tmp_path / "out" / "energy.txt")


def _sod_against_gadget4(tmp_path, **overrides):
    """docs/reference/PEERS.md's tube (48x24x24 + 24x12x12, gamma 1.4, t = 0.2, cubic, 64 +- 2
    neighbours, alpha 1): L1 per particle in 0.5 < x < 1.5 below GADGET-4's 0.0221 (rho), 0.0405 (v),
    0.0272 (P) (a published peer's figures on the same set-up), u > 0; returns (sim, energy drift)."""
    from gadgetpy.ic.sod import l1_errors

    f, sim = run_scene(tmp_path, "sod.yml", **overrides)
    g = f["PartType0"]
    x = g["Coordinates"][:, 0]
    l1 = l1_errors(x, g["Density"][:], g["Velocities"][:, 0], g["Pressure"][:], f["Header"].attrs["Time"])
    assert l1[0] < 0.0221 and l1[1] < 0.0405 and l1[2] < 0.0272
    assert np.all(g["InternalEnergy"][:] > 0)
    assert f["Header"].attrs["Kernel"] in (b"cubic spline", "cubic spline")
    e = energy_log(tmp_path)
    return sim, e[-1, 1] / e[0, 1] - 1


def test_sod_gamma_14_at_least_as_good_as_gadget4(tmp_path):
    """The tube with the scene file's Courant steps (64; GADGET-4 took 128): the L1 bounds above.
    The measured figures are stored in docs/validation_references.json ("sod", "24"; `gadgetpy
    validate sod --resolutions 24 --regenerate` rewrites them), energy drift +1.19e-4 among them,
    for which no bound is derived at 64 steps (test_sod_energy_at_gadget4_steps has GADGET-4's at
    its 128). At n = 12 / 16 / 32 across: L1(rho) = 0.0260 / 0.0238 / 0.0224, so the convergence is
    slow (lattice noise behind the shock)."""
    _sod_against_gadget4(tmp_path)


@pytest.mark.slow
def test_sod_energy_at_gadget4_steps(tmp_path):
    """The same tube with GADGET-4's 128 steps (MaxSizeTimestep 0.2 / 128): GADGET-4's published total
    energy error on it, +5.6e-5 (docs/reference/PEERS.md), is the bound, and the L1 bounds hold
    there too. Measured (docs/validation_references.json, "pinned_figures"): energy +1.08e-6
    (+2.5e-7 with 256 steps: second order; the 64-step run's +1.19e-4 is outside that regime), L1
    0.02139 / 0.03935 / 0.02647. Slow: twice the steps of the test above (~40 s)."""
    sim, drift = _sod_against_gadget4(tmp_path, MaxSizeTimestep=0.2 / 128)
    assert sim.step == 128
    assert abs(drift) < 5.6e-5


def _gresho(tmp_path, **kw):
    # viscosity off: no entropy is generated and every force is a pressure-gradient pair force;
    # MaxNumNgbDeviation 0.01 (the grad-h equations conserve energy for h on the constraint:
    # with a deviation of 1 the drift is 3.5e-7 over t = 0.1, with 0.01 2.6e-7); dt = 0.001
    # global (measured: the drift does not change between dt = 0.001 and 0.00025, so it is
    # not the leapfrog's O(dt^2) error)
    return run_scene(tmp_path, "gresho.yml", InitCondGenerator="gresho --n 24 --z-bits 3", ArtBulkViscConst=0.0,
                     MaxNumNgbDeviation=0.01, MaxSizeTimestep=0.001, TimeMax=kw.pop("TimeMax", 0.1),
                     TimeBetSnapshot=kw.pop("TimeBetSnapshot", 0.1), TimestepLimiter=False, **kw)


def _momenta(f):
    g = f["PartType0"]
    m = f["Header"].attrs["MassTable"][0]
    x = g["Coordinates"][:] - 0.5
    v = g["Velocities"][:]
    return (m * v).sum(0), (m * np.cross(x, v)).sum(0), (m * np.abs(v)).sum(), (m * np.abs(np.cross(x, v))).sum()


def test_gresho_conserves_energy_and_momentum(tmp_path):
    f, _ = _gresho(tmp_path)
    e = energy_log(tmp_path)
    assert np.abs(e[:, 1] / e[0, 1] - 1).max() < 1e-6
    p1, _, scale, _ = _momenta(f)
    with h5py.File(tmp_path / "out" / "snapshot_000.hdf5") as f0:
        p0, _, _, _ = _momenta(f0)
    assert np.abs(p1 - p0).max() < 1e-14 * scale


def test_open_vortex_conserves_angular_momentum(tmp_path):
    """The periodic box breaks rotational symmetry (image pairs exert torques), so angular
    momentum is tested on the same vortex without a box: the slab expands into vacuum, but the
    central pair forces keep L to round-off."""
    f, _ = _gresho(tmp_path, PERIODIC=False, TimeMax=0.05, TimeBetSnapshot=0.05)
    p1, l1, pscale, lscale = _momenta(f)
    with h5py.File(tmp_path / "out" / "snapshot_000.hdf5") as f0:
        p0, l0, _, _ = _momenta(f0)
    assert np.abs(l1 - l0).max() < 1e-13 * lscale
    assert np.abs(p1 - p0).max() < 1e-14 * pscale


def test_noh_stays_positive_and_finite(tmp_path):
    """Noh (Mach -> infinity): u and rho positive and finite at every output. At 16^3 in a box
    of side 2 the shocked sphere (r_s = t/3 = 0.1) is smaller than one smoothing length (~0.3),
    so only the infall region is compared: rho = (1 + t/r)^2 = 2.56 at r = 0.5, t = 0.3."""
    f, _ = run_scene(tmp_path, "noh.yml", InitCondGenerator="noh --n 16", TimeMax=0.3, TimeBetSnapshot=0.1)
    for k in range(4):
        with h5py.File(tmp_path / "out" / f"snapshot_{k:03d}.hdf5") as s:
            g = s["PartType0"]
            u = g["InternalEnergy"][:]
            rho = g["Density"][:]
            assert np.all(np.isfinite(u)) and np.all(u > 0) and np.all(rho > 0)
    g = f["PartType0"]
    r = np.linalg.norm(g["Coordinates"][:] - 1.0, axis=1)
    shell = g["Density"][:][(r > 0.45) & (r < 0.55)]
    # SPH smoothing of the steep (1 + t/r)^2 profile over h ~ 0.3: 10% bound (measured at 20^3: 3%)
    assert abs(np.median(shell) / 2.56 - 1) < 0.1


def _sedov_blast(tmp_path, n, radius_tolerance, min_peak):
    """Run the Sedov scene at n^3 and check the shock radius by three measures against the
    analytic R (ordering r_peak < R < r_half, r_smooth < R; each within radius_tolerance), the
    peak density, u > 0 and energy within 1.5% (measured +1.37% at 48^3)."""
    from gadgetpy.ic.sedov import analytic_radius, shock_front, shock_radius, shock_radius_smoothed

    f, _ = run_scene(tmp_path, "sedov.yml", InitCondGenerator=f"sedov --n {n} --ninject 32")
    g = f["PartType0"]
    pos, rho = g["Coordinates"][:], g["Density"][:]
    ra = analytic_radius(f["Header"].attrs["Time"])
    r_peak, peak = shock_radius(pos, rho)
    r_half = shock_front(pos, rho)
    r_smooth = shock_radius_smoothed(pos, rho, 1.0 / n)
    assert r_peak < ra < r_half and r_smooth < ra
    for r in (r_peak, r_half, r_smooth):
        assert abs(r / ra - 1) < radius_tolerance
    assert peak > min_peak
    u = g["InternalEnergy"][:]
    assert np.all(np.isfinite(u)) and np.all(u > 0)
    e = energy_log(tmp_path)
    assert abs(e[-1, 1] / e[0, 1] - 1) < 0.015


@pytest.mark.slow
def test_sedov_shock_radius(tmp_path):
    """Sedov (E = 1 in the 32 particles nearest the centre, t = 0.1, gamma 5/3, lattice in the unit
    periodic box): R = 1.1517 (E t^2 / rho)^(1/5) = 0.4585 within 3% (issue 5), at 48^3.

    Why 48^3: the radius of the peak of the binned mean density (100 bins, docs/reference/PEERS.md's metric)
    trails the front by a constant distance of about half a lattice spacing, so its error is
    first order in the spacing. Measured at 24^3 / 32^3 / 48^3: -4.58% / -3.49% / -2.40%
    (error x n = 110 / 112 / 115), and at fixed n it shrinks as R grows (32^3 at t = 0.025, 0.05,
    0.075, 0.1: -6.0, -4.3, -4.0, -3.5%). At docs/reference/PEERS.md's 32^3 the 3% is out of reach for this
    metric (GADGET-4: -2.9%, which is what 50 bins give on our run too: docs/benchmarks.md); at
    48^3 it is met with a margin of one 100-bin width (1.1% of R). The middle of the smoothed
    jump lies outside R (+2.41% at 48^3), the binning-free peak of the Gaussian-smoothed profile
    inside (-1.84%): all three within 3%. 80 s on 1 thread at load 3-4, 310 s at load 10."""
    _sedov_blast(tmp_path, 48, 0.03, 2.7)  # peak measured 2.83 (32^3: 2.47, GADGET-4 2.49; analytic 4)


def test_sedov_shock_radius_24(tmp_path):
    """The default suite's version of test_sedov_shock_radius at 24^3 (1/16 of the work). The
    three radius errors are first order in the lattice spacing: |error| x n measured at n = 24,
    32, 48 is at most 127% (24^3: peak -4.58%, half jump +3.23%, smoothed -5.28%), so the bound
    is 1.4 / n = 5.8% at n = 24."""
    _sedov_blast(tmp_path, 24, 1.4 / 24, 2.2)  # peak measured 2.28


def test_sedov_energy_contrast_1e10_needs_the_limiter(tmp_path):
    """Blast u / background u = 1e10 (24^3, E = 1 in 32 particles, u_bg = 4.32e-8). With the
    neighbour timestep limiter the run ends with u > 0 everywhere and energy within 2%; without
    it the cold particles sleep on long steps while the shock sweeps through them and the total
    energy is off by several per cent (measured in the report)."""
    common = dict(InitCondGenerator="sedov --n 24 --ninject 32 --u-background 4.32e-8")
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    f, _ = run_scene(tmp_path / "a", "sedov.yml", **common)
    u = f["PartType0"]["InternalEnergy"][:]
    assert np.all(np.isfinite(u)) and np.all(u > 0)
    e = energy_log(tmp_path / "a")
    good = abs(e[-1, 1] / e[0, 1] - 1)
    f, _ = run_scene(tmp_path / "b", "sedov.yml", TimestepLimiter=False, **common)
    e = energy_log(tmp_path / "b")
    bad = abs(e[-1, 1] / e[0, 1] - 1)
    assert good < 0.02 and bad > 2 * good
