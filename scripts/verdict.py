"""The verdict of a scene check: each quantity, what it is compared against, the error, the
tolerance and OK/FAILED; a last line with the verdict. Used by every scripts/*_check.py."""


def stored_figures(scene, n):
    """The figures ``gadgetpy validate`` stored for a scene at resolution n
    (docs/validation_references.json, rewritten by --regenerate); {} when there are none."""
    import json
    import os

    path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs",
                        "validation_references.json")
    try:
        with open(path) as f:
            return json.load(f).get(scene, {}).get(str(n), {})
    except OSError:
        return {}


def report(title, checks, reported=()):
    """checks: [(quantity, reference, value, error, tolerance)], passing when |error| <= tolerance.
    reported: [(quantity, reference, value, stored or None)]: figures with no derived bound,
    printed against the stored figure, no verdict. Prints the table and the verdict; returns the
    exit status (0 OK, 1 FAILED)."""
    print(title)
    print(f"  {'quantity':34} {'compared against':40} {'value':>11} {'error':>11} {'tolerance':>10}  verdict")
    failed = 0
    for quantity, reference, value, error, tolerance in checks:
        ok = abs(error) <= tolerance
        failed += not ok
        print(f"  {quantity:34} {reference:40} {value:11.5g} {error:+11.4g} {tolerance:10.4g}  "
              f"{'OK' if ok else 'FAILED'}")
    for quantity, reference, value, stored in reported:
        print(f"  {quantity:34} {reference:40} {value:11.5g} {'':11} {'no bound':>10}  "
              + ("(no stored figure)" if stored is None else f"stored {stored:.5g}, moved {value - stored:+.3g}"))
    print(f"verdict: {'FAILED' if failed else 'OK'} ({len(checks) - failed} of {len(checks)} within tolerance)")
    return 1 if failed else 0


def refuse(message):
    """A check that has nothing to compare: FAILED with the reason, exit status 1."""
    print(f"verdict: FAILED ({message})")
    return 1
