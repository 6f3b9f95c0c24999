"""AccuracyPreset: fast | default | precise sets the accuracy knobs together (issue 16, item 3).

Keys the parameter file sets explicitly win over the preset; the run's module table says which
keys the preset set (``ParameterSet.preset_keys``). ``default`` sets nothing (the declared
defaults, GADGET-4's usual values). Each preset's error and cost on the Sedov and Plummer scenes
are measured by scripts/presets.py (docs/validation.md).

DesNumNgb is set only for the cubic spline (no SPHKernel and no kernel option in the file): the
other kernels' neighbour numbers differ (docs/parameters.md) and keep theirs.
"""

PRESETS = {
    "fast": {"ErrTolForceAcc": 0.02, "ErrTolTheta": 0.7, "ErrTolIntAccuracy": 0.05, "CourantFac": 0.3,
             "DesNumNgb": 32.0, "MaxNumNgbDeviation": 2.0},
    "default": {},
    "precise": {"ErrTolForceAcc": 0.0005, "ErrTolTheta": 0.3, "ErrTolIntAccuracy": 0.005, "CourantFac": 0.075,
                "DesNumNgb": 96.0, "MaxNumNgbDeviation": 0.5},
}


def apply(given):
    """The preset's keys that ``given`` (the file's converted keys) does not set: {key: value}."""
    name = given.get("AccuracyPreset", "default")
    chosen = dict(PRESETS[name])
    if "SPHKernel" in given or any("KERNEL" in key for key in given):
        chosen.pop("DesNumNgb", None)
    return {k: v for k, v in chosen.items() if k not in given}
