"""Analysis of snapshots: linear theory (linear.py: Eisenstein & Hu 1998 P(k), sigma(R)),
power spectra (power.py), friends-of-friends groups (fof.py) and halo mass functions
(massfunction.py)."""
