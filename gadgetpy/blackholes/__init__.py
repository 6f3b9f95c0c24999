"""Black holes and AGN feedback (issue 15): Springel, Di Matteo & Hernquist 2005, MNRAS 361, 776
(SDH05), after GADGET-3's blackhole.c: type-5 sinks with a dynamical and a sub-grid mass, seeding in
FOF groups, Bondi-Hoyle accretion capped at the Eddington rate, thermal feedback, stochastic
swallowing of gas, black-hole mergers.

model.py holds the rates as array functions, module.py the run's module (BLACK_HOLES), declare.py
its parameters and fields. docs/blackholes.md has the details and the checks.
"""
