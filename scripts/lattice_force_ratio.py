#!/usr/bin/env python3
"""Lattice discreteness: the force on single plane-wave modes of a perturbed n^3 lattice against
the continuum's 4 pi G rho psi (docs/cosmology.md, session 4).

    python scripts/lattice_force_ratio.py [--n 32] [--pmgrid 64] [--ewald]

For each mode direction m (integer wave vector), the lattice is displaced along k by
psi = A sin(k.q) k/|k| with k A = 0.01 and the accelerations are computed by the run's force
(TreePM, PMGRID --pmgrid, ASMTH 1.25, relative criterion 0.005; --ewald: tree + Ewald as well).
Printed: the ratio sum(acc . psi) / sum(4 pi G rho psi . psi) per mode and its mean over each
shell of width k_f (the shells of scripts/cosmo_box_check.py), weighted by the number of modes.
A ratio below 1 slows the mode's linear growth: in EdS the power loses 1.2 (1 - ratio)
ln(a / a_ic) (Joyce et al. 2005, PRL 95, 011304; Marcos et al. 2006, PRD 73, 103507).
"""
import argparse
import itertools
import sys

import numpy as np

MODES = [(1, 0, 0), (1, 1, 0), (1, 1, 1), (2, 0, 0), (2, 1, 0), (2, 1, 1), (2, 2, 0), (2, 2, 1), (3, 0, 0),
         (3, 1, 0), (3, 1, 1), (2, 2, 2)]


def multiplicity(m):
    """Number of wave vectors equivalent to m under the cube's symmetries (signs, permutations)."""
    return len({tuple(s * c for s, c in zip(signs, perm)) for perm in itertools.permutations(m)
                for signs in itertools.product((1, -1), repeat=3)})


def force_ratio(n, m, **force):
    from gadgetpy.gravity import accelerations

    q = (np.stack(np.meshgrid(*[np.arange(n)] * 3, indexing="ij"), axis=-1).reshape(-1, 3) + 0.5) / n
    kv = 2 * np.pi * np.array(m, dtype=np.float64)
    k = np.linalg.norm(kv)
    psi = (0.01 / k * np.sin(q @ kv))[:, None] * (kv / k)[None, :]
    acc = accelerations(np.mod(q + psi, 1.0), 1.0 / n**3, 1.0 / n / 40, G=1.0, boxsize=1.0, errtol=0.005, **force)
    return float(np.sum(acc * psi) / np.sum(4 * np.pi * psi * psi))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=32, help="lattice particles per side")
    ap.add_argument("--pmgrid", type=int, default=None, help="TreePM mesh (default 2 n)")
    ap.add_argument("--ewald", action="store_true", help="also tree + Ewald (slow)")
    args = ap.parse_args(argv)
    pmgrid = args.pmgrid or 2 * args.n
    ratios = {}
    print(f"# {args.n}^3 lattice, TreePM PMGRID {pmgrid}: force along psi / (4 pi G rho psi)")
    for m in MODES:
        ratios[m] = force_ratio(args.n, m, pmgrid=pmgrid)
        extra = f"  tree+Ewald {force_ratio(args.n, m, pmgrid=0):.5f}" if args.ewald else ""
        print(f"{str(m):10s} modes {multiplicity(m):3d}  TreePM {ratios[m]:.5f}{extra}", flush=True)
    for shell in (1, 2, 3):
        members = [m for m in MODES if round(float(np.linalg.norm(m))) == shell]
        w = np.array([multiplicity(m) for m in members])
        mean = float(np.sum(w * np.array([ratios[m] for m in members])) / w.sum())
        print(f"shell {shell}: {w.sum()} modes, mean force ratio {mean:.5f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
