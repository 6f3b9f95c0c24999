"""Check a run with blastwave feedback (params/blastwave_box.yml, or any run with BLASTWAVE_FEEDBACK):
the SN II energy each star particle has given to the gas by the last snapshot against the energy
its population releases by its age.

    python scripts/blastwave_box_check.py params/blastwave_box.yml     (or the run's OutputDir)

Reference: E(age) = m_* dESN n_SN f(age), n_SN the SN II (dMSNIImin..dMSNIImax) per Msun of the
run's IMF (achIMF) and f the fraction of them whose Raiteri et al. (1996) lifetime at the star's
Metallicity is below its age (gadgetpy.blastwave.model, checked against closed forms in
tests/blastwave/test_bw_model.py). The snapshot is written at a sync point, where every star has
just given what it released by then, so the stars' SNIIEnergyReleased must equal E(age) to
round-off: tolerance 1e-10 relative per star and 1e-12 for the sum (the module computes the same
expression; what this checks is that no event was lost, doubled or left half-done, across restarts
and ranks too). Also printed: the gas whose cooling is off at the snapshot (CoolingShutoffTime in
the future) and its median temperature against the rest's.
"""
import argparse
import glob
import os
import sys

import h5py
import numpy as np
import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from verdict import refuse, report  # noqa: E402


def output_dir(path):
    if os.path.isdir(path):
        return path
    with open(path) as f:
        return yaml.safe_load(f)["OutputDir"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", help="the parameter file of the run, or its OutputDir")
    args = ap.parse_args(argv)
    out = output_dir(args.run)
    snaps = sorted(glob.glob(os.path.join(out, "snapshot_*.hdf5")))
    if len(snaps) < 2:
        return refuse(f"nothing to compare: {len(snaps)} snapshot(s) in {out}, the initial state only")
    with open(os.path.join(out, "used_parameters.yml")) as f:
        params = yaml.safe_load(f)
    if params.get("ComovingIntegrationOn"):
        return refuse("comoving runs: the stars' ages need the cosmology (not done here)")
    from gadgetpy.blastwave.model import IMF, SupernovaII
    from gadgetpy.cooling import CoolingTables, gas_state
    from gadgetpy.units import SEC_PER_YEAR, SOLAR_MASS, Units

    units = Units(params["UnitLength_in_cm"], params["UnitMass_in_g"], params["UnitVelocity_in_cm_per_s"])
    sn = SupernovaII(IMF(params["achIMF"]), params["dMSNIImin"], params["dMSNIImax"])
    e_sn = params["dESN"] * sn.per_msun / SOLAR_MASS / units.specific_energy  # code energy per code mass
    with h5py.File(snaps[-1], "r") as f:
        time = float(f["Header"].attrs["Time"])
        mass_table = f["Header"].attrs["MassTable"]
        if "PartType4" not in f:
            return refuse(f"nothing to compare: no star particles in {snaps[-1]}")
        s = f["PartType4"]
        m = s["Masses"][...] if "Masses" in s else np.full(len(s["ParticleIDs"]), mass_table[4])
        released = s["SNIIEnergyReleased"][...]
        age = (time - s["StellarFormationTime"][...]) * units.time / SEC_PER_YEAR
        z = s["Metallicity"][...] if "Metallicity" in s else np.zeros(len(m))
        g = f["PartType0"]
        shut = g["CoolingShutoffTime"][...] > time
        u, rho = g["InternalEnergy"][...], g["Density"][...]
        ne = g["ElectronAbundance"][...] if "ElectronAbundance" in g else None
    expected = m * e_sn * sn.fraction_released(age, z)
    if not np.any(expected > 0):
        return refuse(f"nothing to compare: no star of {snaps[-1]} is old enough to have exploded")
    rel = np.abs(released - expected) / np.where(expected > 0, expected, 1.0)
    rel = np.where(expected > 0, rel, np.abs(released) / (m * e_sn))
    total = float(np.sum(expected))
    print(f"{snaps[-1]}: t = {time * units.time / SEC_PER_YEAR / 1e6:.4g} Myr, {len(m)} stars, "
          f"{int(np.sum(expected > 0))} exploding or exploded, {int(np.sum(expected == m * e_sn))} done; "
          f"SN II energy released {total * units.mass * units.specific_energy:.4g} erg")
    tables = CoolingTables(treecool_file=None)
    temp = gas_state(u, rho, 0.0, None, tables, units, ne_guess=ne, uvb=False)["temperature"]
    if shut.any():
        print(f"gas with cooling off now: {int(shut.sum())} of {len(shut)}, median T {np.median(temp[shut]):.3g} K "
              f"(the rest: {np.median(temp[~shut]):.3g} K)")
    checks = [("per-star SNIIEnergyReleased", "m dESN n_SN f(age) (IMF, Raiteri 96)", float(rel.max()),
               float(rel.max()), 1e-10),
              ("sum over the stars", f"{total:.6g} (code units)", float(np.sum(released)),
               float(np.sum(released) / total - 1.0), 1e-12)]
    return report(f"blastwave feedback {out}", checks)


if __name__ == "__main__":
    sys.exit(main())
