"""Blastwave supernova feedback (issue 14, item 4): Stinson et al. 2006, MNRAS 373, 1074, as
GASOLINE/ChaNGa do it: young star particles give their SN II energy to their gas neighbours and
switch off their cooling within the McKee & Ostriker (1977) blast radius for the end of the
snowplow phase.

model.py holds the physics as array functions (IMF, stellar lifetimes, R_E, t_E), module.py the
run's module (BLASTWAVE_FEEDBACK), declare.py its parameters and fields. docs/blastwave.md has the
details and the checks.
"""
