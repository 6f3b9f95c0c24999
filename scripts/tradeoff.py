#!/usr/bin/env python
"""The accuracy-for-speed trade per scene (issue 16, item 2): from the default point, each
accuracy knob moved one way and the other (and the resolution), the error against the cost, the
Pareto front, and which knob buys the most accuracy per CPU second (the exchange rate
-d ln(error) / d ln(cost) of each knob's tighter setting from the default: > 1 means the error
falls faster than the cost grows).

Scenes (gadgetpy/validate/scenes.py; the scene files' own values of the knobs are replaced):
Sedov 16^3 (error |R / R_Sedov-Taylor - 1| of the smoothed profile's peak, and the energy drift),
Plummer N = 1000 over one crossing time (error |E(t) / E(0) - 1|; its r_half error is sampling
noise at this N). Cost: CPU seconds of the run (time.process_time), noisy on a loaded machine.

    python scripts/tradeoff.py [--scenes sedov,plummer] [--plot docs/tradeoff] [--markdown FILE]
"""
import argparse
import math
import os
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from gadgetpy.validate import runner  # noqa: E402
from gadgetpy.validate.scenes import SCENES  # noqa: E402

SWEEPS = {
    "sedov": {"base_n": 16, "error": "R_smooth_err", "second": "energy_drift",
              "knobs": {"resolution": (12, 20), "CourantFac": (0.3, 0.075), "DesNumNgb": (32.0, 96.0),
                        "ArtBulkViscConst": (2.0, 0.5)},
              "defaults": {"CourantFac": 0.15, "DesNumNgb": 64.0, "ArtBulkViscConst": 1.0, "MaxNumNgbDeviation": 1.0}},
    "plummer": {"base_n": 1000, "error": "energy_err", "second": "r_half_err",
                "knobs": {"resolution": (500, 2000), "ErrTolForceAcc": (0.02, 0.0005),
                          "ErrTolIntAccuracy": (0.05, 0.005)},
                "defaults": {"ErrTolForceAcc": 0.005, "ErrTolIntAccuracy": 0.025, "ErrTolTheta": 0.5}},
}


def run_point(scene, n, values, work, tag):
    r = runner.run(ROOT, SCENES[scene], n, True, os.path.join(work, tag), extra=values)
    return r


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", default="sedov,plummer")
    ap.add_argument("--plot", default=None, help="folder for <scene>_tradeoff.png (needs matplotlib)")
    ap.add_argument("--markdown", default=None, help="write the tables to this markdown file")
    args = ap.parse_args(argv)
    out = []
    with tempfile.TemporaryDirectory() as work:
        for scene in args.scenes.split(","):
            sw = SWEEPS[scene]
            points = []
            base = run_point(scene, sw["base_n"], sw["defaults"], work, f"{scene}_base")
            points.append(("default", "", base))
            for knob, settings in sw["knobs"].items():
                for value in settings:
                    if knob == "resolution":
                        r = run_point(scene, value, sw["defaults"], work, f"{scene}_n{value}")
                    else:
                        r = run_point(scene, sw["base_n"], dict(sw["defaults"], **{knob: value}), work,
                                      f"{scene}_{knob}_{value}")
                    points.append((knob, value, r))
                    print(f"{scene} {knob} = {value}: error {abs(r.metrics[sw['error']]):.4g}, "
                          f"CPU {r.cost['cpu_s']:.3g} s", flush=True)
            out.append((scene, sw, points))
    lines = []
    for scene, sw, points in out:
        base = points[0][2]
        e0, c0 = abs(base.metrics[sw["error"]]), base.cost["cpu_s"]
        pareto = [p for p in points if not any(
            abs(q[2].metrics[sw["error"]]) < abs(p[2].metrics[sw["error"]]) and q[2].cost["cpu_s"] < p[2].cost["cpu_s"]
            for q in points)]
        lines += [f"### {scene} ({SCENES[scene].doc})", "",
                  f"| knob | value | N | abs({sw['error']}) | {sw['second']} | CPU s | wall s | particle-steps | "
                  "exchange rate from default | Pareto |", "|---|---|---|---|---|---|---|---|---|---|"]
        for knob, value, r in points:
            e, c = abs(r.metrics[sw["error"]]), r.cost["cpu_s"]
            rate = ""
            if knob != "default" and c != c0 and e > 0 and e0 > 0:
                x = -math.log(e / e0) / math.log(c / c0)
                rate = f"{x:+.2f}"
            lines.append(f"| {knob} | {value} | {r.npart} | {e:.4g} | {r.metrics[sw['second']]:+.3g} | {c:.3g} | "
                         f"{r.cost['wall_s']:.3g} | {r.cost['particle_steps']} | {rate} | "
                         f"{'yes' if any(p[2] is r for p in pareto) else ''} |")
        better = [(knob, value, r) for knob, value, r in points
                  if knob != "default" and abs(r.metrics[sw["error"]]) < e0]
        free = [f"{k} = {v}" for k, v, r in better if r.cost["cpu_s"] <= c0]
        paid = sorted(((k, v, -math.log(abs(r.metrics[sw["error"]]) / e0) / math.log(r.cost["cpu_s"] / c0))
                       for k, v, r in better if r.cost["cpu_s"] > c0), key=lambda t: -t[2])
        lines.append("")
        if free:
            lines.append(f"Lower error at no more CPU than the default ({scene}): {', '.join(free)} (within this "
                         "machine's timing noise, these dominate the default).")
        if paid:
            lines.append(f"Most accuracy per CPU second from the default ({scene}): **{paid[0][0]} = {paid[0][1]}** "
                         f"(exchange rate {paid[0][2]:+.2f}" + "".join(f"; {k} = {v}: {x:+.2f}" for k, v, x in paid[1:])
                         + ").")
        if not free and not paid:
            lines.append(f"No knob lowers the error from the default ({scene}).")
        lines.append("")
        if args.plot:
            try:
                import matplotlib

                matplotlib.use("Agg")
                import matplotlib.pyplot as plt
            except ImportError:
                print("no matplotlib: no plot")
            else:
                os.makedirs(args.plot, exist_ok=True)
                fig, ax = plt.subplots(figsize=(6, 4))
                for knob in ["default"] + list(sw["knobs"]):
                    pts = [(p[2].cost["cpu_s"], abs(p[2].metrics[sw["error"]]), p[1]) for p in points if p[0] == knob]
                    if knob != "default":
                        pts.insert(1, (c0, e0, "default"))
                    ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-" if knob != "default" else "ks",
                              label=knob)
                front = sorted((p[2].cost["cpu_s"], abs(p[2].metrics[sw["error"]])) for p in pareto)
                ax.loglog([f[0] for f in front], [f[1] for f in front], "k:", lw=2, label="Pareto front")
                ax.set_xlabel("CPU s")
                ax.set_ylabel(f"|{sw['error']}|")
                ax.set_title(f"{scene}: error against cost, one knob at a time", fontsize=8)
                ax.legend(fontsize=7)
                fig.savefig(os.path.join(args.plot, f"{scene}_tradeoff.png"), dpi=110)
                plt.close(fig)
                lines += [f"![{scene}](tradeoff/{scene}_tradeoff.png)", ""]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines.append(f"(measured by `python scripts/tradeoff.py`; {os.cpu_count()} cores, load average {load:.1f} at the end)")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
