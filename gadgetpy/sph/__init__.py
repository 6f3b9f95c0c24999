"""Smoothed particle hydrodynamics: kernels, cell-grid neighbour search, density loop with
adaptive smoothing lengths, density-entropy equations of motion with viscosity and conduction
(see module.py for how it plugs into a run)."""
